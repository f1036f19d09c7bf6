//! Seat-band surfaces found per region (SPEC 3.4): a chair seat a few centimetres
//! below a larger box or sofa top vanishes into that top's peak of the scan-wide
//! height histogram, and a chair seen from behind shows only the strip of its seat
//! beside the backrest, the rest hidden by the backrest.
//!
//! - Regions: the horizontal-evidence points [`SEAT_BAND`] high, rasterised on the
//!   surface cell and split into 8-connected groups; each group gets its own height
//!   histogram peaks. A height within the height tolerance of a scan-wide level is
//!   left to that level's slab. A regional surface is kept only when it shows its
//!   backrest's shadow (below): a chair seat, not a side table or a stool, and it
//!   needs only half the minimum area observed.
//! - Backrest shadow: a region's slab may grow, up to [`SHADOW_GROW_CELLS`] cells from
//!   its observed cells and to at most twice their number, into cells whose centre at
//!   the seat height is hidden from the sensor by something [`BACKREST_RISE`] above
//!   the seat (a backrest, the person-high back of a chair) within [`BACKREST_REACH`]
//!   horizontally, and that no vertical structure crosses. A horizontal surface never
//!   hides itself, so cells hidden by the seat's own height (its far edge) are not
//!   grown into.

use super::surface_grid::{histogram_levels, Raster};
use super::view_map::ViewMap;
use crate::cloud::PointCloud;
use crate::math::Point3;
use std::collections::BTreeMap;

/// Heights searched for seats per region, metres.
pub const SEAT_BAND: (f32, f32) = (0.30, 0.65);
/// Smallest slab mass (points within the height tolerance) of a regional level.
const REGION_MIN_MASS: u32 = 20;
/// Deepest growth into a backrest's shadow, cells (0.24 m at 3 cm).
pub(super) const SHADOW_GROW_CELLS: usize = 8;
/// The hider of a completed seat cell rises this far above the seat, metres.
pub const BACKREST_RISE: (f32, f32) = (0.10, 0.80);
/// Largest horizontal distance from a completed seat cell to its hider, metres.
pub const BACKREST_REACH: f32 = 1.2;

/// Seat-band levels of the regions of horizontal evidence (see the module doc): one
/// `(height, slab point indices)` per regional histogram peak not within `tol` of a
/// scan-wide level in `global`. Deterministic order (regions by their first cell).
pub(super) fn seat_band_slabs(
    cloud: &PointCloud,
    flat: &[bool],
    cell: f32,
    tol: f32,
    global: &[f32],
) -> Vec<(f32, Vec<usize>)> {
    let mut cells: BTreeMap<(i64, i64), Vec<usize>> = BTreeMap::new();
    for (i, p) in cloud.points.iter().enumerate() {
        if flat[i] && p.z >= SEAT_BAND.0 && p.z <= SEAT_BAND.1 {
            let key = ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
            cells.entry(key).or_default().push(i);
        }
    }
    let mut out = Vec::new();
    let mut done: BTreeMap<(i64, i64), ()> = BTreeMap::new();
    let keys: Vec<(i64, i64)> = cells.keys().copied().collect();
    for start in keys {
        if done.contains_key(&start) {
            continue;
        }
        done.insert(start, ());
        let mut stack = vec![start];
        let mut members: Vec<usize> = Vec::new();
        while let Some((x, y)) = stack.pop() {
            members.extend_from_slice(&cells[&(x, y)]);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let n = (x + dx, y + dy);
                    if cells.contains_key(&n) && !done.contains_key(&n) {
                        done.insert(n, ());
                        stack.push(n);
                    }
                }
            }
        }
        if members.len() < REGION_MIN_MASS as usize {
            continue;
        }
        members.sort_unstable();
        let mut zs: Vec<f32> = members.iter().map(|&i| cloud.points[i].z).collect();
        zs.sort_unstable_by(f32::total_cmp);
        for level in histogram_levels(&zs, tol, REGION_MIN_MASS) {
            if global.iter().any(|g| (g - level).abs() <= tol) {
                continue;
            }
            let slab: Vec<usize> = members
                .iter()
                .copied()
                .filter(|&i| (cloud.points[i].z - level).abs() <= tol)
                .collect();
            out.push((level, slab));
        }
    }
    out
}

/// The cells a seat-band slab grows into behind its backrest (see the module doc):
/// breadth-first from the `observed` cells, through cells not yet `seen`, not
/// `walls`, whose centre (`centre(cell)`, at the seat height `level`) the sensor's
/// `view` sees hidden behind a backrest. Sorted.
pub(super) fn grow_into_backrest_shadow(
    observed: &Raster,
    seen: &Raster,
    walls: &[bool],
    level: f32,
    centre: &dyn Fn(usize) -> Point3,
    view: &ViewMap,
) -> Vec<usize> {
    let (w, h) = (observed.w, observed.h);
    let budget = 2 * observed.on.iter().filter(|&&o| o).count();
    let mut visited: Vec<bool> = seen.on.clone();
    let mut front: Vec<usize> = (0..w * h).filter(|&c| observed.on[c]).collect();
    let mut grown = Vec::new();
    for _ in 0..SHADOW_GROW_CELLS {
        let mut next = Vec::new();
        for &c in &front {
            let (x, y) = ((c % w) as isize, (c / w) as isize);
            for dy in -1..=1isize {
                for dx in -1..=1isize {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx as usize >= w || ny as usize >= h {
                        continue;
                    }
                    let n = ny as usize * w + nx as usize;
                    if visited[n] {
                        continue;
                    }
                    visited[n] = true;
                    if !walls[n] && behind_backrest(view, &centre(n), level) {
                        next.push(n);
                    }
                }
            }
        }
        next.sort_unstable();
        for &n in &next {
            if grown.len() >= budget {
                break;
            }
            grown.push(n);
        }
        if grown.len() >= budget || next.is_empty() {
            break;
        }
        front = next;
    }
    grown.sort_unstable();
    grown
}

/// True when `p` (at seat height `level`) is hidden from the sensor by something
/// [`BACKREST_RISE`] above the seat within [`BACKREST_REACH`] of it horizontally.
fn behind_backrest(view: &ViewMap, p: &Point3, level: f32) -> bool {
    match view.hider(p) {
        Some(q) => {
            let rise = q.z - level;
            let reach = (q.x - p.x).hypot(q.y - p.y);
            rise >= BACKREST_RISE.0 && rise <= BACKREST_RISE.1 && reach <= BACKREST_REACH
        }
        None => false,
    }
}
