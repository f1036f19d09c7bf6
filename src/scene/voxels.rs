//! Voxel occupancy (SPEC 3.5): collision, support and free/unknown queries.
//!
//! A dense grid over the scan (3 cm voxels by default) in the canonical frame. Each
//! voxel is [`VoxelState::Occupied`] (holds scan points), [`VoxelState::Free`] or
//! [`VoxelState::Unknown`]:
//! - a single view (`sensor` given): free space is ray-cast from the sensor to every
//!   point (`raycast`, Amanatides-Woo DDA, the hit voxel excluded); what no ray
//!   crossed inside the field of view (behind a desk, under it) stays unknown. Space
//!   outside the field of view (above a tilted Kinect's view, beside it, behind the
//!   sensor) could never be observed from there; with
//!   [`VoxelSettings::out_of_view_free`] (default) it counts as free, because rooms are
//!   mostly empty there and a 1.6 m floor lamp or a standing person's head would
//!   otherwise never fit under a view tilted down. [`VoxelGrid::in_view`] tells them
//!   apart;
//! - a fused scan (no sensor): every voxel without points is free, except voxels wholly
//!   below the floor (`z < -size`), which are unknown;
//! - anything outside the grid is unknown.
//!
//! Occupied voxels also keep the z range of their points (quantised to 1/255 of a
//! voxel), so the vertical tests are exact at point level: an object resting on a
//! desk is not blocked by the desk's own voxel layer. Horizontal tests are
//! conservative at voxel granularity.

mod oriented_box;
mod raycast;

pub use oriented_box::{
    boxes_overlap, boxes_overlap_prepared, Footprint, OrientedBox, PreparedBox, STACK_GAP,
};

use crate::cloud::PointCloud;
use crate::math::{Point3, Vector3};
use crate::scene::Surface;
use rayon::prelude::*;

/// What is known of a voxel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum VoxelState {
    /// Never observed (behind something, or outside every view).
    Unknown = 0,
    /// Observed empty (a sensor ray passed through it), or assumed empty: a fused scan's
    /// empty space, or a single view's space outside its field of view (see the module
    /// doc and [`VoxelGrid::in_view`]).
    Free = 1,
    /// Holds scan points.
    Occupied = 2,
}

/// Voxel grid settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VoxelSettings {
    /// Voxel side, metres (default 0.03; 0.02-0.05 sensible).
    pub size: f32,
    /// Points a voxel needs to count as occupied (default 1).
    pub min_points: u32,
    /// For single views: treat space outside the sensor's field of view as free
    /// rather than unknown (default true; see the module doc).
    pub out_of_view_free: bool,
    /// The grid reaches at least this height, canonical z in metres (default 2.2): a
    /// floor lamp or a standing person's raised hand must fit under the grid top even
    /// when the scan saw nothing that high.
    pub min_top: f32,
}

impl Default for VoxelSettings {
    fn default() -> Self {
        VoxelSettings {
            size: 0.03,
            min_points: 1,
            out_of_view_free: true,
            min_top: 2.2,
        }
    }
}

/// Largest grid built; beyond it the voxel side grows (see [`VoxelGrid::build`]).
pub const MAX_VOXELS: usize = 1 << 24;

/// Quantisation of a point's height inside its voxel.
const ZQ: f32 = 255.0;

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
    /// Per voxel: (lowest, highest) point height inside it, in 1/255 of a voxel above
    /// its floor; meaningful for occupied voxels only.
    z_extent: Vec<[u8; 2]>,
    /// The sensor origin free space was ray-cast from, if any.
    sensor: Option<Point3>,
    /// Bit per voxel: outside the single view's field of view (empty for fused scans).
    out_of_view: Vec<u64>,
}

/// How many voxels are in each state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct VoxelCounts {
    /// Never observed.
    pub unknown: usize,
    /// Observed empty.
    pub free: usize,
    /// Holding points.
    pub occupied: usize,
}

impl VoxelGrid {
    /// Builds the grid from a canonical cloud. With `sensor` (a single organised
    /// view), free space is ray-cast from it and the rest stays unknown; without, every
    /// voxel that holds no point is free (except below the floor, see the module doc).
    ///
    /// The grid spans the points (and the sensor) plus one voxel on every side, and
    /// reaches up to at least `min_top`. A grid
    /// above [`MAX_VOXELS`] voxels would waste memory on outliers far away, so the
    /// voxel side is then enlarged until it fits (read it back from `size`).
    /// Cost: one sort of the points, plus one ray (of at most ~range/size voxels) per
    /// occupied voxel, to the mean of its points, in parallel.
    pub fn build(cloud: &PointCloud, sensor: Option<Point3>, settings: &VoxelSettings) -> Self {
        Self::from_points(&cloud.points, sensor, settings)
    }

    /// [`VoxelGrid::build`] on bare points.
    pub fn from_points(
        points: &[Point3],
        sensor: Option<Point3>,
        settings: &VoxelSettings,
    ) -> Self {
        let finite = |p: &Point3| p.x.is_finite() && p.y.is_finite() && p.z.is_finite();
        let sensor = sensor.filter(finite);
        let mut lo = Point3::new(f32::INFINITY, f32::INFINITY, f32::INFINITY);
        let mut hi = -lo;
        for p in points.iter().filter(|p| finite(p)).chain(sensor.iter()) {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let mut size = if settings.size.is_finite() && settings.size > 0.0 {
            settings.size
        } else {
            VoxelSettings::default().size
        };
        if lo.x.is_finite() && settings.min_top.is_finite() && settings.min_top < lo.z + 100.0 {
            hi.z = hi.z.max(settings.min_top);
        }
        if lo.x.is_infinite() || lo.x > hi.x {
            return VoxelGrid {
                origin: Point3::origin(),
                size,
                dims: [0, 0, 0],
                states: Vec::new(),
                z_extent: Vec::new(),
                sensor,
                out_of_view: Vec::new(),
            };
        }
        let dims_for = |s: f32| -> ([usize; 3], Point3) {
            let o = Point3::new(
                ((lo.x / s).floor() - 1.0) * s,
                ((lo.y / s).floor() - 1.0) * s,
                ((lo.z / s).floor() - 1.0) * s,
            );
            let d = [
                ((hi.x - o.x) / s).floor() as usize + 2,
                ((hi.y - o.y) / s).floor() as usize + 2,
                ((hi.z - o.z) / s).floor() as usize + 2,
            ];
            (d, o)
        };
        let (mut dims, mut origin) = dims_for(size);
        while dims.iter().map(|&d| d as f64).product::<f64>() > MAX_VOXELS as f64 {
            let n = dims.iter().map(|&d| d as f64).product::<f64>();
            size *= ((n / MAX_VOXELS as f64).cbrt() as f32).max(1.01) * 1.01;
            (dims, origin) = dims_for(size);
        }
        let total = dims[0] * dims[1] * dims[2];
        let mut grid = VoxelGrid {
            origin,
            size,
            dims,
            states: vec![VoxelState::Unknown; total],
            z_extent: vec![[u8::MAX, 0]; total],
            sensor,
            out_of_view: Vec::new(),
        };

        // Occupancy: sort (voxel, quantised height, point) keys, then run-length them.
        let mut keys: Vec<(u32, u8, u32)> = points
            .par_iter()
            .enumerate()
            .filter(|(_, p)| finite(p))
            .filter_map(|(i, p)| {
                let v = grid.voxel_of(p)?;
                let idx = grid.index(v[0], v[1], v[2]);
                let z0 = grid.origin.z + v[2] as f32 * grid.size;
                let q = ((p.z - z0) / grid.size * ZQ).clamp(0.0, ZQ);
                Some((idx as u32, q as u8, i as u32))
            })
            .collect();
        keys.par_sort_unstable();
        // (voxel, lowest, highest quantised height, mean of its points)
        let mut occupied = Vec::new();
        let mut i = 0;
        while i < keys.len() {
            let idx = keys[i].0;
            let mut j = i;
            let mut sum = [0.0f64; 3];
            while j < keys.len() && keys[j].0 == idx {
                let p = points[keys[j].2 as usize];
                sum[0] += p.x as f64;
                sum[1] += p.y as f64;
                sum[2] += p.z as f64;
                j += 1;
            }
            if (j - i) as u32 >= settings.min_points.max(1) {
                let n = (j - i) as f64;
                let mean = Point3::new(
                    (sum[0] / n) as f32,
                    (sum[1] / n) as f32,
                    (sum[2] / n) as f32,
                );
                occupied.push((idx as usize, keys[i].1, keys[j - 1].1, mean));
            }
            i = j;
        }
        drop(keys);

        match sensor {
            Some(s) => {
                let geom = raycast::GridGeom {
                    origin: [origin.x as f64, origin.y as f64, origin.z as f64],
                    size: size as f64,
                    dims,
                };
                // One ray per occupied voxel, to the mean of its points.
                let targets: Vec<Point3> = occupied.iter().map(|o| o.3).collect();
                let free = raycast::free_space(&geom, s, &targets);
                grid.states.par_iter_mut().enumerate().for_each(|(i, st)| {
                    if free.get(i) {
                        *st = VoxelState::Free;
                    }
                });
                if let Some(hull) = raycast::ViewHull::new(s, &targets) {
                    grid.mark_out_of_view(&hull, settings.out_of_view_free);
                }
            }
            None => {
                // Fused scans: all empty space is free, except wholly below the floor.
                let layer = dims[0] * dims[1];
                grid.states
                    .par_chunks_mut(layer)
                    .enumerate()
                    .for_each(|(iz, chunk)| {
                        let top = origin.z + (iz + 1) as f32 * size;
                        let st = if top <= -size {
                            VoxelState::Unknown
                        } else {
                            VoxelState::Free
                        };
                        chunk.fill(st);
                    });
            }
        }
        for (idx, qlo, qhi, _) in occupied {
            grid.states[idx] = VoxelState::Occupied;
            // Widen by one quantum each way so quantisation stays conservative.
            grid.z_extent[idx] = [qlo.saturating_sub(1), qhi.saturating_add(1)];
        }
        grid
    }

    /// The sensor origin free space was ray-cast from (`None` for fused scans).
    pub fn sensor(&self) -> Option<Point3> {
        self.sensor
    }

    /// Flags the unknown voxels whose centre lies outside the view, making them
    /// free when `as_free`. 64 voxels per task so the bit words are not shared.
    fn mark_out_of_view(&mut self, hull: &raycast::ViewHull, as_free: bool) {
        let (o, s, d) = (self.origin, self.size as f64, self.dims);
        let centre = |i: usize| {
            let (ix, iy, iz) = (i % d[0], (i / d[0]) % d[1], i / (d[0] * d[1]));
            [
                o.x as f64 + (ix as f64 + 0.5) * s,
                o.y as f64 + (iy as f64 + 0.5) * s,
                o.z as f64 + (iz as f64 + 0.5) * s,
            ]
        };
        let mut bits = vec![0u64; self.states.len().div_ceil(64)];
        bits.par_iter_mut()
            .zip(self.states.par_chunks_mut(64))
            .enumerate()
            .for_each(|(w, (word, states))| {
                for (k, st) in states.iter_mut().enumerate() {
                    if *st != VoxelState::Unknown {
                        continue;
                    }
                    if hull.outside(centre(w * 64 + k)) {
                        *word |= 1 << k;
                        if as_free {
                            *st = VoxelState::Free;
                        }
                    }
                }
            });
        self.out_of_view = bits;
    }

    /// False when voxel (ix, iy, iz) lies outside the single view's field of view
    /// (never observable from the sensor); true inside it, and for fused scans.
    pub fn in_view(&self, ix: usize, iy: usize, iz: usize) -> bool {
        if self.out_of_view.is_empty() {
            return true;
        }
        let i = self.index(ix, iy, iz);
        self.out_of_view[i / 64] & (1 << (i % 64)) == 0
    }

    /// Row-major index of voxel (ix, iy, iz).
    #[inline]
    pub fn index(&self, ix: usize, iy: usize, iz: usize) -> usize {
        (iz * self.dims[1] + iy) * self.dims[0] + ix
    }

    /// The voxel containing `p`, if inside the grid.
    #[inline]
    pub fn voxel_of(&self, p: &Point3) -> Option<[usize; 3]> {
        let f = |v: f32, o: f32, n: usize| {
            let i = ((v - o) / self.size).floor();
            (i >= 0.0 && i < n as f32).then_some(i as usize)
        };
        Some([
            f(p.x, self.origin.x, self.dims[0])?,
            f(p.y, self.origin.y, self.dims[1])?,
            f(p.z, self.origin.z, self.dims[2])?,
        ])
    }

    /// State of voxel (ix, iy, iz); unknown outside the grid.
    #[inline]
    pub fn state(&self, ix: usize, iy: usize, iz: usize) -> VoxelState {
        if ix >= self.dims[0] || iy >= self.dims[1] || iz >= self.dims[2] {
            return VoxelState::Unknown;
        }
        self.states[self.index(ix, iy, iz)]
    }

    /// State of the voxel containing `p`; unknown outside the grid.
    pub fn state_at(&self, p: &Point3) -> VoxelState {
        match self.voxel_of(p) {
            Some([x, y, z]) => self.states[self.index(x, y, z)],
            None => VoxelState::Unknown,
        }
    }

    /// Lower corner of voxel (ix, iy, iz).
    #[inline]
    pub fn voxel_min(&self, ix: usize, iy: usize, iz: usize) -> Point3 {
        Point3::new(
            self.origin.x + ix as f32 * self.size,
            self.origin.y + iy as f32 * self.size,
            self.origin.z + iz as f32 * self.size,
        )
    }

    /// Lowest and highest point height in an occupied voxel (conservative by one
    /// quantum, ~0.1 mm); `None` unless the voxel is occupied.
    pub fn occupied_z_range(&self, ix: usize, iy: usize, iz: usize) -> Option<(f32, f32)> {
        if self.state(ix, iy, iz) != VoxelState::Occupied {
            return None;
        }
        Some(self.z_range_of(self.index(ix, iy, iz), iz))
    }

    #[inline]
    fn z_range_of(&self, idx: usize, iz: usize) -> (f32, f32) {
        let z0 = self.origin.z + iz as f32 * self.size;
        let [a, b] = self.z_extent[idx];
        (
            z0 + a as f32 / ZQ * self.size,
            z0 + b as f32 / ZQ * self.size,
        )
    }

    /// How many voxels are unknown, free and occupied.
    pub fn counts(&self) -> VoxelCounts {
        let mut c = VoxelCounts::default();
        for s in &self.states {
            match s {
                VoxelState::Unknown => c.unknown += 1,
                VoxelState::Free => c.free += 1,
                VoxelState::Occupied => c.occupied += 1,
            }
        }
        c
    }

    /// Grid bounds (min, max corner).
    pub fn bounds(&self) -> (Point3, Point3) {
        let ext = Vector3::new(
            self.dims[0] as f32 * self.size,
            self.dims[1] as f32 * self.size,
            self.dims[2] as f32 * self.size,
        );
        (self.origin, self.origin + ext)
    }

    /// Voxel index range `[lo, hi)` along axis `a` covering `[v0, v1]`, clamped.
    fn range(&self, a: usize, v0: f32, v1: f32) -> (usize, usize) {
        let o = self.origin[a];
        let n = self.dims[a] as f32;
        let i0 = ((v0 - o) / self.size).floor().clamp(0.0, n) as usize;
        let i1 = ((v1 - o) / self.size).floor().clamp(-1.0, n - 1.0) as isize + 1;
        (i0, i1.max(0) as usize)
    }

    /// True when `[lo, hi]` pokes out of the grid (into unknown space).
    fn leaves_grid(&self, lo: &Point3, hi: &Point3) -> bool {
        let (glo, ghi) = self.bounds();
        (0..3).any(|a| lo[a] < glo[a] || hi[a] > ghi[a])
    }

    /// Occupied and unknown voxels that `b` (grown by `clearance` on every side but
    /// the bottom) strictly intersects; `leaves_grid` when it pokes out of the grid.
    /// Occupied voxels are tested with their points' z range, unknown ones whole.
    pub fn box_census(&self, b: &OrientedBox, clearance: f32) -> BoxCensus {
        let mut census = BoxCensus::default();
        self.scan_box(b, clearance, |st, _| {
            match st {
                VoxelState::Occupied => census.occupied += 1,
                VoxelState::Unknown => census.unknown += 1,
                VoxelState::Free => {}
            }
            false
        });
        census.leaves_grid = self.box_leaves_grid(&b.inflated(clearance));
        census
    }

    /// True when no occupied voxel (and, with `unknown_blocks`, no unknown voxel nor
    /// space outside the grid) intersects `b` grown by `clearance` (sides and top).
    ///
    /// The box is tested as given: a caller checking an object resting on a surface
    /// starts the box a little above the support height (see
    /// [`crate::objects::CandidateSettings::lift`]), because the surface's own
    /// points, with depth noise, sit in the voxels at that height.
    pub fn box_is_free(&self, b: &OrientedBox, clearance: f32, unknown_blocks: bool) -> bool {
        let g = b.inflated(clearance);
        if unknown_blocks && self.box_leaves_grid(&g) {
            return false;
        }
        !self.scan_box(b, clearance, |st, _| {
            st == VoxelState::Occupied || (unknown_blocks && st == VoxelState::Unknown)
        })
    }

    /// [`VoxelGrid::box_is_free`] where only the unknown voxels for which
    /// `unknown_blocks(index)` holds block (space outside the grid always blocks).
    pub fn box_is_free_where(
        &self,
        b: &OrientedBox,
        clearance: f32,
        unknown_blocks: impl Fn(usize) -> bool,
    ) -> bool {
        if self.box_leaves_grid(&b.inflated(clearance)) {
            return false;
        }
        !self.scan_box(b, clearance, |st, idx| {
            st == VoxelState::Occupied || (st == VoxelState::Unknown && unknown_blocks(idx))
        })
    }

    /// Bit per voxel (index `i` is bit `i % 64` of word `i / 64`): within `k` voxels
    /// of an occupied voxel along every axis (a cube of side `2k + 1`). Three
    /// separable passes, O(voxels).
    pub fn near_occupied(&self, k: usize) -> Vec<u64> {
        let [nx, ny, nz] = self.dims;
        let layer = nx * ny;
        let src: Vec<u8> = self
            .states
            .iter()
            .map(|s| u8::from(*s == VoxelState::Occupied))
            .collect();
        if src.is_empty() {
            return Vec::new();
        }
        // x and y within each z layer: running window counts over contiguous memory.
        let mut xy = vec![0u8; src.len()];
        xy.par_chunks_mut(layer)
            .zip(src.par_chunks(layer))
            .for_each(|(out, inp)| {
                let mut rows = vec![0u8; layer];
                for (orow, irow) in rows.chunks_mut(nx).zip(inp.chunks(nx)) {
                    let mut count: usize = irow.iter().take(k.min(nx)).map(|&v| v as usize).sum();
                    for i in 0..nx {
                        if i + k < nx {
                            count += irow[i + k] as usize;
                        }
                        if i > k {
                            count -= irow[i - k - 1] as usize;
                        }
                        orow[i] = u8::from(count > 0);
                    }
                }
                window_or(&rows, out, nx, ny, k);
            });
        // z across layers.
        let mut out = vec![0u8; src.len()];
        window_or(&xy, &mut out, layer, nz, k);
        let mut bits = vec![0u64; out.len().div_ceil(64)];
        bits.par_iter_mut()
            .zip(out.par_chunks(64))
            .for_each(|(w, chunk)| {
                for (i, &v) in chunk.iter().enumerate() {
                    if v != 0 {
                        *w |= 1 << i;
                    }
                }
            });
        bits
    }

    fn box_leaves_grid(&self, b: &OrientedBox) -> bool {
        let (glo, ghi) = self.bounds();
        let (z0, z1) = b.z_range();
        if z0 < glo.z || z1 > ghi.z {
            return true;
        }
        b.corners_2d()
            .iter()
            .any(|c| c.x < glo.x || c.y < glo.y || c.x > ghi.x || c.y > ghi.y)
    }

    /// Visits the non-free voxels the grown box strictly intersects until `stop`
    /// returns true; returns whether it stopped.
    fn scan_box(
        &self,
        b: &OrientedBox,
        clearance: f32,
        mut stop: impl FnMut(VoxelState, usize) -> bool,
    ) -> bool {
        let g = b.inflated(clearance);
        let (lo, hi) = g.aabb();
        let (z0, z1) = g.z_range();
        let (x0, x1) = self.range(0, lo.x, hi.x);
        let (y0, y1) = self.range(1, lo.y, hi.y);
        let (k0, k1) = self.range(2, z0, z1);
        let s = self.size;
        let fp = g.footprint();
        for iy in y0..y1 {
            for ix in x0..x1 {
                let m = self.voxel_min(ix, iy, 0);
                if !fp.overlaps_rect([m.x, m.y], [m.x + s, m.y + s]) {
                    continue;
                }
                for iz in k0..k1 {
                    let idx = self.index(ix, iy, iz);
                    let st = self.states[idx];
                    let (a, c) = match st {
                        VoxelState::Free => continue,
                        VoxelState::Occupied => self.z_range_of(idx, iz),
                        VoxelState::Unknown => {
                            let v0 = self.origin.z + iz as f32 * s;
                            (v0, v0 + s)
                        }
                    };
                    if c > z0 && a < z1 && stop(st, idx) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// In column (ix, iy), the lowest height at or above `base` where an occupied
    /// voxel's points begin, and where unknown space begins (the grid top counts as
    /// unknown; `f32::INFINITY` when none). An upright box over this column from
    /// `base` to `top` is blocked by occupancy iff `top > occupied`, by unknown space
    /// iff `top > unknown`, consistently with [`VoxelGrid::box_is_free`].
    pub fn column_blockers(&self, ix: usize, iy: usize, base: f32) -> (f32, f32) {
        if ix >= self.dims[0] || iy >= self.dims[1] {
            return (f32::INFINITY, base);
        }
        let (glo, ghi) = self.bounds();
        if base < glo.z {
            return (f32::INFINITY, base);
        }
        let (k0, _) = self.range(2, base, base);
        let mut occ = f32::INFINITY;
        let mut unk = ghi.z.max(base);
        let mut unk_found = false;
        for iz in k0..self.dims[2] {
            let idx = self.index(ix, iy, iz);
            match self.states[idx] {
                VoxelState::Free => {}
                VoxelState::Occupied => {
                    let (a, c) = self.z_range_of(idx, iz);
                    if c > base {
                        occ = a.max(base);
                        break;
                    }
                }
                VoxelState::Unknown => {
                    if !unk_found {
                        let v0 = self.origin.z + iz as f32 * self.size;
                        if v0 + self.size > base {
                            unk = v0.max(base);
                            unk_found = true;
                        }
                    }
                }
            }
        }
        (occ, unk)
    }

    /// Share (0-1) of the box's footprint that rests on `surface`: footprint samples
    /// about half a surface cell apart, counted when they fall on a mask cell. A real
    /// desk has holes where objects stood, so this measures the mask, not the voxels.
    pub fn support_fraction(&self, b: &OrientedBox, surface: &Surface) -> f32 {
        support_fraction(b, surface)
    }

    /// True when the capsule (segment `a`-`b`, `radius`) touches no occupied voxel
    /// (and, with `unknown_blocks`, no unknown voxel nor space outside the grid).
    ///
    /// Exact against each voxel's box (occupied voxels shrunk in z to their points'
    /// range): the segment-to-box distance is convex along the segment and is
    /// minimised by golden-section search to ~0.1 mm; clear cases are decided from
    /// the voxel centre first.
    pub fn capsule_is_free(
        &self,
        a: &Point3,
        b: &Point3,
        radius: f32,
        unknown_blocks: bool,
    ) -> bool {
        let r = radius.max(0.0);
        let lo = a.inf(b) - Vector3::repeat(r);
        let hi = a.sup(b) + Vector3::repeat(r);
        if unknown_blocks && self.leaves_grid(&lo, &hi) {
            return false;
        }
        let (x0, x1) = self.range(0, lo.x, hi.x);
        let (y0, y1) = self.range(1, lo.y, hi.y);
        let (k0, k1) = self.range(2, lo.z, hi.z);
        let s = self.size;
        for iz in k0..k1 {
            for iy in y0..y1 {
                for ix in x0..x1 {
                    let idx = self.index(ix, iy, iz);
                    let st = self.states[idx];
                    let (m0, m1) = match st {
                        VoxelState::Free => continue,
                        VoxelState::Unknown if !unknown_blocks => continue,
                        VoxelState::Occupied => {
                            let (za, zb) = self.z_range_of(idx, iz);
                            let m = self.voxel_min(ix, iy, iz);
                            (Point3::new(m.x, m.y, za), Point3::new(m.x + s, m.y + s, zb))
                        }
                        VoxelState::Unknown => {
                            let m = self.voxel_min(ix, iy, iz);
                            (m, m + Vector3::repeat(s))
                        }
                    };
                    // Clear cases from the voxel centre and half diagonal first.
                    let c = Point3::from((m0.coords + m1.coords) * 0.5);
                    let dc = segment_point_distance(a, b, &c);
                    if dc >= r + 0.5 * (m1 - m0).norm() {
                        continue;
                    }
                    if dc < r || segment_box_distance(a, b, &m0, &m1) < r {
                        return false;
                    }
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn near_occupied_matches_brute_force(
            pts in proptest::collection::vec(proptest::array::uniform3(0.0f32..0.6), 1..12),
            k in 0usize..4,
        ) {
            let points: Vec<Point3> = pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
            let g = VoxelGrid::from_points(&points, None, &VoxelSettings { size: 0.05, min_top: 0.0, ..Default::default() });
            let bits = g.near_occupied(k);
            let occ: Vec<[usize; 3]> = points.iter().filter_map(|p| g.voxel_of(p)).collect();
            for iz in 0..g.dims[2] {
                for iy in 0..g.dims[1] {
                    for ix in 0..g.dims[0] {
                        let i = g.index(ix, iy, iz);
                        let want = occ.iter().any(|o| o[0].abs_diff(ix) <= k && o[1].abs_diff(iy) <= k && o[2].abs_diff(iz) <= k);
                        prop_assert_eq!(bits[i / 64] & (1 << (i % 64)) != 0, want);
                    }
                }
            }
        }

        #[test]
        fn segment_box_distance_matches_sampling(
            a in proptest::array::uniform3(-1.0f32..1.0),
            b in proptest::array::uniform3(-1.0f32..1.0),
        ) {
            let (a, b) = (Point3::from(a), Point3::from(b));
            let (lo, hi) = (Point3::new(-0.2, -0.1, 0.0), Point3::new(0.3, 0.2, 0.1));
            let d = segment_box_distance(&a, &b, &lo, &hi);
            let mut best = f32::INFINITY;
            for k in 0..=4000 {
                let p = a + (b - a) * (k as f32 / 4000.0);
                let q = p.sup(&lo).inf(&hi);
                best = best.min((p - q).norm());
            }
            // Sampling overestimates by at most half a step along the segment.
            prop_assert!(d <= best + 1e-5);
            prop_assert!(d >= best - (b - a).norm() / 8000.0 - 1e-5);
        }
    }
}

/// What an oriented box intersects, from [`VoxelGrid::box_census`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BoxCensus {
    /// Occupied voxels intersected.
    pub occupied: usize,
    /// Unknown voxels intersected.
    pub unknown: usize,
    /// Whether the box pokes out of the grid.
    pub leaves_grid: bool,
}

/// `out[j] = OR of inp[j - k ..= j + k]` over `n` consecutive blocks of `len` bytes
/// (0/1 values), by running counts per byte position.
fn window_or(inp: &[u8], out: &mut [u8], len: usize, n: usize, k: usize) {
    let mut count = vec![0u16; len];
    let block = |j: usize| &inp[j * len..(j + 1) * len];
    for j in 0..k.min(n) {
        for (c, &v) in count.iter_mut().zip(block(j)) {
            *c += v as u16;
        }
    }
    for j in 0..n {
        if j + k < n {
            for (c, &v) in count.iter_mut().zip(block(j + k)) {
                *c += v as u16;
            }
        }
        if j > k {
            for (c, &v) in count.iter_mut().zip(block(j - k - 1)) {
                *c -= v as u16;
            }
        }
        for (o, &c) in out[j * len..(j + 1) * len].iter_mut().zip(&count) {
            *o = u8::from(c > 0);
        }
    }
}

/// Share (0-1) of `b`'s footprint on `surface`'s mask cells; see
/// [`VoxelGrid::support_fraction`].
pub fn support_fraction(b: &OrientedBox, surface: &Surface) -> f32 {
    let samples = b.footprint_samples(0.5 * surface.grid.cell);
    if samples.is_empty() {
        return 0.0;
    }
    let on = samples
        .iter()
        .filter(|p| surface.grid.contains(p.x, p.y))
        .count();
    on as f32 / samples.len() as f32
}

/// Distance from segment `a`-`b` to point `p`.
pub fn segment_point_distance(a: &Point3, b: &Point3, p: &Point3) -> f32 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).norm()
}

/// Distance from segment `a`-`b` to the axis-aligned box `[lo, hi]` (0 when they meet).
pub fn segment_box_distance(a: &Point3, b: &Point3, lo: &Point3, hi: &Point3) -> f32 {
    let d2 = |t: f32| {
        let p = a + (b - a) * t;
        let mut s = 0.0;
        for k in 0..3 {
            let e = (lo[k] - p[k]).max(0.0).max(p[k] - hi[k]);
            s += e * e;
        }
        s
    };
    if d2(0.0) == 0.0 || d2(1.0) == 0.0 {
        return 0.0;
    }
    // The squared distance to a convex set along a line is convex: golden section.
    let (mut l, mut r) = (0.0f32, 1.0f32);
    let g = 0.618_034f32;
    let mut m1 = r - g * (r - l);
    let mut m2 = l + g * (r - l);
    let (mut f1, mut f2) = (d2(m1), d2(m2));
    for _ in 0..40 {
        if f1 <= f2 {
            r = m2;
            m2 = m1;
            f2 = f1;
            m1 = r - g * (r - l);
            f1 = d2(m1);
        } else {
            l = m1;
            m1 = m2;
            f1 = f2;
            m2 = l + g * (r - l);
            f2 = d2(m2);
        }
    }
    d2(0.0).min(d2(1.0)).min(f1).min(f2).sqrt()
}
