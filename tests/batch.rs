//! `place-cloud batch`: over generated rooms (a `synth` benchmark is a folder of
//! scans), the committed office and the real Kinect office; a corrupt scan is
//! reported while the others finish; re-runs skip complete scans and redo
//! interrupted ones; shards split the scans; outputs match the main job's.

use crate::shared_or_skip;
use crate::util::repo_cloud;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const OBJECTS: &str = "laptop,mouse,book:2,shoe";

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_place-cloud"))
        .args(args)
        .output()
        .expect("the place-cloud binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn batch(scans: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "batch",
        scans.to_str().unwrap(),
        "--objects",
        OBJECTS,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

fn read_json(p: &Path) -> Value {
    let t = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&t).unwrap()
}

/// Two generated rooms from `synth` plus the committed office, in `dir/scans`.
fn scan_folder(dir: &Path) -> PathBuf {
    let scans = dir.join("scans");
    let out = run(&[
        "synth",
        "--rooms",
        "2",
        "--no-pictures",
        "--out",
        scans.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    std::fs::copy(
        repo_cloud("office_small.ply"),
        scans.join("office_small.ply"),
    )
    .unwrap();
    scans
}

/// Every file under `dir`, relative.
fn files(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    out.sort();
    out
}

fn outcome<'a>(summary: &'a Value, scan: &str) -> &'a Value {
    summary["outcomes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["scan"] == scan)
        .unwrap_or_else(|| panic!("{scan} not in the summary: {summary}"))
}

#[test]
fn a_corrupt_scan_is_reported_and_the_others_finish() {
    let dir = tempfile::tempdir().unwrap();
    let scans = scan_folder(dir.path());
    // A PLY cut off in its body, and one that is not a PLY at all.
    let good = std::fs::read(repo_cloud("office_small.ply")).unwrap();
    std::fs::write(scans.join("broken.ply"), &good[..good.len() * 3 / 5]).unwrap();
    std::fs::write(
        scans.join("garbage.pcd"),
        b"hello, I am not a point cloud\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let r = batch(&scans, &out, &["--jobs", "2"]);
    let stdout = text(&r.stdout);
    assert_eq!(r.status.code(), Some(2), "{stdout}\n{}", text(&r.stderr));
    assert!(
        stdout.contains("5 scans: 3 done, 0 skipped (complete), 2 failed"),
        "{stdout}"
    );
    assert!(stdout.contains("failed: broken.ply"), "{stdout}");
    let stderr = text(&r.stderr);
    assert!(stderr.contains("broken.ply"), "{stderr}");

    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["format"], "place-cloud/batch-summary@1");
    assert_eq!(
        (summary["done"].as_u64(), summary["failed"].as_u64()),
        (Some(3), Some(2))
    );
    for scan in [
        "kitchen_00/scan.ply",
        "office_00/scan.ply",
        "office_small.ply",
    ] {
        let o = outcome(&summary, scan);
        assert_eq!(o["status"], "done", "{o}");
        let placed = o["placed"].as_u64().unwrap() as usize;
        assert_eq!(placed + o["unplaced"].as_array().unwrap().len(), 5, "{o}");
        assert!(placed >= 3, "{o}");
        let report = read_json(&PathBuf::from(o["out"].as_str().unwrap()).join("arrangement.json"));
        assert_eq!(report["objects"].as_array().unwrap().len(), 5);
        let stages: Vec<&str> = o["timings_ms"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t[0].as_str().unwrap())
            .collect();
        for s in ["read", "downsample", "candidates", "poses", "gibbs"] {
            assert!(stages.contains(&s), "{s} missing from {stages:?}");
        }
    }
    // The errors name the file and the problem; the bad scans have no output at all.
    let broken = outcome(&summary, "broken.ply");
    assert_eq!(broken["status"], "failed");
    let e = broken["error"].as_str().unwrap();
    assert!(e.contains("broken.ply") && e.contains("truncated"), "{e}");
    let garbage = outcome(&summary, "garbage.pcd")["error"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(garbage.contains("garbage.pcd"), "{garbage}");
    assert!(!out.join("broken_ply").exists() || files(&out.join("broken_ply")).is_empty());
    // No temporary file is left anywhere.
    let all = files(&out);
    assert!(
        all.iter()
            .all(|f| !f.rsplit('/').next().unwrap().starts_with('.')),
        "{all:?}"
    );
    for scan in [
        "kitchen_00/scan_ply",
        "office_00/scan_ply",
        "office_small_ply",
    ] {
        for f in ["arrangement.json", "arrangement.ply", "topdown.png"] {
            assert!(
                all.contains(&format!("{scan}/{f}")),
                "{scan}/{f} missing: {all:?}"
            );
        }
    }
    // The CSV has a header and one row per scan, the failed ones with their error.
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(
        lines[0].starts_with("scan,status,placed,unplaced,error,wall_ms,"),
        "{}",
        lines[0]
    );
    assert_eq!(lines.len(), 6, "{csv}");
    assert!(
        lines.iter().any(|l| l.starts_with("broken.ply,failed,0,,")),
        "{csv}"
    );
}

#[test]
fn a_rerun_skips_complete_scans_and_redoes_interrupted_or_changed_ones() {
    let dir = tempfile::tempdir().unwrap();
    let scans = scan_folder(dir.path());
    let out = dir.path().join("out");
    let first = batch(&scans, &out, &["--no-pictures"]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let json = out.join("office_small_ply/arrangement.json");
    let before = std::fs::read(&json).unwrap();
    let modified = std::fs::metadata(&json).unwrap().modified().unwrap();

    let again = batch(&scans, &out, &["--no-pictures"]);
    let stdout = text(&again.stdout);
    assert!(again.status.success());
    assert!(stdout.contains("3 scans: 0 done, 3 skipped"), "{stdout}");
    assert_eq!(
        std::fs::metadata(&json).unwrap().modified().unwrap(),
        modified
    );
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(
        outcome(&summary, "office_small.ply")["placed"].as_u64(),
        Some(5)
    );

    // An interrupted scan (its arrangement.json, the last file written, is missing)
    // is redone, to the same bytes: the same seed gives the same arrangement.
    std::fs::remove_file(out.join("kitchen_00/scan_ply/arrangement.json")).unwrap();
    std::fs::write(json.with_file_name("arrangement.json"), b"{\"half\": ").unwrap();
    let third = batch(&scans, &out, &["--no-pictures"]);
    let stdout = text(&third.stdout);
    assert!(stdout.contains("3 scans: 2 done, 1 skipped"), "{stdout}");
    let after: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let mut b: Value = serde_json::from_slice(&before).unwrap();
    let mut a = after.clone();
    a["timings_ms"] = Value::Null;
    b["timings_ms"] = Value::Null;
    assert_eq!(a, b);

    // Another seed asks another question: every scan is redone.
    let fourth = batch(&scans, &out, &["--no-pictures", "--seed", "5"]);
    assert!(text(&fourth.stdout).contains("3 scans: 3 done, 0 skipped"));
}

#[test]
fn shards_split_the_scans_and_outputs_match_the_main_job() {
    let dir = tempfile::tempdir().unwrap();
    let scans = scan_folder(dir.path());
    let out = dir.path().join("out");
    let mut seen = Vec::new();
    for i in 0..2 {
        let shard = format!("{i}/2");
        let r = batch(
            &scans,
            &out,
            &["--shard", &shard, "--no-pictures", "--jobs", "1"],
        );
        assert!(r.status.success(), "{}", text(&r.stderr));
        let s = read_json(&out.join(format!("summary-{i}-of-2.json")));
        assert_eq!(s["shard"], serde_json::json!([i, 2]));
        for o in s["outcomes"].as_array().unwrap() {
            seen.push(o["scan"].as_str().unwrap().to_string());
        }
    }
    seen.sort();
    assert_eq!(
        seen,
        [
            "kitchen_00/scan.ply",
            "office_00/scan.ply",
            "office_small.ply"
        ],
        "the two shards together do every scan once"
    );
    assert!(!out.join("summary.json").exists());

    // The batch's arrangement of a scan is the main job's, for the same seed.
    let single = dir.path().join("single");
    let r = run(&[
        scans.join("office_small.ply").to_str().unwrap(),
        "--objects",
        OBJECTS,
        "--out",
        single.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    let mut a = read_json(&single.join("arrangement.json"));
    let mut b = read_json(&out.join("office_small_ply/arrangement.json"));
    for v in [&mut a, &mut b] {
        v["timings_ms"] = Value::Null;
        v["scan"]["path"] = Value::Null;
    }
    assert_eq!(a, b);
}

#[test]
fn a_list_file_of_real_scans() {
    let office1 = shared_or_skip!("pcl/office1.pcd");
    let dir = tempfile::tempdir().unwrap();
    let list = dir.path().join("scans.txt");
    std::fs::write(
        &list,
        format!(
            "# real Kinect office and the committed generated office\n{}\n\n{}\n",
            office1.display(),
            repo_cloud("office_small.ply").display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let r = batch(&list, &out, &[]);
    assert!(
        r.status.success(),
        "{}\n{}",
        text(&r.stdout),
        text(&r.stderr)
    );
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["done"].as_u64(), Some(2));
    for o in summary["outcomes"].as_array().unwrap() {
        assert_eq!(o["placed"].as_u64(), Some(5), "{o}");
        let d = PathBuf::from(o["out"].as_str().unwrap());
        assert!(
            d.starts_with(&out),
            "{} is outside {}",
            d.display(),
            out.display()
        );
        assert!(d.join("topdown.png").is_file());
    }
}

#[test]
fn bad_batch_arguments_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let out = dir.path().join("out");
    let cases: [(&[&str], &str); 4] = [
        (&["--shard", "2/2"], "i/n"),
        (&["--jobs", "0"], "--jobs 0"),
        (&["--method", "height"], "--train"),
        (&["--method", "nope"], "unknown"),
    ];
    let scans = repo_cloud("");
    for (extra, needle) in cases {
        let r = batch(&scans, &out, extra);
        assert_eq!(r.status.code(), Some(2), "{extra:?}");
        let e = text(&r.stderr);
        assert!(e.contains(needle), "{extra:?}: {e}");
    }
    let r = batch(&empty, &out, &[]);
    assert_eq!(r.status.code(), Some(2));
    assert!(text(&r.stderr).contains("no scans"), "{}", text(&r.stderr));
    assert!(!out.exists(), "a refused batch writes nothing");
}

#[test]
fn a_folder_missing_a_file_is_redone_not_counted_done() {
    // Issue 14: a failed save left arrangement.json without the PLY and the batch
    // counted the folder as done. A scan is skipped only when every file is there.
    let dir = tempfile::tempdir().unwrap();
    let list = dir.path().join("list.txt");
    std::fs::copy(
        repo_cloud("office_small.ply"),
        dir.path().join("office_small.ply"),
    )
    .unwrap();
    std::fs::write(&list, "office_small.ply\n").unwrap();
    let out = dir.path().join("out");
    let first = batch(&list, &out, &["--no-pictures"]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let scan = out.join("office_small_ply");
    std::fs::remove_file(scan.join("arrangement.ply")).unwrap();
    let again = batch(&list, &out, &["--no-pictures"]);
    let stdout = text(&again.stdout);
    assert!(stdout.contains("1 scans: 1 done, 0 skipped"), "{stdout}");
    assert_eq!(
        files(&scan),
        [
            "arrangement.json",
            "arrangement.ply",
            "arrangement_objects.ply",
            "index.html"
        ]
    );
    // Asking for pictures now: the folder without them is redone, with them.
    let third = batch(&list, &out, &[]);
    assert!(text(&third.stdout).contains("1 done, 0 skipped"));
    assert!(scan.join("topdown.png").is_file());
    let fourth = batch(&list, &out, &[]);
    assert!(text(&fourth.stdout).contains("0 done, 1 skipped"));
    // Nothing staged is left beside the scan folders.
    let mut beside: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    beside.sort();
    assert_eq!(beside, ["office_small_ply", "summary.csv", "summary.json"]);
}

#[test]
fn a_panicking_scan_is_failed_and_the_summary_is_written() {
    // Issue 14: `--up 1,0,0` on the office panicked in HumanPlacer::finish and took
    // the batch down (exit 101, no summary). Each scan is now isolated: whether
    // the cause is fixed (done, or a clean error) or not (a caught panic), both
    // scans are in the summary and nothing panics out.
    let dir = tempfile::tempdir().unwrap();
    for name in ["a.ply", "b.ply"] {
        std::fs::copy(repo_cloud("office_small.ply"), dir.path().join(name)).unwrap();
    }
    let list = dir.path().join("list.txt");
    std::fs::write(&list, "a.ply\nb.ply\n").unwrap();
    let out = dir.path().join("out");
    let o = batch(&list, &out, &["--no-pictures", "--up", "1,0,0"]);
    let err = text(&o.stderr);
    assert!(matches!(o.status.code(), Some(0) | Some(2)), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let summary = read_json(&out.join("summary.json"));
    for scan in ["a.ply", "b.ply"] {
        let x = outcome(&summary, scan);
        match x["status"].as_str() {
            Some("done") => assert!(out
                .join(scan.replace('.', "_"))
                .join("arrangement.json")
                .is_file()),
            Some("failed") => {
                let e = x["error"].as_str().unwrap();
                assert!(e.contains(scan), "{e}");
                assert!(!out.join(scan.replace('.', "_")).exists());
            }
            s => panic!("{scan}: {s:?}"),
        }
    }
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
}
