//! Normals by PCA over the k nearest neighbours, oriented (SPEC 3.2).

use super::PointCloud;
use crate::math::{Point3, Vector3};

/// How to orient normals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// Toward a viewpoint (the sensor origin of a single view).
    Toward(Point3),
    /// Along a direction (up, for fused scans).
    Along(Vector3),
}

/// Normal estimation settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NormalSettings {
    /// Neighbours per point (default 20).
    pub k: usize,
}

impl Default for NormalSettings {
    fn default() -> Self {
        NormalSettings { k: 20 }
    }
}

/// Sets `cloud.normals`.
pub fn estimate_normals(
    cloud: &mut PointCloud,
    settings: &NormalSettings,
    orientation: Orientation,
) {
    let _ = (cloud, settings, orientation);
    unimplemented!("cloud::normals::estimate_normals")
}
