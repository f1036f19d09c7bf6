//! One-shot timings of the preprocessing operations on a cloud file, for the Open3D
//! comparison in `scripts/compare_open3d.py` (a plain binary, not criterion).
//!
//! ```text
//! cargo bench --bench ops -- [--cloud FILE.ply|FILE.pcd | --synthetic N] \
//!     [--op read|voxel|normals|sor|ransac|ransac_full|all] [--repeat N] [--voxel 0.02] [--k 20] \
//!     [--out DIR] [--json]
//! ```
//! Prints the median wall time of `--repeat` runs per operation, and its result (voxel
//! count, plane, ...). `--out DIR` writes `points.npy` (the cloud as read), `voxels.npy`
//! (centroids, key order) and `normals.npy` (per point) for the reference checks.

#[path = "synth_room.rs"]
mod synth_room;

use place_cloud::cloud::{self, NormalSettings, Orientation, OutlierSettings, PointCloud};
use place_cloud::math::{Point3, Vector3};
use place_cloud::scene::RansacSettings;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

struct Args {
    cloud: Option<PathBuf>,
    synthetic: usize,
    ops: Vec<String>,
    repeat: usize,
    voxel: f32,
    k: usize,
    out: Option<PathBuf>,
    json: bool,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        cloud: None,
        synthetic: 1_000_000,
        ops: vec!["all".into()],
        repeat: 5,
        voxel: 0.02,
        k: 20,
        out: None,
        json: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut val = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--cloud" => a.cloud = Some(PathBuf::from(val()?)),
            "--synthetic" => {
                a.synthetic = val()?.parse().map_err(|e| format!("--synthetic: {e}"))?
            }
            "--op" => a.ops = val()?.split(',').map(str::to_string).collect(),
            "--repeat" => a.repeat = val()?.parse().map_err(|e| format!("--repeat: {e}"))?,
            "--voxel" => a.voxel = val()?.parse().map_err(|e| format!("--voxel: {e}"))?,
            "--k" => a.k = val()?.parse().map_err(|e| format!("--k: {e}"))?,
            "--out" => a.out = Some(PathBuf::from(val()?)),
            "--json" => a.json = true,
            "--bench" => {} // cargo bench passes this to every bench binary
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if a.ops.iter().any(|o| o == "all") {
        a.ops = ["read", "voxel", "normals", "sor", "ransac", "ransac_full"]
            .map(String::from)
            .to_vec();
    }
    a.repeat = a.repeat.max(1);
    Ok(a)
}

fn read(path: &Path) -> place_cloud::Result<PointCloud> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("pcd") => cloud::read_pcd(path),
        _ => cloud::read_ply(path),
    }
}

/// CPU seconds (all threads) this process has used so far: the sum of the per-thread
/// run times in /proc/self/task/*/schedstat (nanoseconds; the rayon workers live as
/// long as the process), else /proc/self/stat (user + system, 100 Hz ticks); NaN
/// elsewhere.
fn cpu_seconds() -> f64 {
    if let Ok(tasks) = std::fs::read_dir("/proc/self/task") {
        let mut ns = 0u64;
        let mut ok = true;
        for t in tasks.flatten() {
            let v = std::fs::read_to_string(t.path().join("schedstat")).ok();
            match v
                .as_deref()
                .and_then(|s| s.split_whitespace().next()?.parse::<u64>().ok())
            {
                Some(x) => ns += x,
                None => ok = false,
            }
        }
        if ok && ns > 0 {
            return ns as f64 * 1e-9;
        }
    }
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name; utime and stime are fields 14, 15.
    let rest = stat.rsplit_once(')').map(|x| x.1).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| {
        f.get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (tick(11) + tick(12)) / 100.0
}

thread_local! {
    /// CPU seconds of the median run of the last `time` call.
    static LAST_CPU: std::cell::Cell<f64> = const { std::cell::Cell::new(f64::NAN) };
}

/// Median wall seconds of `repeat` runs of `f`, and the last run's value; the CPU
/// seconds of the same median run are left in `LAST_CPU`.
fn time<T>(repeat: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut runs = Vec::with_capacity(repeat);
    let mut last = None;
    for _ in 0..repeat {
        let (c, t) = (cpu_seconds(), Instant::now());
        let v = f();
        runs.push((t.elapsed().as_secs_f64(), cpu_seconds() - c));
        last = Some(v);
    }
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (wall, cpu) = runs[runs.len() / 2];
    LAST_CPU.with(|c| c.set(cpu));
    (wall, last.expect("repeat >= 1"))
}

fn last_cpu() -> f64 {
    LAST_CPU.with(|c| c.get())
}

/// Writes an `n x 3` little-endian f32 array in NumPy's .npy format.
fn write_npy(path: &Path, rows: &[[f32; 3]]) -> std::io::Result<()> {
    let dict = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, 3), }}",
        rows.len()
    );
    let mut header = dict.into_bytes();
    let total = 10 + header.len() + 1;
    header.extend(std::iter::repeat_n(b' ', (64 - total % 64) % 64));
    header.push(b'\n');
    let mut bytes = Vec::with_capacity(10 + header.len() + rows.len() * 12);
    bytes.extend_from_slice(b"\x93NUMPY\x01\x00");
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(&header);
    for r in rows {
        for v in r {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(path, bytes)
}

fn rows_p(p: &[Point3]) -> Vec<[f32; 3]> {
    p.iter().map(|q| [q.x, q.y, q.z]).collect()
}

fn rows_v(p: &[Vector3]) -> Vec<[f32; 3]> {
    p.iter().map(|q| [q.x, q.y, q.z]).collect()
}

fn run(a: &Args) -> Result<Value, String> {
    let mut report = serde_json::Map::new();
    report.insert("threads".into(), json!(rayon::current_num_threads()));
    report.insert("repeat".into(), json!(a.repeat));
    let mut cloud = match &a.cloud {
        Some(p) => {
            let (secs, c) = time(a.repeat, || read(p));
            let c = c.map_err(|e| e.to_string())?;
            if a.ops.iter().any(|o| o == "read") {
                report.insert(
                    "read".into(),
                    json!({"seconds": secs, "cpu_seconds": last_cpu(), "points": c.len()}),
                );
            }
            report.insert("cloud".into(), json!(p.display().to_string()));
            c
        }
        None => {
            report.insert(
                "cloud".into(),
                json!(format!("synthetic room, {} points, seed 0", a.synthetic)),
            );
            synth_room::room(a.synthetic, 0)
        }
    };
    cloud.normals = None;
    report.insert("points".into(), json!(cloud.len()));
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let out = |name: &str| a.out.as_ref().map(|d| d.join(name));
    if let Some(p) = out("points.npy") {
        write_npy(&p, &rows_p(&cloud.points)).map_err(|e| e.to_string())?;
    }

    for op in &a.ops {
        match op.as_str() {
            "read" => {}
            "voxel" => {
                let (secs, v) = time(a.repeat, || cloud::voxel_downsample(&cloud, a.voxel));
                report.insert(
                    "voxel".into(),
                    json!({"seconds": secs, "cpu_seconds": last_cpu(), "size": a.voxel, "voxels": v.len()}),
                );
                if let Some(p) = out("voxels.npy") {
                    write_npy(&p, &rows_p(&v.points)).map_err(|e| e.to_string())?;
                }
            }
            "normals" => {
                let s = NormalSettings { k: a.k };
                // Open3D's estimate_normals leaves them unoriented; orient toward the sensor
                // (or the origin), a cost both share in practice.
                let o = Orientation::Toward(cloud.sensor_origin.unwrap_or(Point3::origin()));
                let mut c = cloud.clone();
                let (secs, ()) = time(a.repeat, || cloud::estimate_normals(&mut c, &s, o));
                report.insert(
                    "normals".into(),
                    json!({"seconds": secs, "cpu_seconds": last_cpu(), "k": a.k}),
                );
                if let (Some(p), Some(n)) = (out("normals.npy"), &c.normals) {
                    write_npy(&p, &rows_v(n)).map_err(|e| e.to_string())?;
                }
            }
            "sor" => {
                let s = OutlierSettings::default();
                let (secs, c) = time(a.repeat, || cloud::remove_statistical_outliers(&cloud, &s));
                report.insert(
                    "sor".into(),
                    json!({"seconds": secs, "k": s.k, "std_ratio": s.std_ratio, "kept": c.len()}),
                );
            }
            "ransac" | "ransac_full" => {
                // `ransac`: default (subset scoring); `ransac_full`: every hypothesis on
                // every point, Open3D's amount of work.
                let mut s = RansacSettings::default();
                if op == "ransac_full" {
                    s.score_subset = 0;
                }
                let pts = &cloud.points;
                // The RANSAC fit lands from another branch; report its absence, not a crash.
                let res = std::panic::catch_unwind(|| {
                    time(a.repeat, || {
                        let mut rng = place_cloud::rng::stream(0, "ops-ransac", 0);
                        place_cloud::scene::fit_plane_ransac(pts, &s, &mut rng)
                    })
                });
                let v = match res {
                    Ok((secs, Some((plane, inliers)))) => json!({
                        "seconds": secs, "cpu_seconds": last_cpu(), "threshold": s.threshold,
                        "iterations": s.iterations, "score_subset": s.score_subset,
                        "normal": [plane.normal.x, plane.normal.y, plane.normal.z],
                        "offset": plane.offset, "inliers": inliers.len()}),
                    Ok((secs, None)) => json!({"seconds": secs, "error": "no plane"}),
                    Err(_) => {
                        json!({"error": "fit_plane_ransac is not implemented on this branch"})
                    }
                };
                report.insert(op.to_string(), v);
            }
            other => return Err(format!("unknown --op {other}")),
        }
    }
    Ok(Value::Object(report))
}

fn main() -> std::process::ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("ops: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(v) => {
            if args.json {
                println!("{v}");
            } else {
                println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
            }
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("ops: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
