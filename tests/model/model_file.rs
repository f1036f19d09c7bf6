//! The model file: round trip through a file, and malformed files rejected with an
//! error naming the file and the field.

use place_cloud::model::HumanModel;
use serde_json::Value;
use std::path::Path;

fn prior_value() -> Value {
    serde_json::from_str(&HumanModel::prior().to_json()).unwrap()
}

#[test]
fn a_model_round_trips_through_a_file() {
    let mut m = HumanModel::prior();
    m.alpha = 0.7;
    m.training.seed = u64::MAX;
    m.training.source = "test \"quoted\"".into();
    m.categories[3].activity = [0.1, 0.2, 0.3, 0.15, 0.25];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.json");
    std::fs::write(&path, m.to_json()).unwrap();
    let back = HumanModel::load(&path).unwrap();
    assert_eq!(back, m);
    assert_eq!(back.to_json(), m.to_json());
    let e = HumanModel::load(&dir.path().join("missing.json")).unwrap_err();
    assert!(e.to_string().contains("missing.json"), "{e}");
    // The embedded default parses and has every category.
    assert_eq!(HumanModel::embedded().categories.len(), 19);
}

/// Each malformed variant and a piece of the message it must give (the field).
#[test]
fn malformed_models_are_rejected_naming_the_field() {
    type Edit = fn(&mut Value);
    let edits: Vec<(&str, Edit)> = vec![
        ("format: expected 'place-cloud/model@1'", |v| {
            v["format"] = "place-cloud/model@0".into()
        }),
        ("alpha: missing", |v| {
            v.as_object_mut().unwrap().remove("alpha");
        }),
        ("alpha: must be > 0", |v| v["alpha"] = (-1.0).into()),
        ("alpha: expected a number", |v| v["alpha"] = "one".into()),
        ("categories.tv: missing", |v| {
            v["categories"].as_object_mut().unwrap().remove("tv");
        }),
        ("categories.sofa: unknown field", |v| {
            v["categories"]["sofa"] = v["categories"]["book"].clone();
        }),
        ("categories.book.dist.sigma: must be > 0", |v| {
            v["categories"]["book"]["dist"]["sigma"] = 0.0.into()
        }),
        ("categories.mouse.rel.kappa: must be >= 0", |v| {
            v["categories"]["mouse"]["rel"]["kappa"] = (-2.0).into()
        }),
        ("categories.tv.ori.mu: missing", |v| {
            v["categories"]["tv"]["ori"]
                .as_object_mut()
                .unwrap()
                .remove("mu");
        }),
        (
            "categories.book.activity: probabilities must sum to 1",
            |v| v["categories"]["book"]["activity"]["reading"] = 0.3.into(),
        ),
        (
            "categories.pen.activity.writing: a probability must be in [0, 1]",
            |v| v["categories"]["pen"]["activity"]["writing"] = 1.5.into(),
        ),
        ("categories.shoe.joint: unknown joint 'right_toe'", |v| {
            v["categories"]["shoe"]["joint"] = "right_toe".into()
        }),
        ("categories.deco.height: expected an object", |v| {
            v["categories"]["deco"]["height"] = Value::Array(vec![])
        }),
        ("pose_activity.standing.talking: missing", |v| {
            v["pose_activity"]["standing"]
                .as_object_mut()
                .unwrap()
                .remove("talking");
        }),
        ("type_prior: probabilities must sum to 1", |v| {
            v["type_prior"]["standing"] = 0.5.into()
        }),
        ("training.seed: expected a whole number >= 0", |v| {
            v["training"]["seed"] = (-3).into()
        }),
        ("training.rooms: expected a whole number >= 0", |v| {
            v["training"]["rooms"] = 1.5.into()
        }),
        ("extra: unknown field", |v| v["extra"] = 1.into()),
    ];
    assert!(edits.len() >= 8);
    let path = Path::new("/tmp/bad_model.json");
    for (want, edit) in edits {
        let mut v = prior_value();
        edit(&mut v);
        let text = serde_json::to_string_pretty(&v).unwrap();
        let e = HumanModel::from_json(&text, path)
            .expect_err(want)
            .to_string();
        assert!(e.contains("bad_model.json"), "{e}");
        assert!(e.contains(want), "wanted '{want}', got '{e}'");
    }
    // A duplicated key (which a plain JSON map would silently overwrite).
    let text = HumanModel::prior().to_json();
    let dup = text.replacen("\"alpha\": 1.0,", "\"alpha\": 1.0,\n  \"alpha\": 2.0,", 1);
    let e = HumanModel::from_json(&dup, path).unwrap_err().to_string();
    assert!(e.contains("alpha: appears more than once"), "{e}");
    let dup = text.replacen("\"book\": {", "\"book\": {\n      \"joint\": \"head\",", 1);
    let e = HumanModel::from_json(&dup, path).unwrap_err().to_string();
    assert!(
        e.contains("categories.book.joint: appears more than once"),
        "{e}"
    );
    // Not JSON at all, and an out-of-range number.
    let e = HumanModel::from_json("{\"format\": ", path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not valid JSON"), "{e}");
    let big = text.replacen("\"alpha\": 1.0", "\"alpha\": 1e999", 1);
    assert!(HumanModel::from_json(&big, path).is_err());
    assert!(HumanModel::from_json("[]", path)
        .unwrap_err()
        .to_string()
        .contains("expected an object"));
}
