//! Every bound a flag sets is the library's: each settings type's `validate` (or
//! constructor) refuses the bad value and names the setting, and the CLI reports that
//! error as a usage error naming the flag (exit status 2, nothing written).

use crate::util::repo_cloud;
use place_cloud::evaluation::{EvalSettings, Scenario};
use place_cloud::job::ScanSettings;
use place_cloud::model::LearnSettings;
use place_cloud::placement::method::check_training;
use place_cloud::placement::{HumanSettings, Method};
use place_cloud::synth::benchmark::SynthSettings;
use place_cloud::{Error, Perception, PerceptionConfig};
use std::process::Command;

/// The setting an error names, or a panic naming the error.
fn setting(r: place_cloud::Result<()>) -> &'static str {
    match r {
        Err(Error::Invalid { name, .. }) => name,
        other => panic!("expected an invalid setting, got {other:?}"),
    }
}

#[test]
fn perception_refuses_a_voxel_outside_1mm_to_50cm_and_a_zero_up() {
    for v in [0.0, 0.0009, 0.51, f32::NAN, f32::INFINITY, -0.02] {
        let c = PerceptionConfig {
            downsample: v,
            ..PerceptionConfig::default()
        };
        assert_eq!(setting(c.validate()), "downsample", "{v}");
        assert!(Perception::new(&c).is_err(), "{v}");
    }
    for v in [0.001, 0.02, 0.5] {
        let c = PerceptionConfig {
            downsample: v,
            ..PerceptionConfig::default()
        };
        assert!(c.validate().is_ok(), "{v}");
    }
    let mut c = PerceptionConfig::default();
    c.gravity.up_hint = Some([0.0, 0.0, 0.0]);
    assert_eq!(setting(c.validate()), "up");
    c.gravity.up_hint = Some([0.0, f32::NAN, 1.0]);
    assert_eq!(setting(c.validate()), "up");
    let up = place_cloud::scene::unit_up([0.0, -2.0, 0.0]).unwrap();
    assert_eq!(up, [0.0, -1.0, 0.0]);
}

#[test]
fn a_scan_needs_a_point_limit_and_a_positive_unit() {
    let s = ScanSettings {
        max_points: 0,
        ..ScanSettings::default()
    };
    assert_eq!(setting(s.validate()), "max_points");
    let s = ScanSettings {
        units_scale: Some(0.0),
        ..ScanSettings::default()
    };
    assert_eq!(setting(s.validate()), "units_scale");
    assert!(ScanSettings::default().validate().is_ok());
    // The one scan path refuses it before reading anything.
    let e = place_cloud::job::prepare_scan(
        &place_cloud::cloud::ScanSource::File(repo_cloud("office_small.ply")),
        &[],
        None,
        &ScanSettings {
            max_points: 0,
            ..ScanSettings::default()
        },
        &place_cloud::Silent,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Invalid {
                name: "max_points",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn folds_iterations_rooms_and_resolution_have_library_bounds() {
    let eval = |folds| EvalSettings {
        folds,
        scenarios: Scenario::ALL.to_vec(),
        seed: 0,
    };
    assert_eq!(setting(eval(1).validate(20)), "folds");
    assert_eq!(setting(eval(21).validate(20)), "folds");
    assert!(eval(2).validate(20).is_ok() && eval(20).validate(20).is_ok());

    let learn = |iterations| LearnSettings {
        iterations,
        ..LearnSettings::default()
    };
    assert_eq!(setting(learn(0).validate()), "iterations");
    assert_eq!(
        setting(learn(LearnSettings::MAX_ITERATIONS + 1).validate()),
        "iterations"
    );
    assert!(learn(LearnSettings::MAX_ITERATIONS).validate().is_ok());
    let mut human = HumanSettings::default();
    human.learn.iterations = 0;
    assert_eq!(setting(human.validate()), "iterations");
    assert!(HumanSettings::default().validate().is_ok());

    let synth = |rooms, resolution| {
        let mut s = SynthSettings {
            rooms,
            ..SynthSettings::default()
        };
        s.scan.resolution = resolution;
        s.validate()
    };
    assert_eq!(setting(synth(0, [320, 240])), "rooms");
    assert_eq!(
        setting(synth(SynthSettings::MAX_ROOMS + 1, [320, 240])),
        "rooms"
    );
    assert_eq!(setting(synth(20, [15, 240])), "resolution");
    assert_eq!(setting(synth(20, [320, 1281])), "resolution");
    assert!(synth(20, [16, 1280]).is_ok());
}

#[test]
fn methods_that_learn_need_labelled_rooms() {
    assert!(check_training(&[Method::Dp, Method::Fmm, Method::Human], false).is_ok());
    assert_eq!(setting(check_training(&[Method::Height], false)), "method");
    assert!(check_training(&[Method::Height], true).is_ok());
    let e = check_training(&[Method::Dp, Method::Height, Method::Obj], false).unwrap_err();
    assert!(e.to_string().contains("height, obj learn from"), "{e}");
}

#[test]
fn the_cli_names_the_flag_of_a_bad_setting() {
    let scan = repo_cloud("office_small.ply");
    let scan = scan.to_str().unwrap();
    let out = tempfile::tempdir().unwrap();
    let bench = out.path().join("bench");
    let bench = bench.to_str().unwrap();
    let model = out.path().join("model.json");
    let model = model.to_str().unwrap();
    let cases: [(Vec<&str>, &str); 7] = [
        (
            vec!["inspect", scan, "--voxel", "0.6"],
            "--voxel: must be between 0.001 and 0.5 metres, got 0.6",
        ),
        (
            vec!["inspect", scan, "--max-points", "0"],
            "--max-points: must be at least 1",
        ),
        (vec!["inspect", scan, "--up", "0,0,0"], "not a direction"),
        (
            vec![scan, "--objects", "laptop", "--method", "height"],
            "--method: height learns from labelled rooms",
        ),
        (
            vec!["synth", "--rooms", "0", "--out", bench],
            "--rooms: must be 1-1000, got 0",
        ),
        (
            vec!["synth", "--resolution", "8x8", "--out", bench],
            "--resolution: each side must be 16-1280 pixels, got 8x8",
        ),
        (
            vec!["train", bench, "--out", model, "--iterations", "101"],
            "--iterations: must be 1-100, got 101",
        ),
    ];
    for (args, needle) in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_place-cloud"))
            .args(&args)
            .output()
            .expect("the binary runs");
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(needle), "{args:?}: {e}");
        assert!(!out.path().join("bench").exists() && !out.path().join("model.json").exists());
    }
}
