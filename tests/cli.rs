//! End-to-end tests of the `place-cloud` binary: help, `inspect` on the committed
//! generated clouds and on a real Kinect scan, and bad input at the command line
//! (clear error naming the file, non-zero exit, no panic, no output file left).

use crate::shared_or_skip;
use crate::util::repo_cloud;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_place-cloud"))
}

fn run(args: &[&str]) -> Output {
    bin()
        .args(args)
        .output()
        .expect("the place-cloud binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Runs, asserts success, and returns stdout.
fn ok(args: &[&str]) -> String {
    let out = run(args);
    let (so, se) = (text(&out.stdout), text(&out.stderr));
    assert!(
        out.status.success(),
        "place-cloud {args:?} failed ({}):\n{se}\n{so}",
        out.status
    );
    assert!(!se.contains("panicked"), "{se}");
    so
}

/// Runs with `--json`, asserts success, and parses stdout.
fn json(args: &[&str]) -> Value {
    let mut a = args.to_vec();
    a.push("--json");
    let so = ok(&a);
    serde_json::from_str(&so).unwrap_or_else(|e| panic!("stdout is not JSON ({e}):\n{so}"))
}

/// The generator's facts beside a committed cloud.
fn facts(name: &str) -> Value {
    let p = repo_cloud(name);
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn surfaces(v: &Value) -> &Vec<Value> {
    v["surfaces"].as_array().expect("surfaces is an array")
}

/// The table-kind surface nearest `height`, with its height.
fn table_near(v: &Value, height: f64) -> Option<(Value, f64)> {
    surfaces(v)
        .iter()
        .filter(|s| s["kind"] == "table")
        .map(|s| (s.clone(), s["height"].as_f64().unwrap()))
        .min_by(|a, b| (a.1 - height).abs().total_cmp(&(b.1 - height).abs()))
}

/// Candidates of `category` on surface `id`.
fn candidates_on(v: &Value, category: &str, id: u64) -> u64 {
    let c = v["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["category"] == category)
        .unwrap_or_else(|| panic!("no candidates entry for {category}"));
    c["per_surface"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["surface"] == id)
        .map(|s| s["count"].as_u64().unwrap())
        .unwrap_or(0)
}

/// Checks the SPEC 6 field shapes shared with arrangement.json.
fn assert_scene_fields(v: &Value) {
    let m = v["canonical_from_sensor"]
        .as_array()
        .expect("canonical_from_sensor");
    assert_eq!(m.len(), 16);
    let m: Vec<f64> = m.iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(&m[12..], &[0.0, 0.0, 0.0, 1.0]);
    // The rotation block is orthonormal.
    for i in 0..3 {
        for j in 0..3 {
            let d: f64 = (0..3).map(|k| m[i * 4 + k] * m[j * 4 + k]).sum();
            assert!(
                (d - if i == j { 1.0 } else { 0.0 }).abs() < 1e-6,
                "R R^T [{i}][{j}] = {d}"
            );
        }
    }
    let n: Vec<f64> = v["floor"]["normal_sensor"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(n.len(), 3);
    // canonical_from_sensor maps the sensor-frame floor normal to +z.
    let up: Vec<f64> = (0..3)
        .map(|r| (0..3).map(|k| m[r * 4 + k] * n[k]).sum())
        .collect();
    assert!(up[2] > 0.999, "R * normal_sensor = {up:?}");
    assert!(v["floor"]["sensor_height"].is_number());
    for s in surfaces(v) {
        for key in ["id", "kind", "height", "area", "polygon"] {
            assert!(s.get(key).is_some(), "surface lacks {key}: {s}");
        }
    }
}

#[test]
fn help_lists_inspect_with_examples() {
    let so = ok(&["--help"]);
    assert!(so.contains("inspect"), "{so}");
    assert!(so.contains("Examples:"), "{so}");
    let so = ok(&["inspect", "--help"]);
    for flag in [
        "--objects",
        "--json",
        "--out",
        "--up",
        "--intrinsics",
        "--color",
        "--units",
        "--seed",
        "--voxel",
    ] {
        assert!(so.contains(flag), "inspect --help lacks {flag}");
    }
}

#[test]
fn no_arguments_prints_usage_and_exits_2() {
    let out = run(&[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("Usage"));
}

#[test]
fn bare_scan_form_runs_the_main_job() {
    let out = run(&["clouds/office_small.ply", "--objects", "laptop"]);
    let (so, se) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(out.status.code(), Some(0), "{se}");
    assert!(so.contains("1 of 1 objects placed by human"), "{so}");
}

/// An object asked for by an alias keeps that name in the outputs: the table,
/// arrangement.json's `name` (beside its category) and index.html, which reads
/// `mug 1`, `mug 2` and `plate`, not `dishware 1` to `3` (the pictures' labels
/// come from the same `instance_labels`).
#[test]
fn objects_asked_by_an_alias_are_shown_by_it() {
    let out = std::env::temp_dir().join(format!("pc-alias-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let so = ok(&[
        "clouds/office_small.ply",
        "--objects",
        "mug:2,plate,book",
        "--no-pictures",
        "--out",
        path_str(&out),
    ]);
    assert!(so.contains("  mug 0 ") && so.contains("  mug 1 "), "{so}");
    assert!(
        so.contains("  plate 2 ") && !so.contains("dishware"),
        "{so}"
    );
    let a: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("arrangement.json")).unwrap())
            .unwrap();
    let objects = a["objects"].as_array().unwrap();
    let got: Vec<(&str, u64, Option<&str>)> = objects
        .iter()
        .map(|o| {
            (
                o["category"].as_str().unwrap(),
                o["instance"].as_u64().unwrap(),
                o["name"].as_str(),
            )
        })
        .collect();
    assert_eq!(
        got,
        [
            ("dishware", 0, Some("mug")),
            ("dishware", 1, Some("mug")),
            ("dishware", 2, Some("plate")),
            ("book", 0, None)
        ]
    );
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        html.contains("<td>mug 1</td>") && html.contains("<td>plate</td>"),
        "{html}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn unknown_flag_is_a_usage_error() {
    let out = run(&["inspect", "x.ply", "--bogus"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).starts_with("place-cloud: error:"));
}

#[test]
fn unknown_category_suggests_the_nearest_name() {
    let scan = repo_cloud("office_small.ply");
    let out = run(&["inspect", path_str(&scan), "--objects", "labtop,mouse"]);
    assert_eq!(out.status.code(), Some(2));
    let se = text(&out.stderr);
    assert!(se.contains("'labtop'") && se.contains("'laptop'"), "{se}");
    assert!(!se.contains("panicked"), "{se}");
}

#[test]
fn bad_flag_values_are_usage_errors() {
    let scan = repo_cloud("office_small.ply");
    let s = path_str(&scan);
    for args in [
        vec!["inspect", s, "--up", "0,0,0"],
        vec!["inspect", s, "--up", "1,2"],
        vec!["inspect", s, "--voxel", "0"],
        vec!["inspect", s, "--voxel", "nan"],
        vec!["inspect", s, "--objects", "book:0"],
        vec!["inspect", s, "--objects", "laptop,,mouse"],
        vec!["inspect", s, "--seed", "-1"],
        vec!["inspect", s, "--units", "inches"],
        vec!["inspect", s, "--color", "rgb.png"],
        vec!["inspect", "depth.png"],
    ] {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let se = text(&out.stderr);
        assert!(se.starts_with("place-cloud: error:"), "{args:?}: {se}");
        assert!(!se.contains("panicked"), "{se}");
    }
}

#[test]
fn inspect_office_small_finds_floor_desk_and_laptop_places() {
    let f = facts("office_small.scene.json");
    let scan = repo_cloud("office_small.ply");
    let v = json(&[
        "inspect",
        path_str(&scan),
        "--objects",
        "laptop,mouse,book:3,shoe",
    ]);
    assert_eq!(v["format"], "place-cloud/inspect@1");
    assert_scene_fields(&v);
    assert_eq!(v["scan"]["organised"], false);
    assert_eq!(v["scan"]["points"], f["points"]);

    // The cloud is in the first camera's frame, 1.4-1.6 m above the floor.
    let h = v["floor"]["sensor_height"].as_f64().unwrap();
    let h0 = f["sensor_height"].as_f64().unwrap();
    assert!(
        (h - h0).abs() < 0.03,
        "sensor height {h:.3}, generator {h0:.3}"
    );
    let up = &f["up_in_cloud"];
    let n = &v["floor"]["normal_sensor"];
    let dot: f64 = (0..3)
        .map(|k| up[k].as_f64().unwrap() * n[k].as_f64().unwrap())
        .sum();
    assert!(
        dot > 2f64.to_radians().cos(),
        "floor normal {n} vs truth {up}"
    );

    let floor = surfaces(&v)
        .iter()
        .find(|s| s["kind"] == "floor")
        .expect("a floor surface");
    assert!(floor["height"].as_f64().unwrap().abs() < 0.02);
    let desk_h = f["room"]["desk_height"].as_f64().unwrap();
    let (desk, dh) = table_near(&v, desk_h).expect("a table-kind surface");
    assert!(
        (dh - desk_h).abs() <= 0.03,
        "desk at {dh:.3}, generator {desk_h:.3}"
    );
    let [dw, dd] = [0, 1].map(|k| f["room"]["desk_size"][k].as_f64().unwrap());
    let area = desk["area"].as_f64().unwrap();
    assert!(
        area > 0.6 * dw * dd && area < 1.2 * dw * dd,
        "desk area {area:.3} of {:.3}",
        dw * dd
    );

    let id = desk["id"].as_u64().unwrap();
    assert!(
        candidates_on(&v, "laptop", id) > 0,
        "no laptop candidates on the desk"
    );
    let floor_id = floor["id"].as_u64().unwrap();
    assert!(
        candidates_on(&v, "shoe", floor_id) > 0,
        "no shoe candidates on the floor"
    );
    let book = v["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["category"] == "book")
        .unwrap();
    assert_eq!(book["count"], 3);
}

#[test]
fn inspect_office_small_prints_a_readable_summary() {
    let scan = repo_cloud("office_small.ply");
    let so = ok(&["inspect", path_str(&scan), "--objects", "laptop,shoe"]);
    for word in [
        "scan",
        "frame",
        "canonical_from_sensor",
        "floor",
        "surfaces",
        "table",
        "candidates",
        "laptop",
        "shoe",
    ] {
        assert!(so.contains(word), "summary lacks '{word}':\n{so}");
    }
}

#[test]
fn inspect_is_deterministic_for_a_seed() {
    let scan = repo_cloud("office_small.ply");
    let strip = |mut v: Value| {
        v.as_object_mut().unwrap().remove("timings_ms");
        v
    };
    let a = strip(json(&[
        "inspect",
        path_str(&scan),
        "--seed",
        "7",
        "--objects",
        "laptop",
    ]));
    let b = strip(json(&[
        "inspect",
        path_str(&scan),
        "--seed",
        "7",
        "--objects",
        "laptop",
    ]));
    assert_eq!(a, b);
}

#[test]
fn inspect_organised_depth_png_view() {
    let f = facts("office_view.scene.json");
    let depth = repo_cloud("office_view_depth.png");
    let intr = repo_cloud("office_view_intrinsics.json");
    let rgb = repo_cloud("office_view_rgb.png");
    let v = json(&[
        "inspect",
        path_str(&depth),
        "--intrinsics",
        path_str(&intr),
        "--color",
        path_str(&rgb),
        "--objects",
        "laptop",
        // Every valid pixel, as the generator counts them (the default drops >= 3 m).
        "--depth-trunc",
        "10",
    ]);
    assert_scene_fields(&v);
    assert_eq!(v["scan"]["organised"], true);
    assert_eq!(v["scan"]["image"], serde_json::json!([320, 240]));
    assert_eq!(v["scan"]["points"], f["points"]);
    let h = v["floor"]["sensor_height"].as_f64().unwrap();
    let h0 = f["sensor_height"].as_f64().unwrap();
    assert!(
        (h - h0).abs() < 0.03,
        "sensor height {h:.3}, generator {h0:.3}"
    );
    let desk_h = f["room"]["desk_height"].as_f64().unwrap();
    let (desk, dh) = table_near(&v, desk_h).expect("a table-kind surface");
    assert!(
        (dh - desk_h).abs() <= 0.03,
        "desk at {dh:.3}, generator {desk_h:.3}"
    );
    assert!(candidates_on(&v, "laptop", desk["id"].as_u64().unwrap()) > 0);
}

#[test]
fn inspect_out_writes_a_coloured_canonical_ply_and_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("viz");
    let scan = repo_cloud("office_small.ply");
    let v = json(&["inspect", path_str(&scan), "--out", path_str(&out)]);
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["inspect.json", "surfaces.ply"]);
    let saved: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("inspect.json")).unwrap()).unwrap();
    assert_eq!(saved["surfaces"], v["surfaces"]);

    let ply = place_cloud::cloud::read_ply(&out.join("surfaces.ply")).unwrap();
    assert_eq!(ply.len() as u64, v["scan"]["points"].as_u64().unwrap());
    // Canonical frame: floor points at z ~ 0 carry the floor colour.
    let colors = ply.colors.as_ref().expect("colours");
    let floor_coloured = ply
        .points
        .iter()
        .zip(colors)
        .filter(|(p, c)| p.z.abs() < 0.02 && **c == [120, 140, 170])
        .count();
    let near_floor = ply.points.iter().filter(|p| p.z.abs() < 0.02).count();
    assert!(
        floor_coloured * 10 > near_floor * 7,
        "{floor_coloured} of {near_floor} floor points coloured"
    );
    let (lo, hi) = ply.bounds().unwrap();
    assert!(lo.z > -0.1 && hi.z < 2.8, "z range {} .. {}", lo.z, hi.z);
}

#[test]
fn inspect_real_office1_kinect_view() {
    let path = shared_or_skip!("pcl/office1.pcd");
    let v = json(&["inspect", path_str(&path), "--objects", "laptop,shoe"]);
    assert_scene_fields(&v);
    assert_eq!(v["scan"]["organised"], true);
    let h = v["floor"]["sensor_height"].as_f64().unwrap();
    assert!((1.1..=1.5).contains(&h), "sensor height {h:.3}");
    let desk = surfaces(&v)
        .iter()
        .filter(|s| s["kind"] == "table")
        .filter(|s| (0.65..=0.85).contains(&s["height"].as_f64().unwrap()))
        .max_by(|a, b| {
            a["area"]
                .as_f64()
                .unwrap()
                .total_cmp(&b["area"].as_f64().unwrap())
        })
        .expect("a table-kind surface 0.65-0.85 m up");
    assert!(desk["area"].as_f64().unwrap() >= 0.3, "desk {desk}");
    assert!(candidates_on(&v, "laptop", desk["id"].as_u64().unwrap()) > 0);
    let floor = surfaces(&v)
        .iter()
        .find(|s| s["kind"] == "floor")
        .expect("floor");
    assert!(candidates_on(&v, "shoe", floor["id"].as_u64().unwrap()) > 0);
}

#[test]
fn millimetre_cloud_is_detected_and_units_mm_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut cloud = place_cloud::cloud::read_ply(&repo_cloud("office_small.ply")).unwrap();
    for p in &mut cloud.points {
        p.coords *= 1000.0;
    }
    let mm = dir.path().join("office_mm.ply");
    place_cloud::cloud::write_ply(
        &mm,
        &cloud,
        place_cloud::cloud::PlyEncoding::BinaryLittleEndian,
    )
    .unwrap();
    let out = dir.path().join("out");
    assert_bad_input(
        &["inspect", path_str(&mm), "--out", path_str(&out)],
        &mm,
        &["millimet"],
        &out,
    );

    let f = facts("office_small.scene.json");
    let v = json(&["inspect", path_str(&mm), "--units", "mm"]);
    let h = v["floor"]["sensor_height"].as_f64().unwrap();
    assert!(
        (h - f["sensor_height"].as_f64().unwrap()).abs() < 0.03,
        "sensor height {h}"
    );
    assert_eq!(v["scan"]["units_scale"], 0.001);
}

/// Bad input: exit 2, `place-cloud: error:` naming the file and saying every one of
/// `problem` (lower-case substrings of the message, all required), no panic, and `out`
/// holding no file.
fn assert_bad_input(args: &[&str], file: &Path, problem: &[&str], out: &Path) {
    let o = run(args);
    let se = text(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{args:?}: status {} stderr {se}",
        o.status
    );
    assert!(se.starts_with("place-cloud: error:"), "{se}");
    assert!(!se.contains("panicked"), "{se}");
    let name = file.file_name().unwrap().to_string_lossy();
    assert!(se.contains(&*name), "error does not name {name}: {se}");
    let lower = se.to_lowercase();
    assert!(
        problem.iter().all(|p| lower.contains(p)),
        "error does not say {problem:?}: {se}"
    );
    if out.exists() {
        let left: Vec<PathBuf> = std::fs::read_dir(out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        assert!(left.is_empty(), "output left behind: {left:?}");
    }
    assert!(
        o.stdout.is_empty(),
        "stdout on failure: {}",
        text(&o.stdout)
    );
}

/// Writes `bytes` to DIR/name and checks `inspect` refuses it, naming the file and
/// saying every one of `problem` (see [`assert_bad_input`]).
fn refuse(name: &str, bytes: &[u8], problem: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(name);
    std::fs::write(&p, bytes).unwrap();
    let out = dir.path().join("out");
    assert_bad_input(
        &["inspect", path_str(&p), "--out", path_str(&out), "--json"],
        &p,
        problem,
        &out,
    );
}

const PLY_HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";

#[test]
fn bad_input_empty_files() {
    refuse("empty.ply", b"", &["empty file", "0 bytes"]);
    refuse("empty.pcd", b"", &["empty file", "0 bytes"]);
}

#[test]
fn bad_input_header_promises_more_points() {
    let ply = "ply\nformat ascii 1.0\nelement vertex 10\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
    refuse(
        "short.ply",
        ply.as_bytes(),
        &["declares 10 vertices", "after 3", "truncated"],
    );
    let pcd = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 10\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 10\nDATA ascii\n0 0 0\n1 0 0\n";
    refuse(
        "short.pcd",
        pcd.as_bytes(),
        &["declares 10 points", "after 2", "truncated"],
    );
}

#[test]
fn bad_input_truncated_binary_body() {
    let mut ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    ply.extend(std::iter::repeat_n(0u8, 12 * 40 + 5));
    refuse(
        "truncated.ply",
        &ply,
        &["declares 100 vertices", "after 40", "truncated"],
    );
    let mut pcd = b"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 100\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 100\nDATA binary\n".to_vec();
    pcd.extend(std::iter::repeat_n(0u8, 12 * 40 + 5));
    refuse(
        "truncated.pcd",
        &pcd,
        &["declares 100 points", "485 bytes", "truncated"],
    );
}

#[test]
fn bad_input_nan_and_inf_coordinates() {
    let ply = format!("{PLY_HEAD}nan 0 0\n0 inf 0\n-inf nan 1\n");
    refuse(
        "nan.ply",
        ply.as_bytes(),
        &["no valid points", "all 3", "nan/inf"],
    );
}

#[test]
fn bad_input_unknown_types() {
    let ply = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
    refuse(
        "weird_type.ply",
        ply.as_bytes(),
        &["unknown ply property type 'float128'"],
    );
    let ply = "ply\nformat ebcdic 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
    refuse(
        "weird_format.ply",
        ply.as_bytes(),
        &["unknown format", "ebcdic"],
    );
    let pcd = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE Q Q Q\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n0 0 0\n";
    refuse(
        "weird_type.pcd",
        pcd.as_bytes(),
        &["field 'x'", "unknown type q"],
    );
    refuse("notes.txt", b"hello", &["unknown scan format", "extension"]);
}

#[test]
fn bad_input_a_directory() {
    let dir = tempfile::tempdir().unwrap();
    let scan = dir.path().join("scan.ply");
    std::fs::create_dir(&scan).unwrap();
    let out = dir.path().join("out");
    assert_bad_input(
        &["inspect", path_str(&scan), "--out", path_str(&out)],
        &scan,
        &["is a directory"],
        &out,
    );
}

#[test]
fn bad_input_missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let scan = dir.path().join("absent.pcd");
    let out = dir.path().join("out");
    assert_bad_input(
        &["inspect", path_str(&scan), "--out", path_str(&out)],
        &scan,
        &["no such file"],
        &out,
    );
}

#[test]
fn bad_input_zero_byte_depth_png() {
    let dir = tempfile::tempdir().unwrap();
    let depth = dir.path().join("depth.png");
    std::fs::write(&depth, b"").unwrap();
    let intr = dir.path().join("cam.json");
    std::fs::write(
        &intr,
        r#"{"fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5, "depth_scale": 0.001}"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    assert_bad_input(
        &[
            "inspect",
            path_str(&depth),
            "--intrinsics",
            path_str(&intr),
            "--out",
            path_str(&out),
        ],
        &depth,
        &["empty depth png", "0 bytes"],
        &out,
    );
}

#[test]
fn bad_input_bad_intrinsics_file() {
    let dir = tempfile::tempdir().unwrap();
    let depth = repo_cloud("office_view_depth.png");
    let intr = dir.path().join("cam.json");
    std::fs::write(&intr, r#"{"fx": 525, "fy": 525}"#).unwrap();
    let out = dir.path().join("out");
    assert_bad_input(
        &[
            "inspect",
            path_str(&depth),
            "--intrinsics",
            path_str(&intr),
            "--out",
            path_str(&out),
        ],
        &intr,
        &["intrinsics", "missing field 'cx'"],
        &out,
    );
}

#[test]
fn unwritable_out_exits_1_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("a_file");
    std::fs::write(&blocker, b"x").unwrap();
    let out = blocker.join("viz");
    let depth = repo_cloud("office_view_depth.png");
    let intr = repo_cloud("office_view_intrinsics.json");
    let o = run(&[
        "inspect",
        path_str(&depth),
        "--intrinsics",
        path_str(&intr),
        "--out",
        path_str(&out),
    ]);
    let se = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{se}");
    assert!(
        se.starts_with("place-cloud: error:") && se.contains("viz"),
        "{se}"
    );
    assert!(!se.contains("panicked"), "{se}");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only the blocker remains"
    );
    // --out naming an existing file is a usage error, caught before any work.
    let o = run(&[
        "inspect",
        path_str(&depth),
        "--intrinsics",
        path_str(&intr),
        "--out",
        path_str(&blocker),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}
