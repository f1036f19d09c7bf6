//! The baselines (SPEC 4) on real perceived rooms: the generated office scan
//! `clouds/office_small.ply` (its furniture known from its scene.json) and PCL's
//! office1 scan, with hand-made training arrangements.

use nalgebra::{Matrix4, Vector4};
use place_cloud::math::{Point3, Vector3};
use place_cloud::objects::{
    find_all_candidates, CandidateSettings, Catalogue, Category, ObjectRequest,
};
use place_cloud::placement::room_frame::RoomFrame;
use place_cloud::placement::{
    self, Example, Method, Outcome, PlacedObject, Placement, PlacementTask, RoomContext,
};
use place_cloud::scene::SurfaceKind;
use place_cloud::{Perception, Scene};
use std::f32::consts::PI;
use std::sync::OnceLock;

use crate::util::repo_cloud;

/// A perceived room and the map from its generator's world frame to canonical.
struct Fixture {
    room: RoomContext,
    canonical_from_world: Matrix4<f64>,
}

impl Fixture {
    fn new(name: &str, scene: Scene, canonical_from_world: Matrix4<f64>) -> Fixture {
        let t = std::time::Instant::now();
        let sets = find_all_candidates(
            &scene.surfaces,
            &scene.voxels,
            &Catalogue::default(),
            &Category::ALL,
            &CandidateSettings::default(),
        )
        .unwrap();
        eprintln!(
            "{name}: candidates of 19 categories in {:.0} ms",
            t.elapsed().as_secs_f64() * 1e3
        );
        Fixture {
            room: RoomContext {
                name: name.into(),
                scene,
                candidate_sets: sets,
            },
            canonical_from_world,
        }
    }

    /// An object given in world coordinates (bottom centre, yaw), canonical frame.
    fn object(
        &self,
        cat: Category,
        instance: usize,
        x: f64,
        y: f64,
        z: f64,
        yaw: f64,
    ) -> PlacedObject {
        let m = &self.canonical_from_world;
        let p = m * Vector4::new(x, y, z, 1.0);
        let dir = m * Vector4::new(1.0, 0.0, 0.0, 0.0);
        PlacedObject {
            category: cat,
            instance,
            position: Point3::new(p.x as f32, p.y as f32, p.z as f32),
            yaw: (yaw + dir.y.atan2(dir.x)) as f32,
            size: cat.info().size,
        }
    }

    /// Canonical (x, y, z) back to the world frame.
    fn to_world(&self, p: &Point3) -> [f64; 3] {
        let inv = self.canonical_from_world.try_inverse().unwrap();
        let w = inv * Vector4::new(p.x as f64, p.y as f64, p.z as f64, 1.0);
        [w.x, w.y, w.z]
    }
}

fn office_small() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let facts: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(repo_cloud("office_small.scene.json")).unwrap(),
        )
        .unwrap();
        let w: Vec<f64> = facts["world_from_cloud"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let world_from_cloud = Matrix4::from_row_slice(&w);
        let raw = place_cloud::cloud::read_ply(&repo_cloud("office_small.ply")).unwrap();
        let scene = Perception::new(&Default::default())
            .unwrap()
            .run(&raw)
            .unwrap();
        let c = scene.frame.canonical_from_sensor.to_homogeneous();
        let m = c * world_from_cloud.try_inverse().unwrap();
        Fixture::new("office_small", scene, m)
    })
}

fn office1() -> Option<&'static Fixture> {
    static F: OnceLock<Option<Fixture>> = OnceLock::new();
    F.get_or_init(|| {
        let path = crate::util::shared_cloud("pcl/office1.pcd")?;
        let raw = place_cloud::cloud::read_pcd(&path).unwrap();
        let scene = Perception::new(&Default::default())
            .unwrap()
            .run(&raw)
            .unwrap();
        Some(Fixture::new("office1", scene, Matrix4::identity()))
    })
    .as_ref()
}

/// Height of office_small's desk top, metres (its scene.json).
const DESK: f64 = 0.7332013;

/// Three labellers' arrangements of office_small (world frame), a few cm apart.
fn arrangements(f: &Fixture) -> Vec<Vec<PlacedObject>> {
    (0..3)
        .map(|k| {
            let j = 0.02 * (k as f64 - 1.0);
            let o =
                |cat, i, x: f64, y: f64, z: f64, yaw: f64| f.object(cat, i, x + j, y - j, z, yaw);
            vec![
                // Monitor at the back of the desk facing the chair (world -y), keyboard
                // in front of it, mouse to its right (world +x), as the rulebook says.
                o(Category::Monitor, 0, 1.39, 3.28, DESK, PI as f64),
                o(Category::Keyboard, 0, 1.39, 2.98, DESK, PI as f64),
                o(Category::Mouse, 0, 1.72, 2.98, DESK, PI as f64),
                o(Category::Shoe, 0, 0.40, 0.30, 0.0, 0.0),
                o(Category::Shoe, 1, 0.75 + j, 0.30, 0.0, 0.0),
                o(Category::Book, 0, 3.80, 1.20, 0.784, 0.5 * PI as f64),
                o(Category::Book, 1, 3.80, 1.00, 0.784, 0.5 * PI as f64),
            ]
        })
        .collect()
}

fn examples<'a>(f: &'a Fixture, arr: &'a [Vec<PlacedObject>]) -> Vec<Example<'a>> {
    arr.iter()
        .map(|a| Example {
            room: &f.room,
            arrangement: a,
        })
        .collect()
}

fn req(cat: Category, count: usize) -> ObjectRequest {
    ObjectRequest {
        category: cat,
        count,
        size: None,
        typical: None,
        name: None,
    }
}

fn placed(p: &Placement) -> Option<(Point3, f32, usize)> {
    match &p.outcome {
        Outcome::Placed {
            position,
            yaw,
            surface,
            ..
        } => Some((*position, *yaw, *surface)),
        Outcome::Unplaced { .. } => None,
    }
}

fn as_object(p: &Placement, size: Vector3) -> Option<PlacedObject> {
    placed(p).map(|(position, yaw, _)| PlacedObject {
        category: p.category,
        instance: p.instance,
        position,
        yaw,
        size,
    })
}

/// Every placement is one of the room's feasible candidates of its category, and no
/// two placed boxes (nor a placed and a given one) overlap.
fn check_valid(room: &RoomContext, given: &[PlacedObject], out: &[Placement]) {
    let mut boxes: Vec<PlacedObject> = given.to_vec();
    for p in out {
        let set = room.candidates(p.category).unwrap();
        let Some(o) = as_object(p, set.size) else {
            continue;
        };
        let (_, _, surface) = placed(p).unwrap();
        assert!(
            set.candidates
                .iter()
                .any(|c| c.position == o.position && c.yaw == o.yaw && c.surface == surface),
            "{:?} {} is not a feasible candidate",
            p.category,
            p.instance
        );
        for b in &boxes {
            assert!(
                !o.oriented_box().overlaps(&b.oriented_box()),
                "{:?} {} overlaps {:?} {}",
                o.category,
                o.instance,
                b.category,
                b.instance
            );
        }
        boxes.push(o);
    }
}

fn surface_kind(room: &RoomContext, id: usize) -> (SurfaceKind, f32) {
    let s = room.scene.surfaces.iter().find(|s| s.id == id).unwrap();
    (s.kind, s.height)
}

#[test]
fn every_baseline_places_valid_non_overlapping_candidates_deterministically() {
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    let request = [
        req(Category::Monitor, 1),
        req(Category::Keyboard, 1),
        req(Category::Mouse, 1),
        req(Category::Shoe, 2),
        req(Category::Book, 3),
        req(Category::Phone, 1), // never seen in training
    ];
    let given = [f.object(Category::Laptop, 0, 1.0, 3.1, DESK, PI as f64)];
    for method in Method::BASELINES {
        let name = method.name();
        let t = std::time::Instant::now();
        let placer = method.settings().fit(&ex, 7).unwrap();
        let fit_ms = t.elapsed().as_secs_f64() * 1e3;
        assert_eq!(placer.name(), name);
        let task = PlacementTask {
            room: &f.room,
            given: &given,
            request: &request,
        };
        let t = std::time::Instant::now();
        let a = placer
            .place(&task, place_cloud::rng::Stream::root(3).child("test", 0))
            .unwrap();
        let place_ms = t.elapsed().as_secs_f64() * 1e3;
        eprintln!("{name}: fit {fit_ms:.1} ms, place 9 objects {place_ms:.1} ms");
        assert_eq!(a.len(), 9);
        let cats: Vec<(Category, usize)> = a.iter().map(|p| (p.category, p.instance)).collect();
        assert_eq!(cats[3], (Category::Shoe, 0));
        assert_eq!(cats[6], (Category::Book, 1));
        for p in &a {
            assert!(
                placed(p).is_some(),
                "{name}: {:?} unplaced: {:?}",
                p.category,
                p.outcome
            );
            if let Outcome::Placed { confidence, .. } = p.outcome {
                assert!((0.0..=1.0).contains(&confidence));
            }
        }
        check_valid(&f.room, &given, &a);
        let b = placer
            .place(&task, place_cloud::rng::Stream::root(3).child("test", 0))
            .unwrap();
        assert_eq!(a, b, "{name} is not deterministic for a seed");
        // Refitting with the same seed gives the same placer.
        let again = method.settings().fit(&ex, 7).unwrap();
        let c = again
            .place(&task, place_cloud::rng::Stream::root(3).child("test", 0))
            .unwrap();
        assert_eq!(a, c, "{name}: refit differs");
    }
}

#[test]
fn height_preference_puts_desk_things_on_the_desk_and_shoes_on_the_floor() {
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    let placer = Method::Height.settings().fit(&ex, 1).unwrap();
    let mut rooms = vec![f];
    rooms.extend(office1());
    for room in rooms {
        let request = [
            req(Category::Monitor, 1),
            req(Category::Mouse, 1),
            req(Category::Shoe, 2),
        ];
        let task = PlacementTask {
            room: &room.room,
            given: &[],
            request: &request,
        };
        let a = placer
            .place(&task, place_cloud::rng::Stream::root(1).child("test", 0))
            .unwrap();
        check_valid(&room.room, &[], &a);
        for p in &a {
            let (pos, _, s) = placed(p).expect("placed");
            let (kind, h) = surface_kind(&room.room, s);
            eprintln!(
                "{}: {:?} on {kind:?} at {h:.3}, z {:.3}",
                room.room.name, p.category, pos.z
            );
            if p.category == Category::Shoe {
                assert_eq!(kind, SurfaceKind::Floor);
                assert!(pos.z.abs() < 0.05);
                continue;
            }
            // The surface nearest the trained height (office_small's desk, 0.733 m)
            // among those with candidates: office_small's desk, office1's (0.81 m).
            // Nearest among the candidates free of the other placed objects (the
            // best free one when it was chosen was at least as near).
            assert_eq!(kind, SurfaceKind::Table, "{:?}", p.category);
            let set = room.room.candidates(p.category).unwrap();
            let others: Vec<_> = a
                .iter()
                .filter(|q| !std::ptr::eq(*q, p))
                .filter_map(|q| as_object(q, room.room.candidates(q.category).unwrap().size))
                .map(|o| o.oriented_box())
                .collect();
            let nearest = set
                .candidates
                .iter()
                .filter(|c| !others.iter().any(|b| c.oriented_box(set.size).overlaps(b)))
                .map(|c| (c.position.z as f64 - DESK).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                (pos.z as f64 - DESK).abs() <= nearest + 0.02 + 1e-6,
                "{:?} z {} while a candidate is {nearest} from {DESK}",
                p.category,
                pos.z
            );
            assert!((pos.z as f64 - DESK).abs() < 0.12);
        }
    }
}

#[test]
fn object_context_puts_the_mouse_beside_a_given_keyboard() {
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    let placer = Method::Obj.settings().fit(&ex, 1).unwrap();
    // The keyboard elsewhere on the desk, turned the same way: the mouse follows it,
    // 0.33 m to its right (world +x).
    for kx in [1.0, 1.25] {
        let given = [f.object(Category::Keyboard, 0, kx, 3.0, DESK, PI as f64)];
        let task = PlacementTask {
            room: &f.room,
            given: &given,
            request: &[req(Category::Mouse, 1)],
        };
        let a = placer
            .place(&task, place_cloud::rng::Stream::root(1).child("test", 0))
            .unwrap();
        check_valid(&f.room, &given, &a);
        let (pos, _, _) = placed(&a[0]).unwrap();
        let w = f.to_world(&pos);
        let err = ((w[0] - (kx + 0.33)).powi(2) + (w[1] - 3.0).powi(2)).sqrt();
        eprintln!("keyboard at x {kx}: mouse at world {w:.3?}, {err:.3} m from the expected spot");
        assert!(err < 0.10, "mouse {err} m from where the keyboard says");
        assert!((w[2] - DESK).abs() < 0.05);
    }
    // With no reference standing (empty room), it falls back to the height preference.
    let task = PlacementTask {
        room: &f.room,
        given: &[],
        request: &[req(Category::Mouse, 1)],
    };
    let a = placer
        .place(&task, place_cloud::rng::Stream::root(1).child("test", 0))
        .unwrap();
    let (pos, _, s) = placed(&a[0]).unwrap();
    assert_eq!(surface_kind(&f.room, s).0, SurfaceKind::Table);
    assert!((pos.z as f64 - DESK).abs() < 0.05);
}

#[test]
fn object_context_ranks_the_tightest_reference_first() {
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    // The mouse is at a fixed offset from the keyboard in every labelling; the
    // books (no front, ~2.5 m away) are rotation-free and far: the keyboard ranks first.
    let placer = placement::ObjectContext.fit_placer(&ex);
    let refs = placer.references_of(Category::Mouse);
    let names: Vec<_> = refs.iter().map(|r| r.reference).collect();
    eprintln!("mouse references: {names:?}");
    let k = names.iter().position(|&c| c == Category::Keyboard).unwrap();
    let b = names.iter().position(|&c| c == Category::Book).unwrap();
    assert!(k < b);
    let kb = &refs[k];
    assert_eq!(kb.n, 3);
    assert!((kb.mean[0] - -0.33).abs() < 0.02, "dx {:?}", kb.mean);
    assert!(
        kb.mean[1].abs() < 0.02 && kb.mean[2].abs() < 0.01,
        "{:?}",
        kb.mean
    );
}

#[test]
fn room_relative_follows_the_training_location_in_the_room() {
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    let placer = Method::Room.settings().fit(&ex, 1).unwrap();
    let frame = RoomFrame::of(&f.room.scene);
    let task = PlacementTask {
        room: &f.room,
        given: &[],
        request: &[req(Category::Shoe, 1)],
    };
    let a = placer
        .place(&task, place_cloud::rng::Stream::root(1).child("test", 0))
        .unwrap();
    let (pos, _, s) = placed(&a[0]).unwrap();
    assert_eq!(surface_kind(&f.room, s).0, SurfaceKind::Floor);
    // The training shoes' folded coordinates.
    let want: Vec<[f32; 2]> = arr
        .iter()
        .flatten()
        .filter(|o| o.category == Category::Shoe)
        .map(|o| frame.relative(o.position.x, o.position.y))
        .collect();
    let mean = [
        want.iter().map(|w| w[0]).sum::<f32>() / want.len() as f32,
        want.iter().map(|w| w[1]).sum::<f32>() / want.len() as f32,
    ];
    let got = frame.relative(pos.x, pos.y);
    eprintln!("shoe: folded {got:?}, training mean {mean:?}");
    assert!((got[0] - mean[0]).abs() < 0.1 && (got[1] - mean[1]).abs() < 0.1);
}

#[test]
fn room_frame_of_office_small_matches_its_walls() {
    let f = office_small();
    let frame = RoomFrame::of(&f.room.scene);
    // The room is [0, 4] x [0, 3.5] in the world (inner wall faces).
    let ext = frame.extent();
    eprintln!("frame {frame:?}, extent {ext:?}");
    assert_eq!(frame.source, "walls");
    assert!(
        (ext[0] - 4.0).abs() < 0.25 && (ext[1] - 3.5).abs() < 0.25,
        "{ext:?}"
    );
    // Its axes are the world's, up to quarter turns.
    let dir = f.canonical_from_world * Vector4::new(1.0, 0.0, 0.0, 0.0);
    let world_x = dir.y.atan2(dir.x) as f32;
    let d = (frame.theta - world_x).rem_euclid(0.5 * PI);
    let d = d.min(0.5 * PI - d);
    assert!(
        d.to_degrees() < 2.0,
        "axes {:.2} deg off the walls",
        d.to_degrees()
    );
    let c = frame.centre();
    let w = f.to_world(&Point3::new(c[0], c[1], 0.0));
    assert!(
        (w[0] - 2.0).abs() < 0.2 && (w[1] - 1.75).abs() < 0.2,
        "centre {w:?}"
    );
}

#[test]
fn open_area_takes_the_most_open_candidate_and_keeps_off_given_objects() {
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    let placer = Method::Open.settings().fit(&ex, 1).unwrap();
    let given = [f.object(Category::Tv, 0, 2.0, 1.75, 0.0, 0.0)];
    let task = PlacementTask {
        room: &f.room,
        given: &given,
        request: &[req(Category::Deco, 2)],
    };
    let a = placer
        .place(&task, place_cloud::rng::Stream::root(1).child("test", 0))
        .unwrap();
    check_valid(&f.room, &given, &a);
    let info = placement::room_info::RoomInfo::of(&f.room);
    let set = f.room.candidates(Category::Deco).unwrap();
    let mut standing = given.to_vec();
    for p in &a {
        let (pos, _, s) = placed(p).unwrap();
        let clear = |x: f32, y: f32, sid: usize| {
            info.field(sid).unwrap().clearance(x, y, &standing).min(1.0)
        };
        let got = clear(pos.x, pos.y, s);
        let best = set
            .candidates
            .iter()
            .filter(|c| placement::feasible::is_free(c, set.size, &standing))
            .map(|c| clear(c.position.x, c.position.y, c.surface))
            .fold(0.0f32, f32::max);
        eprintln!("deco {}: clearance {got:.3}, best {best:.3}", p.instance);
        assert!(got >= best - 0.02 - 1e-6);
        assert!(got > 0.3, "a 4 x 3.5 m room has open floor");
        // Far from the given TV's footprint.
        let tv = placement::open_space::footprint_distance(&given[0], pos.x, pos.y);
        assert!(tv >= got - 1e-4);
        standing.push(as_object(p, set.size).unwrap());
    }
}

#[test]
fn classifier_learns_that_monitors_go_on_the_desk() {
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    let placer = Method::Class.settings().fit(&ex, 5).unwrap();
    let given = [f.object(Category::Keyboard, 0, 1.39, 2.98, DESK, PI as f64)];
    let task = PlacementTask {
        room: &f.room,
        given: &given,
        request: &[req(Category::Monitor, 1), req(Category::Shoe, 1)],
    };
    let a = placer
        .place(&task, place_cloud::rng::Stream::root(1).child("test", 0))
        .unwrap();
    check_valid(&f.room, &given, &a);
    let (m, _, ms) = placed(&a[0]).unwrap();
    let (s, _, ss) = placed(&a[1]).unwrap();
    let w = f.to_world(&m);
    eprintln!(
        "class: monitor at world {w:.3?}, shoe at {:.3?}",
        f.to_world(&s)
    );
    assert_eq!(surface_kind(&f.room, ms).0, SurfaceKind::Table);
    assert_eq!(surface_kind(&f.room, ss).0, SurfaceKind::Floor);
    // Behind the keyboard, as trained (0.30 m behind it, world +y).
    assert!((w[1] - 3.28).abs() < 0.2, "monitor y {}", w[1]);
}

#[test]
fn a_full_room_and_a_missing_candidate_set_are_unplaced_with_a_reason() {
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    for method in Method::BASELINES {
        let name = method.name();
        let placer = method.settings().fit(&ex, 1).unwrap();
        let task = PlacementTask {
            room: &f.room,
            given: &[],
            request: &[req(Category::FloorLight, 200)],
        };
        let a = placer
            .place(&task, place_cloud::rng::Stream::root(1).child("test", 0))
            .unwrap();
        assert_eq!(a.len(), 200);
        check_valid(&f.room, &[], &a);
        let n = a.iter().filter(|p| placed(p).is_some()).count();
        assert!(n > 3 && n < 200, "{name}: {n} floor lights");
        let Outcome::Unplaced { reason } = &a[199].outcome else {
            panic!("{name}: the 200th floor light fits")
        };
        assert!(reason.contains("overlap"), "{reason}");
    }
    // A room whose candidate sets lack the category.
    let bare = RoomContext {
        name: "bare".into(),
        scene: f.room.scene.clone(),
        candidate_sets: Vec::new(),
    };
    let placer = Method::Height.settings().fit(&ex, 1).unwrap();
    let a = placer
        .place(
            &PlacementTask {
                room: &bare,
                given: &[],
                request: &[req(Category::Pen, 2)],
            },
            place_cloud::rng::Stream::root(1).child("test", 0),
        )
        .unwrap();
    assert_eq!(a.len(), 2);
    assert_eq!(a[1].instance, 1);
    match &a[0].outcome {
        Outcome::Unplaced { reason } => assert!(reason.contains("pen") && reason.contains("bare")),
        o => panic!("{o:?}"),
    }
}

#[test]
fn fitting_on_no_examples_still_places() {
    let f = office_small();
    for method in Method::BASELINES {
        let name = method.name();
        let placer = method.settings().fit(&[], 1).unwrap();
        let task = PlacementTask {
            room: &f.room,
            given: &[],
            request: &[req(Category::Book, 1), req(Category::Tv, 1)],
        };
        let a = placer
            .place(&task, place_cloud::rng::Stream::root(1).child("test", 0))
            .unwrap();
        check_valid(&f.room, &[], &a);
        assert!(a.iter().all(|p| placed(p).is_some()), "{name}");
    }
}

#[test]
fn unknown_method_names_list_the_known_ones() {
    let err = "dp-typo".parse::<Method>().unwrap_err().to_string();
    assert!(err.contains("dp-typo"), "{err}");
    for method in Method::BASELINES {
        let name = method.name();
        assert!(err.contains(name), "{err}");
        assert_eq!(method.settings().name(), name);
    }
}

/// `dp+obj` fitted on the three office_small arrangements (its object context and
/// omega; the human model is the shipped default for both) places a mouse beside a
/// given keyboard, 0.33 m to its right within 0.15 m, as the object context says;
/// `dp` alone has no object context, and its mouse is placed elsewhere.
#[test]
fn dp_obj_puts_the_mouse_beside_a_given_keyboard_unlike_dp() {
    use place_cloud::placement::human::default_model;
    use place_cloud::placement::{HumanContext, Placer, Variant};
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    let fit = |v: Variant| -> Box<dyn Placer> {
        let m = std::sync::Arc::new(default_model(v));
        Box::new(HumanContext::with_model(v, m).fit_placer(&ex, 1).unwrap())
    };
    let (dp, dp_obj) = (fit(Variant::Dp), fit(Variant::DpObj));
    for kx in [1.0, 1.25] {
        let given = [f.object(Category::Keyboard, 0, kx, 3.0, DESK, PI as f64)];
        let task = PlacementTask {
            room: &f.room,
            given: &given,
            request: &[req(Category::Mouse, 1)],
        };
        let mouse = |p: &dyn Placer| {
            let a = p
                .place(&task, place_cloud::rng::Stream::root(1).child("test", 0))
                .unwrap();
            check_valid(&f.room, &given, &a);
            let w = f.to_world(&placed(&a[0]).expect("a placed mouse").0);
            let err = ((w[0] - (kx + 0.33)).powi(2) + (w[1] - 3.0).powi(2)).sqrt();
            (w, err)
        };
        let ((w_dp, err_dp), (w_obj, err_obj)) = (mouse(&*dp), mouse(&*dp_obj));
        eprintln!(
            "keyboard at x {kx}: dp mouse {w_dp:.3?} ({err_dp:.3} m off), \
             dp+obj mouse {w_obj:.3?} ({err_obj:.3} m off)"
        );
        assert!(
            err_obj < 0.15,
            "dp+obj mouse {err_obj} m from the keyboard's spot"
        );
        assert!(
            (w_obj[2] - DESK).abs() < 0.05,
            "dp+obj mouse height {}",
            w_obj[2]
        );
        assert!(
            err_dp > err_obj + 0.10,
            "dp's mouse ({err_dp} m off) should not follow the keyboard like dp+obj's ({err_obj} m)"
        );
    }
}

/// `human` keeps a screen set together and desk things off the chair seat: on
/// office_small (a 0.96 m² desk at 0.73 m and a 0.49 m chair seat), with the keyboard
/// in front of the monitor (0.15-0.50 m toward its user, within 0.15 m across;
/// `placement::companions`), the mouse within 0.20 m of the keyboard's edge, and a
/// book and a mug on the desk, not on the seat, as the desk has room for them.
#[test]
fn human_keeps_the_screen_set_together_and_desk_things_off_the_seat() {
    use place_cloud::placement::companions::{
        KEYBOARD_AHEAD, KEYBOARD_ASIDE, MOUSE_ASIDE, MOUSE_GAP,
    };
    use place_cloud::placement::human::default_model;
    use place_cloud::placement::{HumanContext, Placer, Variant};
    let f = office_small();
    let arr = arrangements(f);
    let ex = examples(f, &arr);
    let m = std::sync::Arc::new(default_model(Variant::Human));
    let human = HumanContext::with_model(Variant::Human, m)
        .fit_placer(&ex, 1)
        .unwrap();
    let request = [
        req(Category::Monitor, 1),
        req(Category::Keyboard, 1),
        req(Category::Mouse, 1),
        req(Category::Book, 1),
        req(Category::Dishware, 1),
    ];
    let task = PlacementTask {
        room: &f.room,
        given: &[],
        request: &request,
    };
    for seed in [0, 1] {
        let out = human
            .place(&task, place_cloud::rng::Stream::root(seed).child("test", 0))
            .unwrap();
        check_valid(&f.room, &[], &out);
        for p in &out {
            eprintln!("seed {seed}: {} {:?}", p.category.name(), placed(p));
        }
        let at = |c: Category| {
            let p = out.iter().find(|p| p.category == c).unwrap();
            placed(p).unwrap_or_else(|| panic!("seed {seed}: {} unplaced", c.name()))
        };
        for c in [Category::Book, Category::Dishware] {
            let (_, _, sid) = at(c);
            let (kind, h) = surface_kind(&f.room, sid);
            assert_eq!(
                kind,
                SurfaceKind::Table,
                "seed {seed}: {} on {kind:?} at {h} m while the desk has room",
                c.name()
            );
        }
        let (mon, mon_yaw, mon_s) = at(Category::Monitor);
        let (kb, _, kb_s) = at(Category::Keyboard);
        let (mouse, _, mouse_s) = at(Category::Mouse);
        assert_eq!(
            kb_s, mon_s,
            "seed {seed}: keyboard and monitor on one surface"
        );
        assert_eq!(
            mouse_s, kb_s,
            "seed {seed}: mouse and keyboard on one surface"
        );
        // Toward the user (the explaining pose, within 60 degrees of the monitor's
        // facing, its local +y): the keyboard's centre 0.15-0.50 m ahead and within
        // 0.15 m across, so 0.15-0.52 m from the monitor's and on its front side.
        let (s, c) = mon_yaw.sin_cos();
        let d = (kb - mon).xy();
        let (dist, ahead) = (d.norm(), d.dot(&nalgebra::Vector2::new(-s, c)));
        eprintln!("seed {seed}: keyboard {dist:.3} m from the monitor, {ahead:.3} m ahead");
        assert!(
            dist >= KEYBOARD_AHEAD.0 - 1e-3
                && dist <= KEYBOARD_AHEAD.1.hypot(KEYBOARD_ASIDE) + 1e-3
                && ahead > 0.0,
            "seed {seed}: keyboard {dist} m from the monitor, {ahead} m ahead"
        );
        // The mouse's centre within the two half widths, the largest gap and the
        // largest offset across of the keyboard's.
        let half = 0.5 * (Category::Keyboard.info().size.x + Category::Mouse.info().size.x);
        let md = (mouse - kb).xy().norm();
        assert!(
            md <= (half + MOUSE_GAP).hypot(MOUSE_ASIDE) + 1e-3,
            "seed {seed}: mouse {md} m from the keyboard"
        );
    }
}

/// The walkway field of `human` measures to solid things only: in a view of a bare
/// floor running about 1.6 m up to one wall, floor cells at the near edge of the view
/// (0.1 m or less from the edge of the seen floor) are more than 1 m from anything
/// solid, and cells by the wall are within 0.1 m of it. Fails when the view's edge
/// counts as an obstacle (no cell is then farther from one than from the edge).
#[test]
fn the_solid_field_ignores_the_edge_of_the_view_and_finds_the_wall() {
    use crate::never_crash::{room, view};
    use place_cloud::placement::open_space::OpenField;
    let cloud = view(
        &room(vec![], true),
        [2.5, 2.6, 1.4],
        [2.5, 4.6, 0.0],
        160,
        120,
    );
    let scene = Perception::new(&place_cloud::PerceptionConfig::default())
        .unwrap()
        .run(&cloud)
        .unwrap();
    let floor = scene
        .surfaces
        .iter()
        .find(|s| s.kind == SurfaceKind::Floor)
        .expect("the floor is found");
    let f = OpenField::new(floor, &scene.voxels);
    let cells = || f.distance.iter().zip(&f.solid).filter(|(d, _)| **d > 0.0);
    let edge_far = cells().filter(|(d, s)| **d <= 0.1 && **s > 1.0).count();
    let by_wall = cells().filter(|(_, s)| **s < 0.1).count();
    assert!(
        edge_far > 10,
        "{edge_far} near-edge cells over 1 m from anything solid"
    );
    assert!(by_wall > 10, "{by_wall} cells within 0.1 m of the wall");
}
