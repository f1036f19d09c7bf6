//! Candidate human poses of a scene, the support of the DP's base distribution P0
//! (SPEC 3.7): standing types on observed floor, sitting types on seat-height
//! surfaces with room for the legs, every limb capsule free of the voxel grid and
//! never in unknown space.

use super::{Body, PoseType, Skeleton};
use crate::math::Point3;
use crate::Scene;

/// Settings of the candidate pose grid, with defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseSettings {
    /// The body.
    pub body: Body,
    /// Root grid spacing on the floor, metres (default 0.25).
    pub floor_spacing: f32,
    /// Root grid spacing on seats, metres (default 0.10).
    pub seat_spacing: f32,
    /// Facing yaws per root (default 8).
    pub yaws: usize,
}

impl Default for PoseSettings {
    fn default() -> Self {
        PoseSettings {
            body: Body::default(),
            floor_spacing: 0.25,
            seat_spacing: 0.10,
            yaws: 8,
        }
    }
}

/// One candidate pose (its activity is chosen by the model, not here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseCandidate {
    /// The skeleton type.
    pub kind: PoseType,
    /// Pelvis (hip centre), canonical frame, metres.
    pub root: Point3,
    /// Facing yaw, radians.
    pub yaw: f32,
    /// The surface it stands or sits on (index into `scene.surfaces`).
    pub surface: usize,
    /// Its joints.
    pub skeleton: Skeleton,
}

/// Every candidate pose of a scene.
#[derive(Debug, Clone, Default)]
pub struct PoseSet {
    /// The candidates, in a deterministic order.
    pub candidates: Vec<PoseCandidate>,
}

impl PoseSet {
    /// How many candidates of each type, indexed by [`PoseType::index`].
    pub fn type_counts(&self) -> [usize; 6] {
        let mut n = [0; 6];
        for c in &self.candidates {
            n[c.kind.index()] += 1;
        }
        n
    }
}

/// The candidate poses of `scene` (deterministic; parallel inside).
pub fn find_pose_candidates(scene: &Scene, settings: &PoseSettings) -> PoseSet {
    let _ = (scene, settings);
    unimplemented!("humans helper")
}
