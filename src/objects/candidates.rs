//! Feasible placement candidates (SPEC 3.6; paper section 4.4): surface cells x 8
//! yaws, kept where the footprint is supported and the box is free.
//!
//! For each surface, positions on a lattice `spacing` apart that fall on the
//! surface's mask, times `yaws` evenly spaced yaws. A placement is kept when
//! - **stability:** at least `min_support` of its footprint lies on mask cells
//!   ([`crate::scene::VoxelGrid::support_fraction`]);
//! - **collision:** the box, from `lift` above the surface to its top (at least 1 cm
//!   above the lift, so flat objects are still checked), meets no occupied voxel and,
//!   with `unknown_blocks`, no unknown space;
//! - **headroom:** the surface's headroom at the centre cell is at least the height.
//!
//! The collision test runs on a per-surface column map ([`ClearanceMap`]): for every
//! voxel column, the height above the lifted support where points (or unknown space)
//! begin. A box is free iff every column its footprint overlaps clears its top,
//! which is exactly [`crate::scene::VoxelGrid::box_is_free`] on the lifted box but
//! costs one lookup per column instead of a walk up every column.

use super::catalogue::{Catalogue, Category};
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
    /// Height above the support surface where the collision test starts, metres
    /// (default 0.02). The surface's own points, with depth noise of ~1 cm on a
    /// Kinect desk at 2-3 m after down-sampling, lie below it; anything rising more
    /// than this above the surface blocks.
    pub lift: f32,
    /// Extra room required around the box's sides and top, metres (default 0).
    pub clearance: f32,
    /// Whether unknown (never observed) space blocks a box (default true: an object
    /// must not be put where the sensor could not see).
    pub unknown_blocks: bool,
    /// Whether to require the surface's headroom at the centre cell to fit the box
    /// (default true).
    pub use_headroom: bool,
}

impl Default for CandidateSettings {
    fn default() -> Self {
        CandidateSettings {
            spacing: 0.05,
            yaws: 8,
            min_support: 0.8,
            lift: 0.02,
            clearance: 0.0,
            unknown_blocks: true,
            use_headroom: true,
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

/// Per surface and voxel column, where blocking things begin above the lifted
/// support (see the module doc).
#[derive(Debug, Clone)]
pub struct ClearanceMap {
    /// Surface id.
    pub surface: usize,
    /// Base height (surface height + lift), metres.
    pub base: f32,
    /// First voxel column covered.
    pub ix0: usize,
    /// First voxel row covered.
    pub iy0: usize,
    /// Columns covered along x.
    pub nx: usize,
    /// Columns covered along y.
    pub ny: usize,
    /// Per column: height where points begin (`INFINITY` when none).
    pub occupied: Vec<f32>,
    /// Per column: height where unknown space begins.
    pub unknown: Vec<f32>,
}

impl ClearanceMap {
    /// The map of `surface`, covering its grid grown by `margin` metres.
    pub fn build(surface: &Surface, voxels: &VoxelGrid, lift: f32, margin: f32) -> Self {
        let g = &surface.grid;
        let base = surface.height + lift;
        let lo = [g.origin.x - margin, g.origin.y - margin];
        let hi = [
            g.origin.x + g.nx as f32 * g.cell + margin,
            g.origin.y + g.ny as f32 * g.cell + margin,
        ];
        let col =
            |v: f32, a: usize| ((v - voxels.origin[a]) / voxels.size).floor().max(0.0) as usize;
        let ix0 = col(lo[0], 0).min(voxels.dims[0]);
        let iy0 = col(lo[1], 1).min(voxels.dims[1]);
        let ix1 = (col(hi[0], 0) + 1).min(voxels.dims[0]);
        let iy1 = (col(hi[1], 1) + 1).min(voxels.dims[1]);
        let nx = ix1.saturating_sub(ix0);
        let ny = iy1.saturating_sub(iy0);
        let mut occupied = Vec::with_capacity(nx * ny);
        let mut unknown = Vec::with_capacity(nx * ny);
        for iy in iy0..iy0 + ny {
            for ix in ix0..ix0 + nx {
                let (o, u) = voxels.column_blockers(ix, iy, base);
                occupied.push(o);
                unknown.push(u);
            }
        }
        ClearanceMap {
            surface: surface.id,
            base,
            ix0,
            iy0,
            nx,
            ny,
            occupied,
            unknown,
        }
    }

    /// True when every column that `footprint` (a box; only its footprint is used)
    /// strictly overlaps is clear up to `top`. Columns outside the map (or the grid)
    /// count as unknown from the base up.
    pub fn is_clear(
        &self,
        voxels: &VoxelGrid,
        footprint: &OrientedBox,
        top: f32,
        unknown_blocks: bool,
    ) -> bool {
        let s = voxels.size;
        let (lo, hi) = footprint.aabb();
        let fx = |v: f32, a: usize| ((v - voxels.origin[a]) / s).floor() as i64;
        let (cx0, cx1) = (fx(lo.x, 0), fx(hi.x, 0));
        let (cy0, cy1) = (fx(lo.y, 1), fx(hi.y, 1));
        for cy in cy0..=cy1 {
            for cx in cx0..=cx1 {
                let m = [
                    voxels.origin.x + cx as f32 * s,
                    voxels.origin.y + cy as f32 * s,
                ];
                if !footprint.footprint_overlaps_rect(m, [m[0] + s, m[1] + s]) {
                    continue;
                }
                let inside = cx >= self.ix0 as i64
                    && cy >= self.iy0 as i64
                    && cx < (self.ix0 + self.nx) as i64
                    && cy < (self.iy0 + self.ny) as i64;
                if !inside {
                    if unknown_blocks {
                        return false;
                    }
                    continue;
                }
                let k = (cy as usize - self.iy0) * self.nx + (cx as usize - self.ix0);
                if top > self.occupied[k] || (unknown_blocks && top > self.unknown[k]) {
                    return false;
                }
            }
        }
        true
    }
}

/// Support share of `b` on `surface`, stopping early once it cannot reach `need`.
fn support_at_least(b: &OrientedBox, surface: &Surface, need: f32) -> Option<f32> {
    let samples = b.footprint_samples(0.5 * surface.grid.cell);
    let n = samples.len();
    let allowed_miss = ((1.0 - need) * n as f32).floor() as usize;
    let mut miss = 0;
    for p in &samples {
        if !surface.grid.contains(p.x, p.y) {
            miss += 1;
            if miss > allowed_miss {
                return None;
            }
        }
    }
    Some((n - miss) as f32 / n as f32)
}

/// Whether one placement is feasible (the same rules as [`find_candidates`], through
/// the general voxel queries): returns its support share when it is.
pub fn check_placement(
    surface: &Surface,
    voxels: &VoxelGrid,
    b: &OrientedBox,
    settings: &CandidateSettings,
) -> Option<f32> {
    let support = support_at_least(b, surface, settings.min_support)?;
    if settings.use_headroom && !headroom_fits(surface, b) {
        return None;
    }
    let (z0, z1) = settings.tested_interval(surface.height, b.size.z);
    let tested = OrientedBox::new(
        Point3::new(b.bottom_center.x, b.bottom_center.y, z0),
        b.yaw,
        Vector3::new(
            b.size.x + 2.0 * settings.clearance,
            b.size.y + 2.0 * settings.clearance,
            z1 - z0,
        ),
    );
    voxels
        .box_is_free(&tested, 0.0, settings.unknown_blocks)
        .then_some(support)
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
    let n = settings.yaws;
    let yaws: Vec<f32> = (0..n)
        .map(|k| (k as f64 * std::f64::consts::TAU / n as f64) as f32)
        .collect();
    // A box turned by half a turn is the same box: test the first half only.
    let distinct = if n.is_multiple_of(2) { n / 2 } else { n };
    let (_, top) = settings.tested_interval(surface.height, size.z);
    let grown = Vector3::new(
        size.x + 2.0 * settings.clearance,
        size.y + 2.0 * settings.clearance,
        size.z,
    );
    let mut out = Vec::new();
    let mut ok = vec![None; distinct];
    for (x, y) in lattice(surface, settings.spacing) {
        let p = Point3::new(x, y, surface.height);
        for (k, slot) in ok.iter_mut().enumerate() {
            let b = OrientedBox::new(p, yaws[k], size);
            *slot = support_at_least(&b, surface, settings.min_support).filter(|_| {
                (!settings.use_headroom || headroom_fits(surface, &b))
                    && map.is_clear(
                        voxels,
                        &OrientedBox::new(p, yaws[k], grown),
                        top,
                        settings.unknown_blocks,
                    )
            });
        }
        for (k, &yaw) in yaws.iter().enumerate() {
            if let Some(support) = ok[k % distinct] {
                out.push(Candidate {
                    surface: surface.id,
                    position: p,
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
    r + settings.clearance + voxel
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
    let per: Vec<Vec<Candidate>> = surfaces
        .par_iter()
        .map(|s| {
            let map = ClearanceMap::build(s, voxels, settings.lift, margin);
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
    let maps: Vec<ClearanceMap> = surfaces
        .par_iter()
        .map(|s| ClearanceMap::build(s, voxels, settings.lift, margin))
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
