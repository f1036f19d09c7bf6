//! What a support surface most likely is (a bed, a sofa, a counter, a cabinet top...),
//! from its geometry and what is around and under it, with how sure that is.
//!
//! An addition to the paper (SPEC 4, "Beyond the paper"): the paper's methods use the
//! height class [`SurfaceKind`] only; the `human` method's support prior and the
//! reports use [`Furniture`]. The rules are hand-set and read these cues, measured on
//! the voxel grid (0.03 m voxels by default) and the surface's own points:
//! - height and area, and the footprint's length and width (principal axes of its cells);
//! - top roughness: the spread of the per-cell mean heights of the top's points (a
//!   mattress or cushion sags, a table top is flat to a few millimetres);
//! - under: of the observed voxels 0.15 m above the floor up to 0.1 m below the top,
//!   under and just outside the footprint's edge, the occupied share (a cabinet, a
//!   counter or a bed base is solid there, a table stands on legs);
//! - a backrest: occupied voxels 0.15-0.5 m above the top within 0.15 m outside one of
//!   its edges (a sofa's back, a headboard, or a wall behind a counter);
//! - the open space above (the cells' headroom): a cabinet top is the top, a shelf board
//!   has another board above it.

pub use super::furniture_kind::Furniture;
use super::surfaces::{Surface, SurfaceKind};
use super::voxels::{VoxelGrid, VoxelState};
use crate::cloud::PointCloud;
use crate::math::Point3;

/// The cues of one surface (see the module doc). A share is `None` when nothing
/// there was observed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FurnitureCues {
    /// Footprint length and width along its principal axes, metres (length >= width).
    pub length: f32,
    /// See `length`.
    pub width: f32,
    /// Robust spread (1.4826 MAD) of the per-cell mean heights of the top, metres.
    pub roughness: f32,
    /// Occupied share of the observed voxels under the footprint and its edge.
    pub solid_below: Option<f32>,
    /// Larger occupied share, over the two long sides of the footprint's principal
    /// box, of the observed voxels 0.15-0.5 m above the top and within 0.15 m outside
    /// (a sofa's back; a wall along a bed's or counter's side).
    pub backrest: Option<f32>,
    /// The same over the two short sides (a headboard, a sofa's arms).
    pub end_rest: Option<f32>,
    /// Median headroom of the cells, metres (infinite when nothing was seen above).
    pub headroom: f32,
}

/// Roughness above which a top counts as soft (a mattress or cushion), metres: real
/// Kinect tables measure 0.001-0.009 bare and up to 0.016 with clutter, so softness
/// alone never decides.
const SOFT: f32 = 0.010;
/// Occupied share of the observed voxels below above which a surface stands on a solid
/// body (cabinet, counter, bed base), and below which on legs.
const SOLID: f32 = 0.5;
/// Occupied share of one side's voxels above the top that counts as a backrest.
const BACKREST: f32 = 0.35;
/// Occupied share below a seat-height top with no backrest from which it stands on a
/// body (a box, chest or low cabinet seen from the front) rather than on legs: a chair
/// or stool seat measures 0.0-0.1 (legs and a post), a box front 0.25-0.35.
const BOX_BODY: f32 = 0.2;
/// Median free height above a seat that a seated person needs, metres: a seated
/// torso and head rise about 0.8 m above the seat, a slumped one 0.6 m.
const SEAT_HEADROOM: f32 = 0.5;

/// Measures the cues of `s` in `cloud` (canonical frame) and `voxels`.
pub fn furniture_cues(s: &Surface, cloud: &PointCloud, voxels: &VoxelGrid) -> FurnitureCues {
    let g = &s.grid;
    let cells: Vec<(usize, usize)> = (0..g.ny)
        .flat_map(|iy| (0..g.nx).map(move |ix| (ix, iy)))
        .filter(|&(ix, iy)| g.mask[iy * g.nx + ix])
        .collect();
    let (length, width, axes, center) = principal_extent(s, &cells);

    // Roughness: mean height per cell of the points within 0.03 m of the top.
    let mut sum = vec![0f64; g.nx * g.ny];
    let mut n = vec![0u32; g.nx * g.ny];
    for p in &cloud.points {
        if (p.z - s.height).abs() > 0.03 {
            continue;
        }
        if let Some((ix, iy)) = g.cell_of(p.x, p.y) {
            let c = iy * g.nx + ix;
            if g.mask[c] {
                sum[c] += f64::from(p.z);
                n[c] += 1;
            }
        }
    }
    let means: Vec<f32> = (0..sum.len())
        .filter(|&c| n[c] >= 2)
        .map(|c| (sum[c] / f64::from(n[c])) as f32)
        .collect();
    let roughness = robust_spread(&means);

    // Solid below: voxels from 0.15 m up to 0.1 m under the top, under each cell and
    // one voxel outside the edge.
    let vs = voxels.size;
    let (mut occ, mut seen) = (0u32, 0u32);
    let top = s.height - 0.1;
    if top > 0.15 {
        let step = vs.max(g.cell);
        for &(ix, iy) in &cells {
            let c = g.center_of(ix, iy);
            let edge = is_edge(g, ix, iy);
            let mut z = 0.15;
            while z < top {
                let probes: &[(f32, f32)] = if edge {
                    &[(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)]
                } else {
                    &[(0.0, 0.0)]
                };
                for &(dx, dy) in probes {
                    let q = Point3::new(c.x + dx * step, c.y + dy * step, z);
                    if (dx != 0.0 || dy != 0.0) && g.contains(q.x, q.y) {
                        continue;
                    }
                    match voxels.state_at(&q) {
                        VoxelState::Occupied => {
                            occ += 1;
                            seen += 1
                        }
                        VoxelState::Free => seen += 1,
                        VoxelState::Unknown => {}
                    }
                }
                z += vs;
            }
        }
    }
    let solid_below = (seen >= 8).then(|| occ as f32 / seen as f32);

    // Backrest: each side of the principal box, 0.15 m outside, 0.15-0.5 m above;
    // sides 0-1 are the long ones (across the minor axis), 2-3 the short ones.
    let mut rests: [Option<f32>; 2] = [None, None];
    for side in 0..4 {
        // Long sides lie across axes[1] (offset half the width), short across axes[0].
        let (a, sign) = (1 - side / 2, if side % 2 == 0 { 1.0 } else { -1.0 });
        let (half_a, half_b) = if a == 0 {
            (length / 2.0, width / 2.0)
        } else {
            (width / 2.0, length / 2.0)
        };
        let (u, v) = (axes[a], axes[1 - a]);
        let (mut o, mut k) = (0u32, 0u32);
        let mut t = -half_b;
        while t <= half_b {
            for d in [0.03f32, 0.09, 0.15] {
                let xy = center + u * (sign * (half_a + d)) + v * t;
                let mut z = s.height + 0.15;
                while z <= s.height + 0.5 {
                    match voxels.state_at(&Point3::new(xy.x, xy.y, z)) {
                        VoxelState::Occupied => {
                            o += 1;
                            k += 1
                        }
                        VoxelState::Free => k += 1,
                        VoxelState::Unknown => {}
                    }
                    z += vs;
                }
            }
            t += vs;
        }
        if k >= 8 {
            let share = o as f32 / k as f32;
            let r = &mut rests[side / 2];
            *r = Some(r.map_or(share, |b: f32| b.max(share)));
        }
    }
    let [backrest, end_rest] = rests;

    let mut heads: Vec<f32> = cells
        .iter()
        .map(|&(ix, iy)| g.headroom[iy * g.nx + ix])
        .collect();
    heads.sort_unstable_by(f32::total_cmp);
    let headroom = heads.get(heads.len() / 2).copied().unwrap_or(f32::INFINITY);
    FurnitureCues {
        length,
        width,
        roughness,
        solid_below,
        backrest,
        end_rest,
        headroom,
    }
}

/// What `s` is, and how sure (0-1), from its cues. The rules, first match:
/// - floor below 0.1 m;
/// - a sofa: 0.3-0.6 m, a backrest along a long side, at least 0.9 m long and less
///   than 0.85 m deep;
/// - a bed: 0.25-0.9 m high, at least 1.0 m² and 1.3 x 0.85 m, not on legs, and two
///   of a soft top, a solid body and a headboard (all three from 0.65 m up, where
///   tables are);
/// - a counter: 0.8-1.0 m, solid below, at least 1.0 m long and 0.4-0.8 m deep;
/// - a cabinet top: 0.3-1.3 m, solid below, flat, a median headroom of at least
///   0.4 m (not a shelf board under another), no backrest when at seat height;
/// - a shelf board: a seat or low table with less than `SEAT_HEADROOM` (0.5 m) free above it
///   (a board under a desk top or in a unit: nobody sits there);
/// - a box or chest top (`cabinet_top`): a seat with no backrest on a body (at least
///   `BOX_BODY` (0.2) of the observed voxels below occupied), not on legs;
/// - else the height class's furniture.
///
/// Confidence: 0.55 for a rule read from height and size alone, plus 0.15 for each of
/// its other cues observed in its favour and minus 0.15 for each observed against,
/// within 0.3-0.95.
pub fn classify_furniture(s: &Surface, cues: &FurnitureCues) -> (Furniture, f32) {
    let h = s.height;
    let soft = cues.roughness > SOFT;
    let solid = cues.solid_below.map(|f| f >= SOLID);
    let back = cues.backrest.map(|f| f >= BACKREST);
    let end = cues.end_rest.map(|f| f >= BACKREST);
    let vote = |cues: &[Option<bool>]| -> f32 {
        let mut c = 0.55f32;
        for v in cues.iter().flatten() {
            c += if *v { 0.15 } else { -0.15 };
        }
        c.clamp(0.3, 0.95)
    };
    if s.kind == SurfaceKind::Floor {
        return (Furniture::Floor, 0.95);
    }
    if (0.3..=0.6).contains(&h) && back == Some(true) && cues.length >= 0.9 && cues.width < 0.85 {
        return (Furniture::Sofa, vote(&[Some(soft), solid]));
    }
    if (0.25..=0.9).contains(&h)
        && s.area >= 1.0
        && cues.length >= 1.3
        && cues.width >= 0.85
        && solid != Some(false)
        && {
            // Two of soft top, solid body and headboard; all three at table height.
            let n = [Some(soft), solid, end]
                .iter()
                .filter(|c| **c == Some(true))
                .count();
            n >= if h < 0.65 { 2 } else { 3 }
        }
    {
        return (Furniture::Bed, vote(&[Some(soft), solid, end]));
    }
    if (0.8..=1.0).contains(&h)
        && solid == Some(true)
        && cues.length >= 1.0
        && (0.4..=0.8).contains(&cues.width)
    {
        return (Furniture::Counter, vote(&[back, Some(!soft)]));
    }
    if (0.3..=1.3).contains(&h)
        && solid == Some(true)
        && !soft
        && cues.headroom >= 0.4
        && !(h < 0.6 && back == Some(true))
    {
        return (
            Furniture::CabinetTop,
            vote(&[Some(cues.headroom.is_infinite())]),
        );
    }
    let f = Furniture::from_kind(s.kind);
    if matches!(f, Furniture::Seat | Furniture::LowTable) && cues.headroom < SEAT_HEADROOM {
        return (Furniture::Shelf, vote(&[Some(back != Some(true))]));
    }
    if f == Furniture::Seat && back != Some(true) && cues.solid_below.is_some_and(|x| x >= BOX_BODY)
    {
        return (Furniture::CabinetTop, vote(&[Some(!soft)]));
    }
    let cue: Option<bool> = match f {
        // A table stands on legs; a seat is soft or has a backrest.
        Furniture::Table | Furniture::LowTable => solid.map(|x| !x),
        Furniture::Seat => back.or(Some(soft)),
        _ => None,
    };
    (f, vote(&[cue]))
}

/// Length, width (metres), unit axes (major first) and centre of the footprint's cells.
fn principal_extent(
    s: &Surface,
    cells: &[(usize, usize)],
) -> (f32, f32, [nalgebra::Vector2<f32>; 2], nalgebra::Point2<f32>) {
    let g = &s.grid;
    let pts: Vec<nalgebra::Point2<f32>> = cells.iter().map(|&(x, y)| g.center_of(x, y)).collect();
    let n = pts.len().max(1) as f32;
    let c = pts
        .iter()
        .fold(nalgebra::Vector2::zeros(), |a, p| a + p.coords)
        / n;
    let (mut sxx, mut sxy, mut syy) = (0f32, 0f32, 0f32);
    for p in &pts {
        let d = p.coords - c;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let u = nalgebra::Vector2::new(theta.cos(), theta.sin());
    let v = nalgebra::Vector2::new(-u.y, u.x);
    let span = |a: &nalgebra::Vector2<f32>| {
        let (lo, hi) = pts.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
            let t = (p.coords - c).dot(a);
            (lo.min(t), hi.max(t))
        });
        if pts.is_empty() {
            0.0
        } else {
            hi - lo + g.cell
        }
    };
    let (lu, lv) = (span(&u), span(&v));
    if lu >= lv {
        (lu, lv, [u, v], nalgebra::Point2::from(c))
    } else {
        (lv, lu, [v, u], nalgebra::Point2::from(c))
    }
}

fn is_edge(g: &super::SurfaceGrid, ix: usize, iy: usize) -> bool {
    let on = |x: isize, y: isize| {
        x >= 0
            && y >= 0
            && (x as usize) < g.nx
            && (y as usize) < g.ny
            && g.mask[y as usize * g.nx + x as usize]
    };
    let (x, y) = (ix as isize, iy as isize);
    !(on(x + 1, y) && on(x - 1, y) && on(x, y + 1) && on(x, y - 1))
}

/// 1.4826 times the median absolute deviation (0 for fewer than 3 values).
fn robust_spread(v: &[f32]) -> f32 {
    if v.len() < 3 {
        return 0.0;
    }
    let median = |mut x: Vec<f32>| {
        x.sort_unstable_by(f32::total_cmp);
        x[x.len() / 2]
    };
    let m = median(v.to_vec());
    1.4826 * median(v.iter().map(|x| (x - m).abs()).collect())
}

/// Sets every surface's `furniture` and `furniture_confidence` from its cues.
pub fn classify_surfaces(surfaces: &mut [Surface], cloud: &PointCloud, voxels: &VoxelGrid) {
    use rayon::prelude::*;
    let kinds: Vec<(Furniture, f32)> = surfaces
        .par_iter()
        .map(|s| classify_furniture(s, &furniture_cues(s, cloud, voxels)))
        .collect();
    for (s, (f, c)) in surfaces.iter_mut().zip(kinds) {
        s.furniture = f;
        s.furniture_confidence = c;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Point2;
    use crate::scene::SurfaceGrid;

    fn top(height: f32, area: f32) -> Surface {
        let kind = crate::scene::kind_for(height, area);
        Surface {
            id: 0,
            kind,
            furniture: Furniture::from_kind(kind),
            furniture_confidence: 0.55,
            height,
            area,
            grid: SurfaceGrid {
                origin: Point2::new(0.0, 0.0),
                cell: 0.03,
                nx: 1,
                ny: 1,
                mask: vec![true],
                headroom: vec![f32::INFINITY],
                observed: vec![height],
            },
            polygon: Vec::new(),
            support_points: 100,
        }
    }

    fn cues(length: f32, width: f32, roughness: f32, solid: Option<f32>) -> FurnitureCues {
        FurnitureCues {
            length,
            width,
            roughness,
            solid_below: solid,
            backrest: Some(0.0),
            end_rest: Some(0.0),
            headroom: f32::INFINITY,
        }
    }

    #[test]
    fn a_rough_dining_table_is_not_a_bed() {
        // 1.8 x 1.0 m at 0.75 m, cluttered (rough), legs seen (open below) or not seen.
        let t = top(0.75, 1.8);
        for solid in [Some(0.05), None] {
            let (f, _) = classify_furniture(&t, &cues(1.8, 1.0, 0.016, solid));
            assert_eq!(f, Furniture::Table, "solid below {solid:?}");
        }
        // The same top, soft, solid and with a headboard, at bed height: a bed.
        let mut c = cues(2.0, 1.4, 0.016, Some(0.8));
        c.end_rest = Some(0.6);
        assert_eq!(classify_furniture(&top(0.55, 2.6), &c).0, Furniture::Bed);
    }

    #[test]
    fn confidence_rises_with_agreeing_cues() {
        let s = top(0.9, 1.2);
        let (f, sure) = classify_furniture(&s, &cues(2.0, 0.6, 0.002, Some(0.9)));
        assert_eq!(f, Furniture::Counter);
        let (_, unsure) = classify_furniture(&s, &cues(2.0, 0.6, 0.02, Some(0.9)));
        assert!(sure > unsure, "{sure} {unsure}");
    }

    #[test]
    fn a_seat_height_board_under_a_top_is_a_shelf() {
        // A 0.36 m board with a desk top 0.25 m above it: nobody sits there.
        let t = top(0.36, 0.35);
        assert_eq!(t.kind, SurfaceKind::Seat);
        let mut c = cues(1.0, 0.6, 0.005, Some(0.25));
        c.headroom = 0.25;
        assert_eq!(classify_furniture(&t, &c).0, Furniture::Shelf);
        // A seat on legs with room above (0.6 m, a slumped sitter) stays a seat.
        c.solid_below = Some(0.05);
        c.headroom = 0.6;
        assert_eq!(classify_furniture(&t, &c).0, Furniture::Seat);
        c.headroom = f32::INFINITY;
        assert_eq!(classify_furniture(&t, &c).0, Furniture::Seat);
    }

    #[test]
    fn a_seat_height_top_on_a_body_is_a_box_top_and_on_legs_a_seat() {
        let t = top(0.55, 0.2);
        assert_eq!(t.kind, SurfaceKind::Seat);
        for (solid, want) in [
            (Some(0.29), Furniture::CabinetTop),
            (Some(0.05), Furniture::Seat),
            (None, Furniture::Seat),
        ] {
            let c = cues(0.66, 0.42, 0.007, solid);
            assert_eq!(classify_furniture(&t, &c).0, want, "solid below {solid:?}");
        }
        // A body with a backrest is a seat (an armchair).
        let mut c = cues(0.66, 0.42, 0.007, Some(0.29));
        c.backrest = Some(0.6);
        assert_ne!(classify_furniture(&t, &c).0, Furniture::CabinetTop);
    }
}
