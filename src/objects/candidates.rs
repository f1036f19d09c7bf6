//! Feasible placement candidates (SPEC 3.6): surface cells x 8 yaws, kept where the
//! footprint is supported and the box is free.

use crate::math::Point3;

/// A feasible placement of one object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Surface id it rests on.
    pub surface: usize,
    /// Bottom-face centre, canonical frame, metres.
    pub position: Point3,
    /// Yaw about +z, radians.
    pub yaw: f32,
}

/// Candidate generation settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CandidateSettings {
    /// Spacing of candidate positions, metres (default 0.05).
    pub spacing: f32,
    /// Yaws evenly spaced over a full turn (default 8, the paper's 4.4).
    pub yaws: usize,
    /// Smallest supported share of the footprint (default 0.8).
    pub min_support: f32,
}

impl Default for CandidateSettings {
    fn default() -> Self {
        CandidateSettings {
            spacing: 0.05,
            yaws: 8,
            min_support: 0.8,
        }
    }
}

/// Finds feasible candidates.
pub fn find_candidates() -> Vec<Candidate> {
    unimplemented!("objects::candidates::find_candidates")
}
