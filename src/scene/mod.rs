//! The scene in the canonical frame: gravity and floor, support surfaces, and voxel
//! occupancy for physical checks.

mod floor_candidates;
mod gravity;
mod plane;
mod surfaces;
mod voxels;

pub use gravity::{
    find_frame, find_frame_explained, FloorHypothesis, Frame, GravitySettings, UpSource,
    FALLBACK_TABLE_HEIGHT,
};
pub use plane::{
    count_inliers, fit_plane_lsq, fit_plane_ransac, inlier_indices, Plane, RansacSettings,
};
pub use surfaces::{extract_surfaces, Surface, SurfaceGrid, SurfaceKind, SurfaceSettings};
pub use voxels::{OrientedBox, VoxelGrid, VoxelSettings, VoxelState};
