//! End-to-end perception speed (SPEC 7: `place-cloud inspect` on a 1M-point scan in
//! under 1 s): a seeded, room-like 1M-point cloud written as binary PLY to a temp
//! dir, then read + `Perception::run` + placement candidates for 10 categories, the
//! way `place-cloud inspect --objects ...` does it. Each stage is also benched alone.
//! Set `PIPELINE_BENCH_PLY=/some/file.ply` to keep a copy of the cloud (for timing
//! the real binary on the same data).

#[path = "synth_room.rs"]
mod synth_room;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use place_cloud::cloud::{read_ply, write_ply, PlyEncoding};
use place_cloud::math::Vector3;
use place_cloud::objects::{
    find_sized_candidates, parse_object_list, CandidateSettings, Catalogue, Category,
};
use place_cloud::{Perception, PerceptionConfig, Scene};
use std::hint::black_box;
use std::time::Duration;

const N: usize = 1_000_000;
const OBJECTS: &str = "laptop,monitor,keyboard,mouse,book,shoe,tv,dishware,pen,phone";

/// Candidates for every requested category, as `inspect` counts them.
fn candidates(scene: &Scene, sized: &[(Category, Vector3)]) -> usize {
    find_sized_candidates(
        &scene.surfaces,
        &scene.voxels,
        sized,
        &CandidateSettings::default(),
    )
    .unwrap()
    .iter()
    .map(|s| s.candidates.len())
    .sum()
}

fn pipeline(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("room_1M.ply");
    let room = synth_room::room(N, 0);
    write_ply(&path, &room, PlyEncoding::BinaryLittleEndian).unwrap();
    if let Ok(keep) = std::env::var("PIPELINE_BENCH_PLY") {
        std::fs::copy(&path, keep).unwrap();
    }
    let catalogue = Catalogue::default();
    let sized: Vec<(Category, Vector3)> = parse_object_list(OBJECTS)
        .unwrap()
        .iter()
        .map(|r| (r.category, catalogue.size_of(r)))
        .collect();
    let perception = Perception::new(&PerceptionConfig::default()).unwrap();

    // One run up front: print the per-stage split so the bench log carries it.
    let cloud = read_ply(&path).unwrap();
    let scene = perception.run(&cloud).unwrap();
    eprintln!(
        "pipeline_1M: {} points in, {} after preprocessing, {} surfaces, {} candidates; stages (ms): {:?}",
        cloud.len(),
        scene.cloud.len(),
        scene.surfaces.len(),
        candidates(&scene, &sized),
        scene.timings_ms
    );

    let mut g = c.benchmark_group("pipeline_1M");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("read_perceive_candidates_10", |b| {
        b.iter(|| {
            let cloud = read_ply(black_box(&path)).unwrap();
            let scene = perception.run(&cloud).unwrap();
            candidates(&scene, &sized)
        })
    });
    g.bench_function("perceive", |b| {
        b.iter(|| perception.run(black_box(&cloud)).unwrap())
    });
    g.bench_function("candidates_10", |b| {
        b.iter(|| candidates(black_box(&scene), &sized))
    });
    g.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
