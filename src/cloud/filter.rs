//! Voxel down-sampling and statistical outlier removal (SPEC 3.2).

use super::PointCloud;

/// Statistical outlier removal settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OutlierSettings {
    /// Neighbours per point (default 20).
    pub k: usize,
    /// Points whose mean neighbour distance exceeds mean + `std_ratio` * std are dropped (default 2.0).
    pub std_ratio: f32,
}

impl Default for OutlierSettings {
    fn default() -> Self {
        OutlierSettings {
            k: 20,
            std_ratio: 2.0,
        }
    }
}

/// Centroid (and mean colour) per occupied voxel of side `size` metres.
pub fn voxel_downsample(cloud: &PointCloud, size: f32) -> PointCloud {
    let _ = (cloud, size);
    unimplemented!("cloud::filter::voxel_downsample")
}

/// Drops statistical outliers.
pub fn remove_statistical_outliers(cloud: &PointCloud, settings: &OutlierSettings) -> PointCloud {
    let _ = (cloud, settings);
    unimplemented!("cloud::filter::remove_statistical_outliers")
}
