//! The scene in the canonical frame: gravity and floor, support surfaces, and voxel
//! occupancy for physical checks.

mod floor_candidates;
mod furniture;
mod furniture_kind;
mod gravity;
mod plane;
mod point_spacing;
mod polygon;
mod seat_surfaces;
mod surface_grid;
mod surfaces;
mod view_map;
mod voxels;

pub use furniture::{
    classify_furniture, classify_surfaces, furniture_cues, Furniture, FurnitureCues,
};
pub use gravity::{
    find_frame, find_frame_explained, unit_up, FloorHypothesis, Frame, GravitySettings, UpSource,
    FALLBACK_TABLE_HEIGHT,
};
pub use plane::{
    count_inliers, fit_plane_lsq, fit_plane_ransac, inlier_indices, Plane, RansacSettings,
};
pub use point_spacing::{point_spacing, SPARSE_SPACING};
pub use polygon::{convex_hull, mask_outline, signed_area};
pub use seat_surfaces::{BACKREST_REACH, BACKREST_RISE, SEAT_BAND};
pub use surfaces::{
    extract_surfaces, kind_for, surface_point_mask, Surface, SurfaceGrid, SurfaceKind,
    SurfaceSettings, MAX_HOLE_AREA,
};
pub use voxels::{
    boxes_overlap, boxes_overlap_prepared, segment_box_distance, segment_point_distance,
    support_fraction, BoxCensus, Footprint, OrientedBox, PreparedBox, VoxelCounts, VoxelGrid,
    VoxelSettings, VoxelState, MAX_VOXELS, STACK_GAP,
};
