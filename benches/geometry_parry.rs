//! parry3d 0.31 against the hand-written geometry (issue 15), on fixed-seed inputs
//! like the real ones: object boxes of 0.05-0.6 m, voxels of 2-5 cm (3 cm timed),
//! human-limb capsules, in a 4 x 4 x 2.5 m room. Each query, hand code against its
//! parry equivalent; the parry side pays the nalgebra -> glam conversions the library
//! would, and calls parry's direct query (`query::details`), its fastest path.
//!
//! - `box_vs_column`: an object's footprint against a voxel column
//!   (`Footprint::overlaps_rect`, as `VoxelGrid::scan_box` and the clearance map do)
//!   against a cuboid-cuboid test of the box and the column;
//! - `box_vs_box`: two placed objects conflict (`PreparedBox`,
//!   `boxes_overlap_prepared`, as `scene_posterior` does), against cuboid-cuboid;
//! - `ray_traverse`: the voxels a sensor ray crosses (`raycast::traverse`, the real
//!   file included below), against stepping voxel to voxel by parry's ray-box exit
//!   (`clip_aabb_line`; parry has no voxel traversal that lists crossed voxels);
//! - `ray_first_hit`: the first occupied voxel from a voxel toward the sensor (the
//!   half-voxel march of `hidden_by_chair`, copied), against `Voxels` ray casting;
//! - `capsule_vs_voxel`: a limb capsule against every voxel of its bounds, as
//!   `capsule_is_free` does (centre prefilter, then `segment_box_distance < r`),
//!   against parry's segment distances, and against parry's capsule-cuboid test;
//! - `segment_box_distance`: the distance alone, on pairs the prefilter lets through.
//!
//! Before timing it prints the agreement counts: over 100k random cases per query,
//! how often parry's answer differs from the hand code's, i.e. how often switching
//! would change an output.
//!
//! ```text
//! cargo bench --bench geometry_parry -- --warm-up-time 1 --measurement-time 3
//! ```

use criterion::{criterion_group, criterion_main, Criterion};
use parry3d::bounding_volume::Aabb;
use parry3d::math::{IVector, Pose3, Rot3, Vec3};
use parry3d::query::details::{
    clip_aabb_line, distance_support_map_support_map, intersection_test_cuboid_cuboid,
    intersection_test_support_map_support_map,
};
use parry3d::query::{PointQuery, Ray, RayCast};
use parry3d::shape::{Capsule, Cuboid, Segment, Voxels};
use place_cloud::math::{Point3, Vector3};
use place_cloud::scene::{
    boxes_overlap_prepared, segment_box_distance, segment_point_distance, OrientedBox, PreparedBox,
    VoxelGrid, VoxelSettings, VoxelState, STACK_GAP,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f32::consts::{FRAC_PI_2, TAU};
use std::hint::black_box;

/// `crate::math` for the included raycast.rs.
mod math {
    pub use place_cloud::math::*;
}

/// The library's own DDA (a private module), compiled into this bench.
#[allow(dead_code)]
#[path = "../src/scene/voxels/raycast.rs"]
mod raycast;

use raycast::{traverse, GridGeom};

/// Cases per agreement check.
const CASES: usize = 100_000;
/// Voxel side of the timed runs, metres.
const VOXEL: f32 = 0.03;
/// Room extent, metres.
const ROOM: [f32; 3] = [4.0, 4.0, 2.5];

/// nalgebra point -> glam (what the library would pay per call).
#[inline]
fn gp(p: &Point3) -> Vec3 {
    Vec3::new(p.x, p.y, p.z)
}

/// nalgebra vector -> glam.
#[inline]
fn gv(v: &Vector3) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

fn rng(stream: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(15 + stream)
}

/// An object box: sizes 0.05-0.6 m, on the floor, a seat or a desk. `aligned`:
/// yaw a multiple of 90 degrees, centre on a 1 cm lattice, sizes in whole cm (where
/// touching edges are likeliest).
fn object_box(r: &mut ChaCha8Rng, aligned: bool) -> OrientedBox {
    let support = [0.0, 0.45, 0.75][r.random_range(0..3)];
    if aligned {
        let cm = |r: &mut ChaCha8Rng, a: i32, b: i32| r.random_range(a..b) as f32 * 0.01;
        let yaw = r.random_range(0..4) as f32 * FRAC_PI_2;
        OrientedBox::new(
            Point3::new(cm(r, 50, 350), cm(r, 50, 350), support),
            yaw,
            Vector3::new(cm(r, 5, 61), cm(r, 5, 61), cm(r, 5, 61)),
        )
    } else {
        OrientedBox::new(
            Point3::new(
                r.random_range(0.5..3.5),
                r.random_range(0.5..3.5),
                support + r.random_range(0.0..0.02),
            ),
            r.random_range(0.0..TAU),
            Vector3::new(
                r.random_range(0.05..0.6),
                r.random_range(0.05..0.6),
                r.random_range(0.05..0.6),
            ),
        )
    }
}

/// Voxel index range `[i0, i1)` covering `[v0, v1]` (origin 0, side `s`).
fn span(v0: f32, v1: f32, s: f32) -> (usize, usize) {
    (
        (v0 / s).floor().max(0.0) as usize,
        (v1 / s).floor() as usize + 1,
    )
}

// ---- (a1) box footprint vs voxel column -----------------------------------------

/// parry's form of a box for column tests: its pose (centre, yaw) and cuboid.
struct ParryBox {
    pose: Pose3,
    cuboid: Cuboid,
    column: Cuboid,
}

impl ParryBox {
    /// The box, and a voxel column of side `s` over its height.
    fn new(b: &OrientedBox, s: f32) -> Self {
        let h = 0.5 * b.size.z;
        let centre = gp(&b.bottom_center) + Vec3::new(0.0, 0.0, h);
        let half = gv(&b.size) * 0.5;
        ParryBox {
            pose: Pose3::from_parts(centre, Rot3::from_rotation_z(b.yaw)),
            cuboid: Cuboid::new(half),
            column: Cuboid::new(Vec3::new(0.5 * s, 0.5 * s, h)),
        }
    }

    /// True when the box meets the column whose lower corner (x, y) is `m`.
    #[inline]
    fn meets_column(&self, m: &Point3, s: f32) -> bool {
        let c = gp(m) + Vec3::new(0.5 * s, 0.5 * s, 0.0);
        let at = Pose3::from_translation(Vec3::new(c.x, c.y, self.pose.translation.z));
        intersection_test_cuboid_cuboid(&self.pose.inv_mul(&at), &self.cuboid, &self.column)
    }
}

/// Columns of side `s` that box `b` overlaps, hand code (as `scan_box`).
fn columns_hand(b: &OrientedBox, s: f32) -> usize {
    let (lo, hi) = b.aabb();
    let fp = b.footprint();
    let ((x0, x1), (y0, y1)) = (span(lo.x, hi.x, s), span(lo.y, hi.y, s));
    let mut n = 0;
    for iy in y0..y1 {
        for ix in x0..x1 {
            let m = [ix as f32 * s, iy as f32 * s];
            n += usize::from(fp.overlaps_rect(m, [m[0] + s, m[1] + s]));
        }
    }
    n
}

/// [`columns_hand`] by parry.
fn columns_parry(b: &OrientedBox, s: f32) -> usize {
    let (lo, hi) = b.aabb();
    let pb = ParryBox::new(b, s);
    let ((x0, x1), (y0, y1)) = (span(lo.x, hi.x, s), span(lo.y, hi.y, s));
    let mut n = 0;
    for iy in y0..y1 {
        for ix in x0..x1 {
            let m = Point3::new(ix as f32 * s, iy as f32 * s, 0.0);
            n += usize::from(pb.meets_column(&m, s));
        }
    }
    n
}

// ---- (a2) box vs box (object conflicts) ------------------------------------------

/// parry's form of a placed object for conflict tests: footprint pose at z = 0,
/// cuboid of half height 1 m (both over one height range), and its z range.
struct ParryPrepared {
    pose: Pose3,
    cuboid: Cuboid,
    z: (f32, f32),
}

impl ParryPrepared {
    fn new(b: &OrientedBox) -> Self {
        let c = gp(&b.bottom_center);
        ParryPrepared {
            pose: Pose3::from_parts(Vec3::new(c.x, c.y, 0.0), Rot3::from_rotation_z(b.yaw)),
            cuboid: Cuboid::new(Vec3::new(0.5 * b.size.x, 0.5 * b.size.y, 1.0)),
            z: b.z_range(),
        }
    }
}

/// `boxes_overlap_prepared` with parry's cuboid test for the footprints (the z rule
/// copied from it).
#[inline]
fn conflict_parry(a: &ParryPrepared, b: &ParryPrepared) -> bool {
    let ((a0, a1), (b0, b1)) = (a.z, b.z);
    if a0 >= b1 + STACK_GAP || b0 >= a1 + STACK_GAP {
        return false;
    }
    let (z0, z1) = (a0.min(b0), a1.max(b1));
    if z0 + (z1 - z0) <= z0 {
        return false;
    }
    intersection_test_cuboid_cuboid(&a.pose.inv_mul(&b.pose), &a.cuboid, &b.cuboid)
}

/// Objects on one 1.5 m desk-sized patch (many conflicts).
fn desk_boxes(r: &mut ChaCha8Rng, n: usize) -> Vec<OrientedBox> {
    (0..n)
        .map(|_| {
            let mut b = object_box(r, false);
            b.bottom_center.x = 1.0 + r.random_range(0.0..1.5);
            b.bottom_center.y = 1.0 + r.random_range(0.0..1.5);
            b
        })
        .collect()
}

// ---- (b1) ray traversal -----------------------------------------------------------

fn room_geom(s: f32) -> GridGeom {
    GridGeom {
        origin: [0.0; 3],
        size: s as f64,
        dims: ROOM.map(|e| (e / s).ceil() as usize),
    }
}

/// [`traverse`] by parry: from the voxel of `from`, step through the face by which
/// parry's ray-box clip (`clip_aabb_line`) leaves the voxel, until the voxel of `to`
/// (excluded). In f32, as parry3d is built.
fn traverse_parry(g: &GridGeom, from: [f64; 3], to: [f64; 3], mut mark: impl FnMut(usize)) {
    let s = g.size as f32;
    let o = Vec3::new(from[0] as f32, from[1] as f32, from[2] as f32);
    let d = Vec3::new(to[0] as f32, to[1] as f32, to[2] as f32) - o;
    let dims = g.dims.map(|n| n as i64);
    let voxel = |p: Vec3| -> [i64; 3] {
        std::array::from_fn(|a| ((p[a] / s).floor() as i64).clamp(0, dims[a] - 1))
    };
    let (mut v, end) = (voxel(o), voxel(o + d));
    // Guard against f32 stepping that never reaches the end voxel.
    let mut left = 3 * (dims[0] + dims[1] + dims[2]);
    while v != end && left > 0 {
        left -= 1;
        mark(((v[2] * dims[1] + v[1]) * dims[0] + v[0]) as usize);
        let lo = Vec3::new(v[0] as f32 * s, v[1] as f32 * s, v[2] as f32 * s);
        let Some((_, far)) = clip_aabb_line(&Aabb::new(lo, lo + Vec3::splat(s)), o, d) else {
            break;
        };
        let a = far.2.unsigned_abs() - 1;
        v[a] += if d[a] > 0.0 { 1 } else { -1 };
        if v[a] < 0 || v[a] >= dims[a] {
            break;
        }
    }
}

/// A Kinect-like sensor near a wall, 1.3 m up.
const SENSOR: [f32; 3] = [2.0, 0.2, 1.3];

/// Ray end points: anywhere in the room at least 0.5 m from the sensor.
fn ray_targets(r: &mut ChaCha8Rng, n: usize) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let p = ROOM.map(|e| r.random_range(0.01..e - 0.01));
        let d2: f32 = (0..3).map(|a| (p[a] - SENSOR[a]).powi(2)).sum();
        if d2 > 0.25 {
            out.push(p.map(|x| x as f64));
        }
    }
    out
}

// ---- (b2) first occupied voxel toward the sensor ----------------------------------

/// A furnished room as a fused grid of side `s`: floor, two walls, and desks and
/// cupboards as box surfaces sampled every 1.5 cm.
fn furnished_grid(r: &mut ChaCha8Rng, s: f32) -> VoxelGrid {
    let mut pts = Vec::new();
    let mut plane = |o: Point3, u: Vector3, v: Vector3| {
        let (nu, nv) = ((u.norm() / 0.015) as usize, (v.norm() / 0.015) as usize);
        for j in 0..=nv {
            for i in 0..=nu {
                pts.push(o + u * (i as f32 / nu as f32) + v * (j as f32 / nv as f32));
            }
        }
    };
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    plane(Point3::origin(), x * ROOM[0], y * ROOM[1]);
    plane(Point3::origin(), x * ROOM[0], z * ROOM[2]);
    plane(Point3::new(0.0, ROOM[1], 0.0), x * ROOM[0], z * ROOM[2]);
    for _ in 0..8 {
        let (w, d, h) = (
            r.random_range(0.4..1.6),
            r.random_range(0.4..0.8),
            r.random_range(0.4..1.2),
        );
        let o = Point3::new(
            r.random_range(0.1..ROOM[0] - w - 0.1),
            r.random_range(0.8..ROOM[1] - d - 0.1),
            0.0,
        );
        plane(o + z * h, x * w, y * d);
        plane(o, x * w, z * h);
        plane(o + x * w, y * d, z * h);
    }
    let settings = VoxelSettings {
        size: s,
        min_top: ROOM[2],
        ..Default::default()
    };
    VoxelGrid::from_points(&pts, None, &settings)
}

/// The first occupied voxel on the way from voxel `own`'s centre to `sensor`: the
/// half-voxel march of `humans::hidden_by_chair`, copied (the seat test left out).
fn first_hit_hand(g: &VoxelGrid, own: [usize; 3], sensor: &Point3) -> Option<[usize; 3]> {
    let start = g.voxel_min(own[0], own[1], own[2]) + Vector3::repeat(0.5 * g.size);
    let d = sensor - start;
    let len = d.norm();
    if len <= g.size {
        return None;
    }
    let step = 0.5 * g.size;
    let mut t = step;
    while t < len {
        let q = start + d * (t / len);
        t += step;
        let v = g.voxel_of(&q)?;
        if v == own || g.state(v[0], v[1], v[2]) != VoxelState::Occupied {
            continue;
        }
        return Some(v);
    }
    None
}

/// The grid's occupied voxels as a parry `Voxels` shape (grid-local coordinates).
fn parry_voxels(g: &VoxelGrid) -> Voxels {
    let mut keys = Vec::new();
    for iz in 0..g.dims[2] {
        for iy in 0..g.dims[1] {
            for ix in 0..g.dims[0] {
                if g.state(ix, iy, iz) == VoxelState::Occupied {
                    keys.push(IVector::new(ix as i32, iy as i32, iz as i32));
                }
            }
        }
    }
    Voxels::new(Vec3::splat(g.size), &keys)
}

/// [`first_hit_hand`] by a parry ray cast against the occupied voxels.
fn first_hit_parry(
    g: &VoxelGrid,
    vox: &Voxels,
    own: [usize; 3],
    sensor: &Point3,
) -> Option<[usize; 3]> {
    let start = g.voxel_min(own[0], own[1], own[2]) + Vector3::repeat(0.5 * g.size);
    let d = sensor - start;
    if d.norm() <= g.size {
        return None;
    }
    let ray = Ray::new(gv(&(start - g.origin)), gv(&d));
    let hit = vox.cast_local_ray_and_get_normal(&ray, 1.0, true)?;
    let k = vox.voxel_at_flat_id(hit.subshape)?;
    Some([k.x as usize, k.y as usize, k.z as usize])
}

/// Start voxels: free ones (unknown in the real use) anywhere below 1.8 m.
fn start_voxels(r: &mut ChaCha8Rng, g: &VoxelGrid, n: usize) -> Vec<[usize; 3]> {
    let top = ((1.8 - g.origin.z) / g.size) as usize;
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let v = [
            r.random_range(0..g.dims[0]),
            r.random_range(0..g.dims[1]),
            r.random_range(0..top.min(g.dims[2])),
        ];
        if g.state(v[0], v[1], v[2]) != VoxelState::Occupied {
            out.push(v);
        }
    }
    out
}

// ---- (c) capsule vs voxel ---------------------------------------------------------

/// Limb radii of `body_capsules`, metres.
const RADII: [f32; 8] = [0.09, 0.06, 0.04, 0.08, 0.045, 0.04, 0.065, 0.05];

/// A limb capsule: 0.15-0.55 m long, any direction, 0.1-1.8 m up.
fn limb(r: &mut ChaCha8Rng) -> (Point3, Point3, f32) {
    let c = Point3::new(
        r.random_range(0.5..3.5),
        r.random_range(0.5..3.5),
        r.random_range(0.1..1.8),
    );
    let u = loop {
        let v = Vector3::new(
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            break v / n;
        }
    };
    let half = 0.5 * r.random_range(0.15..0.55);
    (
        c - u * half,
        c + u * half,
        RADII[r.random_range(0..RADII.len())],
    )
}

/// Voxel (ix, iy, iz)'s box; one in three shrunk in z as an occupied voxel's points.
fn voxel_box(ix: usize, iy: usize, iz: usize, s: f32) -> (Point3, Point3) {
    let m = Point3::new(ix as f32 * s, iy as f32 * s, iz as f32 * s);
    if (ix + iy + iz).is_multiple_of(3) {
        (
            m + Vector3::z() * (0.3 * s),
            m + Vector3::new(s, s, 0.8 * s),
        )
    } else {
        (m, m + Vector3::repeat(s))
    }
}

/// The hand code's decision, as `capsule_is_free`: centre prefilter, then the box.
#[inline]
fn touches_hand(a: &Point3, b: &Point3, r: f32, m0: &Point3, m1: &Point3) -> bool {
    let c = Point3::from((m0.coords + m1.coords) * 0.5);
    let dc = segment_point_distance(a, b, &c);
    if dc >= r + 0.5 * (m1 - m0).norm() {
        return false;
    }
    dc < r || segment_box_distance(a, b, m0, m1) < r
}

/// The same decision on parry's segment-point and segment-cuboid distances.
#[inline]
fn touches_parry_dist(seg: &Segment, r: f32, m0: &Point3, m1: &Point3) -> bool {
    let (c, half) = (gp(m0).midpoint(gp(m1)), (gp(m1) - gp(m0)) * 0.5);
    let dc = seg.distance_to_local_point(c, true);
    if dc >= r + half.length() {
        return false;
    }
    dc < r
        || distance_support_map_support_map(&Pose3::from_translation(c), seg, &Cuboid::new(half))
            < r
}

/// parry's capsule-cuboid intersection test (touching counts), no prefilter.
#[inline]
fn touches_parry_capsule(cap: &Capsule, m0: &Point3, m1: &Point3) -> bool {
    let (c, half) = (gp(m0).midpoint(gp(m1)), (gp(m1) - gp(m0)) * 0.5);
    intersection_test_support_map_support_map(&Pose3::from_translation(c), cap, &Cuboid::new(half))
}

/// Voxels of side `s` in the capsule's bounds that `touches` says it meets.
fn capsule_scan(
    (a, b, r): &(Point3, Point3, f32),
    s: f32,
    mut touches: impl FnMut(&Point3, &Point3) -> bool,
) -> usize {
    let lo = a.inf(b) - Vector3::repeat(*r);
    let hi = a.sup(b) + Vector3::repeat(*r);
    let ((x0, x1), (y0, y1), (z0, z1)) = (
        span(lo.x, hi.x, s),
        span(lo.y, hi.y, s),
        span(lo.z, hi.z, s),
    );
    let mut n = 0;
    for iz in z0..z1 {
        for iy in y0..y1 {
            for ix in x0..x1 {
                let (m0, m1) = voxel_box(ix, iy, iz, s);
                n += usize::from(touches(&m0, &m1));
            }
        }
    }
    n
}

/// Segment-box distance in f64 (golden section, 200 steps): the reference both are
/// judged against.
fn segment_box_distance_f64(a: &Point3, b: &Point3, lo: &Point3, hi: &Point3) -> f64 {
    let d2 = |t: f64| {
        (0..3)
            .map(|k| {
                let p = a[k] as f64 + (b[k] as f64 - a[k] as f64) * t;
                let e = (lo[k] as f64 - p).max(0.0).max(p - hi[k] as f64);
                e * e
            })
            .sum::<f64>()
    };
    let (mut l, mut r) = (0.0f64, 1.0f64);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let (m1, m2) = (r - g * (r - l), l + g * (r - l));
        if d2(m1) <= d2(m2) {
            r = m2;
        } else {
            l = m1;
        }
    }
    d2(0.0).min(d2(1.0)).min(d2(0.5 * (l + r))).sqrt()
}

// ---- agreement ----------------------------------------------------------------------

/// Prints how often parry and the hand code answer differently, 100k cases each.
fn agreement() {
    let mut r = rng(100);
    // (a1) A box against a random column in its bounds grown by one voxel.
    let (mut a1, mut a1_aligned, mut a1_parry_only, mut a1_meets) = (0, 0, 0, 0);
    for k in 0..CASES {
        let aligned = k.is_multiple_of(8);
        let b = object_box(&mut r, aligned);
        let s = if aligned {
            [0.02, 0.03, 0.04, 0.05][r.random_range(0..4)]
        } else {
            r.random_range(0.02..0.05)
        };
        let (lo, hi) = b.aabb();
        let ((x0, x1), (y0, y1)) = (span(lo.x - s, hi.x + s, s), span(lo.y - s, hi.y + s, s));
        let m = Point3::new(
            r.random_range(x0..x1) as f32 * s,
            r.random_range(y0..y1) as f32 * s,
            0.0,
        );
        let hand = b.footprint().overlaps_rect([m.x, m.y], [m.x + s, m.y + s]);
        let parry = ParryBox::new(&b, s).meets_column(&m, s);
        a1_meets += usize::from(hand);
        if hand != parry {
            a1 += 1;
            a1_aligned += usize::from(aligned);
            a1_parry_only += usize::from(parry);
        }
    }
    eprintln!(
        "agreement box_vs_column: {a1} of {CASES} differ ({a1_aligned} of them aligned \
         cases, {a1_parry_only} where only parry says overlap); hand overlaps {a1_meets}"
    );

    // (a2) Two objects within 0.7 m; one in eight placed edge to edge.
    let (mut a2, mut a2_edge, mut a2_parry_only, mut a2_meets) = (0, 0, 0, 0);
    for k in 0..CASES {
        let a = object_box(&mut r, false);
        let mut b = object_box(&mut r, false);
        let edge = k.is_multiple_of(8);
        if edge {
            // Same yaw, b's side against a's along a's width axis.
            b.yaw = a.yaw;
            b.bottom_center.z = a.bottom_center.z;
            let ((ax, _), off) = (a.axes(), 0.5 * (a.size.x + b.size.x));
            b.bottom_center.x = a.bottom_center.x + off * ax[0];
            b.bottom_center.y = a.bottom_center.y + off * ax[1];
        } else {
            b.bottom_center.x = a.bottom_center.x + r.random_range(-0.7..0.7);
            b.bottom_center.y = a.bottom_center.y + r.random_range(-0.7..0.7);
        }
        let hand = boxes_overlap_prepared(&PreparedBox::new(&a), &PreparedBox::new(&b));
        let parry = conflict_parry(&ParryPrepared::new(&a), &ParryPrepared::new(&b));
        a2_meets += usize::from(hand);
        if hand != parry {
            a2 += 1;
            a2_edge += usize::from(edge);
            a2_parry_only += usize::from(parry);
        }
    }
    eprintln!(
        "agreement box_vs_box: {a2} of {CASES} differ ({a2_edge} of them edge-to-edge \
         cases, {a2_parry_only} where only parry says conflict); hand conflicts {a2_meets}"
    );

    // (b1) Rays from the sensor; voxel sizes 2-5 cm.
    let (mut b1, mut b1_voxels, mut b1_total) = (0, 0usize, 0usize);
    for _ in 0..CASES {
        let g = room_geom(r.random_range(0.02..0.05));
        let to = ray_targets(&mut r, 1)[0];
        let from = SENSOR.map(|x| x as f64);
        let (mut h, mut p) = (Vec::new(), Vec::new());
        traverse(&g, from, to, |i| h.push(i));
        traverse_parry(&g, from, to, |i| p.push(i));
        b1_total += h.len();
        if h != p {
            b1 += 1;
            let (hs, ps): (std::collections::BTreeSet<_>, std::collections::BTreeSet<_>) =
                (h.iter().collect(), p.iter().collect());
            b1_voxels += hs.symmetric_difference(&ps).count();
        }
    }
    eprintln!(
        "agreement ray_traverse: {b1} of {CASES} rays differ ({b1_voxels} voxels of \
         {b1_total} marked)"
    );

    // (b2) First occupied voxel toward the sensor; grids of 2, 3, 4, 5 cm.
    let sensor = Point3::from(SENSOR);
    let (mut b2, mut b2_hits, mut b2_hand_none, mut b2_earlier) = (0, 0, 0, 0);
    for s in [0.02, 0.03, 0.04, 0.05] {
        let g = furnished_grid(&mut r, s);
        let vox = parry_voxels(&g);
        for own in start_voxels(&mut r, &g, CASES / 4) {
            let hand = first_hit_hand(&g, own, &sensor);
            let parry = first_hit_parry(&g, &vox, own, &sensor);
            b2_hits += usize::from(hand.is_some());
            if hand != parry {
                b2 += 1;
                b2_hand_none += usize::from(hand.is_none());
                // Does the exact segment cross parry's voxel before the hand's?
                let start = g.voxel_min(own[0], own[1], own[2]) + Vector3::repeat(0.5 * s);
                let ray = Ray::new(gp(&start), gv(&(sensor - start)));
                let toi = |v: [usize; 3]| {
                    let lo = gp(&g.voxel_min(v[0], v[1], v[2]));
                    Aabb::new(lo, lo + Vec3::splat(s)).cast_local_ray(&ray, 1.0, true)
                };
                let tp = parry.and_then(toi);
                let th = hand.and_then(toi).unwrap_or(f32::INFINITY);
                b2_earlier += usize::from(tp.is_some_and(|tp| tp <= th));
            }
        }
    }
    eprintln!(
        "agreement ray_first_hit: {b2} of {CASES} differ ({b2_hand_none} where only \
         parry hits; in {b2_earlier} the segment crosses parry's voxel first, one the \
         half-voxel march stepped over); hand hits {b2_hits}"
    );

    // (c) A limb against a random voxel in its bounds.
    let (mut c_dist, mut c_bits, mut c_pt, mut c_dec, mut c_cap, mut c_meets) = (0, 0, 0, 0, 0, 0);
    let (mut worst, mut hand_err, mut parry_err, mut hand_off, mut parry_off) =
        (0.0f32, 0.0f64, 0.0f64, 0, 0);
    for _ in 0..CASES {
        let (a, b, rad) = limb(&mut r);
        let s = r.random_range(0.02..0.05);
        let lo = a.inf(&b) - Vector3::repeat(rad);
        let hi = a.sup(&b) + Vector3::repeat(rad);
        let pick = |r: &mut ChaCha8Rng, v0: f32, v1: f32| {
            let (i0, i1) = span(v0, v1, s);
            r.random_range(i0..i1)
        };
        let (ix, iy, iz) = (
            pick(&mut r, lo.x, hi.x),
            pick(&mut r, lo.y, hi.y),
            pick(&mut r, lo.z, hi.z),
        );
        let (m0, m1) = voxel_box(ix, iy, iz, s);
        let seg = Segment::new(gp(&a), gp(&b));
        let cap = Capsule::new(gp(&a), gp(&b), rad);
        let (c, half) = (gp(&m0).midpoint(gp(&m1)), (gp(&m1) - gp(&m0)) * 0.5);
        let dh = segment_box_distance(&a, &b, &m0, &m1);
        let dp =
            distance_support_map_support_map(&Pose3::from_translation(c), &seg, &Cuboid::new(half));
        worst = worst.max((dh - dp).abs());
        if (dh - dp).abs() > 1e-6 {
            let exact = segment_box_distance_f64(&a, &b, &m0, &m1);
            let (eh, ep) = ((dh as f64 - exact).abs(), (dp as f64 - exact).abs());
            (hand_err, parry_err) = (hand_err.max(eh), parry_err.max(ep));
            hand_off += usize::from(eh > 1e-5);
            parry_off += usize::from(ep > 1e-5);
        }
        c_dist += usize::from((dh - dp).abs() > 1e-6);
        c_bits += usize::from(dh.to_bits() != dp.to_bits());
        let mc = Point3::from((m0.coords + m1.coords) * 0.5);
        let (ph, pp) = (
            segment_point_distance(&a, &b, &mc),
            seg.distance_to_local_point(c, true),
        );
        c_pt += usize::from(ph.to_bits() != pp.to_bits());
        let hand = touches_hand(&a, &b, rad, &m0, &m1);
        c_meets += usize::from(hand);
        c_dec += usize::from(hand != touches_parry_dist(&seg, rad, &m0, &m1));
        c_cap += usize::from(hand != touches_parry_capsule(&cap, &m0, &m1));
    }
    eprintln!(
        "agreement capsule: segment-box distance differs by > 1e-6 m in {c_dist} of \
         {CASES} (bitwise in {c_bits}; largest {worst:.2e} m); segment-point distance \
         bitwise in {c_pt}; decision differs in {c_dec} (parry distances) and {c_cap} \
         (parry capsule test); hand touches {c_meets}"
    );
    eprintln!(
        "  against an f64 reference, where they differ: hand off by > 1e-5 m in \
         {hand_off} (largest {hand_err:.2e} m), parry in {parry_off} (largest \
         {parry_err:.2e} m)"
    );
}

// ---- timings ------------------------------------------------------------------------

fn geometry(c: &mut Criterion) {
    agreement();

    let mut r = rng(0);
    let boxes: Vec<OrientedBox> = (0..1000).map(|_| object_box(&mut r, false)).collect();
    let mut g = c.benchmark_group("box_vs_column");
    g.bench_function("hand", |bn| {
        bn.iter(|| {
            boxes
                .iter()
                .map(|b| columns_hand(black_box(b), VOXEL))
                .sum::<usize>()
        })
    });
    g.bench_function("parry", |bn| {
        bn.iter(|| {
            boxes
                .iter()
                .map(|b| columns_parry(black_box(b), VOXEL))
                .sum::<usize>()
        })
    });
    g.finish();

    let desk = desk_boxes(&mut r, 300);
    let mut g = c.benchmark_group("box_vs_box");
    g.bench_function("hand", |bn| {
        bn.iter(|| {
            let p: Vec<PreparedBox> = black_box(&desk).iter().map(PreparedBox::new).collect();
            let mut n = 0;
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    n += usize::from(boxes_overlap_prepared(&p[i], &p[j]));
                }
            }
            n
        })
    });
    g.bench_function("parry", |bn| {
        bn.iter(|| {
            let p: Vec<ParryPrepared> = black_box(&desk).iter().map(ParryPrepared::new).collect();
            let mut n = 0;
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    n += usize::from(conflict_parry(&p[i], &p[j]));
                }
            }
            n
        })
    });
    g.finish();

    let geom = room_geom(VOXEL);
    let targets = ray_targets(&mut r, 2000);
    let from = SENSOR.map(|x| x as f64);
    let mut g = c.benchmark_group("ray_traverse");
    g.bench_function("hand", |bn| {
        bn.iter(|| {
            let mut acc = 0usize;
            for t in &targets {
                traverse(&geom, from, *black_box(t), |i| acc = acc.wrapping_add(i));
            }
            acc
        })
    });
    g.bench_function("parry", |bn| {
        bn.iter(|| {
            let mut acc = 0usize;
            for t in &targets {
                traverse_parry(&geom, from, *black_box(t), |i| acc = acc.wrapping_add(i));
            }
            acc
        })
    });
    g.finish();

    let grid = furnished_grid(&mut r, VOXEL);
    let starts = start_voxels(&mut r, &grid, 2000);
    let sensor = Point3::from(SENSOR);
    let vox = parry_voxels(&grid);
    let mut g = c.benchmark_group("ray_first_hit");
    g.bench_function("hand", |bn| {
        bn.iter(|| {
            starts
                .iter()
                .filter(|v| first_hit_hand(&grid, *black_box(*v), &sensor).is_some())
                .count()
        })
    });
    g.bench_function("parry", |bn| {
        bn.iter(|| {
            starts
                .iter()
                .filter(|v| first_hit_parry(&grid, &vox, *black_box(*v), &sensor).is_some())
                .count()
        })
    });
    // Once per scan: the occupied voxels as a parry shape.
    g.bench_function("parry_build_voxels", |bn| {
        bn.iter(|| parry_voxels(black_box(&grid)))
    });
    g.finish();

    let limbs: Vec<_> = (0..500).map(|_| limb(&mut r)).collect();
    let mut g = c.benchmark_group("capsule_vs_voxel");
    g.bench_function("hand", |bn| {
        bn.iter(|| {
            limbs
                .iter()
                .map(|l| {
                    let (a, b, rad) = black_box(l);
                    capsule_scan(l, VOXEL, |m0, m1| touches_hand(a, b, *rad, m0, m1))
                })
                .sum::<usize>()
        })
    });
    g.bench_function("parry_distances", |bn| {
        bn.iter(|| {
            limbs
                .iter()
                .map(|l| {
                    let (a, b, rad) = black_box(l);
                    let seg = Segment::new(gp(a), gp(b));
                    capsule_scan(l, VOXEL, |m0, m1| touches_parry_dist(&seg, *rad, m0, m1))
                })
                .sum::<usize>()
        })
    });
    g.bench_function("parry_capsule_test", |bn| {
        bn.iter(|| {
            limbs
                .iter()
                .map(|l| {
                    let (a, b, rad) = black_box(l);
                    let cap = Capsule::new(gp(a), gp(b), *rad);
                    capsule_scan(l, VOXEL, |m0, m1| touches_parry_capsule(&cap, m0, m1))
                })
                .sum::<usize>()
        })
    });
    g.finish();

    // The distance alone, on the (segment, voxel) pairs the centre prefilter passes.
    let mut pairs = Vec::new();
    for (a, b, rad) in &limbs {
        capsule_scan(&(*a, *b, *rad), VOXEL, |m0, m1| {
            let c = Point3::from((m0.coords + m1.coords) * 0.5);
            if segment_point_distance(a, b, &c) < rad + 0.5 * (m1 - m0).norm() {
                pairs.push((*a, *b, *m0, *m1));
            }
            false
        });
    }
    let mut g = c.benchmark_group("segment_box_distance");
    g.bench_function("hand", |bn| {
        bn.iter(|| {
            pairs
                .iter()
                .map(|(a, b, m0, m1)| segment_box_distance(a, b, m0, black_box(m1)))
                .sum::<f32>()
        })
    });
    g.bench_function("parry", |bn| {
        bn.iter(|| {
            pairs
                .iter()
                .map(|(a, b, m0, m1)| {
                    let seg = Segment::new(gp(a), gp(b));
                    let (c, half) = (gp(m0).midpoint(gp(black_box(m1))), (gp(m1) - gp(m0)) * 0.5);
                    distance_support_map_support_map(
                        &Pose3::from_translation(c),
                        &seg,
                        &Cuboid::new(half),
                    )
                })
                .sum::<f32>()
        })
    });
    g.finish();
    eprintln!(
        "inputs: {} boxes, {} desk objects ({} pairs), {} rays, {} first-hit starts, {} limbs, {} prefiltered segment-box pairs",
        boxes.len(),
        desk.len(),
        desk.len() * (desk.len() - 1) / 2,
        targets.len(),
        starts.len(),
        limbs.len(),
        pairs.len()
    );
}

criterion_group!(benches, geometry);
criterion_main!(benches);
