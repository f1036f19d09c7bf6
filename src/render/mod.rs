//! Pictures for people, as PNG in pure Rust: a small raster layer (anti-aliased
//! shapes and embedded-font text on an RGBA canvas) and the pictures drawn with it:
//! top-down and perspective views of arrangements, heat maps and the potential.
//! (A benchmark room's picture is drawn by [`crate::synth::room_picture`].)

pub mod arrangement_perspective;
pub mod arrangement_topdown;
pub mod canvas;
pub mod palette;
pub mod pinhole_camera;
pub mod placement_heatmap;
pub mod pose_heatmap;
pub mod potential_density;
pub mod raster;
pub mod text;
pub mod topdown_map;
pub mod topdown_view;

pub use arrangement_perspective::{render_arrangement_perspective, PerspectiveSettings};
pub use arrangement_topdown::{render_arrangement_topdown, ArrangementPicture, PictureObject};
pub use canvas::{Canvas, LabelStyle, Rgba};
pub use pinhole_camera::{scan_camera, PinholeCamera, Viewpoint};
pub use placement_heatmap::{
    render_placement_heatmap, render_placement_heatmaps, PlacementHeatmap,
};
pub use pose_heatmap::{render_pose_heatmap, PoseHeatmap};
pub use potential_density::{render_potential_density, PotentialPicture};
pub use text::TextStyle;
pub use topdown_view::TopdownView;
