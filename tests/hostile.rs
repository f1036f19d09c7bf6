//! Hostile input at the readers (issue 14): special files refused before they are
//! opened, byte and point limits, data the header declares but the file lacks,
//! values that do not fit their type, absurd extents, control bytes in messages.
//! The CLI cases run the binary under a 1 GiB address-space limit (`ulimit -v`) and
//! a 5 s watchdog: a run that blocks or grows fails the test.

use crate::util::repo_cloud;
use place_cloud::cloud::{read_scan, read_scan_with, ReadOptions, ScanSource};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Limits of every CLI run here: 5 s wall, 1 GiB of address space.
const TIMEOUT: Duration = Duration::from_secs(5);
const MAX_VM_KIB: u64 = 1 << 20;

struct Run {
    code: Option<i32>,
    stderr: Vec<u8>,
    stdout: Vec<u8>,
    secs: f64,
}

/// Runs the binary under `ulimit -v 1 GiB`; kills it and fails after 5 s.
fn run_limited(args: &[&str]) -> Run {
    run_within(args, TIMEOUT)
}

/// [`run_limited`] with another time limit.
fn run_within(args: &[&str], timeout: Duration) -> Run {
    let bin = env!("CARGO_BIN_EXE_place-cloud");
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MAX_VM_KIB} && exec \"$0\" \"$@\""))
        .arg(bin)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    let start = Instant::now();
    loop {
        if let Some(_status) = child.try_wait().unwrap() {
            break;
        }
        if start.elapsed() > timeout {
            child.kill().ok();
            child.wait().ok();
            panic!("place-cloud {args:?} still running after {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let secs = start.elapsed().as_secs_f64();
    let out = child.wait_with_output().unwrap();
    Run {
        code: out.status.code(),
        stderr: out.stderr,
        stdout: out.stdout,
        secs,
    }
}

/// Asserts exit 2 within the limits, stderr naming `name` and saying one of `what`,
/// no panic, nothing on stdout, no raw control byte.
fn assert_refused(args: &[&str], name: &str, what: &[&str]) -> String {
    assert_refused_within(args, name, what, TIMEOUT)
}

/// [`assert_refused`] with another time limit.
fn assert_refused_within(args: &[&str], name: &str, what: &[&str], timeout: Duration) -> String {
    let r = run_within(args, timeout);
    let se = String::from_utf8_lossy(&r.stderr).into_owned();
    assert_eq!(r.code, Some(2), "{args:?}: exit {:?}, stderr {se}", r.code);
    assert!(r.secs < timeout.as_secs_f64(), "{args:?}: {} s", r.secs);
    assert!(se.starts_with("place-cloud: error:"), "{se}");
    assert!(!se.contains("panicked"), "{se}");
    assert!(se.contains(name), "does not name {name}: {se}");
    assert!(
        what.iter().any(|w| se.contains(w)),
        "does not say {what:?}: {se}"
    );
    assert!(
        r.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&r.stdout)
    );
    let body = &r.stderr[..r.stderr.len().saturating_sub(1)]; // the final newline
    assert!(
        !body.iter().any(|&b| b < 0x20 && b != b'\n'),
        "raw control byte in {se:?}"
    );
    se
}

fn office() -> String {
    repo_cloud("office_small.ply").display().to_string()
}

/// A FIFO with no writer in `dir`.
fn fifo(dir: &Path) -> PathBuf {
    let p = dir.join("pipe.ply");
    let ok = Command::new("mkfifo")
        .arg(&p)
        .status()
        .expect("mkfifo runs");
    assert!(ok.success());
    p
}

#[test]
fn inspect_dev_zero_is_refused_unopened() {
    assert_refused(
        &["inspect", "/dev/zero"],
        "/dev/zero",
        &["is a character device"],
    );
    assert_refused(
        &["inspect", "/dev/urandom"],
        "/dev/urandom",
        &["is a character device"],
    );
}

#[test]
fn a_fifo_with_no_writer_does_not_block() {
    let dir = tempfile::tempdir().unwrap();
    let p = fifo(dir.path());
    let s = p.to_str().unwrap();
    assert_refused(&["inspect", s], "pipe.ply", &["is a named pipe (FIFO)"]);
    assert_refused(
        &[s, "--objects", "laptop"],
        "pipe.ply",
        &["is a named pipe (FIFO)"],
    );
}

#[test]
fn every_file_flag_refuses_special_files() {
    let dir = tempfile::tempdir().unwrap();
    let p = fifo(dir.path());
    let f = p.to_str().unwrap();
    let o = office();
    let at_zero = "@/dev/zero".to_string();
    let at_fifo = format!("@{f}");
    for (args, name) in [
        (vec![o.as_str(), "--objects", at_zero.as_str()], "/dev/zero"),
        (
            vec!["inspect", o.as_str(), "--objects", at_zero.as_str()],
            "/dev/zero",
        ),
        (vec![o.as_str(), "--objects", at_fifo.as_str()], "pipe.ply"),
        (
            vec![o.as_str(), "--objects", "laptop", "--sizes", f],
            "pipe.ply",
        ),
        (
            vec![o.as_str(), "--objects", "laptop", "--model", f],
            "pipe.ply",
        ),
    ] {
        assert_refused(
            &args,
            name,
            &["is a character device", "is a named pipe (FIFO)"],
        );
    }
    // --existing is read after perception: a longer limit on a loaded machine.
    assert_refused_within(
        &[&o, "--objects", "laptop", "--existing", "/dev/zero"],
        "/dev/zero",
        &["is a character device"],
        Duration::from_secs(120),
    );
    // A depth PNG whose intrinsics are a FIFO.
    let depth = repo_cloud("office_view_depth.png").display().to_string();
    assert_refused(
        &["inspect", &depth, "--intrinsics", f],
        "pipe.ply",
        &["is a named pipe (FIFO)"],
    );
    // A folder as the object list.
    let d = dir.path().display().to_string();
    let at_dir = format!("@{d}");
    assert_refused(&[&o, "--objects", &at_dir], &d, &["is a directory"]);
}

#[test]
fn text_inputs_are_capped_at_64_mib() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("objects.txt");
    // Sparse: 65 MiB of zeros without writing them.
    std::fs::File::create(&p)
        .unwrap()
        .set_len(65 << 20)
        .unwrap();
    let at = format!("@{}", p.display());
    let se = assert_refused(
        &[&office(), "--objects", &at],
        "objects.txt",
        &["more than the 64.0 MiB"],
    );
    assert!(se.contains("68157440 bytes"), "{se}");
}

#[test]
fn max_points_refuses_a_larger_scan_naming_count_limit_and_flag() {
    let o = office();
    for args in [
        vec!["inspect", o.as_str(), "--max-points", "1000"],
        vec![o.as_str(), "--objects", "laptop", "--max-points", "1000"],
    ] {
        let se = assert_refused(&args, "office_small.ply", &["declares"]);
        assert!(
            se.contains("declares 121415 points, more than the limit of 1000")
                && se.contains("--max-points"),
            "{se}"
        );
    }
    // At the exact count it reads.
    let r = run_limited(&["inspect", &o, "--max-points", "121415", "--json"]);
    assert_eq!(r.code, Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    let r = run_limited(&["inspect", &o, "--max-points", "0"]);
    assert_eq!(r.code, Some(2));
}

#[test]
fn a_scan_file_beyond_the_byte_cap_is_refused_unread() {
    // --max-points 1000 allows 1 GiB (the floor of 32 bytes a point); a sparse file
    // one byte larger is refused by its size, without being read.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.pcd");
    let mut f = std::fs::File::create(&p).unwrap();
    f.write_all(b"VERSION 0.7\n").unwrap();
    f.set_len((1 << 30) + 1).unwrap();
    let se = assert_refused(
        &["inspect", p.to_str().unwrap(), "--max-points", "1000"],
        "huge.pcd",
        &["is 1073741825 bytes"],
    );
    assert!(se.contains("--max-points"), "{se}");
}

// ---- the library readers ----

fn write(dir: &Path, name: &str, bytes: &[u8]) -> ScanSource {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    ScanSource::File(p)
}

fn err(src: &ScanSource) -> String {
    read_scan(src).unwrap_err().to_string()
}

const PLY_XYZ: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";

#[test]
fn declared_faces_the_file_lacks_are_an_error() {
    let dir = tempfile::tempdir().unwrap();
    // ascii: 4 billion faces declared after the vertices, none there.
    let s = format!("{PLY_XYZ}element face 4000000000\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
    let e = err(&write(dir.path(), "faces.ply", s.as_bytes()));
    assert!(
        e.contains("faces.ply: header declares 4000000000 faces but the body ends after 0"),
        "{e}"
    );
    // binary, fixed-size records after the vertices: 2 declared, 1 there.
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement edge 2\nproperty int a\nproperty int b\nend_header\n".to_vec();
    b.extend_from_slice(&[0u8; 12 + 8]);
    let e = err(&write(dir.path(), "edges.ply", &b));
    assert!(
        e.contains("declares 2 'edge' elements but the body ends after 1"),
        "{e}"
    );
    // binary, lists after the vertices.
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 4000000000\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    b.extend_from_slice(&[0u8; 12]);
    b.extend_from_slice(&[3, 0, 0, 0, 0]); // one face cut short
    let e = err(&write(dir.path(), "bfaces.ply", &b));
    assert!(
        e.contains("declares 4000000000 faces but the body ends after 0"),
        "{e}"
    );
    // Complete faces read.
    let s = format!("{PLY_XYZ}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    let dir2 = tempfile::tempdir().unwrap();
    let src = write(dir2.path(), "ok.ply", s.as_bytes());
    let c = place_cloud::cloud::read_ply(src.path()).unwrap();
    assert_eq!(c.len(), 3);
}

#[test]
fn ascii_values_must_fit_their_declared_type() {
    let head = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n";
    for (props, line, want) in [
        (
            "property int8 label\n",
            "0 0 0 1.52",
            "'1.52' is not a value of type char (int8) (property 'label')",
        ),
        (
            "property uchar red\nproperty uchar green\nproperty uchar blue\n",
            "0 0 0 300 0 0",
            "'300' is not a value of type uchar (uint8) (property 'red')",
        ),
        (
            "property ushort s\n",
            "0 0 0 -1",
            "'-1' is not a value of type ushort (uint16)",
        ),
        (
            "property int i\n",
            "0 0 0 nan",
            "'nan' is not a value of type int (int32)",
        ),
        (
            "property float f\n",
            "0 0 0 1e39",
            "'1e39' is not a value of type float (float32)",
        ),
    ] {
        let s = format!("{head}{props}end_header\n{line}\n");
        let e = place_cloud::cloud::read_ply_bytes(s.as_bytes(), Path::new("t.ply"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{props}: {e}");
    }
    // Lists: the count and each item are typed.
    let s = format!("{head}end_header\n0 0 0\n").replace(
        "property float z\n",
        "property float z\nproperty list uchar uchar l\n",
    );
    let s = s.replace("0 0 0\n", "0 0 0 2 1 256\n");
    let e = place_cloud::cloud::read_ply_bytes(s.as_bytes(), Path::new("t.ply"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("'256' is not a value of type uchar"), "{e}");
    // PCD ascii: U 1 of 300, I 1 of 1.52; F 4 of 1e39; nan in a float is fine.
    let pcd = |ty: &str, size: &str, v: &str| {
        format!("VERSION 0.7\nFIELDS x y z t\nSIZE 4 4 4 {size}\nTYPE F F F {ty}\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 0\n1 2 3 {v}\n")
    };
    for (ty, size, v, want) in [
        (
            "U",
            "1",
            "300",
            "'300' is not a value of field 't' (TYPE U 1)",
        ),
        (
            "I",
            "1",
            "1.52",
            "'1.52' is not a value of field 't' (TYPE I 1)",
        ),
        (
            "F",
            "4",
            "1e39",
            "'1e39' is not a value of field 't' (TYPE F 4)",
        ),
    ] {
        let e = place_cloud::cloud::read_pcd_bytes(pcd(ty, size, v).as_bytes(), Path::new("t.pcd"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(want) && e.contains("ascii point 1"), "{e}");
    }
    let c = place_cloud::cloud::read_pcd_bytes(pcd("F", "4", "nan").as_bytes(), Path::new("t.pcd"))
        .unwrap();
    assert_eq!(c.len(), 2);
    let c = place_cloud::cloud::read_pcd_bytes(pcd("U", "1", "255").as_bytes(), Path::new("t.pcd"))
        .unwrap();
    assert_eq!(c.len(), 2);
}

/// A binary PCD of a 60 x 60 grid of floor points, 2 cm apart, at z = 1 m.
fn floor_pcd() -> Vec<u8> {
    let n = 3600;
    let mut b = format!("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\nPOINTS {n}\nDATA binary\n").into_bytes();
    for i in 0..n {
        for v in [(i % 60) as f32 * 0.02, (i / 60) as f32 * 0.02, 1.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    b
}

#[test]
fn an_absurd_extent_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = floor_pcd();
    let body = b.len() - 3600 * 12;
    // Flip point 1000's x into 1e20 m (the "10 flipped bytes" case).
    b[body + 1000 * 12..body + 1000 * 12 + 4].copy_from_slice(&1e20f32.to_le_bytes());
    let src = write(dir.path(), "flipped.pcd", &b);
    let e = err(&src);
    assert!(
        e.starts_with("flipped.pcd: ") || e.contains("/flipped.pcd: "),
        "{e}"
    );
    assert!(
        e.contains("1 of 3600 points lie beyond 1e5 m from the origin")
            && e.contains("x 0.00 to 1.0e20"),
        "{e}"
    );
    // Just inside the limit it reads (and the millimetre check then decides).
    let mut ok = floor_pcd();
    ok[body..body + 4].copy_from_slice(&9.9e4f32.to_le_bytes());
    assert!(read_scan(&write(dir.path(), "far.pcd", &ok)).is_ok());
    // The limit applies after units: 2e5 mm is 200 m.
    let mut mm = floor_pcd();
    mm[body..body + 4].copy_from_slice(&2e5f32.to_le_bytes());
    let src = write(dir.path(), "mm.pcd", &mm);
    assert!(err(&src).contains("beyond 1e5 m"));
    let opts = ReadOptions {
        units: place_cloud::cloud::Units::Millimetres,
        ..ReadOptions::default()
    };
    assert!(read_scan_with(&src, &opts).is_ok());
    // Through the CLI: exit 2, the file named, not "only 0 points".
    let se = assert_refused(
        &["inspect", dir.path().join("flipped.pcd").to_str().unwrap()],
        "flipped.pcd",
        &["beyond 1e5 m"],
    );
    assert!(!se.contains("only 0 points"), "{se}");
}

#[test]
fn max_points_applies_to_declared_counts_in_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let src = write(dir.path(), "floor.pcd", &floor_pcd());
    let opts = ReadOptions {
        max_points: 3599,
        ..ReadOptions::default()
    };
    let e = read_scan_with(&src, &opts).unwrap_err().to_string();
    assert!(
        e.contains("floor.pcd: declares 3600 points, more than the limit of 3599 (raise it with --max-points N)"),
        "{e}"
    );
    let opts = ReadOptions {
        max_points: 3600,
        ..ReadOptions::default()
    };
    assert_eq!(read_scan_with(&src, &opts).unwrap().len(), 3600);
    // PLY: a header declaring 4 billion vertices is refused before any allocation.
    let s = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    let e = err(&write(dir.path(), "big.ply", s.as_bytes()));
    assert!(
        e.contains("declares 4000000000 points, more than the limit of 200000000"),
        "{e}"
    );
}

#[test]
fn control_bytes_from_a_file_are_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let s = "ply\nformat ascii 1.0\nelement vertex 1\nproperty fl\x1b[31moat x\nend_header\n0\n";
    let e = err(&write(dir.path(), "ctl.ply", s.as_bytes()));
    assert!(e.contains("'fl\\x1b[31moat'"), "{e}");
    assert!(!e.contains('\x1b'), "{e:?}");
    let s = format!("{PLY_XYZ}end_header\n0 0 0\n1 \x07\x08 0\n0 1 0\n");
    let e = err(&write(dir.path(), "bell.ply", s.as_bytes()));
    assert!(e.contains("'\\x07\\x08'"), "{e}");
    // An object list line.
    let p = dir.path().join("objects.txt");
    std::fs::write(&p, "laptop\n\x1b]0;owned\x07 2\n").unwrap();
    let e = place_cloud::objects::parse_object_file(&p)
        .unwrap_err()
        .to_string();
    assert!(!e.chars().any(|c| c.is_control()), "{e:?}");
    assert!(e.contains("\\x1b"), "{e}");
}
