//! Feasible placement candidates (SPEC 3.6; paper section 4.4): surface cells x 8
//! yaws, kept where the footprint is supported and the box is free.
//!
//! For each surface, positions on a lattice `spacing` apart that fall on the
//! surface's mask, times `yaws` evenly spaced yaws. A placement is kept when
//! - **stability:** at least `min_support` of its footprint lies on mask cells
//!   ([`crate::scene::VoxelGrid::support_fraction`]), and at least `min_observed` on
//!   cells whose scan points lie at the height it rests at;
//! - **collision:** resting at the local surface height under it (see
//!   [`ClearanceMap`]: real desks are not flat to the centimetre), the box from
//!   `lift` above that height to its top (at least 1 cm above the lift, so flat
//!   objects are still checked) meets no occupied voxel and, with `unknown_blocks`,
//!   no unknown space ([`crate::scene::VoxelGrid::box_is_free`] semantics);
//! - **headroom** (optional): the surface stage's headroom at the centre cell fits.
//!
//! The candidate's z is the resting height. The collision test runs on per-surface
//! column maps, so a box costs one short interval list per column it covers.

use super::catalogue::{Catalogue, Category};
use super::clearance::{ClearanceMap, HEIGHT_WINDOW};
use crate::math::{Point3, Vector3};
use crate::scene::{OrientedBox, Surface, VoxelGrid};
use rayon::prelude::*;

pub use crate::scene::boxes_overlap;

/// A feasible placement of one object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Surface id it rests on.
    pub surface: usize,
    /// Bottom-face centre, canonical frame, metres.
    pub position: Point3,
    /// Yaw about +z, radians.
    pub yaw: f32,
    /// Share of the footprint on the surface's mask (0-1).
    pub support: f32,
}

impl Candidate {
    /// The object's box at this placement.
    pub fn oriented_box(&self, size: Vector3) -> OrientedBox {
        OrientedBox::new(self.position, self.yaw, size)
    }
}

/// Candidate generation settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CandidateSettings {
    /// Spacing of candidate positions, metres (default 0.05).
    pub spacing: f32,
    /// Yaws evenly spaced over a full turn (default 8, the paper's 4.4).
    pub yaws: usize,
    /// Smallest supported share of the footprint (default 0.8).
    pub min_support: f32,
    /// Smallest share of the footprint over cells whose scan points lie within
    /// [`RESTING_BAND`] of the height the box rests at (default 0.5). Support bridged
    /// across unseen cells (between sparse lidar rings, over a filled hole or an
    /// object's shadow), or a box balanced on a bump, is not evidence that it stands.
    pub min_observed: f32,
    /// Height above the local support height where the collision test starts,
    /// metres (default 0.02). The surface's own points, with a Kinect's depth noise,
    /// lie below it; anything rising more than this above the local surface blocks.
    pub lift: f32,
    /// Extra room required around the box's sides and top, metres (default 0).
    pub clearance: f32,
    /// Whether unknown (never observed) space blocks a box (default true: an object
    /// must not be put where the sensor could not see).
    pub unknown_blocks: bool,
    /// With `unknown_blocks`, only unknown space within this distance of an occupied
    /// voxel blocks, metres (default 0.10; `INFINITY`: all of it). Hidden space just
    /// behind a seen surface is where the unseen parts of things are (inside a desk,
    /// behind a monitor, the far side of a cup); an occluder's shadow far from any
    /// surface (office1: a chair back's shadow across the air above the desk) is
    /// almost always empty air.
    pub unknown_reach: f32,
    /// Whether to also require the surface stage's headroom at the centre cell to
    /// fit the box (default false: the voxel test is finer, and that headroom is
    /// measured from the nominal height, so a tilted desk's own high side counts as
    /// an obstacle there).
    pub use_headroom: bool,
    /// Whether the yaws start at each surface's own orientation (the side of its
    /// minimum-area bounding rectangle) instead of the canonical x axis (default
    /// true). The canonical x axis is arbitrary (gravity fixes only z), while people
    /// line objects up with the desk edge: a laptop fits a 0.3 m deep desk shelf
    /// square to it, not at 20 degrees.
    pub align_yaws: bool,
}

impl Default for CandidateSettings {
    fn default() -> Self {
        CandidateSettings {
            spacing: 0.05,
            yaws: 8,
            min_support: 0.8,
            min_observed: 0.5,
            lift: 0.02,
            clearance: 0.0,
            unknown_blocks: true,
            unknown_reach: 0.10,
            use_headroom: false,
            align_yaws: true,
        }
    }
}

impl CandidateSettings {
    fn validate(&self) -> crate::Result<()> {
        let pos = |v: f32| v.is_finite() && v > 0.0;
        if !pos(self.spacing) {
            return Err(crate::Error::invalid(
                "candidate spacing",
                format!("{} must be > 0 metres", self.spacing),
            ));
        }
        if self.yaws == 0 || self.yaws > 360 {
            return Err(crate::Error::invalid(
                "candidate yaws",
                format!("{} must be 1-360", self.yaws),
            ));
        }
        if !(0.0..=1.0).contains(&self.min_support) {
            return Err(crate::Error::invalid(
                "min_support",
                format!("{} must be in [0, 1]", self.min_support),
            ));
        }
        if !(0.0..=1.0).contains(&self.min_observed) {
            return Err(crate::Error::invalid(
                "min_observed",
                format!("{} must be in [0, 1]", self.min_observed),
            ));
        }
        if self.unknown_reach.is_nan() || self.unknown_reach < 0.0 {
            return Err(crate::Error::invalid(
                "unknown_reach",
                format!("{} must be >= 0 metres", self.unknown_reach),
            ));
        }
        if !(self.lift.is_finite()
            && self.lift >= 0.0
            && self.clearance.is_finite()
            && self.clearance >= 0.0)
        {
            return Err(crate::Error::invalid(
                "lift/clearance",
                "must be finite and >= 0",
            ));
        }
        Ok(())
    }

    /// The z interval tested for a box of height `h` on a surface at `height`.
    pub fn tested_interval(&self, height: f32, h: f32) -> (f32, f32) {
        let base = height + self.lift;
        (
            base,
            (height + h + self.clearance).max(base + MIN_TESTED_HEIGHT),
        )
    }
}

/// Footprint support samples per surface cell side (0.5: one sample every half cell,
/// 1.5 cm at 3 cm cells), the same as [`crate::scene::VoxelGrid::support_fraction`].
const SUPPORT_SAMPLES_PER_CELL: f32 = 0.5;

/// Height band around a box's resting height in which a cell's surface points count
/// as holding it up, metres: the default lift (0.02) plus the surface stage's height
/// tolerance (0.02), so a slightly tilted or noisy desk top holds what rests on its
/// high side, while a box balanced on a 5 cm bump does not stand.
pub const RESTING_BAND: f32 = 0.04;

/// Smallest height of the tested box above the lift, metres: flat objects (a phone)
/// are still kept off things that stand up from the surface.
pub const MIN_TESTED_HEIGHT: f32 = 0.01;

/// The feasible candidates of one category.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateSet {
    /// The category.
    pub category: Category,
    /// The box size tested, metres.
    pub size: Vector3,
    /// Feasible placements, by surface, then position (y, then x), then yaw.
    pub candidates: Vec<Candidate>,
}

impl CandidateSet {
    /// (surface id, number of candidates) for every surface given, in order.
    pub fn per_surface(&self, surfaces: &[Surface]) -> Vec<(usize, usize)> {
        surfaces
            .iter()
            .map(|s| {
                (
                    s.id,
                    self.candidates.iter().filter(|c| c.surface == s.id).count(),
                )
            })
            .collect()
    }
}

/// Summed-area table of a surface mask: `(nx + 1) x (ny + 1)` counts of mask cells
/// in `[0, ix) x [0, iy)`, for O(1) "is this cell rectangle all mask" tests.
struct MaskTable {
    nx: usize,
    ny: usize,
    sum: Vec<u32>,
}

impl MaskTable {
    fn new(surface: &Surface) -> Self {
        let g = &surface.grid;
        let w = g.nx + 1;
        let mut sum = vec![0u32; w * (g.ny + 1)];
        for iy in 0..g.ny {
            let mut row = 0u32;
            for ix in 0..g.nx {
                row += g.mask[iy * g.nx + ix] as u32;
                sum[(iy + 1) * w + ix + 1] = sum[iy * w + ix + 1] + row;
            }
        }
        MaskTable {
            nx: g.nx,
            ny: g.ny,
            sum,
        }
    }

    /// Mask cells in the cell rectangle `[x0, x1] x [y0, y1]` (inclusive, in range).
    fn count(&self, x0: usize, x1: usize, y0: usize, y1: usize) -> u32 {
        let w = self.nx + 1;
        self.sum[(y1 + 1) * w + x1 + 1] + self.sum[y0 * w + x0]
            - self.sum[y0 * w + x1 + 1]
            - self.sum[(y1 + 1) * w + x0]
    }

    /// True when every footprint sample of `b` certainly lies on a mask cell: the
    /// cells under its bounds, grown by a millimetre against rounding, are all in
    /// the grid and all mask. Then [`support_at_least`] finds no miss (share 1).
    fn all_on_mask(&self, b: &OrientedBox, surface: &Surface) -> bool {
        let g = &surface.grid;
        let (lo, hi) = b.aabb();
        const EPS: f32 = 1e-3;
        let inv = 1.0 / g.cell;
        let fx0 = ((lo.x - EPS - g.origin.x) * inv).floor();
        let fy0 = ((lo.y - EPS - g.origin.y) * inv).floor();
        let fx1 = ((hi.x + EPS - g.origin.x) * inv).floor();
        let fy1 = ((hi.y + EPS - g.origin.y) * inv).floor();
        if !(fx0 >= 0.0 && fy0 >= 0.0 && fx1 < self.nx as f32 && fy1 < self.ny as f32) {
            return false;
        }
        let (x0, y0, x1, y1) = (fx0 as usize, fy0 as usize, fx1 as usize, fy1 as usize);
        self.count(x0, x1, y0, y1) as usize == (x1 - x0 + 1) * (y1 - y0 + 1)
    }
}

/// [`support_at_least`], first trying the exact shortcut of
/// [`MaskTable::all_on_mask`] (same result: no sample misses, share 1).
fn support_fast(b: &OrientedBox, surface: &Surface, table: &MaskTable, need: f32) -> Option<f32> {
    if table.all_on_mask(b, surface) {
        Some(1.0)
    } else {
        support_at_least(b, surface, need)
    }
}

/// Support share of `b` on `surface`, stopping early once it cannot reach `need`.
fn support_at_least(b: &OrientedBox, surface: &Surface, need: f32) -> Option<f32> {
    let g = &surface.grid;
    share_at_least(b, g, need, |c| g.mask[c])
}

/// Whether at least `need` of `b`'s footprint samples fall on cells of `surface`
/// whose observed points lie within [`RESTING_BAND`] of `rest` (metres).
fn observed_at_least(b: &OrientedBox, surface: &Surface, rest: f32, need: f32) -> bool {
    let g = &surface.grid;
    need <= 0.0
        || share_at_least(b, g, need, |c| (g.observed[c] - rest).abs() <= RESTING_BAND).is_some()
}

/// Share of `b`'s footprint samples whose grid cell (row-major index) `holds`, or
/// `None` once it cannot reach `need` (the sampling stops there).
fn share_at_least(
    b: &OrientedBox,
    g: &crate::scene::SurfaceGrid,
    need: f32,
    holds: impl Fn(usize) -> bool,
) -> Option<f32> {
    let spacing = SUPPORT_SAMPLES_PER_CELL * g.cell;
    let inv = 1.0 / g.cell;
    let on = |x: f32, y: f32| {
        let (fx, fy) = ((x - g.origin.x) * inv, (y - g.origin.y) * inv);
        fx >= 0.0 && fy >= 0.0 && {
            let (ix, iy) = (fx as usize, fy as usize);
            ix < g.nx && iy < g.ny && holds(iy * g.nx + ix)
        }
    };
    // The sample count first, so the early exit knows how many misses are allowed.
    let n = b.for_each_footprint_sample(spacing, |_| false);
    let allowed_miss = ((1.0 - need) * n as f32).floor() as usize;
    let mut miss = 0;
    b.for_each_footprint_sample(spacing, |p| {
        miss += !on(p.x, p.y) as usize;
        miss <= allowed_miss
    });
    (miss <= allowed_miss).then(|| (n - miss) as f32 / n as f32)
}

/// Whether one placement is feasible, by the same rules as [`find_candidates`] but
/// through the general voxel query [`VoxelGrid::box_is_free`] (the reference the
/// fast column test is checked against). `b.bottom_center.z` is ignored: the box rests
/// at the local surface height under it. Returns the candidate when feasible.
pub fn check_placement(
    surface: &Surface,
    voxels: &VoxelGrid,
    blocking: Option<&[u64]>,
    b: &OrientedBox,
    settings: &CandidateSettings,
) -> Option<Candidate> {
    let support = support_at_least(b, surface, settings.min_support)?;
    if settings.use_headroom && !headroom_fits(surface, b) {
        return None;
    }
    let grown = b.inflated(settings.clearance);
    let (lo, hi) = grown.aabb();
    let m = (HEIGHT_WINDOW + 1) as f32 * voxels.size;
    let map = ClearanceMap::build(
        surface,
        voxels,
        [lo.x - m, lo.y - m],
        [hi.x + m, hi.y + m],
        blocking,
    );
    let rest = map.resting_height(voxels, &grown);
    if !observed_at_least(b, surface, rest, settings.min_observed) {
        return None;
    }
    let (z0, z1) = settings.tested_interval(rest, b.size.z);
    let tested = OrientedBox::new(
        Point3::new(b.bottom_center.x, b.bottom_center.y, z0),
        b.yaw,
        Vector3::new(grown.size.x, grown.size.y, z1 - z0),
    );
    let free = match (settings.unknown_blocks, blocking) {
        (false, _) => voxels.box_is_free(&tested, 0.0, false),
        (true, None) => voxels.box_is_free(&tested, 0.0, true),
        (true, Some(bits)) => {
            voxels.box_is_free_where(&tested, 0.0, |i| bits[i / 64] & (1 << (i % 64)) != 0)
        }
    };
    free.then_some(Candidate {
        surface: surface.id,
        position: Point3::new(b.bottom_center.x, b.bottom_center.y, rest),
        yaw: b.yaw,
        support,
    })
}

fn headroom_fits(surface: &Surface, b: &OrientedBox) -> bool {
    let g = &surface.grid;
    match g.cell_of(b.bottom_center.x, b.bottom_center.y) {
        Some((ix, iy)) => g
            .headroom
            .get(iy * g.nx + ix)
            .is_none_or(|&h| h.is_nan() || h >= b.size.z),
        None => true,
    }
}

/// Unknown space lower than this above a surface cell whose own points were seen
/// does not block, metres (0.08). Anything resting on the cell would have hidden
/// them, so the unknown there is only unswept air: a surface seen at a grazing angle
/// (a seat's front edge seen from 0.44 m) has no ray through the layer just above it.
pub const SEEN_SURFACE_CLEAR: f32 = 0.08;

/// The unknown voxels that block under `settings` (a bitset by voxel index), or
/// `None` when none does (`unknown_blocks` off). With a finite `unknown_reach`, only
/// unknown voxels near occupied ones ([`VoxelGrid::near_occupied`]) block; in either
/// case not those whose bottom lies less than [`SEEN_SURFACE_CLEAR`] above a seen
/// cell of one of `surfaces` (see [`crate::scene::SurfaceGrid::observed`]).
pub fn blocking_unknown(
    voxels: &VoxelGrid,
    surfaces: &[Surface],
    settings: &CandidateSettings,
) -> Option<Vec<u64>> {
    if !settings.unknown_blocks {
        return None;
    }
    let n = voxels.dims.iter().product::<usize>();
    let mut bits = if settings.unknown_reach.is_finite() {
        let k = (settings.unknown_reach / voxels.size).ceil() as usize;
        voxels.near_occupied(k)
    } else {
        vec![u64::MAX; n.div_ceil(64)]
    };
    if n == 0 {
        return Some(bits);
    }
    let (s, o) = (voxels.size, voxels.origin);
    let [vx, vy, vz] = voxels.dims;
    let layer = |z: f32| ((z - o.z) / s).floor();
    for surface in surfaces {
        let g = &surface.grid;
        let (x0, y0) = (g.origin.x, g.origin.y);
        let (x1, y1) = (x0 + g.nx as f32 * g.cell, y0 + g.ny as f32 * g.cell);
        let col = |v: f32, a: usize, n: usize| (((v - o[a]) / s).floor().max(0.0) as usize).min(n);
        for iy in col(y0, 1, vy)..(col(y1, 1, vy) + 1).min(vy) {
            for ix in col(x0, 0, vx)..(col(x1, 0, vx) + 1).min(vx) {
                let (cx, cy) = (o.x + (ix as f32 + 0.5) * s, o.y + (iy as f32 + 0.5) * s);
                let Some((gx, gy)) = g.cell_of(cx, cy) else {
                    continue;
                };
                let seen = g.observed[gy * g.nx + gx];
                if !(g.mask[gy * g.nx + gx] && seen.is_finite()) {
                    continue;
                }
                // Voxels from the one holding the seen surface up to those starting
                // below SEEN_SURFACE_CLEAR above it.
                let lo = layer(seen).max(0.0) as usize;
                let hi = (layer(seen + SEEN_SURFACE_CLEAR).max(-1.0) + 1.0) as usize;
                for iz in lo.min(vz)..hi.min(vz) {
                    let i = voxels.index(ix, iy, iz);
                    bits[i / 64] &= !(1 << (i % 64));
                }
            }
        }
    }
    Some(bits)
}

/// The yaws tried on `surface`: `settings.yaws` evenly spaced, starting at the
/// surface's orientation when `align_yaws`, each in [0, 2 pi).
pub fn surface_yaws(surface: &Surface, settings: &CandidateSettings) -> Vec<f32> {
    let n = settings.yaws.max(1);
    let start = if settings.align_yaws {
        surface_orientation(surface) as f64
    } else {
        0.0
    };
    (0..n)
        .map(|k| {
            (start + k as f64 * std::f64::consts::TAU / n as f64).rem_euclid(std::f64::consts::TAU)
                as f32
        })
        .collect()
}

/// Orientation of a surface in [0, pi/2), radians: the direction of a side of the
/// minimum-area rectangle around its mask cells (rotating calipers on their convex
/// hull). 0 for surfaces of fewer than 3 cells.
pub fn surface_orientation(surface: &Surface) -> f32 {
    let g = &surface.grid;
    let h = 0.5 * g.cell;
    let mut pts = Vec::new();
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            if g.mask[iy * g.nx + ix] {
                let c = g.center_of(ix, iy);
                // Cell corners, so thin strips have a proper hull.
                for (dx, dy) in [(-h, -h), (h, -h), (h, h), (-h, h)] {
                    pts.push([c.x + dx, c.y + dy]);
                }
            }
        }
    }
    let hull = crate::scene::convex_hull(&pts);
    if hull.len() < 3 {
        return 0.0;
    }
    let mut best = (f64::INFINITY, 0.0f64);
    for k in 0..hull.len() {
        let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
        let (dx, dy) = ((b[0] - a[0]) as f64, (b[1] - a[1]) as f64);
        let len = (dx * dx + dy * dy).sqrt();
        if len < 1e-9 {
            continue;
        }
        let (ux, uy) = (dx / len, dy / len);
        let (mut u0, mut u1, mut v0, mut v1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for p in &hull {
            let (px, py) = (p[0] as f64, p[1] as f64);
            let (u, v) = (px * ux + py * uy, -px * uy + py * ux);
            u0 = u0.min(u);
            u1 = u1.max(u);
            v0 = v0.min(v);
            v1 = v1.max(v);
        }
        let area = (u1 - u0) * (v1 - v0);
        // Ties (a square mask) keep the first edge, so the choice is deterministic.
        if area < best.0 - 1e-12 {
            best = (area, uy.atan2(ux).rem_euclid(std::f64::consts::FRAC_PI_2));
        }
    }
    let a = best.1 as f32;
    if a >= std::f32::consts::FRAC_PI_2 - 1e-4 {
        0.0
    } else {
        a
    }
}

/// The lattice positions on `surface`: multiples of `spacing` that fall on its mask,
/// row by row (y, then x).
fn lattice(surface: &Surface, spacing: f32) -> Vec<(f32, f32)> {
    let g = &surface.grid;
    let x0 = (g.origin.x / spacing).ceil() as i64;
    let x1 = ((g.origin.x + g.nx as f32 * g.cell) / spacing).floor() as i64;
    let y0 = (g.origin.y / spacing).ceil() as i64;
    let y1 = ((g.origin.y + g.ny as f32 * g.cell) / spacing).floor() as i64;
    let mut out = Vec::new();
    for j in y0..=y1 {
        for i in x0..=x1 {
            let (x, y) = (i as f32 * spacing, j as f32 * spacing);
            if g.contains(x, y) {
                out.push((x, y));
            }
        }
    }
    out
}

/// The feasible candidates for a box of `size` on one surface, using its map.
fn candidates_on(
    surface: &Surface,
    map: &ClearanceMap,
    voxels: &VoxelGrid,
    size: Vector3,
    settings: &CandidateSettings,
) -> Vec<Candidate> {
    let yaws = surface_yaws(surface, settings);
    let n = yaws.len();
    // A box turned by half a turn is the same box: test the first half only.
    let distinct = if n.is_multiple_of(2) { n / 2 } else { n };
    let grown = Vector3::new(
        size.x + 2.0 * settings.clearance,
        size.y + 2.0 * settings.clearance,
        size.z,
    );
    let mut out = Vec::new();
    let mut ok: Vec<Option<(f32, f32)>> = vec![None; distinct];
    let mut buf = Vec::new();
    let table = MaskTable::new(surface);
    for (x, y) in lattice(surface, settings.spacing) {
        let p = Point3::new(x, y, surface.height);
        for (k, slot) in ok.iter_mut().enumerate() {
            let b = OrientedBox::new(p, yaws[k], size);
            *slot = support_fast(&b, surface, &table, settings.min_support).and_then(|support| {
                if settings.use_headroom && !headroom_fits(surface, &b) {
                    return None;
                }
                let fp = OrientedBox::new(p, yaws[k], grown);
                let interval = |rest| settings.tested_interval(rest, size.z);
                map.rest_if_clear(voxels, &fp, interval, settings.unknown_blocks, &mut buf)
                    .filter(|&rest| observed_at_least(&b, surface, rest, settings.min_observed))
                    .map(|rest| (support, rest))
            });
        }
        for (k, &yaw) in yaws.iter().enumerate() {
            if let Some((support, rest)) = ok[k % distinct] {
                out.push(Candidate {
                    surface: surface.id,
                    position: Point3::new(x, y, rest),
                    yaw,
                    support,
                });
            }
        }
    }
    out
}

/// Margin around a surface that footprints of `sizes` may reach, metres.
fn margin_for(sizes: &[Vector3], settings: &CandidateSettings, voxel: f32) -> f32 {
    let r = sizes
        .iter()
        .map(|s| 0.5 * (s.x * s.x + s.y * s.y).sqrt())
        .fold(0.0f32, f32::max);
    r + settings.clearance + (HEIGHT_WINDOW + 2) as f32 * voxel
}

/// Feasible candidates for a box of `size` (w, d, h) on every surface, in surface
/// order. Deterministic for any thread count.
pub fn find_candidates(
    surfaces: &[Surface],
    voxels: &VoxelGrid,
    size: Vector3,
    settings: &CandidateSettings,
) -> crate::Result<Vec<Candidate>> {
    settings.validate()?;
    check_size(size)?;
    let margin = margin_for(&[size], settings, voxels.size);
    let blocking = blocking_unknown(voxels, surfaces, settings);
    let per: Vec<Vec<Candidate>> = surfaces
        .par_iter()
        .map(|s| {
            let map = ClearanceMap::for_surface(s, voxels, margin, blocking.as_deref());
            candidates_on(s, &map, voxels, size, settings)
        })
        .collect();
    Ok(per.into_iter().flatten().collect())
}

/// Feasible candidates of each of `categories` (sizes from `catalogue`) on every
/// surface: one [`CandidateSet`] per category, in the order given. The column maps
/// are built once per surface; surfaces x categories run in parallel,
/// deterministically.
pub fn find_all_candidates(
    surfaces: &[Surface],
    voxels: &VoxelGrid,
    catalogue: &Catalogue,
    categories: &[Category],
    settings: &CandidateSettings,
) -> crate::Result<Vec<CandidateSet>> {
    let sized: Vec<(Category, Vector3)> =
        categories.iter().map(|&c| (c, catalogue.size(c))).collect();
    find_sized_candidates(surfaces, voxels, &sized, settings)
}

/// [`find_all_candidates`] with explicit sizes (e.g. per-request overrides).
pub fn find_sized_candidates(
    surfaces: &[Surface],
    voxels: &VoxelGrid,
    objects: &[(Category, Vector3)],
    settings: &CandidateSettings,
) -> crate::Result<Vec<CandidateSet>> {
    settings.validate()?;
    for (_, s) in objects {
        check_size(*s)?;
    }
    let sizes: Vec<Vector3> = objects.iter().map(|o| o.1).collect();
    let margin = margin_for(&sizes, settings, voxels.size);
    let blocking = blocking_unknown(voxels, surfaces, settings);
    let maps: Vec<ClearanceMap> = surfaces
        .par_iter()
        .map(|s| ClearanceMap::for_surface(s, voxels, margin, blocking.as_deref()))
        .collect();
    let jobs: Vec<(usize, usize)> = (0..objects.len())
        .flat_map(|o| (0..surfaces.len()).map(move |s| (o, s)))
        .collect();
    let results: Vec<Vec<Candidate>> = jobs
        .par_iter()
        .map(|&(o, s)| candidates_on(&surfaces[s], &maps[s], voxels, objects[o].1, settings))
        .collect();
    let mut sets: Vec<CandidateSet> = objects
        .iter()
        .map(|&(category, size)| CandidateSet {
            category,
            size,
            candidates: Vec::new(),
        })
        .collect();
    for (&(o, _), found) in jobs.iter().zip(results) {
        sets[o].candidates.extend(found);
    }
    Ok(sets)
}

fn check_size(s: Vector3) -> crate::Result<()> {
    let ok = |v: f32| v.is_finite() && v > 0.0;
    if ok(s.x) && ok(s.y) && ok(s.z) {
        Ok(())
    } else {
        Err(crate::Error::invalid(
            "object size",
            format!("{s:?} must be three positive sizes in metres"),
        ))
    }
}
