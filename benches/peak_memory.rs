//! Peak memory of reading + perceiving a generated cloud (issue 14: bounded
//! resources). For each size (default 1M and 10M points; `PEAK_MEMORY_POINTS=N,M,...`
//! to choose), a seeded room (`synth_room.rs`) is written as binary PLY with colours
//! to a temp dir, then a child process (this binary, `--child FILE`) reads it with
//! `read_scan` and runs `Perception::run`, and reports its own peak resident set
//! (`VmHWM` of /proc/self/status), so the generator's memory is not counted.
//!
//! `cargo bench --bench peak_memory` prints one line per size: points, peak RSS
//! (MiB) and bytes per point. `--write N FILE` only writes the cloud (for timing the
//! CLI on it with `/usr/bin/time -v`).

#[path = "synth_room.rs"]
mod synth_room;

use place_cloud::cloud::{read_scan, write_ply, PlyEncoding, ScanSource};
use place_cloud::{Perception, PerceptionConfig};
use std::path::Path;

/// Peak resident set of this process, bytes (`VmHWM`); 0 where /proc is absent.
fn peak_rss() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map_or(0, |kib| kib * 1024)
}

fn write_room(n: usize, path: &Path) {
    let room = synth_room::room(n, 0);
    write_ply(path, &room, PlyEncoding::BinaryLittleEndian).expect("write the room");
}

/// The child: read + perceive, then print `points peak_bytes surfaces`.
fn child(path: &Path) {
    let cloud = read_scan(&ScanSource::File(path.to_path_buf())).expect("read the room");
    let scene = Perception::new(&PerceptionConfig::default())
        .unwrap()
        .run(&cloud)
        .expect("perceive the room");
    println!("{} {} {}", cloud.len(), peak_rss(), scene.surfaces.len());
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--child") {
        child(Path::new(&args[i + 1]));
        return;
    }
    if let Some(i) = args.iter().position(|a| a == "--write") {
        let n: usize = args[i + 1].parse().expect("--write N FILE");
        write_room(n, Path::new(&args[i + 2]));
        return;
    }
    if args.iter().any(|a| a == "--list") {
        println!("peak_memory: bench");
        return;
    }
    let sizes: Vec<usize> = std::env::var("PEAK_MEMORY_POINTS")
        .ok()
        .map(|s| s.split(',').filter_map(|t| t.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![1_000_000, 10_000_000]);
    let dir = tempfile::tempdir().expect("temp dir");
    let me = std::env::current_exe().expect("own path");
    for n in sizes {
        let path = dir.path().join(format!("room_{n}.ply"));
        write_room(n, &path);
        let file_bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
        let out = std::process::Command::new(&me)
            .arg("--child")
            .arg(&path)
            .output()
            .expect("run the child");
        assert!(
            out.status.success(),
            "child failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        let f: Vec<u64> = text
            .split_whitespace()
            .filter_map(|t| t.parse().ok())
            .collect();
        let (points, peak, surfaces) = (f[0], f[1], f[2]);
        println!(
            "peak_memory/read+perceive: {points} points ({:.0} MiB binary PLY), peak RSS {:.0} MiB = {:.0} bytes/point, {surfaces} surfaces",
            file_bytes as f64 / (1 << 20) as f64,
            peak as f64 / (1 << 20) as f64,
            peak as f64 / points.max(1) as f64
        );
        std::fs::remove_file(&path).ok();
    }
}
