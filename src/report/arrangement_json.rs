//! `arrangement.json` (SPEC 6): where each object went, which way it faces, the
//! imagined person who explains it, and the scene it was placed in. Field names are
//! fixed by SPEC 6; more fields are welcome.

use super::inspect_json::{ScanJson, Timings};
use super::scene_json::SceneFields;
use crate::math::{row_major, Matrix4, Point3, Rigid};

/// The `format` field of an arrangement.
pub const ARRANGEMENT_FORMAT: &str = "place-cloud/arrangement@1";

/// The whole file.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct ArrangementReport {
    /// [`ARRANGEMENT_FORMAT`].
    pub format: String,
    /// Units, frames, matrix layout and joint names: what the numbers below mean.
    #[serde(flatten)]
    pub conventions: Conventions,
    /// What was read.
    pub scan: ScanJson,
    /// The method (`dp`, `dp+obj`, `fmm`, or a baseline).
    pub method: String,
    /// The seed.
    pub seed: u64,
    /// Which model: `embedded` or the model file's path.
    pub model: String,
    /// `canonical_from_sensor`, `floor`, `surfaces`.
    #[serde(flatten)]
    pub scene: SceneFields,
    /// One entry per requested instance, in request order.
    pub objects: Vec<ObjectJson>,
    /// The most used hallucinated poses, most used first.
    pub poses: Vec<PoseJson>,
    /// Candidate poses considered (P0's support).
    pub pose_candidates: usize,
    /// Things a user should know.
    pub warnings: Vec<String>,
    /// Milliseconds per stage, in order.
    pub timings_ms: Timings,
}

/// What the file's numbers mean, stated in the file (`units`, `angle_units`,
/// `frames`, `matrix_layout`, `yaw_convention`, `joint_names`). Missing in files of
/// earlier versions, which read with these defaults.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Conventions {
    /// Unit of every length and position: `metres`.
    pub units: String,
    /// Unit of every angle (yaws): `radians`.
    pub angle_units: String,
    /// The two frames positions and matrices refer to.
    pub frames: FramesJson,
    /// Layout of every 4x4 matrix (`canonical_from_sensor`, `pose_sensor`):
    /// `row-major`, 16 numbers, the last row `0 0 0 1`.
    pub matrix_layout: String,
    /// How a yaw turns a box or a person.
    pub yaw_convention: String,
    /// Names of the 15 joints, in the order of each pose's `joints`.
    pub joint_names: Vec<String>,
}

/// The frames' names and definitions.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct FramesJson {
    /// The canonical frame (positions, polygons, roots, joints).
    pub canonical: String,
    /// The scan file's own frame (`pose_sensor`, `floor.normal_sensor`).
    pub sensor: String,
}

impl Default for Conventions {
    fn default() -> Self {
        Conventions {
            units: "metres".into(),
            angle_units: "radians".into(),
            frames: FramesJson {
                canonical: "z up, floor at z = 0, x and y horizontal (a rigid map of the \
                            sensor frame: canonical_from_sensor)"
                    .into(),
                sensor: "the scan file's own coordinates, scaled to metres by \
                         scan.units_scale"
                    .into(),
            },
            matrix_layout: "row-major".into(),
            yaw_convention: "counter-clockwise about +z seen from above; yaw t faces \
                             (-sin t, cos t); an object's front is its local +y, its \
                             size is (w along local x, d along local y, h along z)"
                .into(),
            joint_names: crate::humans::Joint::ALL
                .iter()
                .map(|j| crate::model::model_file::joint_name_of(*j).to_string())
                .collect(),
        }
    }
}

/// The name to show each object by, in order: its alias (`name`), else its category;
/// numbered from 1 (`mug 2`) when that name has more than one instance.
pub fn object_labels(objects: &[ObjectJson]) -> Vec<String> {
    crate::objects::numbered_labels(
        objects
            .iter()
            .map(|o| o.name.clone().unwrap_or_else(|| o.category.clone()))
            .collect(),
    )
}

/// One requested instance.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct ObjectJson {
    /// Category name.
    pub category: String,
    /// The alias it was asked by (`mug` for `dishware`), when not the category's name.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub name: Option<String>,
    /// Instance index within the category.
    pub instance: usize,
    /// Whether it was placed.
    pub placed: bool,
    /// Bottom centre, canonical frame, metres (placed only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub position: Option<[f64; 3]>,
    /// Yaw about +z, radians; local +y is the front (placed only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub yaw: Option<f64>,
    /// Box (w, d, h), metres.
    pub size: [f64; 3],
    /// The box frame (origin at the bottom centre) in the scan's own coordinates,
    /// 4x4 row-major (placed only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub pose_sensor: Option<[f64; 16]>,
    /// Supporting surface id (placed only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub surface: Option<usize>,
    /// Share of samples in the chosen neighbourhood (or the method's confidence), 0-1;
    /// the same as `sample_share`, kept under SPEC 6's name.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub confidence: Option<f64>,
    /// Share of the sampler's samples in the chosen neighbourhood, 0-1: how sure the
    /// method is of this place among the feasible ones (relative, not absolute).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub sample_share: Option<f64>,
    /// Absolute plausibility of the place, 0-1: the percentile of its best height score
    /// (Eq. 1's height term, the best pose) among the training placements of its category under their rooms'
    /// poses. Absent for baselines and where no pose could be imagined.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub plausibility: Option<f64>,
    /// The imagined person who explains it.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub human: Option<HumanJson>,
    /// Why it was not placed.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub reason: Option<String>,
}

/// A human pose: `type`, `activity`, `root`, `yaw` (SPEC 6).
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct HumanJson {
    /// Skeleton type (`sitting_upright`, ...).
    #[serde(rename = "type")]
    pub kind: String,
    /// Activity (`working`, ...).
    pub activity: String,
    /// Pelvis, canonical frame, metres.
    pub root: [f64; 3],
    /// Facing yaw, radians.
    pub yaw: f64,
    /// Share of this object's samples near its placement that this pose explained.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub share: Option<f64>,
}

/// One of the most used poses.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct PoseJson {
    /// The pose.
    #[serde(flatten)]
    pub human: HumanJson,
    /// Share of all object-samples assigned to it, 0-1.
    pub usage: f64,
    /// Its 15 joints, canonical frame, metres, in the order of `joint_names`.
    pub joints: Vec<[f64; 3]>,
}

/// Rounds to 0.1 mm / 1e-4 rad so files stay readable and diff well.
pub fn r4(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

/// A point, rounded.
pub fn p3(p: &Point3) -> [f64; 3] {
    [p.x as f64, p.y as f64, p.z as f64].map(r4)
}

/// The box frame of an object at `position` (bottom centre, canonical) with `yaw`,
/// in the scan's coordinates: `sensor_from_canonical * T(position) * Rz(yaw)`, 4x4
/// row-major.
pub fn pose_sensor(canonical_from_sensor: &Rigid, position: &Point3, yaw: f32) -> [f64; 16] {
    let local = Rigid::from_parts(
        nalgebra::Translation3::new(position.x as f64, position.y as f64, position.z as f64),
        nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw as f64),
    );
    let m: Matrix4 = (canonical_from_sensor.inverse() * local).to_homogeneous();
    row_major(&m).map(|v| (v * 1e6).round() / 1e6)
}
