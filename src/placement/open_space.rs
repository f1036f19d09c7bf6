//! Clutter-free space on each support surface: per surface cell, the distance to the
//! nearest obstacle (the surface's edge, or anything the scan shows standing on it),
//! for the open-area baseline (Schuster et al. 2010; paper section 5) and the
//! classifier's features.
//!
//! Obstacles of a surface at height h: cells off its mask (its edge, holes, what is
//! outside its grid), and cells whose voxel column holds an occupied voxel between
//! `h + OBSTACLE_LOW` and `h + OBSTACLE_HIGH` (a monitor, a wall rising from the
//! floor). Distances are an 8-neighbour chamfer transform (weights 1 and sqrt 2,
//! within 8% of Euclidean), in metres. Objects standing in a task (given or just
//! placed) are added exactly, box by box, by [`OpenField::clearance`].

use crate::placement::PlacedObject;
use crate::scene::{Surface, VoxelGrid, VoxelState};

/// Lowest height above the surface where an occupied voxel is an obstacle, metres
/// (above the surface's own noisy points, [`crate::objects::SURFACE_BAND`]).
pub const OBSTACLE_LOW: f32 = 0.06;
/// Highest height above the surface where an occupied voxel is an obstacle, metres.
pub const OBSTACLE_HIGH: f32 = 0.6;

/// Obstacle distances of one surface.
#[derive(Debug, Clone)]
pub struct OpenField {
    /// Surface id.
    pub surface: usize,
    /// Surface height, metres.
    pub height: f32,
    origin: [f32; 2],
    cell: f32,
    nx: usize,
    ny: usize,
    /// Per cell (row-major like the surface grid): distance to the nearest
    /// obstacle, metres (0 on obstacles).
    pub distance: Vec<f32>,
    /// Per cell: distance to the nearest solid obstacle, metres: a cell (on the mask
    /// or off it) whose voxel column is occupied in the obstacle band (a wall, a
    /// piece of furniture), not the edge of what the sensor saw; infinite when the
    /// surface has none.
    pub solid: Vec<f32>,
}

impl OpenField {
    /// The field of `surface` against the scan's occupancy.
    pub fn new(surface: &Surface, voxels: &VoxelGrid) -> OpenField {
        let g = &surface.grid;
        let (nx, ny) = (g.nx, g.ny);
        let h = surface.height;
        let s = voxels.size;
        let layer = |z: f32| ((z - voxels.origin.z) / s).floor();
        let (k0, k1) = (layer(h + OBSTACLE_LOW), layer(h + OBSTACLE_HIGH));
        let k0 = k0.max(0.0) as usize;
        let k1 = if k1 < 0.0 {
            None
        } else {
            Some((k1 as usize).min(voxels.dims[2].saturating_sub(1)))
        };
        let mut obstacle = vec![false; nx * ny];
        let mut solid = vec![false; nx * ny];
        for iy in 0..ny {
            for ix in 0..nx {
                let i = iy * nx + ix;
                let c = g.center_of(ix, iy);
                let vx = ((c.x - voxels.origin.x) / s).floor();
                let vy = ((c.y - voxels.origin.y) / s).floor();
                if vx >= 0.0 && vy >= 0.0 {
                    let (vx, vy) = (vx as usize, vy as usize);
                    if let Some(k1) = k1 {
                        solid[i] =
                            (k0..=k1).any(|iz| voxels.state(vx, vy, iz) == VoxelState::Occupied);
                    }
                }
                obstacle[i] = !g.mask[i] || solid[i];
            }
        }
        OpenField {
            surface: surface.id,
            height: h,
            origin: [g.origin.x, g.origin.y],
            cell: g.cell,
            nx,
            ny,
            distance: chamfer(&obstacle, nx, ny, g.cell, true),
            solid: chamfer(&solid, nx, ny, g.cell, false),
        }
    }

    /// Distance from (x, y) to the nearest static obstacle, metres (0 off the grid).
    pub fn static_distance(&self, x: f32, y: f32) -> f32 {
        self.cell_at(x, y).map_or(0.0, |i| self.distance[i])
    }

    /// The grid cell holding (x, y), if any.
    fn cell_at(&self, x: f32, y: f32) -> Option<usize> {
        let fx = ((x - self.origin[0]) / self.cell).floor();
        let fy = ((y - self.origin[1]) / self.cell).floor();
        if fx < 0.0 || fy < 0.0 || fx >= self.nx as f32 || fy >= self.ny as f32 {
            return None;
        }
        Some(fy as usize * self.nx + fx as usize)
    }

    /// Distance from (x, y) to the nearest solid obstacle (a wall or furniture, not
    /// the edge of the observed surface), metres; infinite off the grid or where the
    /// surface has none.
    pub fn solid_distance(&self, x: f32, y: f32) -> f32 {
        self.cell_at(x, y).map_or(f32::INFINITY, |i| self.solid[i])
    }

    /// Clearance at (x, y): the smaller of [`OpenField::static_distance`] and the 2D
    /// distance to the footprint of each object of `others` standing on this surface
    /// (its box meets the band from the surface to `OBSTACLE_HIGH` above it).
    pub fn clearance(&self, x: f32, y: f32, others: &[PlacedObject]) -> f32 {
        let mut d = self.static_distance(x, y);
        for o in others {
            let (z0, z1) = (o.position.z, o.position.z + o.size.z);
            if z1 <= self.height + 0.01 || z0 >= self.height + OBSTACLE_HIGH {
                continue;
            }
            d = d.min(footprint_distance(o, x, y));
        }
        d
    }
}

/// 2D distance from (x, y) to the footprint of `o` (0 inside).
pub fn footprint_distance(o: &PlacedObject, x: f32, y: f32) -> f32 {
    let (s, c) = o.yaw.sin_cos();
    let (dx, dy) = (x - o.position.x, y - o.position.y);
    let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
    let ex = (lx.abs() - 0.5 * o.size.x).max(0.0);
    let ey = (ly.abs() - 0.5 * o.size.y).max(0.0);
    (ex * ex + ey * ey).sqrt()
}

/// Two-pass 8-neighbour chamfer distance (metres) to the nearest `true` cell; with
/// `border`, cells outside the grid count as obstacles one cell beyond the border
/// (without, a grid with no obstacle is infinitely far from one).
fn chamfer(obstacle: &[bool], nx: usize, ny: usize, cell: f32, border: bool) -> Vec<f32> {
    const D1: f32 = 1.0;
    const D2: f32 = std::f32::consts::SQRT_2;
    let mut d: Vec<f32> = (0..nx * ny)
        .map(|i| {
            if obstacle[i] {
                0.0
            } else if !border {
                f32::INFINITY
            } else {
                let (ix, iy) = (i % nx, i / nx);
                // Distance to the outside, one cell beyond the border.
                let edge = ix.min(iy).min(nx - 1 - ix).min(ny - 1 - iy);
                (edge + 1) as f32
            }
        })
        .collect();
    let at = |d: &Vec<f32>, x: isize, y: isize| -> f32 {
        if x < 0 || y < 0 || x >= nx as isize || y >= ny as isize {
            if border {
                0.0
            } else {
                f32::INFINITY
            }
        } else {
            d[y as usize * nx + x as usize]
        }
    };
    for y in 0..ny as isize {
        for x in 0..nx as isize {
            let i = y as usize * nx + x as usize;
            let v = d[i]
                .min(at(&d, x - 1, y) + D1)
                .min(at(&d, x, y - 1) + D1)
                .min(at(&d, x - 1, y - 1) + D2)
                .min(at(&d, x + 1, y - 1) + D2);
            d[i] = v;
        }
    }
    for y in (0..ny as isize).rev() {
        for x in (0..nx as isize).rev() {
            let i = y as usize * nx + x as usize;
            let v = d[i]
                .min(at(&d, x + 1, y) + D1)
                .min(at(&d, x, y + 1) + D1)
                .min(at(&d, x + 1, y + 1) + D2)
                .min(at(&d, x - 1, y + 1) + D2);
            d[i] = v;
        }
    }
    d.iter().map(|v| v * cell).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chamfer_matches_brute_force_within_eight_percent() {
        let (nx, ny) = (23, 17);
        let mut obstacle = vec![false; nx * ny];
        for &(x, y) in &[(3usize, 4usize), (15, 9), (20, 2), (7, 14)] {
            obstacle[y * nx + x] = true;
        }
        let d = chamfer(&obstacle, nx, ny, 0.03, true);
        for y in 0..ny {
            for x in 0..nx {
                let mut best = [x + 1, y + 1, nx - x, ny - y]
                    .iter()
                    .map(|&v| v as f32)
                    .fold(f32::INFINITY, f32::min);
                for (i, &o) in obstacle.iter().enumerate() {
                    if o {
                        let (ox, oy) = ((i % nx) as f32, (i / nx) as f32);
                        best = best.min(((x as f32 - ox).powi(2) + (y as f32 - oy).powi(2)).sqrt());
                    }
                }
                let got = d[y * nx + x] / 0.03;
                assert!(
                    got >= best - 1e-4 && got <= best * 1.09 + 1e-4,
                    "({x},{y}): chamfer {got} vs exact {best}"
                );
            }
        }
    }

    #[test]
    fn chamfer_without_border_is_the_distance_to_solid_cells_only() {
        let (nx, ny) = (19, 13);
        let none = chamfer(&vec![false; nx * ny], nx, ny, 0.03, false);
        assert!(
            none.iter().all(|d| d.is_infinite()),
            "no obstacle: infinitely far"
        );
        let mut solid = vec![false; nx * ny];
        for &(x, y) in &[(2usize, 3usize), (16, 10)] {
            solid[y * nx + x] = true;
        }
        let d = chamfer(&solid, nx, ny, 0.03, false);
        for y in 0..ny {
            for x in 0..nx {
                // Brute force, with no term for the grid's edge.
                let best = solid
                    .iter()
                    .enumerate()
                    .filter(|(_, &o)| o)
                    .map(|(i, _)| {
                        let (ox, oy) = ((i % nx) as f32, (i / nx) as f32);
                        ((x as f32 - ox).powi(2) + (y as f32 - oy).powi(2)).sqrt()
                    })
                    .fold(f32::INFINITY, f32::min);
                let got = d[y * nx + x] / 0.03;
                assert!(
                    got >= best - 1e-4 && got <= best * 1.09 + 1e-4,
                    "({x},{y}): chamfer {got} vs exact {best}"
                );
            }
        }
        // A corner cell far from both obstacles is farther than the grid's edge.
        assert!(d[(ny - 1) * nx] > 0.03 * 5.0);
    }

    #[test]
    fn footprint_distance_of_a_turned_box() {
        let o = PlacedObject {
            category: crate::objects::Category::Book,
            instance: 0,
            position: crate::math::Point3::new(1.0, 1.0, 0.0),
            yaw: std::f32::consts::FRAC_PI_2,
            size: crate::math::Vector3::new(0.4, 0.2, 0.1),
        };
        // Turned by 90 degrees: 0.2 wide along y, 0.1 half-depth along x.
        assert!(footprint_distance(&o, 1.0, 1.1) < 1e-6);
        assert!((footprint_distance(&o, 1.5, 1.0) - 0.4).abs() < 1e-5);
        assert!((footprint_distance(&o, 1.0, 1.5) - 0.3).abs() < 1e-5);
    }
}
