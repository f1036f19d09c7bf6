//! The `place-cloud inspect --json` report (and `inspect.json` under `--out`): the scan,
//! the frame, the SPEC 6 scene fields, candidate counts per category and surface, and
//! timings.

use super::scene_json::SceneFields;
use crate::cloud::{Layout, PointCloud, SourceFormat};
use crate::scene::UpSource;
use crate::Scene;
use serde::ser::SerializeMap;

/// The `format` field of an inspect report.
pub const INSPECT_FORMAT: &str = "place-cloud/inspect@1";

/// Everything `inspect` found.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct InspectReport {
    /// [`INSPECT_FORMAT`].
    pub format: String,
    /// What was read.
    pub scan: ScanJson,
    /// Seed of every random choice.
    pub seed: u64,
    /// How up was decided.
    pub frame: FrameJson,
    /// `canonical_from_sensor`, `floor`, `surfaces` (SPEC 6).
    #[serde(flatten)]
    pub scene: SceneFields,
    /// Feasible candidates per requested category and surface (empty without `--objects`).
    pub candidates: Vec<CandidateCount>,
    /// Things a user should know (fallbacks, weak evidence).
    pub warnings: Vec<String>,
    /// Milliseconds per stage, in order.
    pub timings_ms: Timings,
}

/// The scan as read.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct ScanJson {
    /// The file (the depth PNG for RGB-D frames).
    pub path: String,
    /// `ply`, `pcd`, `rgbd` or `memory`.
    pub format: String,
    /// Points the file declared, including invalid ones.
    pub points_declared: usize,
    /// Points dropped as NaN/inf or zero depth.
    pub invalid_dropped: usize,
    /// Points kept after reading.
    pub points: usize,
    /// Points after down-sampling and outlier removal.
    pub points_preprocessed: usize,
    /// Whether the scan is a single organised view (a range image).
    pub organised: bool,
    /// Image width and height, pixels, for organised scans.
    pub image: Option<[u32; 2]>,
    /// Scale applied to the file's coordinates to get metres (1 or 0.001).
    pub units_scale: f64,
}

impl ScanJson {
    /// Facts of the raw cloud and its preprocessed scene.
    pub fn of(raw: &PointCloud, scene: &Scene, units_scale: f64) -> Self {
        let p = &raw.provenance;
        let format = match p.format {
            SourceFormat::Ply => "ply",
            SourceFormat::Pcd => "pcd",
            SourceFormat::Rgbd => "rgbd",
            SourceFormat::Memory => "memory",
        };
        ScanJson {
            path: p.path.display().to_string(),
            format: format.into(),
            points_declared: p.declared,
            invalid_dropped: p.invalid_dropped,
            points: raw.len(),
            points_preprocessed: scene.cloud.len(),
            organised: raw.is_organised(),
            image: match raw.layout {
                Layout::Organised { width, height, .. } => Some([width, height]),
                Layout::Unorganised => None,
            },
            units_scale,
        }
    }
}

/// How up was decided (SPEC 3.3).
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct FrameJson {
    /// `floor`, `table_fallback` or `hint`.
    pub up_source: String,
    /// How sure the choice is, 0-1.
    pub confidence: f64,
    /// Points on the floor (or fallback) plane.
    pub floor_inliers: usize,
}

impl FrameJson {
    /// From a scene's frame.
    pub fn of(scene: &Scene) -> Self {
        let f = &scene.frame;
        FrameJson {
            up_source: match f.source {
                UpSource::Floor => "floor",
                UpSource::TableFallback => "table_fallback",
                UpSource::Hint => "hint",
            }
            .into(),
            confidence: (f.confidence as f64 * 1e4).round() / 1e4,
            floor_inliers: f.floor_inliers,
        }
    }
}

/// Feasible candidates of one requested category.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct CandidateCount {
    /// Canonical category name.
    pub category: String,
    /// Instances requested.
    pub count: usize,
    /// Box used (w, d, h), metres.
    pub size: [f64; 3],
    /// Candidates over all surfaces (positions x yaws).
    pub total: usize,
    /// Per surface, in surface order (every surface listed, zeros included).
    pub per_surface: Vec<SurfaceCount>,
}

/// Candidates of a category on one surface.
#[derive(
    Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
pub struct SurfaceCount {
    /// Surface id.
    pub surface: usize,
    /// Feasible candidates on it.
    pub count: usize,
}

/// Milliseconds per stage in run order; serialised as a JSON object in that order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timings(pub Vec<(String, f64)>);

impl Timings {
    /// Appends a stage.
    pub fn push(&mut self, stage: &str, ms: f64) {
        self.0.push((stage.to_string(), (ms * 1e3).round() / 1e3));
    }

    /// Sum over stages, ms.
    pub fn total(&self) -> f64 {
        self.0.iter().map(|(_, ms)| ms).sum()
    }
}

impl serde::Serialize for Timings {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl schemars::JsonSchema for Timings {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Timings".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "Milliseconds per stage (stage name: ms), in run order.",
            "type": "object",
            "additionalProperties": {"type": "number", "minimum": 0}
        })
    }
}

impl<'de> serde::Deserialize<'de> for Timings {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Timings;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map of stage name to milliseconds")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Timings, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = a.next_entry::<String, f64>()? {
                    out.push((k, v));
                }
                Ok(Timings(out))
            }
        }
        d.deserialize_map(V)
    }
}

/// `inspect.json`'s candidate counts: per requested category (`sets[i]` is the
/// feasible candidates of `objects[i]`, from [`crate::job::candidates`]) its total and
/// its count per surface.
pub fn candidate_counts(
    scene: &crate::Scene,
    objects: &[crate::objects::ObjectRequest],
    sets: &[crate::objects::CandidateSet],
) -> Vec<CandidateCount> {
    objects
        .iter()
        .zip(sets)
        .map(|(req, set)| CandidateCount {
            category: req.category.name().to_string(),
            count: req.count,
            size: [set.size.x, set.size.y, set.size.z].map(|v| v as f64),
            total: set.candidates.len(),
            per_surface: set
                .per_surface(&scene.surfaces)
                .into_iter()
                .map(|(surface, count)| SurfaceCount { surface, count })
                .collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timings_keep_their_order_through_json() {
        let mut t = Timings::default();
        t.push("read", 3.0);
        t.push("downsample", 1.5);
        t.push("candidates", 2.25);
        let s = serde_json::to_string(&t).unwrap();
        assert_eq!(s, r#"{"read":3.0,"downsample":1.5,"candidates":2.25}"#);
        let back: Timings = serde_json::from_str(&s).unwrap();
        assert_eq!(back, t);
        assert!((t.total() - 6.75).abs() < 1e-12);
    }
}
