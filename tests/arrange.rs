//! The main job, `place-cloud SCAN --objects LIST`, end to end on the real Kinect office
//! (office1.pcd) and the committed generated office: every object placed and physically
//! valid, desk objects on the desk and the shoe on the floor, a sitting person at the
//! desk chair among the explanations, identical output for 1 and 2 threads, and clear
//! errors with no output files for bad input.

use crate::shared_or_skip;
use crate::util::repo_cloud;
use place_cloud::cloud::{read_scan, ScanSource};
use place_cloud::job::{prepare_scan, ScanSettings};
use place_cloud::math::{Point3, Vector3};
use place_cloud::objects::{Category, ObjectRequest};
use place_cloud::scene::OrientedBox;
use place_cloud::{Perception, PerceptionConfig};
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

const OFFICE_OBJECTS: &str = "monitor,keyboard,mouse,laptop,book,desk_light,shoe";

fn run_with(args: &[&str], threads: Option<usize>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_place-cloud"));
    c.args(args);
    if let Some(n) = threads {
        c.env("RAYON_NUM_THREADS", n.to_string());
    }
    c.output().expect("the place-cloud binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Runs the main job with `--out dir`, asserts exit 0, and reads arrangement.json.
fn arrange(
    scan: &Path,
    objects: &str,
    dir: &Path,
    extra: &[&str],
    threads: Option<usize>,
) -> Value {
    let mut args = vec![
        scan.to_str().unwrap(),
        "--objects",
        objects,
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = run_with(&args, threads);
    assert!(
        out.status.success(),
        "place-cloud {args:?} failed ({}):\n{}\n{}",
        out.status,
        text(&out.stderr),
        text(&out.stdout)
    );
    assert!(dir.join("arrangement.ply").is_file());
    let json = std::fs::read_to_string(dir.join("arrangement.json")).unwrap();
    serde_json::from_str(&json).unwrap()
}

fn f(v: &Value) -> f32 {
    v.as_f64().unwrap() as f32
}

fn v3(v: &Value) -> [f32; 3] {
    [f(&v[0]), f(&v[1]), f(&v[2])]
}

/// Checks every placed object against the scan itself: resting on its surface (from 3
/// cm below its height to 7 cm above, for clutter it may rest on), at least half its
/// footprint over the surface's cells, scan points right under its bottom face, and
/// no scan point inside its box shrunk by 1 cm at the sides and top and raised 2 cm
/// from its bottom (the support's depth noise, the candidates' `lift`).
fn assert_physically_valid(scan: &Path, report: &Value) {
    let raw = read_scan(&ScanSource::File(scan.to_path_buf())).unwrap();
    let scene = Perception::new(&PerceptionConfig::default())
        .unwrap()
        .run(&raw)
        .unwrap();
    let mut pts = raw.points.clone();
    let t = scene.frame.canonical_from_sensor;
    for p in pts.iter_mut() {
        let q = t * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64);
        *p = Point3::new(q.x as f32, q.y as f32, q.z as f32);
    }
    for o in report["objects"].as_array().unwrap() {
        let name = format!("{} {}", o["category"], o["instance"]);
        assert_eq!(o["placed"], true, "{name} unplaced: {}", o["reason"]);
        let p = v3(&o["position"]);
        let size = v3(&o["size"]);
        let yaw = f(&o["yaw"]);
        let sid = o["surface"].as_u64().unwrap() as usize;
        let s = &scene.surfaces[sid];
        let dz = p[2] - s.height;
        assert!(
            (-0.03..0.07).contains(&dz),
            "{name} rests at {} on a surface at {}",
            p[2],
            s.height
        );
        let b = OrientedBox::new(
            Point3::new(p[0], p[1], p[2]),
            yaw,
            Vector3::new(size[0], size[1], size[2]),
        );
        let support = scene.voxels.support_fraction(&b, s);
        assert!(
            support >= 0.5,
            "{name}: only {support:.2} of its footprint is supported"
        );
        let inner = OrientedBox::new(
            Point3::new(p[0], p[1], p[2] + 0.02),
            yaw,
            Vector3::new(size[0] - 0.02, size[1] - 0.02, size[2] - 0.03),
        );
        let under = OrientedBox::new(
            Point3::new(p[0], p[1], p[2] - 0.04),
            yaw,
            Vector3::new(size[0], size[1], 0.05),
        );
        let support_points = pts.iter().filter(|q| under.contains(q)).count();
        assert!(
            support_points >= 5,
            "{name}: {support_points} scan points under it"
        );
        let inside: Vec<f32> = pts
            .iter()
            .filter(|q| inner.contains(q))
            .map(|q| q.z - p[2])
            .collect();
        assert!(
            inside.len() <= 3,
            "{name}: {} scan points inside its box, at {:?} m above its bottom",
            inside.len(),
            inside
        );
    }
}

fn surface_kind(report: &Value, id: &Value) -> String {
    let id = id.as_u64().unwrap();
    report["surfaces"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["id"].as_u64() == Some(id))
        .map(|s| s["kind"].as_str().unwrap().to_string())
        .unwrap()
}

fn largest_table(r: &Value) -> Value {
    r["surfaces"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["kind"] == "table")
        .max_by(|a, b| a["area"].as_f64().partial_cmp(&b["area"].as_f64()).unwrap())
        .expect("office1 has a desk")
        .clone()
}

#[test]
fn office1_objects_are_placed_validly_the_screen_set_on_the_desk_the_shoe_on_the_floor() {
    let scan = shared_or_skip!("pcl/office1.pcd");
    let dir = tempfile::tempdir().unwrap();
    let r = arrange(&scan, OFFICE_OBJECTS, dir.path(), &[], None);
    assert_eq!(r["format"], "place-cloud/arrangement@1");
    assert_eq!(r["method"], "human");
    assert_eq!(r["objects"].as_array().unwrap().len(), 7);
    assert_physically_valid(&scan, &r);
    let desk = largest_table(&r);
    for o in r["objects"].as_array().unwrap() {
        let cat = o["category"].as_str().unwrap();
        match cat {
            "monitor" | "keyboard" | "mouse" => {
                assert_eq!(o["surface"], desk["id"], "{cat} is not on the desk: {o}")
            }
            "shoe" => assert_eq!(surface_kind(&r, &o["surface"]), "floor", "{o}"),
            _ => {}
        }
        assert!(
            o["human"]["type"].is_string(),
            "{cat} has no explaining pose"
        );
    }
}

/// One explaining pose sits at office1's desk chair (seen from behind at about
/// (-0.8, 2.6), its seat found beside the backrest): a sitting type whose pelvis is
/// over a seat-height surface near the desk, facing the desk, explains a desk object
/// on the desk.
#[test]
fn office1_desk_objects_are_explained_by_a_person_sitting_at_the_desk_chair() {
    let scan = shared_or_skip!("pcl/office1.pcd");
    let dir = tempfile::tempdir().unwrap();
    let r = arrange(&scan, OFFICE_OBJECTS, dir.path(), &[], None);
    let surfaces = r["surfaces"].as_array().unwrap();
    let desk = largest_table(&r);
    let seats: Vec<&Value> = surfaces.iter().filter(|s| s["kind"] == "seat").collect();
    let desk_c = centroid(&desk);
    let sitting_at_chair = |o: &Value| {
        let h = &o["human"];
        let kind = h["type"].as_str().unwrap_or("");
        if !kind.starts_with("sitting") {
            return false;
        }
        let root = v3(&h["root"]);
        let yaw = f(&h["yaw"]);
        let on_seat = seats.iter().any(|s| {
            let c = centroid(s);
            (root[0] - c[0]).hypot(root[1] - c[1]) < 0.45 && (root[2] - f(&s["height"])).abs() < 0.3
        });
        let to_desk = [desk_c[0] - root[0], desk_c[1] - root[1]];
        let near = to_desk[0].hypot(to_desk[1]) < 1.0;
        let facing = [-yaw.sin(), yaw.cos()];
        let cos = (to_desk[0] * facing[0] + to_desk[1] * facing[1]) / to_desk[0].hypot(to_desk[1]);
        on_seat && near && cos > 0.5
    };
    let explained: Vec<&str> = r["objects"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["surface"] == desk["id"] && sitting_at_chair(o))
        .map(|o| o["category"].as_str().unwrap())
        .collect();
    assert!(
        explained
            .iter()
            .any(|c| matches!(*c, "monitor" | "keyboard" | "mouse" | "laptop" | "desk_light")),
        "no desk object on the desk is explained by a pose sitting at the desk chair facing the desk: {}",
        r["objects"]
    );
}

/// The desk objects a desk can hold together: which of `cats` fit on surface `desk`
/// at once, free of each other, by exhaustive search over their candidates
/// (supported and free of the scan, as the sampler sees them).
fn fit_together(scan: &Path, desk: usize, cats: &[Category]) -> bool {
    let request: Vec<ObjectRequest> = cats
        .iter()
        .map(|&category| ObjectRequest {
            category,
            count: 1,
            size: None,
            typical: None,
            name: None,
        })
        .collect();
    let p = prepare_scan(
        &ScanSource::File(scan.to_path_buf()),
        &request,
        None,
        &ScanSettings::default(),
        &place_cloud::Silent,
    )
    .unwrap();
    let boxes: Vec<Vec<OrientedBox>> = cats
        .iter()
        .map(|&c| {
            let set = p.room.candidates(c).unwrap();
            set.candidates
                .iter()
                .filter(|k| k.surface == desk)
                .map(|k| k.oriented_box(set.size))
                .collect()
        })
        .collect();
    fn search(boxes: &[Vec<OrientedBox>], chosen: &mut Vec<OrientedBox>) -> bool {
        let Some((first, rest)) = boxes.split_first() else {
            return true;
        };
        for b in first {
            if chosen.iter().all(|c| !c.overlaps(b)) {
                chosen.push(*b);
                if search(rest, chosen) {
                    return true;
                }
                chosen.pop();
            }
        }
        false
    }
    search(&boxes, &mut Vec::new())
}

/// office1's desk is cut by the image's left edge and carries a real monitor, a
/// keyboard and clutter: its free top cannot take all five desk objects of
/// `OFFICE_OBJECTS`. No monitor and laptop fit side by side, nor a monitor with the
/// keyboard, mouse and desk light; the screen set, or keyboard, mouse, laptop and
/// desk light, do. So at most three of the five go on the desk with the monitor (the
/// screen-set test above). (All five would fit only over the 2-4 cm clutter: with the
/// candidates' `lift` at 0.04 m instead of 0.02; the desk's own points lie within
/// +-0.015 m of their cell's height, so 0.02 m is not too strict.)
#[test]
fn office1_desk_cannot_take_a_monitor_and_a_laptop_together() {
    use Category::*;
    let scan = shared_or_skip!("pcl/office1.pcd");
    let dir = tempfile::tempdir().unwrap();
    let r = arrange(&scan, "mouse", dir.path(), &[], None);
    let desk = largest_table(&r)["id"].as_u64().unwrap() as usize;
    assert!(!fit_together(&scan, desk, &[Monitor, Laptop]));
    assert!(!fit_together(
        &scan,
        desk,
        &[Monitor, Keyboard, Mouse, DeskLight]
    ));
    assert!(fit_together(&scan, desk, &[Monitor, Keyboard, Mouse]));
    assert!(fit_together(
        &scan,
        desk,
        &[Keyboard, Mouse, Laptop, DeskLight]
    ));
}

/// Without the monitor there is room: over seeds 0-5 the mouse is on the desk every
/// time, the keyboard in at least 5 of 6 and the laptop in at least 2 of 6, and no
/// desk object is ever on the floor. Measured with the default, `human`: keyboard 5 of
/// 6, laptop 2 of 6, the others on the 0.55 m box top. (Keyboard 6 and laptop 3 of 6
/// before candidates had to rest on seen desk points over half their footprint
/// (`CandidateSettings::min_observed`): the desk's unseen strips behind its clutter no
/// longer hold them.)
#[test]
fn office1_laptop_goes_on_the_desk_when_it_fits() {
    let scan = shared_or_skip!("pcl/office1.pcd");
    let mut laptop_on_desk = 0;
    let mut keyboard_on_desk = 0;
    for seed in 0..6 {
        let dir = tempfile::tempdir().unwrap();
        let seed = seed.to_string();
        let r = arrange(
            &scan,
            "keyboard,mouse,laptop,desk_light,book,shoe",
            dir.path(),
            &["--seed", &seed, "--no-pictures"],
            None,
        );
        assert_physically_valid(&scan, &r);
        let desk = largest_table(&r);
        for o in r["objects"].as_array().unwrap() {
            let cat = o["category"].as_str().unwrap();
            match cat {
                "mouse" => {
                    assert_eq!(
                        o["surface"], desk["id"],
                        "seed {seed}: {cat} is not on the desk: {o}"
                    )
                }
                "keyboard" => keyboard_on_desk += usize::from(o["surface"] == desk["id"]),
                "laptop" => laptop_on_desk += usize::from(o["surface"] == desk["id"]),
                _ => {}
            }
            if cat != "shoe" && o["placed"] == true {
                assert_ne!(surface_kind(&r, &o["surface"]), "floor", "seed {seed}: {o}");
            }
        }
    }
    assert!(
        laptop_on_desk >= 2 && keyboard_on_desk >= 5,
        "laptop on the desk in {laptop_on_desk}, keyboard in {keyboard_on_desk} of 6 seeds"
    );
}

fn centroid(surface: &Value) -> [f32; 2] {
    let poly = surface["polygon"].as_array().unwrap();
    let n = poly.len() as f32;
    let (mut x, mut y) = (0.0, 0.0);
    for p in poly {
        x += f(&p[0]);
        y += f(&p[1]);
    }
    [x / n, y / n]
}

/// The arrangement without its timings.
fn without_timings(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("timings_ms");
    v
}

#[test]
fn one_seed_gives_the_same_arrangement_on_one_and_two_threads() {
    let scan = repo_cloud("office_small.ply");
    let (d1, d2, d3) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    let objects = "laptop,mouse,book:3,shoe";
    let a = without_timings(arrange(
        &scan,
        objects,
        d1.path(),
        &["--seed", "5"],
        Some(1),
    ));
    let b = without_timings(arrange(
        &scan,
        objects,
        d2.path(),
        &["--seed", "5"],
        Some(2),
    ));
    assert_eq!(a, b, "1 and 2 threads differ");
    assert_physically_valid(&scan, &a);
    let c = without_timings(arrange(
        &scan,
        objects,
        d3.path(),
        &["--seed", "6"],
        Some(2),
    ));
    assert_eq!(c["seed"], 6);
}

#[test]
fn an_object_that_fits_nowhere_is_reported_unplaced_with_a_reason() {
    let scan = repo_cloud("office_small.ply");
    let dir = tempfile::tempdir().unwrap();
    let list = dir.path().join("objects.txt");
    std::fs::write(
        &list,
        "laptop\ntv 1 4.0 4.0 2.0   # a TV bigger than the room\n",
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let r = arrange(&scan, &format!("@{}", list.display()), &out_dir, &[], None);
    let objs = r["objects"].as_array().unwrap();
    assert_eq!(objs[0]["placed"], true);
    assert_eq!(objs[1]["placed"], false);
    let reason = objs[1]["reason"].as_str().unwrap();
    assert!(reason.contains("no feasible place for a tv"), "{reason}");
}

#[test]
fn bad_input_fails_clearly_and_writes_nothing() {
    let scan = repo_cloud("office_small.ply");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    let s = scan.to_str().unwrap();
    let bad_existing = dir.path().join("existing.json");
    std::fs::write(
        &bad_existing,
        r#"{"objects": [{"category": "laptop", "position": [0, 0]}]}"#,
    )
    .unwrap();
    let missing_model = dir.path().join("nope.json");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![s, "--out", o], "--objects"),
        (
            vec![s, "--objects", "laptop", "--method", "magic", "--out", o],
            "unknown",
        ),
        (
            vec![s, "--objects", "laptop", "--method", "obj", "--out", o],
            "--train",
        ),
        (
            vec![s, "--objects", "laptop,spaceship", "--out", o],
            "spaceship",
        ),
        (
            vec![
                s,
                "--objects",
                "laptop",
                "--existing",
                bad_existing.to_str().unwrap(),
                "--out",
                o,
            ],
            "position",
        ),
        (
            vec![
                s,
                "--objects",
                "laptop",
                "--model",
                missing_model.to_str().unwrap(),
                "--out",
                o,
            ],
            "nope.json",
        ),
        (
            vec!["/no/such/scan.ply", "--objects", "laptop", "--out", o],
            "scan.ply",
        ),
    ];
    for (args, needle) in cases {
        let r = run_with(&args, None);
        let err = text(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: '{needle}' not in: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            !out.join("arrangement.json").exists(),
            "{args:?} left output"
        );
    }
}

#[test]
fn existing_objects_take_part_and_are_not_overlapped() {
    let scan = repo_cloud("office_small.ply");
    let dir = tempfile::tempdir().unwrap();
    let first = arrange(&scan, "laptop", &dir.path().join("a"), &[], None);
    let existing = dir.path().join("a").join("arrangement.json");
    let second = arrange(
        &scan,
        "laptop,mouse",
        &dir.path().join("b"),
        &["--existing", existing.to_str().unwrap()],
        None,
    );
    let given = &first["objects"][0];
    let gp = v3(&given["position"]);
    for o in second["objects"].as_array().unwrap() {
        let p = v3(&o["position"]);
        let s = v3(&o["size"]);
        let gs = v3(&given["size"]);
        let a = OrientedBox::new(
            Point3::new(p[0], p[1], p[2]),
            f(&o["yaw"]),
            Vector3::new(s[0], s[1], s[2]),
        );
        let b = OrientedBox::new(
            Point3::new(gp[0], gp[1], gp[2]),
            f(&given["yaw"]),
            Vector3::new(gs[0], gs[1], gs[2]),
        );
        assert!(
            !a.overlaps(&b),
            "{} overlaps the existing laptop",
            o["category"]
        );
    }
}

#[test]
fn an_rgbd_frame_works_as_the_scan() {
    let depth = repo_cloud("office_view_depth.png");
    let dir = tempfile::tempdir().unwrap();
    let r = arrange(
        &depth,
        "laptop,book",
        dir.path(),
        &[
            "--intrinsics",
            repo_cloud("office_view_intrinsics.json").to_str().unwrap(),
            "--color",
            repo_cloud("office_view_rgb.png").to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(r["scan"]["format"], "rgbd");
    let objs = r["objects"].as_array().unwrap();
    assert_eq!(objs.len(), 2);
    assert!(objs.iter().all(|o| o["placed"] == true), "{objs:?}");
    assert!(dir.path().join("topdown.png").is_file());
}

#[test]
fn no_pictures_leaves_out_the_pictures_only() {
    let scan = repo_cloud("office_small.ply");
    let dir = tempfile::tempdir().unwrap();
    let r = arrange(&scan, "laptop,book", dir.path(), &["--no-pictures"], None);
    assert_eq!(r["objects"].as_array().unwrap().len(), 2);
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "arrangement.json",
            "arrangement.ply",
            "arrangement_objects.ply",
            "index.html"
        ]
    );
    // Without --out there is nothing to leave out.
    let out = run_with(
        &[
            scan.to_str().unwrap(),
            "--objects",
            "laptop",
            "--no-pictures",
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("--out"), "{}", text(&out.stderr));
}

/// `human` on office1 with its acceptance-set objects: no desk thing on the floor, and
/// none on a chair seat (furniture `seat`) while the desk or the box tops still had
/// room; at seed 0 the book had gone to the 0.34 m seat before the seat rule.
#[test]
fn office1_human_keeps_desk_things_off_the_floor_and_the_chair_seats() {
    let scan = shared_or_skip!("pcl/office1.pcd");
    for seed in ["0", "1"] {
        let dir = tempfile::tempdir().unwrap();
        let r = arrange(
            &scan,
            "monitor,keyboard,mouse,book,mug,phone,shoe",
            dir.path(),
            &["--method", "human", "--seed", seed, "--no-pictures"],
            None,
        );
        assert_physically_valid(&scan, &r);
        let furniture = |id: &Value| {
            r["surfaces"]
                .as_array()
                .unwrap()
                .iter()
                .find(|s| s["id"] == *id)
                .map(|s| s["furniture"].as_str().unwrap().to_string())
                .unwrap()
        };
        for o in r["objects"].as_array().unwrap() {
            let cat = o["category"].as_str().unwrap();
            if cat == "shoe" || o["placed"] != true {
                continue;
            }
            let f = furniture(&o["surface"]);
            assert!(
                f != "floor" && f != "seat",
                "seed {seed}: {cat} on a {f}: {o}"
            );
        }
    }
}
