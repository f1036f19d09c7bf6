//! The scene in the canonical frame: gravity and floor, support surfaces, and voxel
//! occupancy for physical checks.

mod gravity;
mod plane;
mod surfaces;
mod voxels;

pub use gravity::{find_frame, Frame, GravitySettings, UpSource};
pub use plane::{fit_plane_ransac, Plane, RansacSettings};
pub use surfaces::{extract_surfaces, Surface, SurfaceGrid, SurfaceKind, SurfaceSettings};
pub use voxels::{
    boxes_overlap, segment_box_distance, support_fraction, BoxCensus, OrientedBox, VoxelCounts,
    VoxelGrid, VoxelSettings, VoxelState, MAX_VOXELS,
};
