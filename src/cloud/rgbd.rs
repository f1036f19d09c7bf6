//! RGB-D frames: a 16-bit depth PNG, intrinsics (JSON or PCL grabber XML), optional colour.

use super::PointCloud;
use std::path::Path;

/// Pinhole intrinsics and the depth scale (metres per depth unit).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Intrinsics {
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Metres per depth unit (0.001 for millimetre PNGs).
    pub depth_scale: f64,
}

/// Back-projects a depth PNG into an organised cloud in the camera frame.
pub fn read_rgbd(
    depth: &Path,
    intrinsics: &Path,
    color: Option<&Path>,
) -> crate::Result<PointCloud> {
    let _ = (depth, intrinsics, color);
    unimplemented!("cloud::rgbd::read_rgbd")
}
