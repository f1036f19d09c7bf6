//! learn (Eq. 4) on scenes sampled from a known Theta whose poses are latent: each
//! scene has 8 candidate poses, one of which generated its objects; training from
//! the hand-set prior recovers Theta (the must-show).

use super::fixtures::{assert_recovered, errors, random_pose, sample_object, scaled_pose, truths};
use place_cloud::humans::{PoseSet, PoseType};
use place_cloud::inference::{GibbsSettings, Posterior, Samples};
use place_cloud::math::Point3;
use place_cloud::model::{
    learn, learn_with, HumanModel, LearnSettings, ObjectSlot, ScenePosterior, SlotPlacement,
    TrainingScene,
};
use rand::Rng;
use std::f32::consts::{FRAC_PI_2, PI};

/// `n` scenes: a sitting pose that generated one object of each true category, the
/// same pose turned by 90, 180 and 270 degrees, and four poses of random types at
/// least 2 m away; the candidates shuffled.
fn scenes(n: usize, seed: u64) -> Vec<TrainingScene> {
    let mut rng = place_cloud::rng::stream(seed, "model-test-latent", 0);
    let truths = truths();
    (0..n)
        .map(|_| {
            let kind = [
                PoseType::SittingUpright,
                PoseType::SittingReclined,
                PoseType::SittingForward,
            ][rng.random_range(0..3)];
            let scale = rng.random_range(0.89..1.11);
            let root = Point3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(0.42..0.52),
            );
            let yaw = rng.random_range(-PI..PI);
            let gen = scaled_pose(kind, root, yaw, scale);
            let mut candidates = vec![gen];
            for turn in [FRAC_PI_2, PI, -FRAC_PI_2] {
                candidates.push(scaled_pose(kind, root, yaw + turn, scale));
            }
            while candidates.len() < 8 {
                let p = random_pose(&mut rng);
                let far = (p.root.x - root.x).hypot(p.root.y - root.y) > 2.0;
                if far {
                    candidates.push(p);
                }
            }
            // Shuffle so the generating pose is not always index 0.
            for k in (1..candidates.len()).rev() {
                candidates.swap(k, rng.random_range(0..=k));
            }
            let objects = truths
                .iter()
                .map(|(c, theta)| {
                    let (position, yaw, _) = loop {
                        if let Some(o) = sample_object(theta, &gen, &mut rng) {
                            break o;
                        }
                    };
                    ObjectSlot {
                        category: *c,
                        size: c.info().size,
                        given: true,
                        placements: vec![SlotPlacement {
                            position,
                            yaw,
                            surface: 0,
                        }],
                    }
                })
                .collect();
            TrainingScene {
                poses: PoseSet { candidates },
                objects,
            }
        })
        .collect()
}

/// The exact posterior of one pose explaining every object (the DP's alpha -> 0
/// limit): P(h) proportional to P0(h) prod_i Psi(O_i, h), as pose counts out of
/// 10000 sweeps.
fn one_pose_sampler(
    post: &ScenePosterior,
    _: &GibbsSettings,
    _: place_cloud::rng::Stream,
) -> place_cloud::Result<Samples> {
    let n = post.n_objects();
    let lw: Vec<f64> = (0..post.n_poses())
        .map(|h| post.ln_p0(h) + (0..n).map(|i| post.ln_psi(i, 0, h)).sum::<f64>())
        .collect();
    let m = lw.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let z: f64 = lw.iter().map(|l| (l - m).exp()).sum();
    let counts: Vec<(usize, u32)> = lw
        .iter()
        .enumerate()
        .map(|(h, l)| (h, ((l - m).exp() / z * 10_000.0).round() as u32))
        .filter(|&(_, c)| c > 0)
        .collect();
    Ok(Samples {
        sweeps: 10_000,
        pose_counts: vec![counts; n],
        ..Samples::default()
    })
}

#[test]
fn learning_with_an_exact_one_pose_sampler_recovers_theta() {
    let data = scenes(250, 21);
    let model = learn_with(
        &data,
        &HumanModel::prior(),
        &LearnSettings::default(),
        3,
        one_pose_sampler,
    )
    .unwrap();
    eprintln!(
        "learn_with (exact one-pose sampler): {} iterations, mean log-likelihood {:.3}",
        model.training.iterations, model.training.log_likelihood
    );
    assert!(model.training.iterations >= 2);
    for (c, want) in truths() {
        assert_recovered(c.name(), &errors(model.theta(c), &want));
    }
}

#[test]
fn learning_recovers_a_known_theta_with_latent_poses() {
    let data = scenes(250, 21);
    let settings = LearnSettings {
        gibbs: GibbsSettings {
            burn_in: 50,
            samples: 100,
            ..GibbsSettings::default()
        },
        ..LearnSettings::default()
    };
    let t0 = std::time::Instant::now();
    let model = learn(&data, &HumanModel::prior(), &settings, 3).unwrap();
    eprintln!(
        "learn: {} iterations, mean log-likelihood {:.3}, {:.2} s",
        model.training.iterations,
        model.training.log_likelihood,
        t0.elapsed().as_secs_f64()
    );
    assert_eq!(model.training.examples, 250);
    assert!(model.training.iterations >= 2);
    for (c, want) in truths() {
        assert_recovered(c.name(), &errors(model.theta(c), &want));
    }
    // The learned model is a valid model file.
    let back =
        HumanModel::from_json(&model.to_json(), std::path::Path::new("learned.json")).unwrap();
    assert_eq!(back, model);
    // Deterministic for a seed.
    let again = learn(&data, &HumanModel::prior(), &settings, 3).unwrap();
    assert_eq!(again, model);
}

#[test]
fn learning_rejects_bad_input() {
    let mut data = scenes(2, 1);
    let s = LearnSettings::default();
    assert!(learn(&[], &HumanModel::prior(), &s, 0).is_err());
    let bad = LearnSettings {
        sigma_min: 0.0,
        ..LearnSettings::default()
    };
    let e = learn(&data, &HumanModel::prior(), &bad, 0).unwrap_err();
    assert!(e.to_string().contains("sigma_min"), "{e}");
    data[1].objects[0].given = false;
    let e = learn(&data, &HumanModel::prior(), &s, 0).unwrap_err();
    assert!(e.to_string().contains("scene 1"), "{e}");
}

#[test]
fn learning_is_the_same_on_one_and_two_threads() {
    let data = scenes(40, 5);
    let settings = LearnSettings {
        iterations: 3,
        gibbs: GibbsSettings {
            burn_in: 20,
            samples: 40,
            ..GibbsSettings::default()
        },
        ..LearnSettings::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| learn(&data, &HumanModel::prior(), &settings, 9).unwrap())
    };
    let one = run(1);
    assert_eq!(one.to_json(), run(2).to_json());
    // Another seed samples other poses (so the seed is used).
    let other = learn(&data, &HumanModel::prior(), &settings, 10).unwrap();
    assert_ne!(other.training.log_likelihood, one.training.log_likelihood);
}
