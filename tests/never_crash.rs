//! The main job never crashes (issue 12): any scan, object list and seed gives an
//! arrangement, every object placed validly or unplaced with a reason. Small rooms of
//! boxes scanned by the generator's virtual Kinect cover no floor, only a floor, one
//! surface, no candidate poses and no candidates; a regression test rebuilds the
//! single office view that once panicked in `HumanPlacer::finish`.

use place_cloud::cloud::{Layout, PointCloud};
use place_cloud::job::FittedMethod;
use place_cloud::math::{Point3, Vector3};
use place_cloud::objects::{find_sized_candidates, CandidateSettings, Category, ObjectRequest};
use place_cloud::placement::{Method, Outcome, PlacementTask, RoomContext};
use place_cloud::scene::OrientedBox;
use place_cloud::synth::office_clouds::write_depth_png;
use place_cloud::synth::{scan, DepthSensor, Part, PartKind, Room, Viewpoint};
use place_cloud::{Perception, PerceptionConfig};
use proptest::prelude::*;
use std::process::Command;

/// A box resting on z = `z0`: centre (x, y), size (w, d, h).
pub(crate) fn solid(kind: PartKind, x: f32, y: f32, z0: f32, size: [f32; 3]) -> Part {
    Part {
        kind,
        shape: OrientedBox::new(
            Point3::new(x, y, z0),
            0.0,
            Vector3::new(size[0], size[1], size[2]),
        ),
    }
}

/// A room of `parts` (plus a floor slab when `floor`) inside [0, 5] x [0, 5].
pub(crate) fn room(parts: Vec<Part>, floor: bool) -> Room {
    let mut all = parts;
    if floor {
        all.push(solid(PartKind::Floor, 2.5, 2.5, -0.1, [5.0, 5.0, 0.1]));
    }
    all.push(solid(PartKind::Wall, 2.5, 5.05, 0.0, [5.0, 0.1, 2.6]));
    Room::from_parts("office", [5.0, 5.0], 2.6, all)
}

/// One organised view of `room` from `eye` looking at `target`, in the camera frame.
pub(crate) fn view(room: &Room, eye: [f32; 3], target: [f32; 3], w: u32, h: u32) -> PointCloud {
    let sensor = DepthSensor::kinect(w, h);
    let frame = scan(
        room,
        &sensor,
        &Viewpoint { eye, target },
        &mut place_cloud::rng::stream(3, "never-crash-scan", 0),
    );
    let pts = frame.points(&sensor);
    let mut cloud = PointCloud::from_points(pts.iter().map(|p| p.1).collect());
    cloud.colors = Some(pts.iter().map(|p| p.2).collect());
    cloud.layout = Layout::Organised {
        width: w,
        height: h,
        pixels: pts.iter().map(|p| p.0).collect(),
    };
    cloud.sensor_origin = Some(Point3::origin());
    cloud
}

/// Perceives `cloud`, places `request` with `dp` and checks the arrangement.
fn arrange_and_check(
    cloud: &PointCloud,
    request: &[ObjectRequest],
    seed: u64,
) -> Option<place_cloud::placement::Arrangement> {
    arrange_and_check_with(Method::Dp, cloud, request, seed).map(|(a, _)| a)
}

/// Perceives `cloud`, places `request` with `method` and checks the arrangement: one
/// placement per instance, each placed box on a candidate of its category, no two
/// overlapping, each unplaced one with a reason. Also gives the sensor's position in
/// the canonical frame.
fn arrange_and_check_with(
    method: Method,
    cloud: &PointCloud,
    request: &[ObjectRequest],
    seed: u64,
) -> Option<(place_cloud::placement::Arrangement, Option<Point3>)> {
    let config = PerceptionConfig {
        seed,
        ..PerceptionConfig::default()
    };
    let scene = match Perception::new(&config).unwrap().run(cloud) {
        Ok(s) => s,
        // A scan perception refuses (too few points, no plane) is a clean error.
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return None;
        }
    };
    let catalogue = place_cloud::objects::Catalogue::default();
    let mut sized: Vec<(Category, Vector3)> = Vec::new();
    for r in request {
        if !sized.iter().any(|(c, _)| *c == r.category) {
            sized.push((r.category, catalogue.size_of(r)));
        }
    }
    let sets = find_sized_candidates(
        &scene.surfaces,
        &scene.voxels,
        &sized,
        &CandidateSettings::default(),
    )
    .expect("candidates");
    let sensor = scene.sensor;
    let room = RoomContext {
        name: "generated view".into(),
        scene,
        candidate_sets: sets,
    };
    let task = PlacementTask {
        room: &room,
        given: &[],
        request,
    };
    let method = FittedMethod::fit(method, None, &[], seed).expect("no training needed");
    let run = place_cloud::rng::Stream::root(seed).child("arrange", 0);
    let arr = method.arrange(&task, run).expect("an arrangement");
    let instances: usize = request.iter().map(|r| r.count).sum();
    assert_eq!(arr.placements.len(), instances);
    let mut boxes: Vec<OrientedBox> = Vec::new();
    for p in &arr.placements {
        match &p.outcome {
            Outcome::Placed { position, yaw, .. } => {
                let set = room.candidates(p.category).expect("a candidate set");
                assert!(
                    set.candidates
                        .iter()
                        .any(|c| (c.position - position).norm() < 1e-6 && c.yaw == *yaw),
                    "{} placed off its candidates",
                    p.category.name()
                );
                let b = OrientedBox::new(*position, *yaw, set.size);
                for other in &boxes {
                    assert!(!b.overlaps(other), "{} overlaps another", p.category.name());
                }
                boxes.push(b);
            }
            Outcome::Unplaced { reason } => assert!(!reason.is_empty()),
        }
    }
    Some((arr, sensor))
}

fn requests(cats: &[(Category, usize)]) -> Vec<ObjectRequest> {
    cats.iter()
        .map(|&(category, count)| ObjectRequest {
            category,
            count,
            size: None,
            typical: None,
            name: None,
        })
        .collect()
}

const DESK_SET: [(Category, usize); 6] = [
    (Category::Laptop, 1),
    (Category::Keyboard, 1),
    (Category::Monitor, 1),
    (Category::Mouse, 1),
    (Category::Book, 1),
    (Category::Shoe, 1),
];

/// The single office frame that panicked (`index out of bounds: the len is 0` in
/// `HumanPlacer::finish`): two desks at 0.73 m, seats at 0.52 m, a 1.16 m cabinet,
/// seen from 1.73 m. The main job must exit 0 and account for every object.
#[test]
fn a_single_office_view_with_two_desks_gives_an_arrangement() {
    let parts = vec![
        solid(PartKind::Desk, 1.3, 3.6, 0.0, [1.4, 0.7, 0.73]),
        solid(PartKind::Desk, 3.2, 3.6, 0.0, [1.4, 0.7, 0.73]),
        solid(PartKind::Chair, 1.3, 2.8, 0.0, [0.5, 0.5, 0.52]),
        solid(PartKind::Chair, 3.2, 2.8, 0.0, [0.5, 0.5, 0.52]),
        solid(PartKind::Bookcase, 4.6, 2.0, 0.0, [0.5, 1.0, 1.16]),
    ];
    let room = room(parts, true);
    let sensor = DepthSensor::kinect(320, 240);
    let frame = scan(
        &room,
        &sensor,
        &Viewpoint {
            eye: [2.3, 0.3, 1.73],
            target: [2.3, 3.4, 0.5],
        },
        &mut place_cloud::rng::stream(5, "never-crash-scan", 1),
    );
    let dir = tempfile::tempdir().unwrap();
    let depth = dir.path().join("office_view_depth.png");
    write_depth_png(&depth, &frame, 0.001).unwrap();
    let intr = dir.path().join("intrinsics.json");
    std::fs::write(
        &intr,
        format!(
            "{{\"fx\": {}, \"fy\": {}, \"cx\": {}, \"cy\": {}, \"depth_scale\": 0.001}}",
            sensor.fx, sensor.fy, sensor.cx, sensor.cy
        ),
    )
    .unwrap();
    for seed in ["0", "3"] {
        let out = Command::new(env!("CARGO_BIN_EXE_place-cloud"))
            .args([
                depth.to_str().unwrap(),
                "--intrinsics",
                intr.to_str().unwrap(),
            ])
            .args(["--objects", "laptop,keyboard,monitor,mouse,book,shoe"])
            .args(["--seed", seed, "--json"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "seed {seed}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let objects = v["objects"].as_array().unwrap();
        assert_eq!(objects.len(), 6);
        for o in objects {
            if o["placed"] == true {
                assert!(o["position"].is_array(), "{o}");
            } else {
                assert!(o["reason"].as_str().is_some_and(|r| !r.is_empty()), "{o}");
            }
        }
        // The desks are seen: the desk objects are placed, not all refused.
        let placed = objects.iter().filter(|o| o["placed"] == true).count();
        assert!(placed >= 4, "seed {seed}: only {placed} of 6 placed: {v}");
    }
}

/// A 1.6 x 1.0 m table, 0.75 m high, seen from 1.4 m up and 1 m back, with no floor in
/// view.
fn tabletop_view() -> PointCloud {
    let parts = vec![solid(PartKind::Desk, 2.5, 2.5, 0.0, [1.6, 1.0, 0.75])];
    view(
        &room(parts, false),
        [2.5, 1.6, 1.4],
        [2.5, 2.6, 0.75],
        160,
        120,
    )
}

/// A tabletop view with no floor: no candidate poses (standing needs floor), one
/// surface; every object still gets a place on the table or a reason.
#[test]
fn a_tabletop_view_with_no_poses_gives_an_arrangement() {
    let cloud = tabletop_view();
    let arr = arrange_and_check(&cloud, &requests(&DESK_SET), 0).expect("perceived");
    assert_eq!(arr.pose_candidates, 0, "the case of no candidate poses");
    let placed = arr
        .placements
        .iter()
        .filter(|p| matches!(p.outcome, Outcome::Placed { .. }))
        .count();
    assert!(
        placed >= 3,
        "the table takes some desk objects: {:?}",
        arr.placements
    );
    assert!(arr
        .warnings
        .iter()
        .any(|w| w.contains("no place where a person")));
}

/// The same tabletop view with `human`: with no pose, the person who held the sensor
/// is the context, so every object goes to the table's near half (the table's centre
/// is 0.9 m from the sensor, horizontally; its near edge 0.4 m). Fails when the
/// objects go to the most open stretch instead (which put the phone 0.96 m away).
#[test]
fn a_tabletop_view_with_no_poses_puts_things_in_front_of_the_viewer() {
    let cloud = tabletop_view();
    let request = requests(&[
        (Category::Mouse, 1),
        (Category::Phone, 1),
        (Category::Book, 1),
        (Category::Pen, 1),
    ]);
    let (arr, sensor) =
        arrange_and_check_with(Method::Human, &cloud, &request, 0).expect("perceived");
    let sensor = sensor.expect("a single view knows its sensor");
    assert_eq!(arr.pose_candidates, 0);
    let mut placed = 0;
    for p in &arr.placements {
        if let Outcome::Placed { position, .. } = &p.outcome {
            let d = (position.x - sensor.x).hypot(position.y - sensor.y);
            assert!(d < 0.9, "{} {d:.2} m from the sensor", p.category.name());
            placed += 1;
        }
    }
    assert_eq!(placed, 4, "{:?}", arr.placements);
    assert!(arr
        .warnings
        .iter()
        .any(|w| w.contains("where the sensor was held")));
}

/// Only a floor: no seats, no tables; desk objects have candidates only there.
#[test]
fn a_bare_floor_gives_an_arrangement() {
    let cloud = view(
        &room(Vec::new(), true),
        [2.5, 0.5, 1.5],
        [2.5, 3.0, 0.0],
        160,
        120,
    );
    arrange_and_check(&cloud, &requests(&DESK_SET), 1).expect("perceived");
}

/// A request nothing can take: a thousand TVs in a small view.
#[test]
fn every_object_unplaceable_gives_an_arrangement() {
    let parts = vec![solid(PartKind::Desk, 2.5, 2.5, 0.0, [0.6, 0.5, 0.75])];
    let cloud = view(
        &room(parts, false),
        [2.5, 1.8, 1.3],
        [2.5, 2.5, 0.75],
        160,
        120,
    );
    let arr = arrange_and_check(
        &cloud,
        &requests(&[(Category::Tv, 40), (Category::FloorLight, 3)]),
        2,
    )
    .expect("perceived");
    let unplaced = arr
        .placements
        .iter()
        .filter(|p| matches!(p.outcome, Outcome::Unplaced { .. }))
        .count();
    assert!(unplaced >= 40, "{unplaced} of 43 unplaced");
}

fn category() -> impl Strategy<Value = Category> {
    (0usize..19).prop_map(|k| Category::ALL[k])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    /// Random small scenes: 0-3 boxes of random heights (seats, tables, shelves),
    /// with or without a floor, seen from a random height; random requests and seeds.
    #[test]
    fn random_small_scenes_never_crash(
        floor in any::<bool>(),
        boxes in prop::collection::vec((0.8f32..4.2, 2.0f32..4.0, 0.2f32..1.4, 0.3f32..1.6), 0..4),
        eye_z in 0.6f32..2.0,
        cats in prop::collection::vec((category(), 1usize..3), 1..5),
        seed in 0u64..1000,
    ) {
        let parts = boxes
            .iter()
            .map(|&(x, y, h, w)| solid(PartKind::Desk, x, y, 0.0, [w, 0.6, h]))
            .collect();
        let cloud = view(&room(parts, floor), [2.5, 0.4, eye_z], [2.5, 3.0, 0.4], 96, 72);
        // dp on even seeds, the default `human` on odd ones.
        let method = if seed % 2 == 0 { Method::Dp } else { Method::Human };
        arrange_and_check_with(method, &cloud, &requests(&cats), seed);
    }
}
