//! Per-surface column maps for fast collision tests: for each voxel column near a
//! surface, the local height it supports an object at, and the occupied and unknown
//! intervals above it.
//!
//! Real surfaces are not flat at the centimetre level: office1's desk, seen by a
//! Kinect at 2.5-3 m, runs 3-4 cm higher on one side than the other (tilt and depth
//! distortion), more than the depth noise. So an object rests on the *local* surface:
//! - each column's *top* is the highest point of the surface's band
//!   (`height +- band`, 4 cm) in it; flat things lying on the surface (paper, a
//!   keyboard up to the band) count as surface;
//! - the column's *local height* is the median of the tops over a 5 x 5 column window
//!   (15 cm at 3 cm voxels), robust to single noisy columns;
//! - a box rests at the highest local height under its footprint, and is free when
//!   nothing occupied (or unknown) lies between that height plus `lift` and its top.

use crate::scene::{OrientedBox, Surface, VoxelGrid, VoxelState};

/// Half width of the band of heights around a surface that counts as the surface
/// itself, metres.
pub const SURFACE_BAND: f32 = 0.04;
/// Radius of the median window of local heights, in voxel columns.
pub const HEIGHT_WINDOW: usize = 2;

/// Column map of one surface over an xy region (see the module doc).
#[derive(Debug, Clone)]
pub struct ClearanceMap {
    /// Surface id.
    pub surface: usize,
    /// The surface's nominal height, metres.
    pub height: f32,
    /// First voxel column covered.
    pub ix0: usize,
    /// First voxel row covered.
    pub iy0: usize,
    /// Columns covered along x.
    pub nx: usize,
    /// Columns covered along y.
    pub ny: usize,
    /// Per column: local support height, metres.
    pub local_height: Vec<f32>,
    occ_start: Vec<u32>,
    occ: Vec<(f32, f32)>,
    unk_start: Vec<u32>,
    unk: Vec<(f32, f32)>,
}

impl ClearanceMap {
    /// The map of `surface` over its grid grown by `margin` metres. `blocking`
    /// (a voxel bitset, see [`crate::objects::blocking_unknown`]) limits which unknown
    /// voxels count as unknown; `None` counts them all.
    pub fn for_surface(
        surface: &Surface,
        voxels: &VoxelGrid,
        margin: f32,
        blocking: Option<&[u64]>,
    ) -> Self {
        let g = &surface.grid;
        let lo = [g.origin.x - margin, g.origin.y - margin];
        let hi = [
            g.origin.x + g.nx as f32 * g.cell + margin,
            g.origin.y + g.ny as f32 * g.cell + margin,
        ];
        Self::build(surface, voxels, lo, hi, blocking)
    }

    /// The map of `surface` over the xy rectangle `[lo, hi]` (clamped to the grid).
    pub fn build(
        surface: &Surface,
        voxels: &VoxelGrid,
        lo: [f32; 2],
        hi: [f32; 2],
        blocking: Option<&[u64]>,
    ) -> Self {
        let h = surface.height;
        let col =
            |v: f32, a: usize| ((v - voxels.origin[a]) / voxels.size).floor().max(0.0) as usize;
        let ix0 = col(lo[0], 0).min(voxels.dims[0]);
        let iy0 = col(lo[1], 1).min(voxels.dims[1]);
        let ix1 = (col(hi[0], 0) + 1).min(voxels.dims[0]);
        let iy1 = (col(hi[1], 1) + 1).min(voxels.dims[1]);
        let nx = ix1.saturating_sub(ix0);
        let ny = iy1.saturating_sub(iy0);
        let (glo, ghi) = voxels.bounds();
        let s = voxels.size;
        let k_start = if voxels.dims[2] == 0 {
            0
        } else {
            (((h - SURFACE_BAND - glo.z) / s).floor().max(0.0) as usize).min(voxels.dims[2])
        };
        let mut map = ClearanceMap {
            surface: surface.id,
            height: h,
            ix0,
            iy0,
            nx,
            ny,
            local_height: Vec::with_capacity(nx * ny),
            occ_start: Vec::with_capacity(nx * ny + 1),
            occ: Vec::new(),
            unk_start: Vec::with_capacity(nx * ny + 1),
            unk: Vec::new(),
        };
        let mut tops = Vec::with_capacity(nx * ny);
        for iy in iy0..iy0 + ny {
            for ix in ix0..ix0 + nx {
                map.occ_start.push(map.occ.len() as u32);
                map.unk_start.push(map.unk.len() as u32);
                // Space below the grid is unknown.
                let mut run: Option<(f32, f32)> =
                    (h - SURFACE_BAND < glo.z).then_some((f32::NEG_INFINITY, glo.z));
                let mut top = f32::NAN;
                for iz in k_start..voxels.dims[2] {
                    let z0 = glo.z + iz as f32 * s;
                    match voxels.state(ix, iy, iz) {
                        VoxelState::Free => {
                            if let Some(r) = run.take() {
                                map.unk.push(r);
                            }
                        }
                        VoxelState::Occupied => {
                            if let Some(r) = run.take() {
                                map.unk.push(r);
                            }
                            let (a, b) =
                                voxels.occupied_z_range(ix, iy, iz).unwrap_or((z0, z0 + s));
                            if a <= h + SURFACE_BAND && b >= h - SURFACE_BAND {
                                let t = b.min(h + SURFACE_BAND);
                                top = if top.is_nan() { t } else { top.max(t) };
                            }
                            map.occ.push((a, b));
                        }
                        VoxelState::Unknown => {
                            let i = voxels.index(ix, iy, iz);
                            if blocking.is_none_or(|b| b[i / 64] & (1 << (i % 64)) != 0) {
                                match &mut run {
                                    Some(r) => r.1 = z0 + s,
                                    None => run = Some((z0, z0 + s)),
                                }
                            } else if let Some(r) = run.take() {
                                map.unk.push(r);
                            }
                        }
                    }
                }
                // Above the grid is unknown too.
                match run.take() {
                    Some(r) => map.unk.push((r.0, f32::INFINITY)),
                    None => map.unk.push((ghi.z, f32::INFINITY)),
                }
                tops.push(top);
            }
        }
        map.occ_start.push(map.occ.len() as u32);
        map.unk_start.push(map.unk.len() as u32);
        // Median of the tops over the window; the nominal height where none.
        let r = HEIGHT_WINDOW as isize;
        let mut window = Vec::with_capacity((2 * HEIGHT_WINDOW + 1).pow(2));
        for jy in 0..ny as isize {
            for jx in 0..nx as isize {
                window.clear();
                for dy in -r..=r {
                    for dx in -r..=r {
                        let (x, y) = (jx + dx, jy + dy);
                        if x >= 0 && y >= 0 && x < nx as isize && y < ny as isize {
                            let t = tops[y as usize * nx + x as usize];
                            if !t.is_nan() {
                                window.push(t);
                            }
                        }
                    }
                }
                let lh = if window.is_empty() {
                    h
                } else {
                    window.sort_by(|a, b| a.total_cmp(b));
                    window[window.len() / 2]
                };
                map.local_height.push(lh);
            }
        }
        map
    }

    /// The columns `footprint` strictly overlaps, as map indices; `None` for a column
    /// outside the map.
    fn columns<'a>(
        &'a self,
        voxels: &'a VoxelGrid,
        footprint: &'a OrientedBox,
    ) -> impl Iterator<Item = Option<usize>> + 'a {
        let s = voxels.size;
        let (lo, hi) = footprint.aabb();
        let fx = move |v: f32, a: usize| ((v - voxels.origin[a]) / s).floor() as i64;
        let (cx0, cx1) = (fx(lo.x, 0), fx(hi.x, 0));
        let (cy0, cy1) = (fx(lo.y, 1), fx(hi.y, 1));
        let fp = footprint.footprint();
        (cy0..=cy1).flat_map(move |cy| {
            (cx0..=cx1).filter_map(move |cx| {
                let m = [
                    voxels.origin.x + cx as f32 * s,
                    voxels.origin.y + cy as f32 * s,
                ];
                if !fp.overlaps_rect(m, [m[0] + s, m[1] + s]) {
                    return None;
                }
                let inside = cx >= self.ix0 as i64
                    && cy >= self.iy0 as i64
                    && cx < (self.ix0 + self.nx) as i64
                    && cy < (self.iy0 + self.ny) as i64;
                Some(inside.then(|| (cy as usize - self.iy0) * self.nx + (cx as usize - self.ix0)))
            })
        })
    }

    /// Resting height and clearance in one pass over the footprint's columns: the
    /// height the box rests at ([`ClearanceMap::resting_height`]) when the interval
    /// `interval(rest)` is clear ([`ClearanceMap::is_clear`]), else `None`. `buf` is
    /// scratch space reused between calls.
    pub fn rest_if_clear(
        &self,
        voxels: &VoxelGrid,
        footprint: &OrientedBox,
        interval: impl Fn(f32) -> (f32, f32),
        unknown_blocks: bool,
        buf: &mut Vec<Option<usize>>,
    ) -> Option<f32> {
        buf.clear();
        // The columns as in [`ClearanceMap::columns`], as a plain loop; a column off
        // the map blocks whatever the interval when unknown space blocks, so stop there.
        let s = voxels.size;
        let (lo, hi) = footprint.aabb();
        let fx = |v: f32, a: usize| ((v - voxels.origin[a]) / s).floor() as i64;
        let (cx0, cx1) = (fx(lo.x, 0), fx(hi.x, 0));
        let (cy0, cy1) = (fx(lo.y, 1), fx(hi.y, 1));
        let fp = footprint.footprint();
        for cy in cy0..=cy1 {
            for cx in cx0..=cx1 {
                let m = [
                    voxels.origin.x + cx as f32 * s,
                    voxels.origin.y + cy as f32 * s,
                ];
                if !fp.overlaps_rect(m, [m[0] + s, m[1] + s]) {
                    continue;
                }
                let inside = cx >= self.ix0 as i64
                    && cy >= self.iy0 as i64
                    && cx < (self.ix0 + self.nx) as i64
                    && cy < (self.iy0 + self.ny) as i64;
                if !inside && unknown_blocks {
                    return None;
                }
                buf.push(
                    inside.then(|| (cy as usize - self.iy0) * self.nx + (cx as usize - self.ix0)),
                );
            }
        }
        let rest = buf
            .iter()
            .map(|k| k.map(|k| self.local_height[k]).unwrap_or(self.height))
            .fold(f32::NEG_INFINITY, f32::max)
            .max(f32::MIN);
        let (z0, z1) = interval(rest);
        for k in buf.iter() {
            if !self.column_clear(*k, z0, z1, unknown_blocks) {
                return None;
            }
        }
        Some(rest)
    }

    fn column_clear(&self, k: Option<usize>, z0: f32, z1: f32, unknown_blocks: bool) -> bool {
        let Some(k) = k else {
            return !unknown_blocks;
        };
        let occ = &self.occ[self.occ_start[k] as usize..self.occ_start[k + 1] as usize];
        if occ.iter().any(|&(a, b)| b > z0 && a < z1) {
            return false;
        }
        if unknown_blocks {
            let unk = &self.unk[self.unk_start[k] as usize..self.unk_start[k + 1] as usize];
            if unk.iter().any(|&(a, b)| b > z0 && a < z1) {
                return false;
            }
        }
        true
    }

    /// The height a box with this footprint rests at: the highest local height under
    /// it (the nominal height where the footprint leaves the map).
    pub fn resting_height(&self, voxels: &VoxelGrid, footprint: &OrientedBox) -> f32 {
        self.columns(voxels, footprint)
            .map(|k| k.map(|k| self.local_height[k]).unwrap_or(self.height))
            .fold(f32::NEG_INFINITY, f32::max)
            .max(f32::MIN)
    }

    /// True when every column `footprint` strictly overlaps holds nothing occupied
    /// (and, with `unknown_blocks`, nothing unknown) between `z0` and `z1`, with the
    /// same strict interval tests as [`VoxelGrid::box_is_free`]. Columns outside the
    /// map count as unknown.
    pub fn is_clear(
        &self,
        voxels: &VoxelGrid,
        footprint: &OrientedBox,
        z0: f32,
        z1: f32,
        unknown_blocks: bool,
    ) -> bool {
        self.columns(voxels, footprint)
            .all(|k| self.column_clear(k, z0, z1, unknown_blocks))
    }
}
