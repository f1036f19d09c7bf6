//! RANSAC plane fitting with a least-squares refit on the inliers.

use crate::math::{Point3, Vector3};

/// A plane `normal . p + offset = 0`, with `|normal| = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vector3,
    /// Signed offset, metres.
    pub offset: f32,
}

impl Plane {
    /// Signed distance of `p` to the plane, metres.
    #[inline]
    pub fn distance(&self, p: &Point3) -> f32 {
        self.normal.dot(&p.coords) + self.offset
    }
}

/// RANSAC settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RansacSettings {
    /// Inlier distance, metres (default 0.02).
    pub threshold: f32,
    /// Hypotheses tried (default 1000).
    pub iterations: usize,
}

impl Default for RansacSettings {
    fn default() -> Self {
        RansacSettings {
            threshold: 0.02,
            iterations: 1000,
        }
    }
}

/// Fits the plane with most inliers; returns it and its inlier indices.
/// `None` when there are fewer than 3 points or every sample is degenerate.
pub fn fit_plane_ransac<R: rand::Rng>(
    points: &[Point3],
    settings: &RansacSettings,
    rng: &mut R,
) -> Option<(Plane, Vec<usize>)> {
    let _ = (points, settings, rng);
    unimplemented!("scene::plane::fit_plane_ransac")
}
