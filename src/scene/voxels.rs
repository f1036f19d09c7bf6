//! Voxel occupancy (SPEC 3.5): collision, support and free/unknown queries.

use crate::cloud::PointCloud;
use crate::math::{Point3, Vector3};

/// What is known of a voxel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum VoxelState {
    /// Never observed (behind something, or outside every view).
    Unknown = 0,
    /// Observed empty (a sensor ray passed through it).
    Free = 1,
    /// Holds scan points.
    Occupied = 2,
}

/// An object's box: bottom-face centre, yaw about z, and size (w along local x,
/// d along local y = front, h along z), canonical frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedBox {
    /// Centre of the bottom face.
    pub bottom_center: Point3,
    /// Yaw about +z, radians.
    pub yaw: f32,
    /// (w, d, h), metres.
    pub size: Vector3,
}

/// Voxel grid settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VoxelSettings {
    /// Voxel side, metres (default 0.03; 0.02-0.05 sensible).
    pub size: f32,
    /// Points a voxel needs to count as occupied (default 1).
    pub min_points: u32,
}

impl Default for VoxelSettings {
    fn default() -> Self {
        VoxelSettings {
            size: 0.03,
            min_points: 1,
        }
    }
}

/// A dense voxel grid over the scan bounds, canonical frame.
#[derive(Debug, Clone)]
pub struct VoxelGrid {
    /// Corner of voxel (0, 0, 0).
    pub origin: Point3,
    /// Voxel side, metres.
    pub size: f32,
    /// Voxels along x, y, z.
    pub dims: [usize; 3],
    /// Row-major states (x fastest).
    pub states: Vec<VoxelState>,
}

impl VoxelGrid {
    /// Builds the grid from a canonical cloud. With `sensor` (a single organised
    /// view), free space is ray-cast from it and the rest stays unknown; without, every
    /// voxel that holds no point is free.
    pub fn build(cloud: &PointCloud, sensor: Option<Point3>, settings: &VoxelSettings) -> Self {
        let _ = (cloud, sensor, settings);
        unimplemented!("scene::voxels::VoxelGrid::build")
    }
}
