//! Gravity and floor: the up direction and floor plane with no user hint (SPEC 3.3).

use crate::cloud::PointCloud;
use crate::math::{Rigid, Vector3};

/// Where the up direction came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum UpSource {
    /// Found in the data (floor plane, confirmed by walls).
    Floor,
    /// No floor: the dominant horizontal plane (a table) was used.
    TableFallback,
    /// Given by the user with `--up`.
    Hint,
}

/// Gravity settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GravitySettings {
    /// User override of up in the sensor frame (`--up x,y,z`), normalised.
    pub up_hint: Option<[f32; 3]>,
    /// Plane inlier distance, metres (default 0.02).
    pub plane_threshold: f32,
    /// Smallest plane, as a fraction of the points, that may be floor (default 0.03).
    pub min_floor_fraction: f32,
}

impl Default for GravitySettings {
    fn default() -> Self {
        GravitySettings {
            up_hint: None,
            plane_threshold: 0.02,
            min_floor_fraction: 0.03,
        }
    }
}

/// The canonical frame of a scan: z up, floor at z = 0.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Frame {
    /// Maps sensor coordinates to canonical ones.
    pub canonical_from_sensor: Rigid,
    /// Floor normal (up) in sensor coordinates.
    pub normal_sensor: Vector3,
    /// Height of the sensor origin above the floor, metres.
    pub sensor_height: f32,
    /// How up was decided.
    pub source: UpSource,
    /// How sure the choice is, 0-1 (margin over the next-best hypothesis).
    pub confidence: f32,
    /// Points on the floor plane (or the fallback plane).
    pub floor_inliers: usize,
    /// Things a user should know (fallbacks, weak evidence).
    pub warnings: Vec<String>,
}

/// Finds up and the floor in `cloud` (sensor frame).
pub fn find_frame<R: rand::Rng>(
    cloud: &PointCloud,
    settings: &GravitySettings,
    rng: &mut R,
) -> crate::Result<Frame> {
    let _ = (cloud, settings, rng);
    unimplemented!("scene::gravity::find_frame")
}
