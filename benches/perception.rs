//! Criterion benches of the preprocessing stages (SPEC 3.2) on a seeded, room-like
//! 1M-point synthetic cloud: KD-tree build, kNN, voxel down-sampling, statistical
//! outlier removal, normals. Throughput is in input points.

#[path = "synth_room.rs"]
mod synth_room;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use place_cloud::cloud::{self, KdTree, NormalSettings, Orientation, OutlierSettings};
use place_cloud::math::Point3;
use std::hint::black_box;
use std::time::Duration;

const N: usize = 1_000_000;

fn preprocessing(c: &mut Criterion) {
    let room = synth_room::room(N, 0);
    let mut g = c.benchmark_group("preprocess_1M");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(N as u64));

    g.bench_function("kdtree_build", |b| {
        b.iter(|| KdTree::build(black_box(&room.points)))
    });
    let tree = KdTree::build(&room.points);
    g.bench_function("knn_all_k20", |b| b.iter(|| tree.knn_all(black_box(20))));
    g.bench_function("voxel_downsample_2cm", |b| {
        b.iter(|| cloud::voxel_downsample(black_box(&room), 0.02))
    });
    g.bench_function("statistical_outliers_k20", |b| {
        b.iter(|| cloud::remove_statistical_outliers(black_box(&room), &OutlierSettings::default()))
    });
    let o = Orientation::Toward(Point3::new(2.5, 0.3, 1.4));
    g.bench_function("normals_k20", |b| {
        b.iter_batched(
            || room.clone(),
            |mut c| cloud::estimate_normals(&mut c, &NormalSettings::default(), o),
            BatchSize::LargeInput,
        )
    });
    g.finish();

    // Single queries against the 1M-point tree.
    let mut q = c.benchmark_group("kdtree_query_1M");
    q.throughput(Throughput::Elements(1000));
    let probes: Vec<Point3> = room.points.iter().step_by(N / 1000).copied().collect();
    q.bench_function("knn_k20_x1000", |b| {
        b.iter(|| probes.iter().map(|p| tree.knn(p, 20).len()).sum::<usize>())
    });
    q.bench_function("within_5cm_x1000", |b| {
        b.iter(|| {
            probes
                .iter()
                .map(|p| tree.within(p, 0.05).len())
                .sum::<usize>()
        })
    });
    q.bench_function("nearest_x1000", |b| {
        b.iter(|| probes.iter().filter_map(|p| tree.nearest(p)).count())
    });
    q.finish();
}

criterion_group!(benches, preprocessing);
criterion_main!(benches);
