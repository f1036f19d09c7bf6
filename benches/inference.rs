//! Criterion benches of the samplers (SPEC 4, paper section 4.2 and Eq. 5) on a
//! seeded synthetic posterior the size of a real room: 10 free objects with 3000
//! candidate placements each, 20000 candidate poses, ln Psi a Gaussian in the distance
//! between 2D points. Throughput is in Gibbs sweeps, and separately in Psi
//! evaluations (counted by the sampler, `Samples::psi_evaluations`).
//!
//! ```text
//! cargo bench --bench inference
//! ```

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use place_cloud::inference::{fit_fmm, sample_posterior, FmmSettings, GibbsSettings, Posterior};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::Duration;

/// A room-sized posterior with closed-form Psi.
struct Room {
    poses: Vec<[f32; 2]>,
    ln_p0: Vec<f64>,
    /// placements[i][o]: 2D position.
    placements: Vec<Vec<[f32; 2]>>,
    /// Preferred distance of each object from the pose, metres.
    mu: Vec<f32>,
}

impl Room {
    fn new(objects: usize, placements: usize, poses: usize, seed: u64) -> Room {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let pt = |rng: &mut rand_chacha::ChaCha8Rng| {
            [rng.random_range(0.0..6.0f32), rng.random_range(0.0..5.0f32)]
        };
        Room {
            poses: (0..poses).map(|_| pt(&mut rng)).collect(),
            ln_p0: (0..poses).map(|_| rng.random_range(-2.0..0.0)).collect(),
            placements: (0..objects)
                .map(|_| (0..placements).map(|_| pt(&mut rng)).collect())
                .collect(),
            mu: (0..objects).map(|_| rng.random_range(0.3..0.9)).collect(),
        }
    }
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

impl Posterior for Room {
    fn n_objects(&self) -> usize {
        self.placements.len()
    }
    fn is_given(&self, _: usize) -> bool {
        false
    }
    fn n_placements(&self, i: usize) -> usize {
        self.placements[i].len()
    }
    fn n_poses(&self) -> usize {
        self.poses.len()
    }
    fn ln_p0(&self, pose: usize) -> f64 {
        self.ln_p0[pose]
    }
    fn ln_psi(&self, i: usize, placement: usize, pose: usize) -> f64 {
        let d = dist(self.placements[i][placement], self.poses[pose]) - self.mu[i];
        -(d * d / (2.0 * 0.3 * 0.3)) as f64
    }
    fn conflicts(&self, i: usize, a: usize, j: usize, b: usize) -> bool {
        i != j && dist(self.placements[i][a], self.placements[j][b]) < 0.25
    }
}

fn gibbs(c: &mut Criterion) {
    let room = Room::new(10, 3000, 20_000, 1);
    // Per-sweep cost after burn-in, one chain.
    let per_sweep = GibbsSettings {
        burn_in: 50,
        samples: 50,
        chains: 1,
        ..GibbsSettings::default()
    };
    let sweeps = (per_sweep.burn_in + per_sweep.samples) as u64;
    let probe = sample_posterior(&room, &per_sweep, place_cloud::rng::Stream::root(7)).unwrap();
    let evals = probe.psi_evaluations;
    eprintln!(
        "gibbs_room: {sweeps} sweeps make {evals} Psi evaluations ({} per sweep); \
         {} of {} placement jumps taken; {:?} components",
        evals / sweeps,
        probe.jumps_taken,
        probe.jumps_tried,
        probe.components
    );
    let mut g = c.benchmark_group("gibbs_room_10x3000x20000");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(sweeps));
    g.bench_function("sweeps_1_chain", |b| {
        b.iter(|| {
            sample_posterior(
                black_box(&room),
                &per_sweep,
                place_cloud::rng::Stream::root(7),
            )
            .unwrap()
        })
    });
    let no_jumps = GibbsSettings {
        jumps: false,
        ..per_sweep
    };
    g.bench_function("sweeps_1_chain_no_jumps", |b| {
        b.iter(|| {
            sample_posterior(
                black_box(&room),
                &no_jumps,
                place_cloud::rng::Stream::root(7),
            )
            .unwrap()
        })
    });
    g.throughput(Throughput::Elements(evals));
    g.bench_function("psi_evaluations_1_chain", |b| {
        b.iter(|| {
            sample_posterior(
                black_box(&room),
                &per_sweep,
                place_cloud::rng::Stream::root(7),
            )
            .unwrap()
        })
    });
    // The main job's default sampler (2 chains x 800 sweeps).
    let main_job = GibbsSettings::default();
    g.throughput(Throughput::Elements(
        (main_job.chains * (main_job.burn_in + main_job.samples)) as u64,
    ));
    g.bench_function("main_job_default_sampler", |b| {
        b.iter(|| {
            sample_posterior(
                black_box(&room),
                &main_job,
                place_cloud::rng::Stream::root(7),
            )
            .unwrap()
        })
    });
    g.finish();
}

fn fmm(c: &mut Criterion) {
    let room = Room::new(10, 3000, 20_000, 1);
    let mut g = c.benchmark_group("fmm_room_10x3000x20000");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("fit_default", |b| {
        b.iter(|| {
            fit_fmm(
                black_box(&room),
                &FmmSettings::default(),
                place_cloud::rng::Stream::root(7),
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, gibbs, fmm);
criterion_main!(benches);
