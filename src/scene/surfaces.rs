//! Support surfaces (SPEC 3.4): horizontal planar regions in the canonical frame, each
//! a connected component on a 2D grid with height, mask, polygon, area and headroom.

use crate::cloud::PointCloud;
use crate::math::Point2;

/// A coarse kind from height above the floor and size.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceKind {
    /// The floor, z ~ 0.
    Floor,
    /// Seat height, ~0.35-0.6 m, small.
    Seat,
    /// Coffee-table height, ~0.3-0.6 m, larger than a seat.
    LowTable,
    /// Table, desk or counter, ~0.6-1.1 m.
    Table,
    /// Shelf board, ~1.1-1.6 m.
    Shelf,
    /// Above ~1.6 m.
    HighShelf,
}

/// A surface's cells on a horizontal grid in the canonical frame.
#[derive(Debug, Clone)]
pub struct SurfaceGrid {
    /// Canonical (x, y) of the corner of cell (0, 0), metres.
    pub origin: Point2,
    /// Cell side, metres.
    pub cell: f32,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Row-major (index = iy * nx + ix): true where the surface is.
    pub mask: Vec<bool>,
    /// Free space above each cell up to the first obstacle, metres
    /// (`f32::INFINITY` when nothing was seen above).
    pub headroom: Vec<f32>,
}

impl SurfaceGrid {
    /// The cell containing canonical (x, y), if inside the grid.
    pub fn cell_of(&self, x: f32, y: f32) -> Option<(usize, usize)> {
        let ix = ((x - self.origin.x) / self.cell).floor();
        let iy = ((y - self.origin.y) / self.cell).floor();
        if ix < 0.0 || iy < 0.0 || ix >= self.nx as f32 || iy >= self.ny as f32 {
            return None;
        }
        Some((ix as usize, iy as usize))
    }

    /// Canonical (x, y) of the centre of cell (ix, iy).
    pub fn center_of(&self, ix: usize, iy: usize) -> Point2 {
        Point2::new(
            self.origin.x + (ix as f32 + 0.5) * self.cell,
            self.origin.y + (iy as f32 + 0.5) * self.cell,
        )
    }

    /// True when canonical (x, y) falls on a surface cell.
    pub fn contains(&self, x: f32, y: f32) -> bool {
        self.cell_of(x, y)
            .map(|(ix, iy)| self.mask[iy * self.nx + ix])
            .unwrap_or(false)
    }
}

/// One support surface.
#[derive(Debug, Clone)]
pub struct Surface {
    /// Index in the scene's surface list.
    pub id: usize,
    /// Coarse kind.
    pub kind: SurfaceKind,
    /// Height above the floor, metres.
    pub height: f32,
    /// Area of the mask, m².
    pub area: f32,
    /// Cells, mask and headroom.
    pub grid: SurfaceGrid,
    /// Outline, canonical (x, y), counter-clockwise.
    pub polygon: Vec<[f32; 2]>,
    /// Scan points on the surface.
    pub support_points: usize,
}

/// Surface extraction settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceSettings {
    /// Grid cell, metres (default 0.03).
    pub cell: f32,
    /// Largest tilt of a surface normal from up, degrees (default 10).
    pub max_tilt_deg: f32,
    /// Smallest surface area kept, m² (default 0.04).
    pub min_area: f32,
    /// Height tolerance of one surface, metres (default 0.02).
    pub height_tolerance: f32,
}

impl Default for SurfaceSettings {
    fn default() -> Self {
        SurfaceSettings {
            cell: 0.03,
            max_tilt_deg: 10.0,
            min_area: 0.04,
            height_tolerance: 0.02,
        }
    }
}

/// Extracts support surfaces from a cloud in the canonical frame (z up, floor z = 0).
/// Uses normals when the cloud has them.
pub fn extract_surfaces(cloud: &PointCloud, settings: &SurfaceSettings) -> Vec<Surface> {
    let _ = (cloud, settings);
    unimplemented!("scene::surfaces::extract_surfaces")
}
