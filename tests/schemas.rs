//! The JSON Schemas in docs/schemas/: they are what the types generate (regenerate
//! with `place-cloud schemas docs/schemas`), and every JSON file the commands write
//! validates against its schema. The output folder's PLYs: the scan's `label` and the
//! objects' triangle mesh.

use crate::util::repo_cloud;
use place_cloud::file_schemas::{file_schemas, schema_text};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_place-cloud"))
        .args(args)
        .output()
        .expect("the place-cloud binary runs")
}

fn ok(args: &[&str]) {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn schema_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/schemas")
}

fn schema(file: &str) -> Value {
    let p = schema_dir().join(file);
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

/// Validates `file` (a JSON file) against `docs/schemas/<schema_file>`.
fn validate(file: &Path, schema_file: &str) {
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let value: Value = serde_json::from_str(&text).unwrap();
    validate_value(&value, schema_file, &file.display().to_string());
}

fn validate_value(value: &Value, schema_file: &str, what: &str) {
    let validator = jsonschema::validator_for(&schema(schema_file))
        .unwrap_or_else(|e| panic!("{schema_file} is not a valid schema: {e}"));
    let errors: Vec<String> = validator
        .iter_errors(value)
        .map(|e| e.to_string())
        .collect();
    assert!(
        errors.is_empty(),
        "{what} vs {schema_file}:\n{}",
        errors.join("\n")
    );
}

#[test]
fn committed_schemas_are_what_the_types_generate() {
    let dir = schema_dir();
    let mut expected = Vec::new();
    for fs in file_schemas() {
        let path = dir.join(fs.file);
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == schema_text(&fs),
            "{} differs from the types: run `cargo run --release -- schemas docs/schemas`",
            path.display()
        );
        expected.push(fs.file.to_string());
    }
    let mut present: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    present.sort();
    expected.sort();
    assert_eq!(
        present, expected,
        "docs/schemas holds a schema no type generates"
    );
}

#[test]
fn a_schema_rejects_a_broken_arrangement() {
    // a crude check that validation can fail: a wrong format and a missing field
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("a");
    ok(&[
        s(&repo_cloud("office_small.ply")),
        "--objects",
        "laptop",
        "--no-pictures",
        "--out",
        s(&out),
    ]);
    let text = std::fs::read_to_string(out.join("arrangement.json")).unwrap();
    let good: Value = serde_json::from_str(&text).unwrap();
    validate_value(&good, "arrangement.schema.json", "arrangement.json");
    let validator = jsonschema::validator_for(&schema("arrangement.schema.json")).unwrap();
    let mut bad = good.clone();
    bad["format"] = Value::from("place-cloud/arrangement@9");
    assert!(!validator.is_valid(&bad));
    let mut bad = good.clone();
    bad.as_object_mut().unwrap().remove("objects");
    assert!(!validator.is_valid(&bad));
    let mut bad = good;
    bad["objects"][0]["size"] = Value::from(vec![0.1, 0.2]);
    assert!(!validator.is_valid(&bad));
}

#[test]
fn every_json_file_the_commands_write_validates_against_its_schema() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let office = repo_cloud("office_small.ply");
    // main job, --json too
    let job = t.join("job");
    ok(&[
        s(&office),
        "--objects",
        "laptop,mouse,book:2,shoe",
        "--out",
        s(&job),
    ]);
    validate(&job.join("arrangement.json"), "arrangement.schema.json");
    let o = run(&[s(&office), "--objects", "laptop,shoe", "--json"]);
    assert!(o.status.success());
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    validate_value(&v, "arrangement.schema.json", "--json");
    // inspect
    let ins = t.join("inspect");
    ok(&[
        "inspect",
        s(&office),
        "--objects",
        "laptop,shoe",
        "--out",
        s(&ins),
    ]);
    validate(&ins.join("inspect.json"), "inspect.schema.json");
    // synth, train, eval
    let bench = t.join("bench");
    ok(&["synth", "--rooms", "3", "--no-pictures", "--out", s(&bench)]);
    validate(&bench.join("index.json"), "benchmark-index.schema.json");
    let index: Value =
        serde_json::from_str(&std::fs::read_to_string(bench.join("index.json")).unwrap()).unwrap();
    let rooms = index["rooms"].as_array().unwrap();
    assert_eq!(rooms.len(), 3);
    for r in rooms {
        validate(
            &bench.join(r["scene"].as_str().unwrap()),
            "scene.schema.json",
        );
    }
    let model = t.join("model.json");
    ok(&["train", s(&bench), "--out", s(&model), "--iterations", "2"]);
    validate(&model, "model.schema.json");
    let res = t.join("results");
    ok(&[
        "eval",
        s(&bench),
        "--folds",
        "3",
        "--methods",
        "open,height",
        "--scenario",
        "empty-room",
        "--out",
        s(&res),
    ]);
    validate(&res.join("eval.json"), "eval.schema.json");
    // batch over the benchmark's scans
    let batch = t.join("batch");
    ok(&[
        "batch",
        s(&bench),
        "--objects",
        "laptop,shoe",
        "--no-pictures",
        "--out",
        s(&batch),
    ]);
    validate(&batch.join("summary.json"), "batch-summary.schema.json");
    // rate export
    let sheets = t.join("sheets");
    ok(&[
        "rate",
        "export",
        "--scans",
        s(&office),
        "--objects",
        "laptop,book:2",
        "--methods",
        "dp,height",
        "--train",
        s(&bench),
        "--out",
        s(&sheets),
    ]);
    validate(&sheets.join("key.json"), "rating-key.schema.json");
    // the committed clouds' ground truth
    for e in std::fs::read_dir(repo_cloud("")).unwrap() {
        let p = e.unwrap().path();
        if p.to_string_lossy().ends_with(".scene.json") {
            validate(&p, "generated-scene.schema.json");
        }
    }
}

/// The header lines and the body of a binary PLY.
fn ply_parts(bytes: &[u8]) -> (Vec<String>, &[u8]) {
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .expect("a PLY header")
        + 11;
    let header = String::from_utf8_lossy(&bytes[..end])
        .lines()
        .map(str::to_string)
        .collect();
    (header, &bytes[end..])
}

fn element_count(header: &[String], name: &str) -> usize {
    header
        .iter()
        .find_map(|l| l.strip_prefix(&format!("element {name} ")))
        .unwrap_or_else(|| panic!("no element {name}"))
        .parse()
        .unwrap()
}

#[test]
fn the_output_folder_has_a_labelled_scan_and_a_mesh_of_the_objects() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    ok(&[
        s(&repo_cloud("office_small.ply")),
        "--objects",
        "laptop,mouse,book:2,shoe",
        "--no-pictures",
        "--out",
        s(&out),
    ]);
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("arrangement.json")).unwrap())
            .unwrap();
    // the frame is stated
    assert_eq!(report["units"], "metres");
    assert_eq!(report["angle_units"], "radians");
    assert_eq!(report["matrix_layout"], "row-major");
    let names = report["joint_names"].as_array().unwrap();
    assert_eq!(names.len(), 15);
    assert_eq!(
        (names[0].as_str(), names[14].as_str()),
        (Some("head"), Some("right_foot"))
    );
    for p in report["poses"].as_array().unwrap() {
        assert_eq!(p["joints"].as_array().unwrap().len(), 15);
    }
    let objects = report["objects"].as_array().unwrap();
    let placed: Vec<usize> = (0..objects.len())
        .filter(|&k| objects[k]["placed"] == true)
        .map(|k| k + 1)
        .collect();
    assert!(!placed.is_empty());

    // arrangement.ply: x y z (f32) rgb (u8) label (i32) = 19 bytes a point
    let bytes = std::fs::read(out.join("arrangement.ply")).unwrap();
    let (header, body) = ply_parts(&bytes);
    assert!(
        header.contains(&"property int label".to_string()),
        "{header:?}"
    );
    let n = element_count(&header, "vertex");
    assert_eq!(body.len(), n * 19);
    let mut counts = std::collections::BTreeMap::new();
    for k in 0..n {
        let o = k * 19 + 15;
        let label = i32::from_le_bytes(body[o..o + 4].try_into().unwrap());
        *counts.entry(label).or_insert(0usize) += 1;
    }
    let points = report["scan"]["points"].as_u64().unwrap() as usize;
    assert_eq!(
        counts.get(&0),
        Some(&points),
        "every scan point has label 0"
    );
    for k in &placed {
        assert!(
            counts.get(&(*k as i32)).copied().unwrap_or(0) > 0,
            "object {k} drawn"
        );
    }
    assert!(counts
        .keys()
        .any(|&l| l > 1000 && l <= 1000 + objects.len() as i32));

    // arrangement_objects.ply: 12 faces per box and per bone (14 bones a skeleton)
    let bytes = std::fs::read(out.join("arrangement_objects.ply")).unwrap();
    let (header, body) = ply_parts(&bytes);
    assert!(header.contains(&"property list uchar int vertex_indices".to_string()));
    assert!(header.contains(&"property int object_id".to_string()));
    let (nv, nf) = (
        element_count(&header, "vertex"),
        element_count(&header, "face"),
    );
    assert_eq!(body.len(), nv * 15 + nf * 17);
    let mut faces = std::collections::BTreeMap::new();
    for f in 0..nf {
        let o = nv * 15 + f * 17;
        assert_eq!(body[o], 3);
        for i in 0..3 {
            let v = i32::from_le_bytes(body[o + 1 + 4 * i..o + 5 + 4 * i].try_into().unwrap());
            assert!((0..nv as i32).contains(&v));
        }
        let id = i32::from_le_bytes(body[o + 13..o + 17].try_into().unwrap());
        *faces.entry(id).or_insert(0usize) += 1;
    }
    for k in &placed {
        assert_eq!(faces.get(&(*k as i32)), Some(&12), "object {k}: one box");
    }
    let bones = place_cloud::humans::skeleton::bones().len();
    for (id, n) in faces.iter().filter(|(id, _)| **id > 1000) {
        assert_eq!(*n, 12 * bones, "skeleton {id}");
    }
}
