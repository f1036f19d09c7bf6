//! Outputs for people and programs: the JSON fields shared with `arrangement.json`
//! (SPEC 6), the `inspect` report, and the coloured-surfaces PLY export.

mod inspect_json;
mod scene_json;
mod surfaces_ply;

pub use inspect_json::{
    CandidateCount, FrameJson, InspectReport, ScanJson, SurfaceCount, Timings, INSPECT_FORMAT,
};
pub use scene_json::{FloorJson, HeadroomJson, SceneFields, SurfaceJson};
pub use surfaces_ply::{
    assign_surfaces, color_surfaces, surface_color, write_surfaces_ply, SURFACE_TOLERANCE,
};
