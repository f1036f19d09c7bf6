//! Outputs for people and programs: `arrangement.json` and its PLY (SPEC 6), the JSON
//! fields it shares with the `inspect` report, and the coloured-surfaces PLY export.

mod arrangement_json;
mod arrangement_ply;
mod index_html;
mod inspect_json;
mod objects_mesh_ply;
mod scene_json;
mod surfaces_ply;

pub use arrangement_json::{
    p3, pose_sensor, r4, ArrangementReport, Conventions, FramesJson, HumanJson, ObjectJson,
    PoseJson, ARRANGEMENT_FORMAT,
};
pub use arrangement_ply::{
    arrangement_cloud, box_edge_points, skeleton_points, write_arrangement_ply, LabelledCloud,
    OBJECT_COLORS,
};
pub use index_html::{html_escape, index_html, picture_caption, INDEX_FILE};
pub use inspect_json::candidate_counts;
pub use inspect_json::{
    CandidateCount, FrameJson, InspectReport, ScanJson, SurfaceCount, Timings, INSPECT_FORMAT,
};
pub use objects_mesh_ply::{
    write_objects_mesh, Drawing, TriangleMesh, GIVEN_ID_BASE, LIMB_THICKNESS, OBJECTS_MESH_FILE,
    SKELETON_ID_BASE,
};
pub use scene_json::{FloorJson, HeadroomJson, SceneFields, SurfaceJson};
pub use surfaces_ply::{
    assign_surfaces, color_surfaces, surface_color, write_surfaces_ply, SURFACE_TOLERANCE,
};
