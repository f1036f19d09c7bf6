//! The labelled scene file, `scene.json` beside its scan (SPEC 6): room type, the
//! generator's furniture (ground truth for the generator and pictures only; the
//! pipeline never reads it), the object list, and each labeller's placements.
//!
//! Every position in this file is in the room's *world* frame (z up, floor z = 0);
//! `world_from_scan` maps the scan's own coordinates into it.

use crate::objects::Category;
use crate::synth::office_clouds::PartRecord;
use crate::synth::Viewpoint;

use super::furniture::{FurnitureKind, SupportRegion};
use super::room::RoomType;

/// The `format` value of this version of the file.
pub const SCENE_FORMAT: &str = "place-cloud/scene@1";

/// `scene.json`.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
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
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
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
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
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
#[derive(
    Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
#[serde(deny_unknown_fields)]
pub struct ObjectEntry {
    /// The category.
    pub category: Category,
    /// Instances (>= 1); box sizes are the catalogue defaults.
    pub count: usize,
}

/// One labeller's arrangement of the whole list.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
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
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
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
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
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

/// Largest deviation from orthonormality accepted in a rigid 4x4.
const RIGID_TOLERANCE: f64 = 1e-4;

impl SceneFile {
    /// Reads and validates `path` (a `scene.json`): a clear error naming the file and
    /// the problem (serde's message with line and column for bad JSON or wrong types;
    /// [`SceneFile::validate`] for the rest).
    pub fn load(path: &std::path::Path) -> crate::Result<SceneFile> {
        let text = std::fs::read_to_string(path).map_err(|e| crate::Error::io(path, e))?;
        let scene: SceneFile = serde_json::from_str(&text)
            .map_err(|e| crate::Error::format(path, format!("not a valid scene file: {e}")))?;
        scene.validate(path)?;
        Ok(scene)
    }

    /// Checks what serde cannot: the `format`, that the scan exists beside `path`,
    /// rigid and finite frames, finite positive sizes, finite positions and yaws, a
    /// non-empty object list without repeated categories, at least one labelling,
    /// distinct labeller ids, every labelling placing each object instance
    /// (category, instance < count) exactly once, and furniture ids in range.
    /// `path` is the file's own path (for messages and to find the scan).
    pub fn validate(&self, path: &std::path::Path) -> crate::Result<()> {
        use std::collections::{BTreeMap, BTreeSet};
        let bad = |problem: String| Err(crate::Error::content(path, problem));
        if self.format != SCENE_FORMAT {
            return Err(crate::Error::format(
                path,
                format!("format is '{}', expected '{SCENE_FORMAT}'", self.format),
            ));
        }
        let dir = path.parent().unwrap_or(std::path::Path::new("."));
        let scan = dir.join(&self.scan);
        if self.scan.is_empty() || !scan.is_file() {
            return bad(format!("scan file '{}' is missing", scan.display()));
        }
        if let Some(p) = rigid_problem(&self.world_from_scan) {
            return bad(format!("world_from_scan is not a rigid transform: {p}"));
        }
        for (k, f) in self.frames.iter().enumerate() {
            if let Some(p) = rigid_problem(&f.world_from_camera) {
                return bad(format!(
                    "frames[{k}].world_from_camera is not a rigid transform: {p}"
                ));
            }
        }
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if !(positive(self.room_size[0]) && positive(self.room_size[1])) {
            return bad(format!(
                "room_size {:?} must be two positive finite sizes in metres",
                self.room_size
            ));
        }
        if !positive(self.wall_height) {
            return bad(format!(
                "wall_height {} must be a positive finite height in metres",
                self.wall_height
            ));
        }
        for (k, v) in self.viewpoints.iter().enumerate() {
            if !all_finite(&v.eye) || !all_finite(&v.target) {
                return bad(format!("viewpoints[{k}] has a non-finite number"));
            }
        }
        for (k, f) in self.furniture.iter().enumerate() {
            if f.id != k {
                return bad(format!("furniture[{k}] has id {}, expected {k}", f.id));
            }
            let finite = all_finite(&f.bottom_center)
                && f.yaw.is_finite()
                && all_finite(&f.size)
                && f.parts.iter().all(|p| {
                    all_finite(&p.bottom_center) && p.yaw.is_finite() && all_finite(&p.size)
                })
                && f.supports.iter().all(|s| {
                    s.center.iter().all(|v| v.is_finite())
                        && s.yaw.is_finite()
                        && all_finite(&s.extent)
                        && !s.headroom.is_nan()
                });
            if !finite {
                return bad(format!("furniture[{k}] has a non-finite number"));
            }
            if let Some(s) = f.serves {
                if s >= self.furniture.len() {
                    return bad(format!(
                        "furniture[{k}] serves piece {s}, but there are {} pieces",
                        self.furniture.len()
                    ));
                }
            }
        }
        if self.objects.is_empty() {
            return bad("the object list is empty".into());
        }
        let mut counts: BTreeMap<Category, usize> = BTreeMap::new();
        for o in &self.objects {
            if o.count == 0 {
                return bad(format!("object '{}' has count 0", o.category));
            }
            if counts.insert(o.category, o.count).is_some() {
                return bad(format!(
                    "object '{}' is listed twice in objects",
                    o.category
                ));
            }
        }
        if self.labellings.is_empty() {
            return bad("no labellings: at least one labeller must place the list".into());
        }
        let mut ids = BTreeSet::new();
        for l in &self.labellings {
            if !ids.insert(l.labeller) {
                return bad(format!("labeller id {} appears twice", l.labeller));
            }
            let who = format!("labeller {}", l.labeller);
            if !(l.traits.position_noise.is_finite() && l.traits.yaw_noise.is_finite()) {
                return bad(format!("{who}: traits have a non-finite noise"));
            }
            let mut seen = BTreeSet::new();
            for p in &l.placements {
                let what = format!("{who}: {} #{}", p.category, p.instance);
                match counts.get(&p.category) {
                    None => {
                        return bad(format!(
                            "{what} is placed, but '{}' is not in objects",
                            p.category
                        ))
                    }
                    Some(&n) if p.instance >= n => {
                        return bad(format!(
                            "{what} is placed, but objects lists {n} '{}'",
                            p.category
                        ))
                    }
                    _ => {}
                }
                if !seen.insert((p.category, p.instance)) {
                    return bad(format!("{what} is placed twice"));
                }
                if !all_finite(&p.position) || !p.yaw.is_finite() {
                    return bad(format!("{what} has a non-finite position or yaw"));
                }
                if let Some(fid) = p.furniture {
                    if fid >= self.furniture.len() {
                        return bad(format!(
                            "{what} rests on furniture {fid}, but there are {} pieces",
                            self.furniture.len()
                        ));
                    }
                }
            }
            let expected: usize = counts.values().sum();
            if seen.len() != expected {
                let missing: Vec<String> = counts
                    .iter()
                    .flat_map(|(&c, &n)| (0..n).map(move |i| (c, i)))
                    .filter(|k| !seen.contains(k))
                    .take(5)
                    .map(|(c, i)| format!("{c} #{i}"))
                    .collect();
                return bad(format!(
                    "{who} places {} of {expected} object instances; missing {}",
                    seen.len(),
                    missing.join(", ")
                ));
            }
        }
        Ok(())
    }

    /// The room's floor diagonal, metres: the evaluation's location penalty for an
    /// instance a method leaves unplaced.
    pub fn diagonal(&self) -> f32 {
        self.room_size[0].hypot(self.room_size[1])
    }
}

fn all_finite(v: &[f32]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Why a row-major 4x4 is not a rigid transform, if it is not.
fn rigid_problem(m: &[f64; 16]) -> Option<String> {
    if m.iter().any(|v| !v.is_finite()) {
        return Some("it has a non-finite entry".into());
    }
    let bottom = [m[12], m[13], m[14], m[15]];
    if bottom != [0.0, 0.0, 0.0, 1.0] {
        return Some(format!("its last row is {bottom:?}, expected [0, 0, 0, 1]"));
    }
    let r = nalgebra::Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let err = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max();
    if err > RIGID_TOLERANCE {
        return Some(format!(
            "its rotation part is not orthonormal (R^T R deviates by {err:.2e})"
        ));
    }
    if r.determinant() < 0.0 {
        return Some("its rotation part is a reflection (determinant < 0)".into());
    }
    None
}

/// A rigid 4x4 stored row-major, as an isometry (after [`SceneFile::validate`]).
pub fn rigid_from_row_major(m: &[f64; 16]) -> crate::math::Rigid {
    let r = nalgebra::Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let rot = nalgebra::UnitQuaternion::from_matrix(&r);
    crate::math::Rigid::from_parts(nalgebra::Translation3::new(m[3], m[7], m[11]), rot)
}
