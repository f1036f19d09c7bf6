//! The labelled scene file, `scene.json` beside its scan (SPEC 6): room type, the
//! generator's furniture (ground truth for the generator and pictures only; the
//! pipeline never reads it), the object list, and each labeller's placements.
//!
//! Every position in this file is in the room's *world* frame (z up, floor z = 0);
//! `world_from_scan` maps the scan's own coordinates into it.

use crate::bench_data::office_clouds::PartRecord;
use crate::bench_data::Viewpoint;
use crate::objects::Category;

use super::furniture::{FurnitureKind, SupportRegion};
use super::room::RoomType;

/// The `format` value of this version of the file.
pub const SCENE_FORMAT: &str = "place-cloud/scene@1";

/// `scene.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Always [`SCENE_FORMAT`].
    pub format: String,
    /// Room name, unique in its benchmark (`office_03`); also its folder name.
    pub name: String,
    /// Kitchen, living room or office.
    pub room_type: RoomType,
    /// The seed this room was generated from.
    pub seed: u64,
    /// The fused scan, a file name relative to this file's folder.
    pub scan: String,
    /// Optional single organised views written beside the scan.
    #[serde(default)]
    pub frames: Vec<FrameFiles>,
    /// Maps scan coordinates to the world frame: rigid 4x4, row-major.
    pub world_from_scan: [f64; 16],
    /// Where the virtual sensor stood for each fused view, world frame.
    pub viewpoints: Vec<Viewpoint>,
    /// Inside extent (x, y), metres.
    pub room_size: [f32; 2],
    /// Floor to ceiling, metres.
    pub wall_height: f32,
    /// Ground truth furniture (never read by the pipeline).
    pub furniture: Vec<FurnitureRecord>,
    /// The room's object list.
    pub objects: Vec<ObjectEntry>,
    /// One complete arrangement of `objects` per simulated labeller.
    pub labellings: Vec<Labelling>,
}

/// One organised RGB-D view of the room, file names relative to `scene.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameFiles {
    /// 16-bit depth PNG.
    pub depth: String,
    /// 8-bit colour PNG.
    pub color: String,
    /// Intrinsics JSON {fx, fy, cx, cy, depth_scale}.
    pub intrinsics: String,
    /// Maps this frame's camera coordinates to the world: rigid 4x4, row-major.
    pub world_from_camera: [f64; 16],
}

/// One furniture piece as stored (world frame).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FurnitureRecord {
    /// Index in the list.
    pub id: usize,
    /// What it is.
    pub kind: FurnitureKind,
    /// Bottom centre of the overall box, metres.
    pub bottom_center: [f32; 3],
    /// Yaw, radians (local +y is the front).
    pub yaw: f32,
    /// Overall (w, d, h), metres.
    pub size: [f32; 3],
    /// The piece it serves or faces.
    pub serves: Option<usize>,
    /// Its boxes.
    pub parts: Vec<PartRecord>,
    /// Where objects may rest on it.
    pub supports: Vec<SupportRegion>,
}

/// One line of the object list: a category and how many.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectEntry {
    /// The category.
    pub category: Category,
    /// Instances (>= 1); box sizes are the catalogue defaults.
    pub count: usize,
}

/// One labeller's arrangement of the whole list.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Labelling {
    /// Labeller index within the room (0..).
    pub labeller: usize,
    /// The personal traits drawn for this room (SPEC Appendix B).
    pub traits: LabellerTraits,
    /// One placement per object instance.
    pub placements: Vec<LabelledPlacement>,
}

/// A labeller's personal traits (SPEC Appendix B).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabellerTraits {
    /// Right-handed (85 %).
    pub right_handed: bool,
    /// Position noise scale, metres (0.02-0.10).
    pub position_noise: f32,
    /// Yaw noise scale, radians (5-15 degrees).
    pub yaw_noise: f32,
    /// Where this labeller puts books (a rulebook option name).
    pub books: String,
    /// Where this labeller puts a laptop (a rulebook option name).
    pub laptop: String,
}

/// One object instance as a labeller placed it, world frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelledPlacement {
    /// The category.
    pub category: Category,
    /// Instance index within the category (0..count).
    pub instance: usize,
    /// Bottom centre of the object's box, metres.
    pub position: [f32; 3],
    /// Yaw, radians (local +y is the object's front).
    pub yaw: f32,
    /// The furniture piece it rests on (`None` for the floor).
    pub furniture: Option<usize>,
    /// The support region's name on that piece, or `floor`.
    pub support: String,
    /// The rulebook option that put it there (e.g. `monitor/desk_facing_chair`).
    pub rule: String,
}
