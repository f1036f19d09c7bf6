//! The evaluation harness: the scene loader's rejections, the Hungarian method against
//! brute force, folds, and an end-to-end cross-validation on a tiny benchmark built
//! here (generated offices scanned at low resolution, two hand-written labellers),
//! with test-only methods, checked for its files, its ordering of a good and a bad
//! method, and determinism across thread counts.

use place_cloud::cloud::{write_ply, PlyEncoding};
use place_cloud::evaluation::{self, Dataset, EvalSettings, Scenario, CSV_HEADER};
use place_cloud::objects::{Candidate, Category};
use place_cloud::placement::{
    Example, Method, MethodSettings, Outcome, Placement, PlacementTask, Placer, RoomContext,
};
use place_cloud::synth::office_clouds::{fused_scan, fused_viewpoints, office_room};
use place_cloud::synth::DepthSensor;
use place_cloud::synth::{
    LabelledPlacement, LabellerTraits, Labelling, ObjectEntry, RoomType, SceneFile, SCENE_FORMAT,
};
use proptest::prelude::*;
use rand::Rng as _;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

// ---------------------------------------------------------------- scene files

fn traits() -> LabellerTraits {
    LabellerTraits {
        right_handed: true,
        position_noise: 0.03,
        yaw_noise: 0.1,
        books: "desk".into(),
        laptop: "desk".into(),
    }
}

fn placement(category: Category, instance: usize, p: [f32; 3]) -> LabelledPlacement {
    LabelledPlacement {
        category,
        instance,
        position: p,
        yaw: 0.0,
        furniture: None,
        support: if p[2] == 0.0 { "floor" } else { "top" }.into(),
        rule: "test/hand_written".into(),
    }
}

/// An office scene.json (world frame) with two labellers; the scan is `scan.ply`.
fn office_scene(
    name: &str,
    seed: u64,
    world_from_scan: [f64; 16],
    desk: ([f32; 2], f32),
) -> SceneFile {
    let ([dx, dy], dh) = desk;
    let labelling = |labeller: usize, j: f32| Labelling {
        labeller,
        traits: traits(),
        placements: vec![
            placement(Category::Laptop, 0, [dx + j, dy - 0.05, dh]),
            placement(Category::Mouse, 0, [dx + 0.3 + j, dy - 0.15, dh]),
            placement(Category::Book, 0, [dx - 0.5, dy + 0.1 - j, dh]),
            placement(Category::Book, 1, [dx - 0.5 + j, dy - 0.15, dh]),
            placement(Category::Shoe, 0, [0.9 + j, 0.4, 0.0]),
        ],
    };
    SceneFile {
        format: SCENE_FORMAT.into(),
        name: name.into(),
        room_type: RoomType::Office,
        seed,
        scan: "scan.ply".into(),
        frames: vec![],
        world_from_scan,
        viewpoints: vec![],
        room_size: [4.0, 3.5],
        wall_height: 2.6,
        furniture: vec![],
        objects: vec![
            ObjectEntry {
                category: Category::Book,
                count: 2,
            },
            ObjectEntry {
                category: Category::Laptop,
                count: 1,
            },
            ObjectEntry {
                category: Category::Mouse,
                count: 1,
            },
            ObjectEntry {
                category: Category::Shoe,
                count: 1,
            },
        ],
        labellings: vec![labelling(0, 0.0), labelling(1, 0.06)],
    }
}

const IDENTITY: [f64; 16] = [
    1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];

/// Writes `value` as dir/scene.json beside a placeholder scan and loads it.
fn load_json(value: &Value) -> (Result<SceneFile, place_cloud::Error>, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scan.ply"), b"placeholder").unwrap();
    let path = dir.path().join("scene.json");
    std::fs::write(&path, serde_json::to_string_pretty(value).unwrap()).unwrap();
    (SceneFile::load(&path), dir)
}

fn valid_json() -> Value {
    serde_json::to_value(office_scene("office_00", 1, IDENTITY, ([1.3, 3.1], 0.74))).unwrap()
}

#[test]
fn loader_accepts_a_valid_scene() {
    let (r, _d) = load_json(&valid_json());
    let s = r.expect("a valid scene loads");
    assert_eq!(s.labellings.len(), 2);
    assert_eq!(s.objects.len(), 4);
    assert!((s.diagonal() - 4.0f32.hypot(3.5)).abs() < 1e-6);
}

#[test]
fn loader_rejects_each_malformed_variant_with_its_reason() {
    type Mutation = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Mutation, &str)> = vec![
        (
            "wrong type",
            Box::new(|v| v["objects"][0]["count"] = json!("two")),
            "line",
        ),
        (
            "unknown field",
            Box::new(|v| v["colour"] = json!(1)),
            "unknown field",
        ),
        (
            "wrong format",
            Box::new(|v| v["format"] = json!("place-cloud/scene@9")),
            "expected 'place-cloud/scene@1'",
        ),
        (
            "missing scan",
            Box::new(|v| v["scan"] = json!("gone.ply")),
            "gone.ply' is missing",
        ),
        (
            "scaled frame",
            Box::new(|v| v["world_from_scan"][0] = json!(2.0)),
            "not orthonormal",
        ),
        (
            "reflection",
            Box::new(|v| v["world_from_scan"][10] = json!(-1.0)),
            "reflection",
        ),
        (
            "projective row",
            Box::new(|v| v["world_from_scan"][14] = json!(0.5)),
            "last row",
        ),
        (
            "overflowing position",
            Box::new(|v| v["labellings"][1]["placements"][2]["position"][0] = json!(1e40)),
            // serde_json (float_roundtrip) refuses a float that overflows f32
            "number out of range at line",
        ),
        (
            "overflowing room size",
            Box::new(|v| v["room_size"][1] = json!(1e40)),
            "number out of range at line",
        ),
        (
            "missing placement",
            Box::new(|v| {
                v["labellings"][0]["placements"]
                    .as_array_mut()
                    .unwrap()
                    .remove(4);
            }),
            "labeller 0 places 4 of 5 object instances; missing shoe #0",
        ),
        (
            "instance out of range",
            Box::new(|v| v["labellings"][0]["placements"][1]["instance"] = json!(1)),
            "labeller 0: mouse #1 is placed, but objects lists 1 'mouse'",
        ),
        (
            "placed twice",
            Box::new(|v| v["labellings"][1]["placements"][3]["instance"] = json!(0)),
            "labeller 1: book #0 is placed twice",
        ),
        (
            "category not in the list",
            Box::new(|v| v["labellings"][0]["placements"][4]["category"] = json!("pan")),
            "'pan' is not in objects",
        ),
        (
            "count raised",
            Box::new(|v| v["objects"][3]["count"] = json!(2)),
            "places 5 of 6 object instances; missing shoe #1",
        ),
        (
            "zero count",
            Box::new(|v| v["objects"][3]["count"] = json!(0)),
            "has count 0",
        ),
        (
            "category twice",
            Box::new(|v| v["objects"][3]["category"] = json!("book")),
            "listed twice",
        ),
        (
            "zero labellings",
            Box::new(|v| v["labellings"] = json!([])),
            "no labellings",
        ),
        (
            "duplicate labeller",
            Box::new(|v| v["labellings"][1]["labeller"] = json!(0)),
            "labeller id 0 appears twice",
        ),
        (
            "furniture out of range",
            Box::new(|v| v["labellings"][0]["placements"][0]["furniture"] = json!(3)),
            "rests on furniture 3, but there are 0 pieces",
        ),
        (
            "empty object list",
            Box::new(|v| v["objects"] = json!([])),
            "object list is empty",
        ),
    ];
    for (what, mutate, expected) in cases {
        let mut v = valid_json();
        mutate(&mut v);
        let (r, dir) = load_json(&v);
        let msg = match r {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            msg.contains(expected),
            "{what}: message '{msg}' lacks '{expected}'"
        );
        let file = dir.path().join("scene.json");
        assert!(
            msg.contains(&file.display().to_string()),
            "{what}: message '{msg}' does not name the file"
        );
    }
    // Not JSON at all.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.json");
    std::fs::write(&path, "{ not json").unwrap();
    let msg = SceneFile::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("not a valid scene file") && msg.contains("line 1"),
        "{msg}"
    );
    // No file.
    let msg = SceneFile::load(&dir.path().join("absent.json"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("absent.json"), "{msg}");
}

// ---------------------------------------------------------------- matching, folds

fn brute_force(cost: &[Vec<f64>]) -> f64 {
    fn go(cost: &[Vec<f64>], row: usize, used: &mut Vec<bool>) -> f64 {
        if row == cost.len() {
            return 0.0;
        }
        let mut best = f64::INFINITY;
        for j in 0..used.len() {
            if !used[j] {
                used[j] = true;
                best = best.min(cost[row][j] + go(cost, row + 1, used));
                used[j] = false;
            }
        }
        best
    }
    go(cost, 0, &mut vec![false; cost[0].len()])
}

proptest! {
    #[test]
    fn hungarian_matches_brute_force(
        n in 1usize..=6,
        extra in 0usize..=2,
        seed in any::<u64>(),
        integer in any::<bool>(),
    ) {
        let m = (n + extra).min(7);
        let mut rng = place_cloud::rng::stream(seed, "test-hungarian", 0);
        let cost: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..m).map(|_| if integer {
                rng.random_range(0..4) as f64 // many ties
            } else {
                rng.random_range(-5.0..5.0)
            }).collect())
            .collect();
        let a = evaluation::hungarian(&cost);
        prop_assert_eq!(a.len(), n);
        let mut cols = a.clone();
        cols.sort();
        cols.dedup();
        prop_assert_eq!(cols.len(), n, "columns used twice: {:?}", a);
        prop_assert!(a.iter().all(|&j| j < m));
        let total: f64 = a.iter().enumerate().map(|(i, &j)| cost[i][j]).sum();
        prop_assert!((total - brute_force(&cost)).abs() < 1e-9, "{} vs {}", total, brute_force(&cost));
    }
}

#[test]
fn matching_swaps_instances_to_the_nearest_labels() {
    use place_cloud::math::Point3;
    let labelled = [Point3::new(0.0, 0.0, 0.7), Point3::new(3.0, 0.0, 0.0)];
    let predicted = [Point3::new(3.0, 0.4, 0.3), Point3::new(0.0, 0.3, 0.7)];
    let e = evaluation::match_category(&predicted, &labelled, 5.0, 2.6);
    assert!((e[0].location - 0.3).abs() < 1e-6 && e[0].height.abs() < 1e-6);
    assert!((e[1].location - 0.5).abs() < 1e-6 && (e[1].height - 0.3).abs() < 1e-6);
    assert!(e.iter().all(|x| !x.unplaced));
    // Nothing placed: both charged.
    let e = evaluation::match_category(&[], &labelled, 5.0, 2.6);
    assert!(e
        .iter()
        .all(|x| x.unplaced && x.location == 5.0 && x.height == 2.6));
}

#[test]
fn folds_are_deterministic_balanced_and_checked() {
    let mut types = vec![RoomType::Kitchen; 7];
    types.extend([RoomType::LivingRoom; 6]);
    types.extend([RoomType::Office; 7]);
    let a = evaluation::assign_folds(&types, 5, 3).unwrap();
    assert_eq!(a, evaluation::assign_folds(&types, 5, 3).unwrap());
    assert_ne!(a, evaluation::assign_folds(&types, 5, 4).unwrap());
    for f in 0..5 {
        let rooms: Vec<usize> = (0..20).filter(|&i| a[i] == f).collect();
        assert_eq!(rooms.len(), 4, "fold {f}: {rooms:?}");
        for t in RoomType::ALL {
            let n = rooms.iter().filter(|&&i| types[i] == t).count();
            assert!((1..=2).contains(&n), "fold {f} has {n} rooms of {t:?}");
        }
    }
    let e = evaluation::assign_folds(&types, 1, 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 2"), "{e}");
    let e = evaluation::assign_folds(&types[..3], 4, 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("only 3 rooms"), "{e}");
}

#[test]
fn metrics_on_hand_made_numbers() {
    use evaluation::Summary;
    let a = Summary::of(&[0.2, 0.4, 0.9]);
    assert!((a.mean - 0.5).abs() < 1e-12);
    // sd = sqrt(((0.3)^2 + (0.1)^2 + (0.4)^2) / 2) = sqrt(0.13); se = sd / sqrt(3).
    assert!((a.stderr - (0.13f64 / 3.0).sqrt()).abs() < 1e-12);
    let b = Summary::of(&[1.0, 1.0]);
    assert_eq!((b.mean, b.stderr, b.n), (1.0, 0.0, 2));
    let avg = Summary::average(&[a, b]);
    assert!((avg.mean - 0.75).abs() < 1e-12);
    assert!((avg.stderr - a.stderr / 2.0).abs() < 1e-12);
    assert_eq!(avg.n, 5);
}

// ---------------------------------------------------------------- test-only methods

/// Places every instance at the candidate nearest the centroid of the candidates whose
/// height is within 5 cm of a target height: the mean training height of the category
/// (`learned`) or the floor.
struct HeightCentre {
    learned: bool,
}

struct HeightCentrePlacer {
    name: &'static str,
    heights: BTreeMap<Category, f32>,
}

impl MethodSettings for HeightCentre {
    fn name(&self) -> &'static str {
        if self.learned {
            "test-height"
        } else {
            "test-floor"
        }
    }
    fn fit(&self, examples: &[Example<'_>], _seed: u64) -> place_cloud::Result<Box<dyn Placer>> {
        let mut sums: BTreeMap<Category, (f32, usize)> = BTreeMap::new();
        if self.learned {
            for e in examples {
                for o in e.arrangement {
                    let s = sums.entry(o.category).or_default();
                    s.0 += o.position.z;
                    s.1 += 1;
                }
            }
        }
        Ok(Box::new(HeightCentrePlacer {
            name: self.name(),
            heights: sums
                .into_iter()
                .map(|(c, (s, n))| (c, s / n as f32))
                .collect(),
        }))
    }
}

fn placed(category: Category, instance: usize, c: Option<&Candidate>) -> Placement {
    Placement {
        category,
        instance,
        outcome: match c {
            Some(c) => Outcome::Placed {
                position: c.position,
                yaw: c.yaw,
                surface: c.surface,
                confidence: 1.0,
            },
            None => Outcome::Unplaced {
                reason: "no candidate".into(),
            },
        },
    }
}

fn candidates(room: &RoomContext, c: Category) -> &[Candidate] {
    room.candidates(c).map_or(&[], |s| &s.candidates)
}

impl Placer for HeightCentrePlacer {
    fn name(&self) -> &'static str {
        self.name
    }
    fn place(
        &self,
        task: &PlacementTask<'_>,
        _run: place_cloud::rng::Stream,
    ) -> place_cloud::Result<Vec<Placement>> {
        let mut out = Vec::new();
        for r in task.request {
            let target = self.heights.get(&r.category).copied().unwrap_or(0.0);
            let all = candidates(task.room, r.category);
            let best_z = all
                .iter()
                .map(|c| (c.position.z - target).abs())
                .fold(f32::INFINITY, f32::min);
            let near: Vec<&Candidate> = all
                .iter()
                .filter(|c| (c.position.z - target).abs() < best_z + 0.05)
                .collect();
            let centre = near
                .iter()
                .fold(nalgebra::Vector3::zeros(), |a, c| a + c.position.coords)
                / near.len().max(1) as f32;
            let pick = near.iter().copied().min_by(|a, b| {
                (a.position.coords - centre)
                    .norm()
                    .total_cmp(&(b.position.coords - centre).norm())
            });
            for i in 0..r.count {
                out.push(placed(r.category, i, pick));
            }
        }
        Ok(out)
    }
}

/// Places every instance at a uniformly random candidate (uses the task's rng).
struct RandomCandidate;

impl MethodSettings for RandomCandidate {
    fn name(&self) -> &'static str {
        "test-random"
    }
    fn fit(&self, _: &[Example<'_>], _seed: u64) -> place_cloud::Result<Box<dyn Placer>> {
        Ok(Box::new(RandomCandidate))
    }
}

impl Placer for RandomCandidate {
    fn name(&self) -> &'static str {
        "test-random"
    }
    fn place(
        &self,
        task: &PlacementTask<'_>,
        run: place_cloud::rng::Stream,
    ) -> place_cloud::Result<Vec<Placement>> {
        let mut rng = run.rng();
        let mut out = Vec::new();
        for r in task.request {
            let all = candidates(task.room, r.category);
            for i in 0..r.count {
                let c = (!all.is_empty()).then(|| &all[rng.random_range(0..all.len())]);
                out.push(placed(r.category, i, c));
            }
        }
        Ok(out)
    }
}

// ---------------------------------------------------------------- tiny benchmark

/// Writes the tiny benchmark into `dir`: three generated offices, each scanned at
/// 160 x 120 from five viewpoints, with the hand-written two-labeller scene.json.
fn write_tiny_benchmark(dir: &Path) {
    for (k, seed) in [11u64, 12, 13].into_iter().enumerate() {
        let name = format!("office_{k:02}");
        let room_dir = dir.join(&name);
        std::fs::create_dir_all(&room_dir).unwrap();
        let room = office_room(seed);
        let mut sensor = DepthSensor::kinect(160, 120);
        sensor.noise_a /= 4.0;
        sensor.noise_b /= 4.0;
        let views = fused_viewpoints(&room, seed);
        let cloud = fused_scan(&room, &sensor, &views, seed, 0.02);
        write_ply(
            &room_dir.join("scan.ply"),
            &cloud,
            PlyEncoding::BinaryLittleEndian,
        )
        .unwrap();
        let world_from_scan =
            place_cloud::math::row_major(&views[0].world_from_camera().to_homogeneous());
        let scene = office_scene(
            &name,
            seed,
            world_from_scan,
            (room.facts.desk_center, room.facts.desk_height),
        );
        std::fs::write(
            room_dir.join("scene.json"),
            serde_json::to_string_pretty(&scene).unwrap(),
        )
        .unwrap();
    }
}

/// The tiny benchmark, written and loaded once for every test that needs it.
fn tiny_benchmark() -> &'static (tempfile::TempDir, Dataset, f64) {
    static BENCH: OnceLock<(tempfile::TempDir, Dataset, f64)> = OnceLock::new();
    BENCH.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        write_tiny_benchmark(dir.path());
        let clock = std::time::Instant::now();
        let dataset = evaluation::load_benchmark(dir.path(), &place_cloud::Silent).unwrap();
        let ms = clock.elapsed().as_secs_f64() * 1e3;
        (dir, dataset, ms)
    })
}

fn settings(folds: usize) -> EvalSettings {
    EvalSettings {
        folds,
        scenarios: Scenario::ALL.to_vec(),
        seed: 5,
    }
}

/// The csv row's (mean, n) for a scenario, method, category and metric.
fn cell(csv: &str, scenario: &str, method: &str, category: &str, metric: &str) -> (f64, usize) {
    let row = csv
        .lines()
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|f| f[..4] == [scenario, method, category, metric])
        .unwrap_or_else(|| panic!("no row {scenario},{method},{category},{metric} in\n{csv}"));
    (row[4].parse().unwrap(), row[6].parse().unwrap())
}

#[test]
fn labels_convert_into_the_perceived_canonical_frame() {
    let (_, data, _) = tiny_benchmark();
    assert_eq!(data.rooms.len(), 3);
    for room in &data.rooms {
        for arrangement in &room.labellings {
            for o in arrangement {
                // Desk objects sit on a perceived table surface, shoes on the floor.
                let nearest = room
                    .context
                    .scene
                    .surfaces
                    .iter()
                    .map(|s| (s.height - o.position.z).abs())
                    .fold(f32::INFINITY, f32::min);
                assert!(
                    nearest < 0.04 || o.position.z.abs() < 0.04,
                    "{}: {:?} at z {} is on no surface",
                    room.name,
                    o.category,
                    o.position.z
                );
            }
        }
        // The canonical map keeps distances: laptop to shoe as in the world.
        let a = &room.labellings[0];
        let laptop = a.iter().find(|o| o.category == Category::Laptop).unwrap();
        let shoe = a.iter().find(|o| o.category == Category::Shoe).unwrap();
        let file = SceneFile::load(&room.scene_path).unwrap();
        let p = |c: Category| {
            let q = file.labellings[0]
                .placements
                .iter()
                .find(|p| p.category == c)
                .unwrap()
                .position;
            nalgebra::Vector3::new(q[0], q[1], q[2])
        };
        let world = (p(Category::Laptop) - p(Category::Shoe)).norm();
        assert!(((laptop.position - shoe.position).norm() - world).abs() < 1e-3);
    }
}

#[test]
fn end_to_end_eval_ranks_the_better_method_first_and_writes_table1() {
    let (_, data, load_ms) = tiny_benchmark();
    let good = HeightCentre { learned: true };
    let bad = HeightCentre { learned: false };
    let methods: Vec<&dyn MethodSettings> = vec![&good, &bad];
    let clock = std::time::Instant::now();
    let results = evaluation::evaluate(data, &methods, &settings(3), &place_cloud::Silent).unwrap();
    eprintln!(
        "tiny benchmark: load {:.0} ms, evaluate {:.1} ms",
        load_ms,
        clock.elapsed().as_secs_f64() * 1e3
    );
    let out = tempfile::tempdir().unwrap();
    let facts = evaluation::RunFacts::default();
    let written = evaluation::write_results(out.path(), &results, &facts).unwrap();
    assert_eq!(written.len(), 3);
    let csv = std::fs::read_to_string(out.path().join("table1.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(CSV_HEADER));
    assert_eq!(CSV_HEADER, "scenario,method,category,metric,mean,stderr,n");
    // 2 scenarios x 2 methods x 2 metrics x (4 categories + AVG).
    assert_eq!(lines.count(), 2 * 2 * 2 * 5);
    for scenario in ["new-objects", "empty-room"] {
        // new-objects: 3 rooms x 2 labellers x 2 books; empty-room: the same count.
        assert_eq!(
            cell(&csv, scenario, "test-height", "book", "location").1,
            12
        );
        assert_eq!(cell(&csv, scenario, "test-height", "AVG", "location").1, 30);
        for metric in ["location", "height"] {
            let g = cell(&csv, scenario, "test-height", "AVG", metric).0;
            let b = cell(&csv, scenario, "test-floor", "AVG", metric).0;
            assert!(
                g < b,
                "{scenario} {metric}: learned height {g} vs floor {b}"
            );
        }
        // Desk objects: the floor method is off by the desk height at least.
        let (h, _) = cell(&csv, scenario, "test-floor", "laptop", "height");
        assert!(h > 0.65, "floor method's laptop height error {h}");
        let (h, _) = cell(&csv, scenario, "test-height", "laptop", "height");
        assert!(h < 0.05, "learned method's laptop height error {h}");
        let (l, _) = cell(&csv, scenario, "test-height", "laptop", "location");
        assert!(l < 0.6, "learned method's laptop location error {l}");
    }
    // The placer contract check: the test methods put every instance of a category at
    // one candidate. New objects, floor method: only the 2 books of each of the 6 book
    // tasks collide (the given objects are on the desk). Empty room, floor method: all
    // 5 objects of each of the 3 rooms at the floor's centre.
    let block = |s: Scenario, m: &str| {
        results
            .results
            .iter()
            .find(|r| r.scenario == s && r.method == m)
            .unwrap()
    };
    let b = block(Scenario::NewObjects, "test-floor");
    assert_eq!((b.invalid, b.placed), (12, 30));
    let b = block(Scenario::EmptyRoom, "test-floor");
    assert_eq!((b.invalid, b.placed), (15, 15));
    for r in &results.results {
        assert_eq!(r.unplaced, 0, "{} {}", r.scenario.name(), r.method);
        let expected = if r.scenario == Scenario::NewObjects {
            3 * 2 * 4
        } else {
            3
        };
        assert_eq!(r.tasks, expected);
    }
    let md = std::fs::read_to_string(out.path().join("table1.md")).unwrap();
    for s in [
        "## Arranging new objects",
        "## Arranging empty rooms",
        "| category | test-height | test-floor |",
        "| **AVG** |",
        "±",
        "Unplaced instances",
        "overlapping another object: test-height: ",
    ] {
        assert!(md.contains(s), "table1.md lacks '{s}':\n{md}");
    }
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("eval.json")).unwrap())
            .unwrap();
    assert_eq!(json["settings"]["seed"], 5);
    assert_eq!(json["rooms"].as_array().unwrap().len(), 3);
    assert_eq!(json["unplaced"].as_array().unwrap().len(), 4);
}

#[test]
fn eval_is_the_same_for_one_and_two_threads() {
    let (_, data, _) = tiny_benchmark();
    let random = RandomCandidate;
    let good = HeightCentre { learned: true };
    let methods: Vec<&dyn MethodSettings> = vec![&random, &good];
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let r =
                evaluation::evaluate(data, &methods, &settings(3), &place_cloud::Silent).unwrap();
            (evaluation::csv(&r), r.folds.clone())
        })
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one, two);
    // The random method really is random: another seed gives other numbers.
    let other = evaluation::evaluate(
        data,
        &methods,
        &EvalSettings {
            seed: 6,
            ..settings(3)
        },
        &place_cloud::Silent,
    )
    .unwrap();
    assert_ne!(evaluation::csv(&other), one.0);
    // A scenario run alone gives the same rows as in a run of both.
    let alone = evaluation::evaluate(
        data,
        &methods,
        &EvalSettings {
            scenarios: vec![Scenario::EmptyRoom],
            ..settings(3)
        },
        &place_cloud::Silent,
    )
    .unwrap();
    let rows = |csv: &str| -> Vec<String> {
        csv.lines()
            .filter(|l| l.starts_with("empty-room,"))
            .map(String::from)
            .collect()
    };
    let alone = rows(&evaluation::csv(&alone));
    assert_eq!(alone.len(), 2 * 2 * 5);
    assert_eq!(alone, rows(&one.0));
}

// ---------------------------------------------------------------- command line

fn eval_cli(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_place-cloud"))
        .arg("eval")
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    (out.status.code() == Some(2), err)
}

fn tiny_dir() -> PathBuf {
    tiny_benchmark().0.path().to_path_buf()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn eval_command_rejects_bad_flags_helpfully() {
    let dir = tiny_dir();
    let out = tempfile::tempdir().unwrap();
    let res = out.path().join("res");
    let base = |extra: &[&str]| {
        let mut a = vec![s(&dir), "--out", s(&res)];
        a.extend_from_slice(extra);
        eval_cli(&a)
    };
    let (usage, err) = base(&["--folds", "1"]);
    assert!(
        usage && err.contains("--folds: ") && err.contains("at least 2 folds, got 1"),
        "{err}"
    );
    let (usage, err) = base(&["--folds", "4"]);
    assert!(usage && err.contains("only 3 rooms"), "{err}");
    let (usage, err) = base(&["--folds", "3", "--scenario", "kitchen-sink"]);
    assert!(
        usage && err.contains("new-objects, empty-room or both"),
        "{err}"
    );
    let (usage, err) = base(&["--folds", "3", "--methods", "open,telepathy"]);
    assert!(
        usage && err.contains("unknown method") && err.contains("known methods:"),
        "{err}"
    );
    let missing = out.path().join("no_such_benchmark");
    let (usage, err) = eval_cli(&[s(&missing), "--out", s(&res)]);
    assert!(usage && err.contains("no_such_benchmark"), "{err}");
    assert!(!res.exists(), "a failed eval left {}", res.display());
}

#[test]
fn benchmark_folder_follows_index_json_and_skips_a_bad_room() {
    let src = tiny_dir();
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("office_00");
    std::fs::create_dir_all(&good).unwrap();
    for f in ["scan.ply", "scene.json"] {
        std::fs::copy(src.join("office_00").join(f), good.join(f)).unwrap();
    }
    let bad = dir.path().join("office_01");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(bad.join("scene.json"), "{ \"format\": ").unwrap();
    // Without index.json: every */scene.json, sorted; the bad one is reported, not fatal.
    let paths = evaluation::scene_paths(dir.path()).unwrap();
    assert_eq!(paths, vec![good.join("scene.json"), bad.join("scene.json")]);
    let hidden = place_cloud::Silent;
    // The progress hears one step per room tried, the bad one included.
    let steps = std::sync::atomic::AtomicU64::new(0);
    struct Steps<'a>(&'a std::sync::atomic::AtomicU64);
    impl place_cloud::Progress for Steps<'_> {
        fn advance(&self, n: u64) {
            self.0.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
        }
    }
    let data = evaluation::load_benchmark(dir.path(), &Steps(&steps)).unwrap();
    assert_eq!(steps.into_inner(), 2);
    assert_eq!(data.rooms.len(), 1);
    assert_eq!(data.rooms[0].name, "office_00");
    assert_eq!(data.skipped.len(), 1);
    assert!(data.skipped[0].0.ends_with("office_01/scene.json"));
    assert!(
        data.skipped[0].1.contains("not a valid scene file"),
        "{:?}",
        data.skipped
    );
    // index.json decides which rooms, in its order; a listed room that is absent fails.
    std::fs::write(
        dir.path().join("index.json"),
        r#"{"rooms": [{"name": "office_00"}]}"#,
    )
    .unwrap();
    assert_eq!(
        evaluation::scene_paths(dir.path()).unwrap(),
        vec![good.join("scene.json")]
    );
    std::fs::write(dir.path().join("index.json"), r#"{"rooms": ["office_01"]}"#).unwrap();
    let e = evaluation::load_benchmark(dir.path(), &hidden)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("office_01") && e.contains("not a valid scene file"),
        "{e}"
    );
    std::fs::write(dir.path().join("index.json"), r#"{"roomz": []}"#).unwrap();
    let e = evaluation::scene_paths(dir.path()).unwrap_err().to_string();
    assert!(e.contains("index.json") && e.contains("rooms"), "{e}");
}

/// Not a test: writes the tiny benchmark to `$PLACE_CLOUD_TINY_BENCH` for trying the
/// `eval` command by hand (`cargo test --test tests write_tiny -- --ignored`).
#[test]
#[ignore]
fn write_tiny_benchmark_for_manual_runs() {
    let dir =
        PathBuf::from(std::env::var("PLACE_CLOUD_TINY_BENCH").expect("set PLACE_CLOUD_TINY_BENCH"));
    std::fs::create_dir_all(&dir).unwrap();
    write_tiny_benchmark(&dir);
}

#[test]
fn contract_check_flags_off_candidate_and_overlapping_placements() {
    let (_, data, _) = tiny_benchmark();
    let room = &data.rooms[0];
    let c = candidates(&room.context, Category::Laptop)[0];
    let at = |p: place_cloud::math::Point3| Placement {
        category: Category::Laptop,
        instance: 0,
        outcome: Outcome::Placed {
            position: p,
            yaw: c.yaw,
            surface: c.surface,
            confidence: 1.0,
        },
    };
    let check = |given: &[place_cloud::placement::PlacedObject], p: &[Placement]| {
        evaluation::invalid_placements(&room.context, &room.candidate_index, given, p)
    };
    assert_eq!(check(&[], &[at(c.position)]), 0);
    // Half the 0.05 m lattice spacing: off every candidate (a whole spacing may land
    // on the next candidate).
    let shifted = c.position + nalgebra::Vector3::new(0.025, 0.0, 0.0);
    assert_eq!(check(&[], &[at(shifted)]), 1);
    let mut on_top = room.labellings[0][0];
    on_top.position = c.position;
    assert_eq!(check(&[on_top], &[at(c.position)]), 1);
    let unplaced = Placement {
        category: Category::Laptop,
        instance: 0,
        outcome: Outcome::Unplaced {
            reason: "none".into(),
        },
    };
    assert_eq!(check(&[on_top], &[unplaced]), 0);
}

/// Fails whenever a shoe is requested; otherwise as the learned height method.
struct ShoeAllergic(HeightCentre);

impl MethodSettings for ShoeAllergic {
    fn name(&self) -> &'static str {
        "test-noshoe"
    }
    fn fit(&self, examples: &[Example<'_>], seed: u64) -> place_cloud::Result<Box<dyn Placer>> {
        Ok(Box::new(ShoeAllergicPlacer(self.0.fit(examples, seed)?)))
    }
}

struct ShoeAllergicPlacer(Box<dyn Placer>);

impl Placer for ShoeAllergicPlacer {
    fn name(&self) -> &'static str {
        "test-noshoe"
    }
    fn place(
        &self,
        task: &PlacementTask<'_>,
        run: place_cloud::rng::Stream,
    ) -> place_cloud::Result<Vec<Placement>> {
        if task.request.iter().any(|r| r.category == Category::Shoe) {
            return Err(place_cloud::Error::invalid("shoe", "no shoes here"));
        }
        self.0.place(task, run)
    }
}

#[test]
fn a_method_failing_on_a_task_is_charged_and_reported() {
    let (_, data, _) = tiny_benchmark();
    let m = ShoeAllergic(HeightCentre { learned: true });
    let methods: Vec<&dyn MethodSettings> = vec![&m];
    let r = evaluation::evaluate(data, &methods, &settings(3), &place_cloud::Silent).unwrap();
    let new = &r.results[0];
    assert_eq!((new.failed_tasks, new.tasks), (6, 24));
    assert!(new
        .first_failure
        .as_deref()
        .unwrap()
        .contains("no shoes here"));
    let shoe = new
        .categories
        .iter()
        .find(|c| c.category == Category::Shoe)
        .unwrap();
    assert_eq!(shoe.unplaced, 6);
    assert!((shoe.location.mean - 4.0f64.hypot(3.5)).abs() < 1e-5);
    assert!((shoe.height.mean - 2.6).abs() < 1e-5);
    let empty = &r.results[1];
    assert_eq!(
        (empty.failed_tasks, empty.unplaced, empty.instances),
        (3, 30, 30)
    );
    let md = evaluation::markdown(&r);
    assert!(
        md.contains("**test-noshoe failed on 6 of 24 tasks**"),
        "{md}"
    );
}

#[test]
fn eval_command_runs_the_baselines_on_the_tiny_benchmark() {
    let dir = tiny_dir();
    let out = tempfile::tempdir().unwrap();
    let res = out.path().join("results");
    let run = Command::new(env!("CARGO_BIN_EXE_place-cloud"))
        .args(["eval", s(&dir), "--folds", "3", "--methods", "open,height"])
        .args(["--scenario", "new-objects", "--seed", "2", "--out", s(&res)])
        .output()
        .unwrap();
    let (so, se) = (
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr),
    );
    assert!(run.status.success(), "eval failed:\n{se}\n{so}");
    assert!(
        so.contains("new-objects  height") && so.contains("3 rooms, 3 folds"),
        "{so}"
    );
    let csv = std::fs::read_to_string(res.join("table1.csv")).unwrap();
    assert!(csv.starts_with(&format!("{CSV_HEADER}\n")));
    // 1 scenario x 2 methods x 2 metrics x (4 categories + AVG).
    assert_eq!(csv.lines().count(), 1 + 20);
    let open = cell(&csv, "new-objects", "open", "AVG", "height").0;
    let height = cell(&csv, "new-objects", "height", "AVG", "height").0;
    assert!(
        height < open,
        "height preference {height} vs open area {open}"
    );
    assert!(res.join("table1.md").is_file() && res.join("eval.json").is_file());
}

/// A human-context method beats a baseline: on the tiny benchmark (3 offices, 3
/// folds, new objects), `dp` with the shipped model has an average location error at
/// least 0.5 m below the `open` baseline's, and places every instance validly.
#[test]
fn dp_beats_the_open_area_baseline_on_new_objects() {
    use place_cloud::placement::human::default_model;
    use place_cloud::placement::{HumanContext, Variant};
    let (_, data, _) = tiny_benchmark();
    let model = std::sync::Arc::new(default_model(Variant::Dp));
    let dp = HumanContext::with_model(Variant::Dp, model);
    let open = Method::Open.settings();
    let methods: Vec<&dyn MethodSettings> = vec![&*open, &dp];
    let clock = std::time::Instant::now();
    let settings = EvalSettings {
        folds: 3,
        scenarios: vec![Scenario::NewObjects],
        seed: 5,
    };
    let results = evaluation::evaluate(data, &methods, &settings, &place_cloud::Silent).unwrap();
    let block = |m: &str| results.results.iter().find(|r| r.method == m).unwrap();
    let (o, d) = (block("open"), block("dp"));
    eprintln!(
        "tiny benchmark, new objects, {:.1} s: location AVG open {:.3} +- {:.3}, \
         dp {:.3} +- {:.3} m; dp placed {} of {} ({} invalid)",
        clock.elapsed().as_secs_f64(),
        o.location_avg.mean,
        o.location_avg.stderr,
        d.location_avg.mean,
        d.location_avg.stderr,
        d.placed,
        d.instances,
        d.invalid
    );
    assert_eq!((d.unplaced, d.invalid, d.failed_tasks), (0, 0, 0));
    assert!(
        d.location_avg.mean < o.location_avg.mean - 0.5,
        "dp {} m vs open {} m",
        d.location_avg.mean,
        o.location_avg.mean
    );
}
