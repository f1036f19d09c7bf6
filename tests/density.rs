//! Density-invariant perception (issue 14.6): one generated room at 200k, 1M and 10M
//! points gives the same surfaces (count and kinds; heights within 1 cm, areas within
//! 10 %), and so do the noisy-room fixture and a 200k subsample of it.

use crate::shared_or_skip;
use place_cloud::cloud::{self, PointCloud};
use place_cloud::math::Point3;
use place_cloud::scene::{Surface, SurfaceKind};
use place_cloud::{Perception, PerceptionConfig};
use rand::Rng;
use rayon::prelude::*;

/// Floor of the generated room in its own frame, metres (the sensor-ish origin is
/// 1.5 m above it, as in the fixture).
const FLOOR_Z: f32 = -1.5;

/// One axis-aligned rectangle of a room: a corner, two edge vectors, noise (metres).
struct Face {
    corner: [f32; 3],
    u: [f32; 3],
    v: [f32; 3],
    noise: f32,
}

impl Face {
    fn area(&self) -> f32 {
        let n = |a: [f32; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        n(self.u) * n(self.v)
    }
}

/// The faces of an axis-aligned box: its top and four sides (no bottom).
fn box_faces(lo: [f32; 3], hi: [f32; 3], noise: f32, out: &mut Vec<Face>) {
    let (dx, dy, dz) = (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    let face = |corner, u, v| Face {
        corner,
        u,
        v,
        noise,
    };
    out.push(face([lo[0], lo[1], hi[2]], [dx, 0.0, 0.0], [0.0, dy, 0.0]));
    out.push(face(lo, [dx, 0.0, 0.0], [0.0, 0.0, dz]));
    out.push(face([lo[0], hi[1], lo[2]], [dx, 0.0, 0.0], [0.0, 0.0, dz]));
    out.push(face(lo, [0.0, dy, 0.0], [0.0, 0.0, dz]));
    out.push(face([hi[0], lo[1], lo[2]], [0.0, dy, 0.0], [0.0, 0.0, dz]));
}

/// A 6 x 6 m room with 2.5 m walls, a seat (top 0.45 m), a table (top 0.75 m, four
/// legs) and a shelf board (1.3 m), floor at [`FLOOR_Z`]; furniture noise 1 cm peak.
fn room_faces() -> Vec<Face> {
    let f = FLOOR_Z;
    let mut faces = vec![Face {
        corner: [-3.0, -3.0, f],
        u: [6.0, 0.0, 0.0],
        v: [0.0, 6.0, 0.0],
        noise: 0.01,
    }];
    for (corner, u) in [
        ([-3.0, -3.0, f], [6.0, 0.0, 0.0]),
        ([-3.0, 3.0, f], [6.0, 0.0, 0.0]),
        ([-3.0, -3.0, f], [0.0, 6.0, 0.0]),
        ([3.0, -3.0, f], [0.0, 6.0, 0.0]),
    ] {
        faces.push(Face {
            corner,
            u,
            v: [0.0, 0.0, 2.5],
            noise: 0.005,
        });
    }
    // Seat: a 0.45 m cube-ish box; table: a 1.2 x 0.8 m top 4 cm thick on four legs.
    box_faces([-0.2, -0.2, f], [0.25, 0.25, f + 0.45], 0.01, &mut faces);
    box_faces(
        [-0.6, 0.5, f + 0.71],
        [0.6, 1.3, f + 0.75],
        0.01,
        &mut faces,
    );
    for (x, y) in [(-0.6, 0.5), (0.55, 0.5), (-0.6, 1.25), (0.55, 1.25)] {
        box_faces([x, y, f], [x + 0.05, y + 0.05, f + 0.71], 0.01, &mut faces);
    }
    box_faces(
        [1.5, -2.9, f + 1.28],
        [2.5, -2.55, f + 1.3],
        0.01,
        &mut faces,
    );
    faces
}

/// `n` points on the room's faces, area-weighted, with triangular noise of the face's
/// peak along its normal; seeded per chunk so it is fast and deterministic.
fn room_cloud(n: usize, seed: u64) -> PointCloud {
    let faces = room_faces();
    let total: f32 = faces.iter().map(Face::area).sum();
    let mut cum = Vec::with_capacity(faces.len());
    let mut acc = 0.0;
    for f in &faces {
        acc += f.area() / total;
        cum.push(acc);
    }
    const CHUNK: usize = 1 << 16;
    let points: Vec<Point3> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .flat_map_iter(|c| {
            let mut rng = place_cloud::rng::stream(seed, "density-room", c as u64);
            let m = CHUNK.min(n - c * CHUNK);
            let (faces, cum) = (&faces, &cum);
            (0..m).map(move |_| {
                let r: f32 = rng.random();
                let f = &faces[cum.partition_point(|&c| c < r).min(faces.len() - 1)];
                let (a, b): (f32, f32) = (rng.random(), rng.random());
                let e: f32 = (rng.random::<f32>() - rng.random::<f32>()) * f.noise;
                let nrm = normal_of(f);
                Point3::new(
                    f.corner[0] + a * f.u[0] + b * f.v[0] + e * nrm[0],
                    f.corner[1] + a * f.u[1] + b * f.v[1] + e * nrm[1],
                    f.corner[2] + a * f.u[2] + b * f.v[2] + e * nrm[2],
                )
            })
        })
        .collect();
    PointCloud::from_points(points)
}

/// The unit normal of an axis-aligned face.
fn normal_of(f: &Face) -> [f32; 3] {
    let (u, v) = (f.u, f.v);
    let c = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let l = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    [c[0] / l, c[1] / l, c[2] / l]
}

/// (kind, height m, area m²) of every surface, in the scene's order.
fn summary(surfaces: &[Surface]) -> Vec<(SurfaceKind, f32, f32)> {
    surfaces
        .iter()
        .map(|s| (s.kind, s.height, s.area))
        .collect()
}

fn surfaces_of(raw: &PointCloud) -> Vec<(SurfaceKind, f32, f32)> {
    let scene = Perception::new(&PerceptionConfig::default())
        .unwrap()
        .run(raw)
        .expect("perception");
    summary(&scene.surfaces)
}

/// Same count and kinds, each height within 1 cm and each area within 10 %.
fn assert_same(what: &str, a: &[(SurfaceKind, f32, f32)], b: &[(SurfaceKind, f32, f32)]) {
    assert_close(what, a, b, 0.1);
}

/// Same count and kinds, each height within 1 cm and each area within `area_tol`.
fn assert_close(
    what: &str,
    a: &[(SurfaceKind, f32, f32)],
    b: &[(SurfaceKind, f32, f32)],
    area_tol: f32,
) {
    assert_eq!(a.len(), b.len(), "{what}: {a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.0, y.0, "{what}: {a:?} vs {b:?}");
        assert!((x.1 - y.1).abs() <= 0.01, "{what}: height {x:?} vs {y:?}");
        assert!(
            (x.2 - y.2).abs() <= area_tol * y.2,
            "{what}: area {x:?} vs {y:?}"
        );
    }
}

/// A random subsample of `n` points (seeded).
fn subsample(raw: &PointCloud, n: usize, seed: u64) -> PointCloud {
    use rand::seq::index::sample;
    let mut rng = place_cloud::rng::stream(seed, "density-subsample", 0);
    let mut keep = sample(&mut rng, raw.len(), n.min(raw.len())).into_vec();
    keep.sort_unstable();
    raw.retain_indices(&keep)
}

/// The generated room at 200k, 1M and 10M points: floor, seat, table and shelf each
/// time, with the same heights (1 cm) and areas (10 %).
#[test]
fn same_room_same_surfaces_at_200k_1m_10m() {
    let base = surfaces_of(&room_cloud(200_000, 7));
    let kinds: Vec<SurfaceKind> = base.iter().map(|s| s.0).collect();
    for want in [SurfaceKind::Floor, SurfaceKind::Seat, SurfaceKind::Table] {
        assert!(kinds.contains(&want), "200k misses {want:?}: {base:?}");
    }
    assert!(
        base.iter().any(|s| (s.1 - 1.3).abs() < 0.02),
        "200k misses the shelf: {base:?}"
    );
    for n in [1_000_000, 10_000_000] {
        let s = surfaces_of(&room_cloud(n, 7));
        assert_same(&format!("{n} points vs 200k"), &s, &base);
    }
}

/// The shared fixture (1M points) gives the surfaces of a 200k subsample of itself:
/// floor, seat (0.45 m) and table (0.75 m).
#[test]
fn noisy_room_fixture_matches_its_subsample() {
    let path = shared_or_skip!("../fixtures/noisy_room_1m.ply");
    let raw = cloud::read_ply(&path).unwrap();
    let full = surfaces_of(&raw);
    let sub = surfaces_of(&subsample(&raw, 200_000, 3));
    assert_same("noisy_room_1m vs its 200k subsample", &full, &sub);
    for h in [0.0, 0.45, 0.75] {
        assert!(
            full.iter().any(|s| (s.1 - h).abs() < 0.01),
            "no surface at {h} m: {full:?}"
        );
    }
}

/// Perception of `raw` with down-sampling at `voxel` metres: its surfaces and warnings.
fn perceive_at(raw: &PointCloud, voxel: f32) -> (Vec<(SurfaceKind, f32, f32)>, Vec<String>) {
    let config = PerceptionConfig {
        downsample: voxel,
        ..PerceptionConfig::default()
    };
    let scene = Perception::new(&config)
        .unwrap()
        .run(raw)
        .expect("perception");
    (summary(&scene.surfaces), scene.frame.warnings)
}

/// A whole-room cloud at ~5 cm spacing (the 200k room down-sampled at 5 cm, as a
/// sparse fused reconstruction) gives the dense cloud's surfaces: the grid and the
/// minimum supports follow the measured spacing. No sparse warning at 5 cm. Areas
/// within 15 %, not 10: at 6.25 cm cells the 0.45 m seat's rim costs it ~12 %
/// (measured: 0.165 vs 0.187 m²); count, kinds and heights (1 cm) are as strict.
#[test]
fn room_at_5cm_spacing_keeps_its_surfaces() {
    let raw = room_cloud(200_000, 7);
    let dense = surfaces_of(&raw);
    let sparse = cloud::voxel_downsample(&raw, 0.05);
    let spacing = place_cloud::scene::point_spacing(&sparse.points).unwrap();
    assert!((0.035..0.06).contains(&spacing), "spacing {spacing}");
    let (s, warnings) = perceive_at(&sparse, 0.02);
    assert_close("5 cm spacing vs 200k", &s, &dense, 0.15);
    assert!(
        !warnings.iter().any(|w| w.contains("sparse")),
        "{warnings:?}"
    );
}

/// `--voxel 0.06` on the room (gravity failed there: its 15 cm patches held too few
/// points) finds the floor, seat and table at their heights.
#[test]
fn voxel_6cm_finds_floor_seat_and_table() {
    let raw = room_cloud(200_000, 7);
    let (s, _) = perceive_at(&raw, 0.06);
    for (kind, h) in [
        (SurfaceKind::Floor, 0.0),
        (SurfaceKind::Seat, 0.45),
        (SurfaceKind::Table, 0.75),
    ] {
        assert!(
            s.iter().any(|x| x.0 == kind && (x.1 - h).abs() <= 0.01),
            "no {kind:?} at {h} m: {s:?}"
        );
    }
}

/// Below the trusted density (12 cm voxels: spacing above 8 cm) a warning names the
/// measured spacing and what to do.
#[test]
fn too_sparse_cloud_warns_with_its_spacing() {
    let raw = room_cloud(200_000, 7);
    let (_, warnings) = perceive_at(&raw, 0.12);
    let w = warnings
        .iter()
        .find(|w| w.contains("sparse"))
        .unwrap_or_else(|| panic!("no sparse warning: {warnings:?}"));
    assert!(w.contains("cm") && w.contains("denser"), "{w}");
    let spacing =
        place_cloud::scene::point_spacing(&cloud::voxel_downsample(&raw, 0.12).points).unwrap();
    assert!(
        w.contains(&format!("{:.1} cm", spacing * 100.0)),
        "{w} (spacing {spacing})"
    );
}

/// Issue 14: the main job on a 10M-point binary PLY (the generated room above, 143
/// MiB) succeeds under a 1.5 GiB address-space limit (`ulimit -v`), which bounds its
/// peak memory, and still places its objects.
#[test]
fn the_main_job_on_a_10m_point_binary_ply_stays_within_1_5_gib() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("room_10m.ply");
    cloud::write_ply(
        &path,
        &room_cloud(10_000_000, 7),
        cloud::PlyEncoding::BinaryLittleEndian,
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1572864 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_place-cloud"))
        .arg(&path)
        .args(["--objects", "laptop,book,shoe", "--no-pictures", "--out"])
        .arg(&out_dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "10M points under 1.5 GiB: {}\n{stderr}",
        out.status
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("arrangement.json")).unwrap())
            .unwrap();
    let placed = json["objects"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["placed"] == true)
        .count();
    assert_eq!(placed, 3, "{}", json["objects"]);
}
