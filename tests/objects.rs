//! Voxel occupancy, the object catalogue and placement candidates: synthetic scenes
//! scanned by a small virtual depth sensor, and the real office1 Kinect view.

use place_cloud::math::{Point2, Point3, Vector3};
use place_cloud::objects::{
    check_placement, find_all_candidates, find_candidates, parse_object_list, parse_object_text,
    Candidate, CandidateSettings, Catalogue, Category,
};
use place_cloud::scene::{
    OrientedBox, Surface, SurfaceGrid, SurfaceKind, VoxelGrid, VoxelSettings, VoxelState,
};
use place_cloud::Error;
use rand::Rng as _;
use std::path::Path;

// ---------------------------------------------------------------------------------
// A tiny virtual depth sensor over solid axis-aligned boxes.

/// A solid axis-aligned box.
#[derive(Clone, Copy)]
struct Solid {
    lo: [f32; 3],
    hi: [f32; 3],
}

/// Entry distance of the ray `o + t d` into `s`, if it hits.
fn hit(o: &Point3, d: &Vector3, s: &Solid) -> Option<f32> {
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for a in 0..3 {
        if d[a].abs() < 1e-12 {
            if o[a] < s.lo[a] || o[a] > s.hi[a] {
                return None;
            }
            continue;
        }
        let (mut ta, mut tb) = ((s.lo[a] - o[a]) / d[a], (s.hi[a] - o[a]) / d[a]);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
    }
    (t0 <= t1 && t0 > 1e-4).then_some(t0)
}

/// Scans `solids` from `sensor` looking along +y, pitched down by `pitch` radians:
/// a `w x h` range image over a 58 x 45 degree field of view, with depth noise of
/// `noise` metres (uniform, along the ray) from a fixed seed.
fn scan(
    solids: &[Solid],
    sensor: Point3,
    pitch: f32,
    w: usize,
    h: usize,
    noise: f32,
) -> Vec<Point3> {
    let mut rng = place_cloud::rng::stream(7, "test-scan", 0);
    let (fx, fy) = ((29f32).to_radians().tan(), (22.5f32).to_radians().tan());
    let (sp, cp) = pitch.sin_cos();
    let mut out = Vec::new();
    for r in 0..h {
        for c in 0..w {
            let u = ((c as f32 + 0.5) / w as f32 * 2.0 - 1.0) * fx;
            let v = ((r as f32 + 0.5) / h as f32 * 2.0 - 1.0) * fy;
            // Camera: forward +y, right +x, image down = -z; then pitch down.
            let d = Vector3::new(u, cp - v * sp, -sp - v * cp).normalize();
            let best = solids
                .iter()
                .filter_map(|s| hit(&sensor, &d, s))
                .fold(f32::INFINITY, f32::min);
            if best.is_finite() {
                let t = best + rng.random_range(-noise..=noise);
                out.push(sensor + d * t);
            }
        }
    }
    out
}

/// An office corner: floor, back wall at y = 4, a solid desk (top 0.75 m) and,
/// optionally, a monitor-sized block standing on it.
fn office(with_monitor: bool) -> Vec<Solid> {
    let mut s = vec![
        Solid {
            lo: [-2.0, -0.5, -0.05],
            hi: [3.0, 4.0, 0.0],
        }, // floor
        Solid {
            lo: [-2.0, 4.0, -0.05],
            hi: [3.0, 4.1, 2.6],
        }, // back wall
        Solid {
            lo: [0.0, 2.0, 0.0],
            hi: [1.2, 2.7, 0.75],
        }, // desk
    ];
    if with_monitor {
        s.push(Solid {
            lo: [0.35, 2.45, 0.75],
            hi: [0.85, 2.6, 1.15],
        });
    }
    s
}

const SENSOR: Point3 = Point3::new(0.6, 0.0, 1.3);
const PITCH: f32 = 0.45;

fn office_scan(with_monitor: bool) -> Vec<Point3> {
    scan(&office(with_monitor), SENSOR, PITCH, 320, 240, 0.003)
}

/// A surface at `height` from the scan points near it inside `[lo, hi]` (x, y),
/// the way the surface extractor sees one: cells where points are, holes elsewhere.
fn surface_from_points(
    id: usize,
    kind: SurfaceKind,
    height: f32,
    points: &[Point3],
    lo: [f32; 2],
    hi: [f32; 2],
) -> Surface {
    let cell = 0.03;
    let nx = ((hi[0] - lo[0]) / cell).ceil() as usize;
    let ny = ((hi[1] - lo[1]) / cell).ceil() as usize;
    let mut grid = SurfaceGrid {
        origin: Point2::new(lo[0], lo[1]),
        cell,
        nx,
        ny,
        mask: vec![false; nx * ny],
        headroom: vec![f32::INFINITY; nx * ny],
        observed: vec![f32::NAN; nx * ny],
    };
    let mut n = 0;
    for p in points {
        if (p.z - height).abs() < 0.015 && p.x > lo[0] && p.y > lo[1] && p.x < hi[0] && p.y < hi[1]
        {
            if let Some((ix, iy)) = grid.cell_of(p.x, p.y) {
                grid.mask[iy * nx + ix] = true;
                grid.observed[iy * nx + ix] = height;
                n += 1;
            }
        }
    }
    let area = grid.mask.iter().filter(|&&m| m).count() as f32 * cell * cell;
    Surface {
        id,
        kind,
        furniture: place_cloud::scene::Furniture::from_kind(kind),
        furniture_confidence: 0.55,
        height,
        area,
        grid,
        polygon: Vec::new(),
        support_points: n,
    }
}

fn office_surfaces(points: &[Point3]) -> Vec<Surface> {
    vec![
        surface_from_points(0, SurfaceKind::Floor, 0.0, points, [-2.0, -0.5], [3.0, 4.0]),
        surface_from_points(1, SurfaceKind::Table, 0.75, points, [0.0, 2.0], [1.2, 2.7]),
    ]
}

/// Scan points strictly inside `b` shrunk by `margin` on every side.
fn points_inside(points: &[Point3], b: &OrientedBox, margin: f32) -> usize {
    let mut s = *b;
    s.size -= Vector3::repeat(2.0 * margin);
    s.bottom_center.z += margin;
    if s.size.iter().any(|&v| v <= 0.0) {
        return 0;
    }
    points.iter().filter(|p| s.contains(p)).count()
}

fn grid(points: &[Point3], sensor: Option<Point3>) -> VoxelGrid {
    VoxelGrid::from_points(points, sensor, &VoxelSettings::default())
}

// ---------------------------------------------------------------------------------
// Voxel occupancy

#[test]
fn ray_casting_leaves_space_behind_and_under_the_desk_unknown() {
    let pts = office_scan(false);
    assert!(pts.len() > 50_000, "scan has {} points", pts.len());
    let g = grid(&pts, Some(SENSOR));
    // Seen empty: between the sensor and the desk, and above the desk.
    assert_eq!(g.state_at(&Point3::new(0.6, 1.0, 0.9)), VoxelState::Free);
    assert_eq!(g.state_at(&Point3::new(0.6, 2.35, 0.95)), VoxelState::Free);
    assert_eq!(g.state_at(&Point3::new(0.6, 3.5, 0.8)), VoxelState::Free);
    // Out of the view (above the top ray, behind the sensor): free by assumption.
    let top = Point3::new(0.6, 1.0, 2.0);
    assert_eq!(g.state_at(&top), VoxelState::Free);
    let v = g.voxel_of(&top).unwrap();
    assert!(!g.in_view(v[0], v[1], v[2]));
    let v = g.voxel_of(&Point3::new(0.6, 1.0, 0.9)).unwrap();
    assert!(g.in_view(v[0], v[1], v[2]));
    let strict = VoxelGrid::from_points(
        &pts,
        Some(SENSOR),
        &VoxelSettings {
            out_of_view_free: false,
            ..Default::default()
        },
    );
    assert_eq!(strict.state_at(&top), VoxelState::Unknown);
    assert_eq!(
        strict.state_at(&Point3::new(0.6, 1.0, 0.9)),
        VoxelState::Free
    );
    // Hidden: inside and under the desk, and the floor's shadow behind it.
    assert_eq!(
        g.state_at(&Point3::new(0.6, 2.35, 0.4)),
        VoxelState::Unknown
    );
    assert_eq!(
        g.state_at(&Point3::new(0.6, 2.85, 0.08)),
        VoxelState::Unknown
    );
    // Behind the back wall.
    assert_eq!(g.state_at(&Point3::new(0.6, 4.3, 1.0)), VoxelState::Unknown);
    // The desk top and the floor hold points.
    // (They sit on a voxel boundary, so look 1 cm either side.)
    let occupied_near = |x: f32, y: f32, z: f32| {
        [-0.01f32, 0.0, 0.01]
            .iter()
            .any(|&dz| g.state_at(&Point3::new(x, y, z + dz)) == VoxelState::Occupied)
    };
    assert!(occupied_near(0.6, 2.35, 0.75));
    assert!(occupied_near(0.6, 1.5, 0.0));
    assert!(!occupied_near(0.6, 2.35, 0.85));
    // Outside the grid is unknown.
    assert_eq!(
        g.state_at(&Point3::new(50.0, 0.0, 0.0)),
        VoxelState::Unknown
    );
    let c = g.counts();
    assert_eq!(c.unknown + c.free + c.occupied, g.states.len());
    assert!(c.unknown > c.occupied && c.free > c.occupied, "{c:?}");

    // A fused scan (no sensor): everything without points is free, except below the floor.
    let f = grid(&pts, None);
    assert_eq!(f.state_at(&Point3::new(0.6, 2.35, 0.4)), VoxelState::Free);
    assert_eq!(
        f.state_at(&Point3::new(0.6, 2.35, -0.1)),
        VoxelState::Unknown
    );
    assert_eq!(
        f.states
            .iter()
            .filter(|s| **s == VoxelState::Occupied)
            .count(),
        c.occupied
    );
}

#[test]
fn ray_casting_is_deterministic_for_any_thread_count() {
    let pts = office_scan(true);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let a = one.install(|| grid(&pts, Some(SENSOR)));
    let b = grid(&pts, Some(SENSOR));
    assert_eq!(a.states, b.states);
}

#[test]
fn boxes_on_the_desk_free_and_blocked() {
    let pts = office_scan(true);
    let g = grid(&pts, Some(SENSOR));
    let size = Vector3::new(0.3, 0.2, 0.2);
    // On the free front part of the desk, starting 2 cm above the top.
    let free = OrientedBox::new(Point3::new(0.6, 2.2, 0.77), 0.3, size);
    assert!(g.box_is_free(&free, 0.0, true));
    assert!(g.box_is_free(&free, 0.02, true));
    // Resting exactly on the desk top it touches the desk's own points.
    let touching = OrientedBox::new(Point3::new(0.6, 2.2, 0.745), 0.3, size);
    assert!(!g.box_is_free(&touching, 0.0, false));
    // Sunk into the desk, or through the monitor.
    assert!(!g.box_is_free(
        &OrientedBox::new(Point3::new(0.6, 2.2, 0.6), 0.0, size),
        0.0,
        false
    ));
    let through_monitor = OrientedBox::new(Point3::new(0.6, 2.5, 0.77), 0.0, size);
    assert!(!g.box_is_free(&through_monitor, 0.0, false));
    let census = g.box_census(&through_monitor, 0.0);
    assert!(census.occupied > 0, "{census:?}");
    // Behind the monitor is unseen: blocked only when unknown blocks.
    let behind = OrientedBox::new(
        Point3::new(0.6, 2.65, 0.77),
        0.0,
        Vector3::new(0.2, 0.05, 0.2),
    );
    assert!(g.box_census(&behind, 0.0).unknown > 0);
    assert!(!g.box_is_free(&behind, 0.0, true));
    // A box reaching out of the grid meets unknown space.
    let out = OrientedBox::new(
        Point3::new(0.6, 3.8, 0.05),
        0.0,
        Vector3::new(0.3, 0.6, 0.2),
    );
    assert!(!g.box_is_free(&out, 0.0, true));
}

#[test]
fn support_fraction_of_a_footprint_half_off_the_edge() {
    let pts = office_scan(false);
    let g = grid(&pts, Some(SENSOR));
    let desk = &office_surfaces(&pts)[1];
    let size = Vector3::new(0.3, 0.2, 0.1);
    let on = OrientedBox::new(Point3::new(0.6, 2.3, 0.75), 0.0, size);
    assert!(g.support_fraction(&on, desk) > 0.97);
    // Centred on the left edge (x = 0): half on the desk.
    let half = OrientedBox::new(Point3::new(0.0, 2.3, 0.75), 0.0, size);
    let f = g.support_fraction(&half, desk);
    assert!((f - 0.5).abs() < 0.06, "support {f}");
    // Turned 90 degrees on the front edge (y = 2.0): still half.
    let turned = OrientedBox::new(
        Point3::new(0.6, 2.0, 0.75),
        std::f32::consts::FRAC_PI_2,
        size,
    );
    let f = g.support_fraction(&turned, desk);
    assert!((f - 0.5).abs() < 0.06, "support {f}");
    let off = OrientedBox::new(Point3::new(-0.5, 2.3, 0.75), 0.0, size);
    assert_eq!(g.support_fraction(&off, desk), 0.0);
}

#[test]
fn capsules_against_the_desk_and_unknown_space() {
    let pts = office_scan(false);
    let g = grid(&pts, Some(SENSOR));
    let r = 0.05;
    // A forearm above the desk, in seen free space.
    assert!(g.capsule_is_free(
        &Point3::new(0.3, 2.2, 0.9),
        &Point3::new(0.8, 2.3, 0.9),
        r,
        true
    ));
    // Lowered onto the desk top.
    assert!(!g.capsule_is_free(
        &Point3::new(0.3, 2.2, 0.78),
        &Point3::new(0.8, 2.3, 0.78),
        r,
        false
    ));
    // A shank under the desk: unknown space, blocked only when unknown blocks.
    let (a, b) = (Point3::new(0.6, 2.4, 0.15), Point3::new(0.6, 2.4, 0.5));
    assert!(!g.capsule_is_free(&a, &b, r, true));
    assert!(g.capsule_is_free(&a, &b, r, false));
    // Radius matters: 3 cm above the front edge with a 2 cm radius is free, 6 cm is not.
    let (a, b) = (Point3::new(0.2, 1.9, 0.80), Point3::new(1.0, 1.9, 0.80));
    assert!(g.capsule_is_free(&a, &b, 0.02, false));
    assert!(!g.capsule_is_free(&a, &b, 0.12, false));
}

// ---------------------------------------------------------------------------------
// Candidates

#[test]
fn laptop_candidates_on_the_synthetic_desk_avoid_the_monitor_and_the_points() {
    let pts = office_scan(true);
    let g = grid(&pts, Some(SENSOR));
    let surfaces = office_surfaces(&pts);
    let size = Category::Laptop.info().size;
    let set = CandidateSettings::default();
    let cands = find_candidates(&surfaces, &g, size, &set).unwrap();
    let on_desk: Vec<&Candidate> = cands.iter().filter(|c| c.surface == 1).collect();
    assert!(on_desk.len() >= 40, "{} desk candidates", on_desk.len());
    assert!(cands.iter().any(|c| c.surface == 0), "no floor candidates");
    for c in &cands {
        let b = c.oriented_box(size);
        assert_eq!(
            points_inside(&pts, &b, 0.01),
            0,
            "candidate {c:?} holds points"
        );
        assert!(c.support >= 0.8);
        assert!(!b.overlaps(&OrientedBox::new(
            Point3::new(0.6, 2.525, 0.75),
            0.0,
            Vector3::new(0.5, 0.15, 0.4)
        )));
    }
    // No box meets the scene's true solids, seen or hidden (the desk's sides, the
    // floor behind it): shrink the solids by 5 mm for the depth noise.
    for c in &cands {
        let b = c.oriented_box(size);
        for s in office(true) {
            let solid = OrientedBox::new(
                Point3::new(
                    0.5 * (s.lo[0] + s.hi[0]),
                    0.5 * (s.lo[1] + s.hi[1]),
                    s.lo[2] + 0.005,
                ),
                0.0,
                Vector3::new(
                    s.hi[0] - s.lo[0] - 0.01,
                    s.hi[1] - s.lo[1] - 0.01,
                    s.hi[2] - s.lo[2] - 0.01,
                ),
            );
            assert!(!b.overlaps(&solid), "{c:?} meets a solid");
        }
    }
    // Floor behind the desk is hidden: no floor candidate there.
    assert!(cands
        .iter()
        .filter(|c| c.surface == 0)
        .all(|c| !(c.position.y > 2.7 && c.position.x > 0.1 && c.position.x < 1.1)));
    // Every yaw of the 8 appears.
    for k in 0..8 {
        let yaw = k as f32 * std::f32::consts::TAU / 8.0;
        assert!(
            on_desk.iter().any(|c| (c.yaw - yaw).abs() < 1e-5),
            "no yaw {yaw}"
        );
    }
}

#[test]
fn fast_candidate_search_matches_brute_force_placement_checks() {
    let pts = office_scan(true);
    let g = grid(&pts, Some(SENSOR));
    let surfaces = office_surfaces(&pts);
    for (cat, unknown_blocks, unknown_reach, clearance) in [
        (Category::Laptop, true, 0.1, 0.0),
        (Category::Laptop, true, f32::INFINITY, 0.0),
        (Category::Book, true, 0.05, 0.02),
        (Category::Monitor, false, 0.1, 0.0),
        (Category::Phone, true, 0.1, 0.0),
    ] {
        let settings = CandidateSettings {
            unknown_blocks,
            unknown_reach,
            clearance,
            spacing: 0.1,
            ..Default::default()
        };
        let size = cat.info().size;
        let fast = find_candidates(&surfaces, &g, size, &settings).unwrap();
        let blocking = place_cloud::objects::blocking_unknown(&g, &surfaces, &settings);
        // Brute force over the same lattice with the general voxel queries.
        let mut slow = Vec::new();
        for s in &surfaces {
            let gr = &s.grid;
            let sp = settings.spacing;
            let (x0, x1) = (
                (gr.origin.x / sp).ceil() as i64,
                ((gr.origin.x + gr.nx as f32 * gr.cell) / sp).floor() as i64,
            );
            let (y0, y1) = (
                (gr.origin.y / sp).ceil() as i64,
                ((gr.origin.y + gr.ny as f32 * gr.cell) / sp).floor() as i64,
            );
            for j in y0..=y1 {
                for i in x0..=x1 {
                    let (x, y) = (i as f32 * sp, j as f32 * sp);
                    if !gr.contains(x, y) {
                        continue;
                    }
                    for yaw in place_cloud::objects::surface_yaws(s, &settings) {
                        let b = OrientedBox::new(Point3::new(x, y, s.height), yaw, size);
                        if let Some(c) = check_placement(s, &g, blocking.as_deref(), &b, &settings)
                        {
                            slow.push(c);
                        }
                    }
                }
            }
        }
        assert!(!slow.is_empty(), "{cat}: nothing feasible");
        // Half-turn symmetry in the fast path may flip a sample on a mask edge; allow
        // a tiny disagreement, and none at all in the collision verdicts.
        let key = |c: &Candidate| {
            (
                (c.position.x * 1000.0).round() as i64,
                (c.position.y * 1000.0).round() as i64,
                c.surface,
                (c.yaw * 1000.0).round() as i64,
                (c.position.z * 10000.0).round() as i64,
            )
        };
        let fs: std::collections::BTreeSet<_> = fast.iter().map(key).collect();
        let ss: std::collections::BTreeSet<_> = slow.iter().map(key).collect();
        let diff = fs.symmetric_difference(&ss).count();
        assert!(
            diff * 200 <= ss.len().max(1),
            "{cat}: fast {} vs brute force {}, {} differ",
            fs.len(),
            ss.len(),
            diff
        );
    }
}

#[test]
fn all_categories_run_in_parallel_deterministically() {
    let pts = office_scan(true);
    let g = grid(&pts, Some(SENSOR));
    let surfaces = office_surfaces(&pts);
    let cat = Catalogue::default();
    let settings = CandidateSettings::default();
    let all = find_all_candidates(&surfaces, &g, &cat, &Category::ALL, &settings).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let again = one
        .install(|| find_all_candidates(&surfaces, &g, &cat, &Category::ALL, &settings).unwrap());
    assert_eq!(all, again);
    assert_eq!(all.len(), 19);
    for set in &all {
        let single = find_candidates(&surfaces, &g, set.size, &settings).unwrap();
        assert_eq!(set.candidates, single, "{}", set.category);
        let counts = set.per_surface(&surfaces);
        eprintln!("{:12} {:?}", set.category.name(), counts);
        assert_eq!(
            counts.iter().map(|c| c.1).sum::<usize>(),
            set.candidates.len()
        );
    }
    // A floor light is too tall for under... it stands on the floor only.
    let fl = &all[Category::FloorLight.index()];
    assert!(fl.candidates.iter().all(|c| c.surface == 0));
    assert!(!fl.candidates.is_empty());
    // A TV (1 m wide) does not fit on the 1.2 x 0.7 desk beside the monitor at every yaw,
    // but its candidates never overlap the monitor.
    let tv = &all[Category::Tv.index()];
    let monitor = OrientedBox::new(
        Point3::new(0.6, 2.525, 0.75),
        0.0,
        Vector3::new(0.5, 0.15, 0.4),
    );
    assert!(tv
        .candidates
        .iter()
        .all(|c| !c.oriented_box(tv.size).overlaps(&monitor)));
}

/// Support must have been seen: with the desk's cells left of x = 0.6 m bridged (in
/// the mask, no points of their own), no laptop stands with more than half of its
/// footprint there, while with `min_observed` 0 they do; and where the seen points
/// lie 6 cm above the height the box would rest at (a bump, beyond
/// `RESTING_BAND`), none stands.
#[test]
fn candidates_need_seen_support_under_half_their_footprint() {
    let pts = office_scan(false);
    let g = grid(&pts, Some(SENSOR));
    let mut surfaces = office_surfaces(&pts);
    let size = Vector3::new(0.34, 0.24, 0.02);
    let desk = &mut surfaces[1];
    assert_eq!(desk.kind, SurfaceKind::Table);
    let sg = &mut desk.grid;
    for iy in 0..sg.ny {
        for ix in 0..sg.nx {
            if sg.center_of(ix, iy).x < 0.6 {
                sg.observed[iy * sg.nx + ix] = f32::NAN;
            }
        }
    }
    let on_desk = |surfaces: &[Surface], min_observed: f32| -> Vec<Candidate> {
        let settings = CandidateSettings {
            min_observed,
            ..Default::default()
        };
        find_candidates(surfaces, &g, size, &settings)
            .unwrap()
            .into_iter()
            .filter(|c| c.surface == 1)
            .collect()
    };
    let free = on_desk(&surfaces, 0.0);
    let seen = on_desk(&surfaces, 0.5);
    // The footprint is at most 0.34 m across: centred left of 0.6 - 0.17 m, more than
    // half of it is over the unseen cells whatever the yaw.
    assert!(free.iter().filter(|c| c.position.x < 0.4).count() > 20);
    assert!(seen.iter().all(|c| c.position.x >= 0.4), "{seen:?}");
    assert!(seen.iter().filter(|c| c.position.x > 0.8).count() > 20);
    let sg = &mut surfaces[1].grid;
    for v in sg.observed.iter_mut() {
        *v += 0.06;
    }
    assert!(on_desk(&surfaces, 0.5).is_empty());
    assert!(!on_desk(&surfaces, 0.0).is_empty());
}

/// Unknown air just above a seen surface does not block: the desk's top layer of
/// voxels (0.75-0.87 m) is made unknown, as a surface seen at a grazing angle leaves
/// it (a seat's front edge seen from 0.44 m). Over cells whose own points were seen,
/// unknown space starting less than `SEEN_SURFACE_CLEAR` (0.08 m) above them does
/// not block (anything resting there would have hidden those points), so a phone lies
/// there; a mug (0.10 m, reaching the unknown above 0.83 m) does not, and over
/// bridged cells (no points of their own) nothing does.
#[test]
fn unknown_air_just_above_a_seen_surface_does_not_block() {
    let pts = office_scan(false);
    let mut g = grid(&pts, Some(SENSOR));
    let surfaces = office_surfaces(&pts);
    assert_eq!(place_cloud::objects::SEEN_SURFACE_CLEAR, 0.08);
    let s = g.size;
    let mut hidden = 0;
    for iz in 0..g.dims[2] {
        let z0 = g.origin.z + iz as f32 * s;
        if z0 + s <= 0.76 || z0 >= 0.87 {
            continue;
        }
        for iy in 0..g.dims[1] {
            for ix in 0..g.dims[0] {
                let (x, y) = (
                    g.origin.x + (ix as f32 + 0.5) * s,
                    g.origin.y + (iy as f32 + 0.5) * s,
                );
                let i = g.index(ix, iy, iz);
                if (0.0..1.2).contains(&x)
                    && (2.0..2.7).contains(&y)
                    && g.states[i] == VoxelState::Free
                {
                    g.states[i] = VoxelState::Unknown;
                    hidden += 1;
                }
            }
        }
    }
    assert!(hidden > 500, "{hidden} voxels hidden");
    let on_desk = |surfaces: &[Surface], size: Vector3, settings: &CandidateSettings| {
        find_candidates(surfaces, &g, size, settings)
            .unwrap()
            .into_iter()
            .filter(|c| c.surface == 1)
            .count()
    };
    let phone = Category::Phone.info().size;
    let mug = Vector3::new(0.12, 0.09, 0.10);
    let default = CandidateSettings::default();
    assert!(on_desk(&surfaces, phone, &default) > 100);
    assert_eq!(on_desk(&surfaces, mug, &default), 0);
    let all_unknown = CandidateSettings {
        unknown_reach: f32::INFINITY,
        ..Default::default()
    };
    assert!(on_desk(&surfaces, phone, &all_unknown) > 100);
    let mut bridged = surfaces.clone();
    bridged[1]
        .grid
        .observed
        .iter_mut()
        .for_each(|v| *v = f32::NAN);
    let unseen = CandidateSettings {
        min_observed: 0.0,
        ..Default::default()
    };
    assert_eq!(on_desk(&bridged, phone, &unseen), 0);
    assert!(on_desk(&surfaces, phone, &unseen) > 100);
}

#[test]
fn bad_candidate_settings_are_errors() {
    let pts = office_scan(false);
    let g = grid(&pts, Some(SENSOR));
    let surfaces = office_surfaces(&pts);
    let size = Vector3::new(0.1, 0.1, 0.1);
    for s in [
        CandidateSettings {
            spacing: 0.0,
            ..Default::default()
        },
        CandidateSettings {
            yaws: 0,
            ..Default::default()
        },
        CandidateSettings {
            min_support: 1.5,
            ..Default::default()
        },
        CandidateSettings {
            lift: f32::NAN,
            ..Default::default()
        },
        CandidateSettings {
            min_observed: -0.1,
            ..Default::default()
        },
    ] {
        assert!(matches!(
            find_candidates(&surfaces, &g, size, &s),
            Err(Error::Invalid { .. })
        ));
    }
    let bad = Vector3::new(0.1, -0.1, 0.1);
    assert!(find_candidates(&surfaces, &g, bad, &CandidateSettings::default()).is_err());
}

#[test]
fn empty_cloud_gives_an_empty_grid_and_no_candidates() {
    let g = grid(&[], None);
    assert_eq!(g.state_at(&Point3::origin()), VoxelState::Unknown);
    assert!(!g.box_is_free(
        &OrientedBox::new(Point3::origin(), 0.0, Vector3::repeat(0.1)),
        0.0,
        true
    ));
    assert!(g.box_is_free(
        &OrientedBox::new(Point3::origin(), 0.0, Vector3::repeat(0.1)),
        0.0,
        false
    ));
    let pts = office_scan(false);
    let surfaces = office_surfaces(&pts);
    let c = find_candidates(
        &surfaces,
        &g,
        Vector3::repeat(0.1),
        &CandidateSettings::default(),
    )
    .unwrap();
    assert!(c.is_empty());
}

// ---------------------------------------------------------------------------------
// Catalogue

#[test]
fn names_aliases_plurals_and_suggestions() {
    for (name, want) in [
        ("laptop", Category::Laptop),
        ("Desk Light", Category::DeskLight),
        ("desk-light", Category::DeskLight),
        ("mug", Category::Dishware),
        ("plates", Category::Dishware),
        ("Books", Category::Book),
        ("knives", Category::Utensil),
        ("remote controls", Category::Remote),
        ("Table_Lamp", Category::DeskLight),
        ("floor lamp", Category::FloorLight),
        ("cellphone", Category::Phone),
        ("sneakers", Category::Shoe),
        ("shoes", Category::Shoe),
        ("pillow", Category::Cushion),
        ("television", Category::Tv),
        ("frying pan", Category::Pan),
        ("strawberries", Category::Food),
        ("notebook", Category::Book),
        ("display", Category::Monitor),
        ("mice", Category::Mouse),
    ] {
        assert_eq!(name.parse::<Category>().unwrap(), want, "{name}");
    }
    let suggestion = |name: &str| match Category::parse(name) {
        Err(Error::UnknownCategory { suggestion, .. }) => suggestion,
        other => panic!("{name}: {other:?}"),
    };
    assert_eq!(suggestion("labtop").as_deref(), Some("laptop"));
    assert_eq!(suggestion("keybord").as_deref(), Some("keyboard"));
    assert_eq!(suggestion("monitr").as_deref(), Some("monitor"));
    assert_eq!(suggestion("cellfone").as_deref(), Some("cellphone"));
    assert_eq!(suggestion("labtops").as_deref(), Some("laptop"));
    assert_eq!(suggestion("xylophone_stand"), None);
    assert_eq!(suggestion(""), None);
    let msg = Category::parse("labtop").unwrap_err().to_string();
    assert!(
        msg.contains("labtop") && msg.contains("did you mean 'laptop'"),
        "{msg}"
    );
}

#[test]
fn catalogue_sizes_and_overrides() {
    let c = Catalogue::default();
    assert_eq!(c.size(Category::Tv), Vector3::new(1.0, 0.25, 0.65));
    assert!(Category::Book.info().stacks && Category::Dishware.info().stacks);
    assert!(!Category::Laptop.info().stacks && Category::Laptop.info().has_front);
    assert!(!Category::Book.info().has_front);
    let path = Path::new("sizes.json");
    let o = Catalogue::from_json(
        r#"{ "laptop": [0.36, 0.25, 0.02], "Mug": [0.1, 0.1, 0.1] }"#,
        path,
    )
    .unwrap();
    assert_eq!(o.size(Category::Laptop), Vector3::new(0.36, 0.25, 0.02));
    assert_eq!(o.size(Category::Dishware), Vector3::new(0.1, 0.1, 0.1));
    assert_eq!(o.size(Category::Tv), c.size(Category::Tv));
    for (text, needle) in [
        (r#"{ "labtop": [0.3, 0.2, 0.1] }"#, "laptop"),
        (r#"{ "laptop": [0.3, 0.2] }"#, "laptop"),
        (r#"{ "laptop": [0.3, -0.2, 0.1] }"#, "laptop"),
        (r#"{ "laptop": "big" }"#, "laptop"),
        (
            r#"{ "mug": [0.1, 0.1, 0.1], "plate": [0.2, 0.2, 0.02] }"#,
            "dishware",
        ),
        (r#"[1, 2, 3]"#, "object"),
        (r#"{ "laptop": [0.3, 0.2, 0.1] "#, "JSON"),
    ] {
        let e = Catalogue::from_json(text, path).unwrap_err().to_string();
        assert!(
            e.contains("sizes.json") && e.contains(needle),
            "{text}: {e}"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.json");
    std::fs::write(&f, r#"{"tv": [1.2, 0.3, 0.7]}"#).unwrap();
    assert_eq!(
        Catalogue::from_file(&f).unwrap().size(Category::Tv),
        Vector3::new(1.2, 0.3, 0.7)
    );
    assert!(matches!(
        Catalogue::from_file(&dir.path().join("missing.json")),
        Err(Error::Io { .. })
    ));
}

#[test]
fn object_lists_and_files() {
    let l = parse_object_list("laptop, mouse,book:3 ,TV").unwrap();
    let cats: Vec<_> = l.iter().map(|r| (r.category, r.count)).collect();
    assert_eq!(
        cats,
        vec![
            (Category::Laptop, 1),
            (Category::Mouse, 1),
            (Category::Book, 3),
            (Category::Tv, 1)
        ]
    );
    for bad in ["", "laptop,,mouse", "book:0", "book:x", "book:-1", "labtop"] {
        assert!(parse_object_list(bad).is_err(), "{bad}");
    }
    assert!(matches!(
        parse_object_list("labtop"),
        Err(Error::UnknownCategory { .. })
    ));

    let path = Path::new("objects.txt");
    let text = "# my desk\nlaptop\n\nbook 3   # a pile\nmug 0.1 0.1 0.12\nremote control 2 0.05 0.2 0.02\n";
    let r = parse_object_text(text, path).unwrap();
    assert_eq!(r.len(), 4);
    assert_eq!(
        (r[1].category, r[1].count, r[1].size),
        (Category::Book, 3, None)
    );
    assert_eq!((r[2].category, r[2].count), (Category::Dishware, 1));
    assert_eq!(r[2].size, Some(Vector3::new(0.1, 0.1, 0.12)));
    assert_eq!((r[3].category, r[3].count), (Category::Remote, 2));
    for (text, line) in [
        ("laptop\nlabtop\n", "line 2"),
        ("book 0\n", "line 1"),
        ("\n\nbook 2 0.1\n", "line 3"),
        ("book 1 0.1 0 0.1\n", "line 1"),
        ("3 book\n", "line 1"),
        ("book 1.5\n", "line 1"),
    ] {
        let e = parse_object_text(text, path).unwrap_err().to_string();
        assert!(
            e.contains("objects.txt") && e.contains(line),
            "{text:?}: {e}"
        );
    }
    assert!(parse_object_text("laptop\nlabtop\n", path)
        .unwrap_err()
        .to_string()
        .contains("laptop'?"));
    assert!(parse_object_text("# nothing\n", path).is_err());
}

// ---------------------------------------------------------------------------------
// Real scan: office1, one Kinect view (pipeline: down-sample, outliers, normals,
// gravity, surfaces, voxels), then candidates of all 19 categories.

/// Raw points of a sensor-frame cloud taken to the canonical frame.
fn canonical_raw(raw: &place_cloud::cloud::PointCloud, scene: &place_cloud::Scene) -> Vec<Point3> {
    let mut c = raw.clone();
    c.transform(&scene.frame.canonical_from_sensor);
    c.points
}

/// Raw points binned on a 5 cm xy grid, each bin sorted by z, for fast box queries.
struct PointBins {
    cell: f32,
    bins: std::collections::HashMap<(i32, i32), Vec<Point3>>,
}

impl PointBins {
    fn new(points: &[Point3], cell: f32) -> Self {
        let mut bins: std::collections::HashMap<(i32, i32), Vec<Point3>> = Default::default();
        for p in points {
            bins.entry(((p.x / cell).floor() as i32, (p.y / cell).floor() as i32))
                .or_default()
                .push(*p);
        }
        for v in bins.values_mut() {
            v.sort_by(|a, b| a.z.total_cmp(&b.z));
        }
        PointBins { cell, bins }
    }

    /// Points strictly inside `b` shrunk by `margin(p)` (sides, bottom and top).
    fn inside(&self, b: &OrientedBox, margin: impl Fn(&Point3) -> f32) -> Vec<Point3> {
        let (lo, hi) = b.aabb();
        let (z0, z1) = b.z_range();
        let mut out = Vec::new();
        for ix in (lo.x / self.cell).floor() as i32..=(hi.x / self.cell).floor() as i32 {
            for iy in (lo.y / self.cell).floor() as i32..=(hi.y / self.cell).floor() as i32 {
                let Some(v) = self.bins.get(&(ix, iy)) else {
                    continue;
                };
                let start = v.partition_point(|p| p.z <= z0);
                for p in v[start..].iter().take_while(|p| p.z < z1) {
                    let m = margin(p);
                    let mut s = *b;
                    s.size -= Vector3::new(2.0 * m, 2.0 * m, 2.0 * m);
                    s.bottom_center.z += m;
                    if s.size.x > 0.0 && s.size.y > 0.0 && s.size.z > 0.0 && s.contains(p) {
                        out.push(*p);
                    }
                }
            }
        }
        out
    }
}

#[test]
fn office1_candidates_desk_and_floor_and_never_inside_the_scan() {
    let path = crate::shared_or_skip!("pcl/office1.pcd");
    let raw = place_cloud::cloud::read_pcd(&path).unwrap();
    let scene = place_cloud::Perception::new(&Default::default())
        .unwrap()
        .run(&raw)
        .unwrap();
    let g = &scene.voxels;
    let c = g.counts();
    eprintln!(
        "office1: {} raw, {} preprocessed points; voxels {:?} x {} m: {c:?}; sensor {:?}",
        raw.len(),
        scene.cloud.len(),
        g.dims,
        g.size,
        scene.sensor
    );
    eprintln!("timings {:?}", scene.timings_ms);
    for s in &scene.surfaces {
        eprintln!(
            "surface {} {:?} h {:.3} area {:.2}",
            s.id, s.kind, s.height, s.area
        );
    }
    {
        let mut nn = scene.cloud.clone();
        nn.normals = None;
        for s in place_cloud::scene::extract_surfaces(&nn, &Default::default()) {
            eprintln!(
                "no-normals surface {} {:?} h {:.3} area {:.2}",
                s.id, s.kind, s.height, s.area
            );
        }
    }
    let settings = CandidateSettings::default();
    let t = std::time::Instant::now();
    let sets = find_all_candidates(
        &scene.surfaces,
        g,
        &Catalogue::default(),
        &Category::ALL,
        &settings,
    )
    .unwrap();
    eprintln!(
        "candidates for 19 categories: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    for set in &sets {
        eprintln!(
            "{:12} {:?}",
            set.category.name(),
            set.per_surface(&scene.surfaces)
        );
    }

    let desk = scene
        .surfaces
        .iter()
        .filter(|s| s.kind == SurfaceKind::Table && (0.65..=0.85).contains(&s.height))
        .max_by(|a, b| a.area.total_cmp(&b.area))
        .expect("no desk");
    let floor = scene
        .surfaces
        .iter()
        .find(|s| s.kind == SurfaceKind::Floor)
        .expect("no floor");
    let count = |cat: Category, surface: usize| {
        sets[cat.index()]
            .candidates
            .iter()
            .filter(|c| c.surface == surface)
            .count()
    };
    assert!(
        // 42 with occupancy from the raw points (60 from the filtered cloud); a floor of
        // 20 leaves room for noise yet fails if the desk stops taking laptops.
        count(Category::Laptop, desk.id) >= 20,
        "laptop on desk: {}",
        count(Category::Laptop, desk.id)
    );
    assert!(
        count(Category::Shoe, floor.id) >= 50,
        "shoe on floor: {}",
        count(Category::Shoe, floor.id)
    );

    // No candidate of any category holds a raw scan point. Kinect depth noise grows
    // with range (sigma ~ 1.4e-3 r^2, Khoshelham & Elberink 2012): a point counts when
    // it is inside the box shrunk by 1 cm + 2 sigma at its range from the sensor.
    let sensor = scene.sensor.expect("office1 is a single view");
    let margin = |p: &Point3| 0.01 + 0.0028 * (p - sensor).norm_squared();
    let pts = canonical_raw(&raw, &scene);
    let bins = PointBins::new(&pts, 0.05);
    let mut total = 0;
    for set in &sets {
        let mut bad = 0;
        for c in &set.candidates {
            let inside = bins.inside(&c.oriented_box(set.size), margin);
            if !inside.is_empty() {
                if bad < 3 {
                    eprintln!(
                        "{} {:?} holds {} points, e.g. {:?}",
                        set.category,
                        c,
                        inside.len(),
                        inside[0]
                    );
                }
                bad += 1;
            }
        }
        total += set.candidates.len();
        assert_eq!(
            bad,
            0,
            "{}: {bad} of {} candidates hold raw points",
            set.category,
            set.candidates.len()
        );
    }
    eprintln!(
        "{total} candidates checked against {} raw points",
        pts.len()
    );
    // For the record: a fixed 2 cm margin flags a few candidates, all on floor and desk
    // points 3.5-5 m away, where Kinect noise is 2-3 cm.
    let mut nearest = f32::INFINITY;
    let mut fixed = 0;
    for set in &sets {
        for c in &set.candidates {
            let inside = bins.inside(&c.oriented_box(set.size), |_| 0.02);
            for p in &inside {
                nearest = nearest.min((p - sensor).norm());
            }
            fixed += usize::from(!inside.is_empty());
        }
    }
    eprintln!("with a fixed 2 cm margin, {fixed} of {total} candidates hold raw points, the nearest {nearest:.2} m away");
    let desk_z: Vec<f32> = sets[Category::Laptop.index()]
        .candidates
        .iter()
        .filter(|c| c.surface == desk.id)
        .map(|c| c.position.z)
        .collect();
    let (lo, hi) = desk_z
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &z| {
            (a.min(z), b.max(z))
        });
    eprintln!(
        "laptops rest at z {lo:.3}-{hi:.3} on the desk at {:.3}",
        desk.height
    );
    // Resting heights follow the local desk, within the surface band.
    assert!(desk_z
        .iter()
        .all(|z| (z - desk.height).abs() <= 0.04 + 1e-4));
}

/// (candidates, candidates holding raw points) of `categories` on `rel` (margin as for
/// office1), with the pipeline's voxel grid or one built from the raw canonical points.
fn raw_points_in_candidates(
    rel: &str,
    categories: &[Category],
    from_raw: bool,
) -> Option<(usize, usize)> {
    let path = crate::util::shared_cloud(rel)?;
    let raw = place_cloud::cloud::read_pcd(&path).unwrap();
    let scene = place_cloud::Perception::new(&Default::default())
        .unwrap()
        .run(&raw)
        .unwrap();
    let voxels = if from_raw {
        VoxelGrid::from_points(
            &canonical_raw(&raw, &scene),
            scene.sensor,
            &VoxelSettings::default(),
        )
    } else {
        scene.voxels.clone()
    };
    let sets = find_all_candidates(
        &scene.surfaces,
        &voxels,
        &Catalogue::default(),
        categories,
        &CandidateSettings::default(),
    )
    .unwrap();
    let sensor = scene.sensor.unwrap_or(Point3::origin());
    let bins = PointBins::new(&canonical_raw(&raw, &scene), 0.05);
    let margin = |p: &Point3| 0.01 + 0.0028 * (p - sensor).norm_squared();
    let (mut total, mut bad) = (0, 0);
    for set in &sets {
        for c in &set.candidates {
            total += 1;
            let inside = bins.inside(&c.oriented_box(set.size), margin);
            bad += usize::from(!inside.is_empty());
        }
    }
    Some((total, bad))
}

#[test]
fn floor_scans_have_floor_candidates_that_hold_no_raw_points() {
    // Bottles on a carpet (camera 0.47 m up) and an office floor seen 32 degrees down.
    // The grid is built from the raw points: on region_growing, statistical outlier
    // removal drops a real 14-point object 4 cm above the floor at 3.3 m, and the
    // pipeline's grid (from the preprocessed cloud) then lets 164 of 19354
    // candidates overlap it (regression: build occupancy from the raw cloud).
    for rel in [
        "pcl/milk_cartoon_all_small_clorox.pcd",
        "pcl-data/region_growing_rgb_tutorial.pcd",
    ] {
        let Some((total, bad)) = raw_points_in_candidates(
            rel,
            &[Category::Shoe, Category::Book, Category::Laptop],
            true,
        ) else {
            continue;
        };
        eprintln!("{rel}: {total} candidates, {bad} hold raw points");
        assert!(total >= 1000, "{rel}: {total} candidates");
        assert_eq!(bad, 0, "{rel}");
    }
}
