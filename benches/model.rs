//! Potential evaluations per second (issue 4 benchmark): `ScenePosterior::ln_psi` as
//! the DP sampler calls it (every pose for one placement, and random triples),
//! against the direct `HumanModel::ln_psi`.
//!
//! ```text
//! cargo bench --bench model
//! ```

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use place_cloud::humans::{PoseCandidate, PoseSet, PoseType, Skeleton};
use place_cloud::inference::Posterior;
use place_cloud::math::Point3;
use place_cloud::model::{HumanModel, ObjectSlot, ScenePosterior, SlotPlacement};
use place_cloud::objects::Category;
use rand::Rng;
use std::hint::black_box;

/// A scene of the main job's size: 2000 candidate poses (10000 with activities), 7
/// objects with 400 candidate placements each.
fn scene() -> (PoseSet, Vec<ObjectSlot>) {
    let mut rng = place_cloud::rng::stream(1, "bench-model", 0);
    let candidates = (0..2000)
        .map(|_| {
            let kind = PoseType::ALL[rng.random_range(0..6)];
            let root = Point3::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                0.5,
            );
            let mut joints = [root; 15];
            for j in joints.iter_mut() {
                *j += place_cloud::math::Vector3::new(
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.5),
                    rng.random_range(-0.5..0.8),
                );
            }
            PoseCandidate {
                kind,
                root,
                yaw: rng.random_range(-3.1..3.1),
                surface: 0,
                skeleton: Skeleton { joints },
            }
        })
        .collect();
    let cats = [
        Category::Monitor,
        Category::Keyboard,
        Category::Mouse,
        Category::Laptop,
        Category::Book,
        Category::DeskLight,
        Category::Shoe,
    ];
    let objects = cats
        .iter()
        .map(|&c| ObjectSlot {
            category: c,
            size: c.info().size,
            given: false,
            placements: (0..400)
                .map(|_| SlotPlacement {
                    position: Point3::new(
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-3.0..3.0),
                        rng.random_range(0.0..1.0),
                    ),
                    yaw: rng.random_range(-3.1..3.1),
                    surface: 0,
                })
                .collect(),
        })
        .collect();
    (PoseSet { candidates }, objects)
}

fn bench(c: &mut Criterion) {
    let model = HumanModel::prior();
    let (poses, objects) = scene();
    let post = ScenePosterior::new(&model, &poses, objects.clone());
    let n_poses = post.n_poses();
    let mut g = c.benchmark_group("ln_psi");
    // The c and H updates: one object at one placement against every pose.
    g.throughput(Throughput::Elements(n_poses as u64));
    g.bench_function("scene_posterior_all_poses", |b| {
        let mut k = 0usize;
        b.iter(|| {
            k = (k + 1) % 400;
            let mut s = 0.0;
            for h in 0..n_poses {
                s += post.ln_psi(k % 7, k, h);
            }
            black_box(s)
        })
    });
    // The same through ln_psi_row, the geometry once per skeleton.
    g.bench_function("scene_posterior_row", |b| {
        let mut k = 0usize;
        let mut row = vec![0.0; n_poses];
        b.iter(|| {
            k = (k + 1) % 400;
            post.ln_psi_row(k % 7, k, &mut row);
            black_box(row[k])
        })
    });
    // The O update: one pose against every placement of an object.
    g.throughput(Throughput::Elements(400));
    g.bench_function("scene_posterior_all_placements", |b| {
        let mut h = 0usize;
        b.iter(|| {
            h = (h + 7) % n_poses;
            let mut s = 0.0;
            for p in 0..400 {
                s += post.ln_psi(h % 7, p, h);
            }
            black_box(s)
        })
    });
    // Random access, cache-unfriendly.
    let mut rng = place_cloud::rng::stream(2, "bench-model", 0);
    let triples: Vec<(usize, usize, usize)> = (0..100_000)
        .map(|_| {
            (
                rng.random_range(0..7),
                rng.random_range(0..400),
                rng.random_range(0..n_poses),
            )
        })
        .collect();
    g.throughput(Throughput::Elements(triples.len() as u64));
    g.bench_function("scene_posterior_random", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for &(i, p, h) in &triples {
                s += post.ln_psi(i, p, h);
            }
            black_box(s)
        })
    });
    g.bench_function("human_model_direct_random", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for &(i, p, h) in &triples {
                let (gi, a) = post.pose_of(h);
                let o = &objects[i];
                let pl = o.placements[p];
                s += model.ln_psi(o.category, &pl.position, pl.yaw, &poses.candidates[gi], a);
            }
            black_box(s)
        })
    });
    g.finish();
    let mut g = c.benchmark_group("setup");
    g.bench_function("scene_posterior_new", |b| {
        b.iter(|| black_box(ScenePosterior::new(&model, &poses, objects.clone()).n_poses()))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
