//! Voxel down-sampling and statistical outlier removal (SPEC 3.2).

mod outlier_removal;
mod voxel_downsample;

pub use outlier_removal::{remove_statistical_outliers, OutlierSettings};
pub use voxel_downsample::{voxel_downsample, voxel_keys, VoxelKey};
