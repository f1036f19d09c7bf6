//! A seeded, bounded mutation test of the readers, perception and the main job's
//! placement (issue 14, item 7): stable Rust, in the suite, no cargo-fuzz.
//!
//! Bases: the committed clouds (binary PLY, the depth PNG frame) with ascii PLY and
//! ascii PCD cuts of them, and, when `../shared` is present, real scans: PCD
//! binary_compressed and binary (office1 both ways, a lidar room, an mOSD tabletop
//! with labels, Open3D's fragment), a mesh PLY with faces, a grabber depth PNG with
//! its XML intrinsics, and ascii cuts. Each base gets the same number of mutants from
//! its own named ChaCha8 stream (`rng::stream(SEED, "fuzz-mutants", base)`):
//! truncations, byte and bit flips, special floats (NaN, inf, 1e20, denormals)
//! written into the body, header numbers replaced (0, n±1, 2n, 4e9, 2^64-1, -1, 1.5),
//! type, size, field-name and DATA edits, duplicated or inserted header lines, ascii
//! tokens replaced, PNG header fields edited.
//!
//! Every mutant goes through `read_scan` in-process under `catch_unwind`; a panic or
//! a read slower than 5 s fails the test with the mutant's description. Of those that
//! still parse, some are perceived (at most 20k points, strided) and a few mutants of
//! `clouds/office_small.ply` (a scan with a floor) run the main job's placement
//! (`prepare_scan` + `arrange`, dp, one laptop). Any panic there fails too (the one
//! site once allowed, with no candidate poses, was fixed in issue 14).

use crate::util::{repo_cloud, shared_dir};
use place_cloud::cloud::{
    read_scan, write_ply, DepthSettings, PlyEncoding, PointCloud, ScanSource,
};
use place_cloud::job::{prepare_scan, FittedMethod, ScanSettings};
use place_cloud::objects::{Category, ObjectRequest};
use place_cloud::{Perception, PerceptionConfig};
use rand::Rng as _;
use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Seed of every mutant.
const SEED: u64 = 14;
/// Mutants per base.
const PER_BASE: usize = 260;
/// Mutants that parse and are perceived, at most.
const MAX_PERCEIVED: usize = 48;
/// Mutants of the office scan that run placement, at most.
const MAX_PLACED: usize = 4;
/// No new mutant starts after this (the suite's 2-minute bound on a loaded machine).
const BUDGET: Duration = Duration::from_secs(95);
/// A single read slower than this counts as a hang.
const SLOW: Duration = Duration::from_secs(5);

thread_local! {
    /// Where the last panic on this thread happened (`file:line`).
    static PANIC_AT: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Records each panic's location for this thread, then runs the previous hook.
fn install_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let at = info
                .location()
                .map(|l| format!("{}:{}", l.file(), l.line()));
            PANIC_AT.with(|p| *p.borrow_mut() = at);
            prev(info);
        }));
    });
}

/// Runs `f`; on a panic returns its location and message.
fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    PANIC_AT.with(|p| *p.borrow_mut() = None);
    catch_unwind(AssertUnwindSafe(f)).map_err(|e| {
        let msg = e
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| e.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let at = PANIC_AT.with(|p| p.borrow().clone()).unwrap_or_default();
        format!("{at}: {msg}")
    })
}

/// What a base is.
#[derive(Clone)]
enum Kind {
    /// A PLY or PCD file.
    Scan,
    /// A depth PNG with its intrinsics (not mutated).
    Depth { intrinsics: PathBuf },
}

struct Base {
    name: String,
    /// File name the mutant is written under (its extension matters).
    file: String,
    bytes: Vec<u8>,
    kind: Kind,
    /// Has a floor: its mutants may run placement.
    placeable: bool,
}

/// Every `k`-th point of `c`, at most `max` points.
fn strided(c: &PointCloud, max: usize) -> PointCloud {
    let k = c.len().div_ceil(max).max(1);
    let keep: Vec<usize> = (0..c.len()).step_by(k).collect();
    c.retain_indices(&keep)
}

/// An ascii PCD of `c`: x y z, and rgb as PCL >= 1.8 writes it (the integer bits).
fn ascii_pcd(c: &PointCloud) -> Vec<u8> {
    let n = c.len();
    let rgb = c.colors.is_some();
    let mut s = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z{}\nSIZE 4 4 4{}\nTYPE F F F{}\nCOUNT 1 1 1{}\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA ascii\n",
        if rgb { " rgb" } else { "" },
        if rgb { " 4" } else { "" },
        if rgb { " U" } else { "" },
        if rgb { " 1" } else { "" },
    );
    for (i, p) in c.points.iter().enumerate() {
        s += &format!("{} {} {}", p.x, p.y, p.z);
        if let Some(col) = &c.colors {
            let [r, g, b] = col[i];
            s += &format!(" {}", ((r as u32) << 16) | ((g as u32) << 8) | b as u32);
        }
        s.push('\n');
    }
    s.into_bytes()
}

/// An ascii PLY of `c`.
fn ascii_ply(c: &PointCloud, dir: &Path, name: &str) -> Vec<u8> {
    let p = dir.join(name);
    write_ply(&p, c, PlyEncoding::Ascii).unwrap();
    std::fs::read(p).unwrap()
}

fn scan_base(name: &str, path: &Path, placeable: bool) -> Base {
    Base {
        name: name.to_string(),
        file: path.file_name().unwrap().to_string_lossy().into_owned(),
        bytes: std::fs::read(path).unwrap(),
        kind: Kind::Scan,
        placeable,
    }
}

fn text_base(name: &str, file: &str, bytes: Vec<u8>) -> Base {
    Base {
        name: name.to_string(),
        file: file.to_string(),
        bytes,
        kind: Kind::Scan,
        placeable: false,
    }
}

fn bases(dir: &Path) -> (Vec<Base>, bool) {
    let office = repo_cloud("office_small.ply");
    let cut = strided(&read_scan(&ScanSource::File(office.clone())).unwrap(), 4000);
    let mut out = vec![
        scan_base(
            "clouds/office_small.ply (binary PLY, colours)",
            &office,
            true,
        ),
        text_base(
            "office_small cut (ascii PLY)",
            "cut.ply",
            ascii_ply(&cut, dir, "a.ply"),
        ),
        text_base(
            "office_small cut (ascii PCD, rgb)",
            "cut.pcd",
            ascii_pcd(&cut),
        ),
        Base {
            name: "clouds/office_view_depth.png (depth PNG)".into(),
            file: "depth.png".into(),
            bytes: std::fs::read(repo_cloud("office_view_depth.png")).unwrap(),
            kind: Kind::Depth {
                intrinsics: repo_cloud("office_view_intrinsics.json"),
            },
            placeable: false,
        },
    ];
    let Some(shared) = shared_dir() else {
        return (out, false);
    };
    let clouds = shared.join("clouds");
    for rel in [
        "pcl/office1.pcd",
        "pcl/office1_uncompressed.pcd",
        "pcl-data/room_scan1.pcd",
        "mosd/test43.pcd",
        "open3d/fragment.pcd",
        "open3d/frag_115.ply",
    ] {
        let p = clouds.join(rel);
        if p.exists() {
            out.push(scan_base(rel, &p, false));
        }
    }
    let o1 = clouds.join("pcl/office1.pcd");
    if o1.exists() {
        let cut = strided(&read_scan(&ScanSource::File(o1)).unwrap(), 3000);
        out.push(text_base(
            "office1 cut (ascii PCD, rgb)",
            "o1.pcd",
            ascii_pcd(&cut),
        ));
        out.push(text_base(
            "office1 cut (ascii PLY)",
            "o1.ply",
            ascii_ply(&cut, dir, "b.ply"),
        ));
    }
    let grabber = clouds.join("pcl/grabber");
    if let Ok(rd) = std::fs::read_dir(&grabber) {
        let mut depth: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.to_string_lossy().ends_with("_depth.png"))
            .collect();
        depth.sort();
        if let Some(d) = depth.first() {
            let xml = PathBuf::from(d.to_string_lossy().replace("_depth.png", ".xml"));
            if xml.exists() {
                out.push(Base {
                    name: format!(
                        "pcl/grabber/{} (depth PNG, XML)",
                        d.file_name().unwrap().to_string_lossy()
                    ),
                    file: "gdepth.png".into(),
                    bytes: std::fs::read(d).unwrap(),
                    kind: Kind::Depth { intrinsics: xml },
                    placeable: false,
                });
            }
        }
    }
    (out, true)
}

/// Where the header ends (the body starts): after `end_header\n`, `DATA ...\n`, or
/// for a PNG after its 33-byte signature + IHDR.
fn header_end(b: &[u8]) -> usize {
    if b.starts_with(b"\x89PNG") {
        return 33.min(b.len());
    }
    for key in [&b"end_header"[..], &b"\nDATA "[..]] {
        if let Some(i) = b.windows(key.len()).position(|w| w == key) {
            if let Some(nl) = b[i + 1..].iter().position(|&c| c == b'\n') {
                return i + 1 + nl + 1;
            }
        }
    }
    b.len().min(512)
}

/// Replaces the first `from` in the header with `to`; false when absent.
fn header_replace(b: &mut Vec<u8>, from: &str, to: &str) -> bool {
    let end = header_end(b);
    let Some(i) = b[..end]
        .windows(from.len())
        .position(|w| w == from.as_bytes())
    else {
        return false;
    };
    b.splice(i..i + from.len(), to.bytes());
    true
}

/// The numbers in the header (offset, text).
fn header_numbers(b: &[u8]) -> Vec<(usize, String)> {
    let end = header_end(b);
    let mut out = Vec::new();
    let mut i = 0;
    while i < end {
        if b[i].is_ascii_digit() && (i == 0 || b[i - 1] == b' ') {
            let j = (i..end).find(|&j| !b[j].is_ascii_digit()).unwrap_or(end);
            out.push((i, String::from_utf8_lossy(&b[i..j]).into_owned()));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// Edits for header text, tried in random order until one applies.
const HEADER_EDITS: &[(&str, &str)] = &[
    ("float", "double"),
    ("float", "uchar"),
    ("float", "int8"),
    ("float", "int64"),
    ("float x", "float q"),
    ("property float z\n", ""),
    ("property float x\n", "property float x\nproperty float x\n"),
    ("uchar", "float"),
    ("uchar red", "ushort red"),
    ("vertex", "vertez"),
    ("binary_little_endian", "binary_big_endian"),
    ("binary_little_endian", "ascii"),
    ("ascii", "binary_little_endian"),
    (
        "end_header",
        "element face 4000000000\nproperty list uchar int vertex_indices\nend_header",
    ),
    (
        "end_header",
        "element face 7\nproperty list uchar float vertex_indices\nend_header",
    ),
    ("end_header", "comment \x1b[31m\x07\nend_header"),
    ("FIELDS x", "FIELDS q"),
    ("rgb", "rgba"),
    ("TYPE F", "TYPE U"),
    ("TYPE F", "TYPE X"),
    ("SIZE 4", "SIZE 8"),
    ("SIZE 4", "SIZE 3"),
    ("COUNT 1", "COUNT 4096"),
    ("COUNT 1", "COUNT 0"),
    ("DATA binary_compressed", "DATA binary"),
    ("DATA binary_compressed", "DATA ascii"),
    ("DATA binary\n", "DATA binary_compressed\n"),
    ("DATA binary\n", "DATA ascii\n"),
    ("DATA ascii", "DATA binary"),
    ("DATA ascii", "DATA lzf"),
    ("HEIGHT 1\n", ""),
    ("VIEWPOINT 0 0 0 1 0 0 0", "VIEWPOINT nan 0 0 1 0 0 0"),
    ("VERSION 0.7", "VERSION 9"),
];

/// Special values written into a binary body.
const SPECIAL_F32: &[f32] = &[
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    1e20,
    -3e38,
    1e-40,
    0.0,
    -0.0,
    1e5,
];

/// Tokens that replace one in an ascii body.
const SPECIAL_TOKENS: &[&str] = &[
    "nan", "-nan", "inf", "-inf", "1e20", "1e39", "-0", "1.52", "300", "-1", "abc", "", "1e",
    "0x10", "\x1b[2J",
];

/// One mutant of `base`: the bytes and a description.
fn mutate(base: &[u8], rng: &mut place_cloud::rng::Rng) -> (Vec<u8>, String) {
    let mut b = base.to_vec();
    let n = b.len();
    let hdr = header_end(&b);
    let is_png = b.starts_with(b"\x89PNG");
    let ascii_body = !is_png
        && (b[..hdr].windows(5).any(|w| w == b"ascii"))
        && !b[..hdr].windows(6).any(|w| w == b"binary");
    match rng.random_range(0..9u32) {
        0 => {
            // Truncation: anywhere, or near the header's end.
            let at = if rng.random_bool(0.5) {
                rng.random_range(0..n)
            } else {
                (hdr + rng.random_range(0..64)).saturating_sub(32).min(n)
            };
            b.truncate(at);
            (b, format!("truncated to {at} of {n} bytes"))
        }
        1 => {
            let k = rng.random_range(1..=16);
            let mut at = Vec::new();
            for _ in 0..k {
                let i = rng.random_range(0..n);
                b[i] ^= 1 << rng.random_range(0..8);
                at.push(i);
            }
            (b, format!("{k} bit flips at {at:?}"))
        }
        2 => {
            // Random bytes in the body (10 bytes, the case).
            let i = rng.random_range(hdr.min(n - 1)..n);
            let k = 10.min(n - i);
            for x in &mut b[i..i + k] {
                *x = rng.random();
            }
            (b, format!("{k} random bytes at {i}"))
        }
        3 if !ascii_body && !is_png && n >= hdr + 8 => {
            let v = SPECIAL_F32[rng.random_range(0..SPECIAL_F32.len())];
            let mut at = Vec::new();
            for _ in 0..rng.random_range(1..=8) {
                let i = hdr + rng.random_range(0..((n - hdr - 4) / 4).max(1)) * 4;
                b[i..i + 4].copy_from_slice(&v.to_le_bytes());
                at.push(i);
            }
            (b, format!("f32 {v:e} written at {at:?}"))
        }
        3 | 4 if !is_png => {
            let nums = header_numbers(&b);
            if nums.is_empty() {
                b.truncate(hdr);
                return (b, "header only".into());
            }
            let (i, old) = &nums[rng.random_range(0..nums.len())];
            let v: u64 = old.parse().unwrap_or(1);
            let new = match rng.random_range(0..10u32) {
                0 => "0".to_string(),
                1 => "1".to_string(),
                2 => v.saturating_sub(1).to_string(),
                3 => (v + 1).to_string(),
                4 => (v * 2).to_string(),
                5 => "4000000000".to_string(),
                6 => u64::MAX.to_string(),
                7 => "-1".to_string(),
                8 => "1.5".to_string(),
                _ => "99999999999999999999999".to_string(),
            };
            b.splice(*i..*i + old.len(), new.bytes());
            (b, format!("header number '{old}' at {i} -> '{new}'"))
        }
        5 if !is_png => {
            let start = rng.random_range(0..HEADER_EDITS.len());
            for k in 0..HEADER_EDITS.len() {
                let (from, to) = HEADER_EDITS[(start + k) % HEADER_EDITS.len()];
                if header_replace(&mut b, from, to) {
                    return (b, format!("header {from:?} -> {to:?}"));
                }
            }
            b.truncate(hdr);
            (b, "header only".into())
        }
        6 if ascii_body && n > hdr => {
            // Replace a few body tokens.
            let mut done = Vec::new();
            for _ in 0..rng.random_range(1..=4) {
                if b.len() <= hdr {
                    break;
                }
                let mut i = rng.random_range(hdr..b.len());
                while i > hdr && !b[i - 1].is_ascii_whitespace() {
                    i -= 1;
                }
                let j = (i..b.len())
                    .find(|&j| b[j].is_ascii_whitespace())
                    .unwrap_or(b.len());
                let t = SPECIAL_TOKENS[rng.random_range(0..SPECIAL_TOKENS.len())];
                b.splice(i..j, t.bytes());
                done.push(format!("{i}:{t:?}"));
            }
            (b, format!("ascii tokens replaced {done:?}"))
        }
        7 if ascii_body && n > hdr => {
            // Delete or duplicate a body line.
            let i = rng.random_range(hdr..n);
            let s = b[..i]
                .iter()
                .rposition(|&c| c == b'\n')
                .map_or(hdr, |p| p + 1);
            let e = b[i..]
                .iter()
                .position(|&c| c == b'\n')
                .map_or(n, |p| i + p + 1);
            let line = b[s..e].to_vec();
            if rng.random_bool(0.5) {
                b.drain(s..e);
                (b, format!("body line at {s} deleted"))
            } else {
                b.splice(s..s, line);
                (b, format!("body line at {s} duplicated"))
            }
        }
        _ if is_png && n > 33 => {
            // IHDR width/height/bit depth/colour type, or a chunk length.
            let (at, what) = match rng.random_range(0..4u32) {
                0 => (16, "width"),
                1 => (20, "height"),
                2 => (24, "bit depth + colour type"),
                _ => (33, "second chunk length"),
            };
            let v: u32 = match rng.random_range(0..4u32) {
                0 => 0,
                1 => u32::MAX,
                2 => 1 << 20,
                _ => rng.random(),
            };
            let k = if at == 24 { 2 } else { 4 };
            b[at..at + k].copy_from_slice(&v.to_be_bytes()[4 - k..]);
            (b, format!("PNG {what} set to {v:#x}"))
        }
        _ => {
            // Append junk after the data.
            let k = rng.random_range(1..64);
            b.extend((0..k).map(|_| rng.random::<u8>()));
            (b, format!("{k} junk bytes appended"))
        }
    }
}

#[derive(Default)]
struct Tally {
    mutants: usize,
    parsed: usize,
    perceived: usize,
    placed: usize,
    failures: Vec<String>,
}

fn source_for(kind: &Kind, path: &Path) -> ScanSource {
    match kind {
        Kind::Scan => ScanSource::File(path.to_path_buf()),
        Kind::Depth { intrinsics } => ScanSource::Rgbd {
            depth: path.to_path_buf(),
            intrinsics: intrinsics.clone(),
            color: None,
            depth_settings: DepthSettings::default(),
        },
    }
}

/// The main job's placement on a mutant file: dp, one laptop.
fn place(src: &ScanSource) -> Option<usize> {
    let request = [ObjectRequest {
        category: Category::Laptop,
        count: 1,
        size: None,
        typical: None,
        name: None,
    }];
    let scan = prepare_scan(
        src,
        &request,
        None,
        &ScanSettings::default(),
        &place_cloud::Silent,
    )
    .ok()?;
    let method = FittedMethod::fit(place_cloud::placement::Method::Dp, None, &[], SEED).ok()?;
    let done = scan.arrange(&method, SEED, "embedded").ok()?;
    Some(done.report.objects.len())
}

#[test]
fn mutants_of_real_and_committed_clouds_never_panic_or_hang() {
    install_hook();
    let dir = tempfile::tempdir().unwrap();
    let (bases, shared) = bases(dir.path());
    if !shared {
        eprintln!("fuzz_mutants: ../shared is absent: committed clouds only");
    }
    let start = Instant::now();
    let mut t = Tally::default();
    let perceive_every = (bases.len() * PER_BASE / MAX_PERCEIVED).max(1);
    'bases: for (bi, base) in bases.iter().enumerate() {
        let mut rng = place_cloud::rng::stream(SEED, "fuzz-mutants", bi as u64);
        let path = dir.path().join(&base.file);
        let mut placed_here = 0;
        for m in 0..PER_BASE {
            if start.elapsed() > BUDGET {
                eprintln!("fuzz_mutants: time budget reached at base {bi}, mutant {m}");
                break 'bases;
            }
            let (bytes, what) = mutate(&base.bytes, &mut rng);
            let what = format!("{} mutant {m}: {what}", base.name);
            std::fs::write(&path, &bytes).unwrap();
            let src = source_for(&base.kind, &path);
            t.mutants += 1;
            let clock = Instant::now();
            let read = guarded(|| read_scan(&src));
            if clock.elapsed() > SLOW {
                // Timed again, so a busy machine is not taken for a hang: a hang is slow
                // both times.
                let first = clock.elapsed();
                let again = Instant::now();
                let _ = guarded(|| read_scan(&src));
                if again.elapsed() > SLOW {
                    t.failures.push(format!(
                        "{what}: read took {first:?}, and {:?} again",
                        again.elapsed()
                    ));
                }
            }
            let cloud = match read {
                Err(p) => {
                    t.failures.push(format!("{what}: reader panicked at {p}"));
                    continue;
                }
                Ok(Err(e)) => {
                    // Errors must name the file and carry no raw control byte.
                    let s = e.to_string();
                    if !s.contains(&base.file) && !s.contains("intrinsics") {
                        t.failures.push(format!("{what}: error names no file: {s}"));
                    }
                    if s.chars().any(|c| c.is_control()) {
                        t.failures
                            .push(format!("{what}: raw control character in {s:?}"));
                    }
                    continue;
                }
                Ok(Ok(c)) => c,
            };
            t.parsed += 1;
            if t.mutants % perceive_every == 0 && t.perceived < MAX_PERCEIVED {
                let small = strided(&cloud, 20_000);
                t.perceived += 1;
                if let Err(p) = guarded(|| {
                    Perception::new(&PerceptionConfig::default())
                        .unwrap()
                        .run(&small)
                }) {
                    t.failures
                        .push(format!("{what}: perception panicked at {p}"));
                }
            }
            if base.placeable && placed_here < MAX_PLACED && m % 7 == 3 {
                placed_here += 1;
                t.placed += 1;
                match guarded(|| place(&src)) {
                    Ok(_) => {}
                    Err(p) => t
                        .failures
                        .push(format!("{what}: placement panicked at {p}")),
                }
            }
        }
    }
    eprintln!(
        "fuzz_mutants: {} mutants of {} bases in {:.1} s: {} parsed, {} perceived, {} placed; {} failures",
        t.mutants,
        bases.len(),
        start.elapsed().as_secs_f64(),
        t.parsed,
        t.perceived,
        t.placed,
        t.failures.len()
    );
    assert!(
        t.failures.is_empty(),
        "{} failures:\n{}",
        t.failures.len(),
        t.failures.join("\n")
    );
    assert!(t.mutants >= 500, "only {} mutants ran", t.mutants);
    assert!(
        t.parsed > 0,
        "no mutant parsed: the mutations are too blunt"
    );
}
