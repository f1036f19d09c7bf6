//! What a placer returns beside its placements: the pose that explains each one, the
//! poses the chains used and each placement's distribution (the paper's Fig. 6 heat
//! map). A baseline fills only the placements.

use super::Placement;
use crate::humans::{Activity, PoseCandidate, PoseType};
use crate::math::Point3;

/// The pose that explains a placement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Explanation {
    /// The imagined person's skeleton type.
    pub kind: PoseType,
    /// What they are doing.
    pub activity: Activity,
    /// Pelvis, canonical frame, metres.
    pub root: Point3,
    /// Facing yaw, radians.
    pub yaw: f32,
    /// Share of the samples at this placement that this pose explained, 0-1.
    pub share: f32,
    /// The pose candidate.
    pub pose: PoseCandidate,
}

/// A pose the chains used, with how often.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsedPose {
    /// The pose candidate.
    pub pose: PoseCandidate,
    /// Its activity.
    pub activity: Activity,
    /// Object-samples assigned to it, over all kept sweeps.
    pub count: u64,
}

/// Poses listed in [`Arrangement::poses`].
pub const POSES_REPORTED: usize = 8;

/// One candidate of a placement distribution (the paper's Fig. 6 heatmap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeatPoint {
    /// Bottom centre, canonical frame, metres.
    pub position: Point3,
    /// Yaw, radians.
    pub yaw: f32,
    /// Support surface id.
    pub surface: usize,
    /// Probability (the final score's distribution: the DP's placement marginal, or
    /// `dp+obj`'s mixture), summing to 1 over the instance's candidates.
    pub weight: f32,
}

/// A placer's result with its explanation ([`super::Placer::arrange`]).
#[derive(Debug, Clone)]
pub struct Arrangement {
    /// One placement per requested instance, in request order.
    pub placements: Vec<Placement>,
    /// Per placement, the pose that explains it (None when unplaced).
    pub explanations: Vec<Option<Explanation>>,
    /// The most used poses, most used first (at most [`POSES_REPORTED`]).
    pub poses: Vec<UsedPose>,
    /// Every pose the chains used, most used first (the sampled-pose heatmap).
    pub pose_heat: Vec<UsedPose>,
    /// Per placement (request order): its distribution over its candidates, the
    /// candidates of non-zero weight (empty when unplaced or for a baseline).
    pub heat: Vec<Vec<HeatPoint>>,
    /// Candidate poses in the room.
    pub pose_candidates: usize,
    /// Kept sweeps (DP) or EM restarts (FMM).
    pub sweeps: usize,
    /// Milliseconds per stage.
    pub timings_ms: Vec<(&'static str, f64)>,
    /// What a person should know about how the placements were scored.
    pub warnings: Vec<String>,
    /// Per placement (request order): its place's plausibility, the percentile of its
    /// best height score (Eq. 1's height term) among training placements of its category (0-1; None when
    /// unplaced, uncalibrated or without candidate poses).
    pub plausibility: Vec<Option<f32>>,
}

impl Arrangement {
    /// A baseline's result: `placements`, no explanations, poses or heat; `place_ms`
    /// is the time placing took, milliseconds.
    pub fn placements_only(placements: Vec<Placement>, place_ms: f64) -> Arrangement {
        let n = placements.len();
        Arrangement {
            placements,
            explanations: vec![None; n],
            poses: Vec::new(),
            pose_heat: Vec::new(),
            heat: vec![Vec::new(); n],
            pose_candidates: 0,
            sweeps: 0,
            timings_ms: vec![("place", place_ms)],
            warnings: Vec::new(),
            plausibility: vec![None; n],
        }
    }
}
