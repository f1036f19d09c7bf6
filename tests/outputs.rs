//! Outputs that are never mixed (issue 14 item 4, issue 13 item 4): `--out` is
//! replaced as a whole, a failed or killed run leaves the previous folder as it was,
//! leftovers of killed runs are removed by the next run; and CLI hygiene: a closed
//! stdout ends quietly, messages say what was written, `--existing` names the field.

use crate::util::repo_cloud;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Instant;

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

/// The main job on the committed office with `objects`, into `out`.
fn arrange_args<'a>(out: &'a Path, objects: &'a str, seed: &'a str) -> Vec<String> {
    vec![
        repo_cloud("office_small.ply").to_str().unwrap().to_string(),
        "--objects".into(),
        objects.into(),
        "--seed".into(),
        seed.into(),
        "--out".into(),
        out.to_str().unwrap().into(),
    ]
}

fn arrange(out: &Path, objects: &str, seed: &str) -> Output {
    bin()
        .args(arrange_args(out, objects, seed))
        .output()
        .unwrap()
}

/// Every entry under `dir` (recursive), by relative path, with its bytes
/// (`<dir>` for a folder).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                out.insert(rel, b"<dir>".to_vec());
                walk(root, &p, out);
            } else {
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(dir, dir, &mut m);
    m
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Whether `files` are exactly what one complete run with pictures for the
/// categories `heatmaps` writes: the fixed files, one heatmap per category, and
/// only the optional pictures besides.
fn complete_files(files: &[String], heatmaps: &[&str]) -> bool {
    let mut must: Vec<String> = [
        "arrangement.json",
        "arrangement.ply",
        "arrangement_objects.ply",
        "index.html",
        "topdown.png",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    must.extend(heatmaps.iter().map(|c| format!("heatmap_{c}.png")));
    let optional = ["perspective.png", "poses_heatmap.png", "potential.png"];
    must.iter().all(|m| files.contains(m))
        && files
            .iter()
            .all(|f| must.contains(f) || optional.contains(&f.as_str()))
}

/// Whether two snapshots of an output folder are the same run's: the same files,
/// the same bytes except `arrangement.json`'s `timings_ms` and `index.html`
/// (which shows the timings).
fn same_run(a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>) -> bool {
    let json = |v: &[u8]| {
        let mut j: serde_json::Value = serde_json::from_slice(v).unwrap();
        j["timings_ms"] = serde_json::Value::Null;
        j
    };
    a.len() == b.len()
        && a.iter().all(|(k, v)| match (k.as_str(), b.get(k)) {
            (_, None) => false,
            ("arrangement.json", Some(w)) => json(v) == json(w),
            ("index.html", Some(_)) => true,
            (_, Some(w)) => v == w,
        })
}

/// The categories in `dir/arrangement.json`.
fn categories(dir: &Path) -> Vec<String> {
    let t = std::fs::read_to_string(dir.join("arrangement.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&t).unwrap();
    v["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["category"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_failed_save_leaves_the_previous_folder_byte_identical() {
    // Issue 14: index.html made a folder in a previous run's folder, rerun with
    // another seed. The old version deleted the PLY and the PNGs and kept the JSON.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let first = arrange(&out, "laptop,mouse", "0");
    assert!(first.status.success(), "{}", text(&first.stderr));
    std::fs::remove_file(out.join("index.html")).unwrap();
    std::fs::create_dir(out.join("index.html")).unwrap();
    let before = snapshot(&out);
    assert!(before.contains_key("arrangement.ply") && before["index.html"] == b"<dir>");

    let second = arrange(&out, "laptop,mouse", "3");
    let err = text(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(err.starts_with("place-cloud: error: --out "), "{err}");
    assert!(
        err.contains("index.html") && err.contains("not a plain file"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(snapshot(&out) == before, "the previous folder changed");
    assert_eq!(names(tmp.path()), ["out"], "nothing new beside it");
}

#[test]
fn a_reused_out_holds_only_the_new_runs_files() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let first = arrange(&out, "laptop,mouse,book", "0");
    assert!(first.status.success(), "{}", text(&first.stderr));
    assert!(complete_files(&names(&out), &["book", "laptop", "mouse"]));

    let second = arrange(&out, "shoe", "0");
    assert!(second.status.success(), "{}", text(&second.stderr));
    let now = names(&out);
    assert!(complete_files(&now, &["shoe"]), "stale files kept: {now:?}");
    assert_eq!(categories(&out), ["shoe"]);
    assert_eq!(names(tmp.path()), ["out"]);
    let said = text(&second.stdout);
    let pngs = now.iter().filter(|f| f.ends_with(".png")).count();
    let wrote = format!(
        "arrangement.json, arrangement.ply, arrangement_objects.ply, index.html and {pngs} pictures"
    );
    assert!(said.contains(&wrote), "{said}");

    // --no-pictures replaces the folder too, and says what it wrote.
    let mut args = arrange_args(&out, "mouse", "0");
    args.push("--no-pictures".into());
    let third = bin().args(&args).output().unwrap();
    assert!(third.status.success(), "{}", text(&third.stderr));
    assert_eq!(
        names(&out),
        [
            "arrangement.json",
            "arrangement.ply",
            "arrangement_objects.ply",
            "index.html"
        ]
    );
    let said = text(&third.stdout);
    assert!(
        said.contains("wrote ")
            && said.contains(
                ": arrangement.json, arrangement.ply, arrangement_objects.ply and index.html;"
            ),
        "{said}"
    );
    assert!(!said.contains("picture"), "{said}");

    // A folder that is not a place-cloud output is refused, untouched.
    let mine = tmp.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("thesis.tex"), b"mine").unwrap();
    let o = arrange(&mine, "mouse", "0");
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("thesis.tex"), "{err}");
    assert_eq!(names(&mine), ["thesis.tex"]);
}

#[test]
fn kill_9_at_random_points_never_leaves_a_mixed_or_stale_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // The previous run: other objects, so a mixed folder would show.
    let clock = Instant::now();
    let first = arrange(&out, "laptop,mouse", "0");
    let full = clock.elapsed();
    assert!(first.status.success(), "{}", text(&first.stderr));
    let mut expected = snapshot(&out);
    let previous = expected.clone();
    let mut new_states = Vec::new();

    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    let (mut completed, mut leftovers, mut missing) = (0, 0, 0);
    for round in 0..20 {
        let mut child = bin()
            .args(arrange_args(&out, "book,shoe", "1"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        if round % 2 == 0 {
            // Uniform over 20 % to 110 % of a full run: reading, Gibbs, the writes.
            std::thread::sleep(full.mul_f64(rng.random_range(0.2..1.1)));
        } else {
            // Aimed at the writes: 0-40 ms after the staging folder appears.
            let clock = Instant::now();
            while !names(tmp.path())
                .iter()
                .any(|n| n.starts_with(".out.staged-"))
                && child.try_wait().unwrap().is_none()
                && clock.elapsed() < full * 10
            {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            std::thread::sleep(std::time::Duration::from_millis(rng.random_range(0..40)));
        }
        let _ = child.kill(); // SIGKILL
        let status = child.wait().unwrap();
        if status.success() {
            completed += 1;
        }
        if !out.exists() {
            // Killed between moving the old folder aside and renaming the new one
            // in (two renames): no folder, which is neither mixed nor stale.
            missing += 1;
            expected = BTreeMap::new();
            continue;
        }
        // Either the previous folder, byte for byte, or the new run's, whole.
        let now = snapshot(&out);
        if now != expected {
            let files = names(&out);
            assert!(
                complete_files(&files, &["book", "shoe"]),
                "round {round}: a mixed folder: {files:?}"
            );
            assert_eq!(categories(&out), ["book", "shoe"], "round {round}");
            new_states.push(now.clone());
            expected = now;
        }
        let beside = names(tmp.path());
        leftovers += beside.len() - 1;
        for n in &beside {
            assert!(
                n == "out" || n.starts_with(".out.staged-"),
                "round {round}: {n} is not ours"
            );
        }
    }
    eprintln!(
        "20 kills (full run {full:?}): {completed} completed first, {leftovers} staged \
         leftovers seen, {missing} times no folder"
    );
    // The next run removes every leftover and writes a whole folder.
    let last = arrange(&out, "book,shoe", "1");
    assert!(last.status.success(), "{}", text(&last.stderr));
    assert_eq!(names(tmp.path()), ["out"], "leftovers not removed");
    // Every new folder seen was that run's whole output, file for file (a folder
    // with a file of another run under the same name would differ).
    let reference = snapshot(&out);
    assert!(complete_files(&names(&out), &["book", "shoe"]));
    for (k, state) in new_states.iter().enumerate() {
        assert!(
            same_run(state, &reference),
            "new folder {k} is not one run's"
        );
    }
    assert!(!same_run(&previous, &reference));
}

/// A pipe whose reading end is already closed: every write to it fails with EPIPE.
fn closed_pipe() -> std::io::PipeWriter {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    writer
}

#[test]
fn a_closed_stdout_ends_quietly() {
    let office = repo_cloud("office_small.ply");
    let cases: [&[&str]; 3] = [
        &["--help"],
        &["inspect", "--help"],
        &[office.to_str().unwrap(), "--objects", "mouse", "--json"],
    ];
    for args in cases {
        let o = bin()
            .args(args)
            .stdout(closed_pipe())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = text(&o.stderr);
        assert_ne!(o.status.code(), Some(101), "{args:?}: {err}");
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}

#[test]
fn an_absurd_existing_position_names_the_file_and_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let given = tmp.path().join("given.json");
    std::fs::write(
        &given,
        r#"{"frame": "canonical", "objects": [{"category": "laptop", "position": [1e30, 0, 0.7], "yaw": 0}]}"#,
    )
    .unwrap();
    let office = repo_cloud("office_small.ply");
    let o = run(&[
        office.to_str().unwrap(),
        "--objects",
        "mouse",
        "--existing",
        given.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("given.json: objects[0]: \"position\"") && err.contains("1000 m"),
        "{err}"
    );
    assert!(!err.contains("Psi"), "{err}");
}
