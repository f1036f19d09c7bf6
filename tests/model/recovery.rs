//! fit_theta (the M-step of Eq. 4) on objects drawn from a known Theta against known
//! poses, and the guards of a rarely seen category.

use super::fixtures::{assert_recovered, errors, pose, random_pose, sample_object, truths};
use place_cloud::humans::{Activity, PoseType};
use place_cloud::math::Point3;
use place_cloud::model::{fit_theta, HumanModel, LearnSettings, Observation};
use place_cloud::objects::Category;

/// Desk objects are drawn against sitting poses (their hands are ahead, where the
/// desk is), the rest against any pose.
fn wants_sitting(c: Category) -> bool {
    matches!(c, Category::Monitor | Category::Mouse | Category::Book)
}

fn observations(per_category: usize, seed: u64) -> (Vec<Observation>, usize) {
    let mut rng = place_cloud::rng::stream(seed, "model-test-known", 0);
    let mut out = Vec::new();
    let mut rejected = 0;
    for (c, theta) in truths() {
        let mut n = 0;
        while n < per_category {
            let mut p = random_pose(&mut rng);
            while wants_sitting(c) && !p.kind.is_sitting() {
                p = random_pose(&mut rng);
            }
            match sample_object(&theta, &p, &mut rng) {
                Some((position, yaw, activity)) => {
                    out.push(Observation {
                        category: c,
                        position,
                        yaw,
                        pose: p,
                        activity,
                        weight: 1.0,
                    });
                    n += 1;
                }
                None => rejected += 1,
            }
        }
    }
    (out, rejected)
}

#[test]
fn fit_theta_recovers_a_known_theta_from_known_poses() {
    let (obs, rejected) = observations(400, 7);
    // The construction almost never fails, so the draws are not truncated.
    assert!(rejected * 100 < obs.len(), "{rejected} rejected draws");
    let prior = HumanModel::prior();
    let fit = fit_theta(&obs, &prior, &LearnSettings::default());
    for (c, want) in truths() {
        assert_recovered(c.name(), &errors(fit.theta(c), &want));
        // The activity row by counting: within 0.06 of the truth with 400 draws.
        for a in 0..5 {
            let got = fit.theta(c).activity[a];
            assert!(
                (got - want.activity[a]).abs() < 0.06,
                "{}: activity {a} {got}",
                c.name()
            );
        }
    }
    // Categories never observed keep the prior's Theta.
    assert_eq!(fit.theta(Category::Pan), prior.theta(Category::Pan));
    // Tables are distributions.
    for row in &fit.pose_activity {
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }
    assert!((fit.type_prior.iter().sum::<f64>() - 1.0).abs() < 1e-9);
}

#[test]
fn weights_act_as_repeats() {
    let (obs, _) = observations(60, 11);
    let mut doubled = obs.clone();
    doubled.extend(obs.iter().take(30).cloned());
    let mut weighted = obs.clone();
    for o in weighted.iter_mut().take(30) {
        o.weight = 2.0;
    }
    let s = LearnSettings::default();
    let prior = HumanModel::prior();
    let a = fit_theta(&doubled, &prior, &s);
    let b = fit_theta(&weighted, &prior, &s);
    for (c, _) in truths() {
        let (x, y) = (a.theta(c), b.theta(c));
        assert_eq!(x.joint, y.joint);
        assert!((x.dist.mu() - y.dist.mu()).abs() < 1e-9);
        assert!((x.rel.kappa() - y.rel.kappa()).abs() < 1e-6 * x.rel.kappa().max(1.0));
        assert!((x.height.sigma() - y.height.sigma()).abs() < 1e-9);
    }
}

#[test]
fn a_category_seen_once_cannot_collapse() {
    let p = pose(PoseType::SittingUpright, Point3::new(0.0, 0.0, 0.48), 0.0);
    let one = Observation {
        category: Category::Pen,
        position: Point3::new(0.1, 0.4, 0.72),
        yaw: 0.3,
        pose: p,
        activity: Activity::Writing,
        weight: 1.0,
    };
    let prior = HumanModel::prior();
    for prior_weight in [0.0, 2.0] {
        let s = LearnSettings {
            prior_weight,
            ..LearnSettings::default()
        };
        let fit = fit_theta(&[one], &prior, &s);
        let t = fit.theta(Category::Pen);
        for sigma in [t.dist.sigma(), t.height.sigma()] {
            assert!(sigma.is_finite() && sigma >= s.sigma_min, "sigma {sigma}");
        }
        for kappa in [t.rel.kappa(), t.ori.kappa()] {
            assert!(kappa.is_finite() && kappa <= s.kappa_max, "kappa {kappa}");
        }
        if prior_weight == 0.0 {
            // One point alone: sigma at the floor, kappa at the cap.
            assert_eq!(t.dist.sigma(), s.sigma_min);
            assert_eq!(t.rel.kappa(), s.kappa_max);
        } else {
            // Two pseudo-observations of the prior keep it loose, on the prior's joint.
            assert!(t.dist.sigma() > 0.3 && t.rel.kappa() < 5.0, "{t:?}");
            assert_eq!(t.joint, prior.theta(Category::Pen).joint);
        }
        for row in std::iter::once(&t.activity).chain(fit.pose_activity.iter()) {
            assert!(row.iter().all(|&p| p > 0.0 && p.is_finite()), "{row:?}");
        }
        assert!(fit.type_prior.iter().all(|&p| p > 0.0));
        // Laplace: writing has (1 + 1) / (1 + 5).
        assert!((t.activity[Activity::Writing.index()] - 2.0 / 6.0).abs() < 1e-12);
        // Its ln Psi is finite everywhere near it.
        let v = fit.ln_psi(
            Category::Pen,
            &Point3::new(2.0, -1.0, 0.0),
            2.0,
            &p,
            Activity::Resting,
        );
        assert!(v.is_finite());
    }
}

#[test]
fn bad_observations_are_ignored() {
    let (mut obs, _) = observations(50, 3);
    let good = fit_theta(&obs, &HumanModel::prior(), &LearnSettings::default());
    let mut bad = obs[0];
    bad.weight = f64::NAN;
    obs.push(bad);
    bad.weight = -1.0;
    obs.push(bad);
    bad.weight = 1.0;
    bad.position.x = f32::INFINITY;
    obs.push(bad);
    let with_bad = fit_theta(&obs, &HumanModel::prior(), &LearnSettings::default());
    assert_eq!(good, with_bad);
}

/// The hand-set prior, with the real skeletons, prefers the pose a person would
/// use: desk objects the person at the desk facing them, the tv the reclined
/// person facing it, the shoe the standing person beside it.
#[test]
fn the_prior_prefers_the_sensible_pose_with_real_skeletons() {
    use place_cloud::humans::{Body, PoseCandidate, Skeleton};
    let body = Body::default();
    let mk = |kind: PoseType, x: f32, y: f32, z: f32, yaw: f32| PoseCandidate {
        kind,
        root: Point3::new(x, y, z),
        yaw,
        surface: 0,
        skeleton: Skeleton::build(kind, Point3::new(x, y, z), yaw, &body),
    };
    let stand_z = Skeleton::standing_pelvis_height(&body);
    let pi = std::f32::consts::PI;
    let at_desk = mk(PoseType::SittingUpright, 0.0, 0.0, 0.45, 0.0);
    let turned = mk(PoseType::SittingUpright, 0.0, 0.0, 0.45, pi);
    let reclined = mk(PoseType::SittingReclined, 0.0, -0.5, 0.45, 0.0);
    let standing = mk(PoseType::Standing, 2.0, 2.0, stand_z, 0.0);
    let m = HumanModel::prior();
    let best = |c: Category, p: Point3, yaw: f32, pose: &PoseCandidate| {
        Activity::ALL
            .iter()
            .map(|&a| m.ln_psi(c, &p, yaw, pose, a))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    // A desk ahead of the chair, top at 0.74 m.
    let desk = [
        (Category::Monitor, Point3::new(0.0, 0.85, 0.74)),
        (Category::Keyboard, Point3::new(0.0, 0.45, 0.74)),
        (Category::Mouse, Point3::new(0.3, 0.45, 0.74)),
        (Category::Laptop, Point3::new(-0.1, 0.5, 0.74)),
    ];
    for (c, p) in desk {
        let good = best(c, p, pi, &at_desk);
        for other in [&turned, &reclined, &standing] {
            assert!(
                good > best(c, p, pi, other),
                "{}: {good} vs {:?}",
                c.name(),
                other.kind
            );
        }
        // And facing the person beats facing away.
        assert!(good > best(c, p, 0.0, &at_desk), "{}", c.name());
    }
    let tv = Point3::new(0.0, 2.3, 0.5);
    assert!(best(Category::Tv, tv, pi, &reclined) > best(Category::Tv, tv, pi, &turned));
    let shoe = Point3::new(2.15, 2.25, 0.0);
    assert!(best(Category::Shoe, shoe, 0.0, &standing) > best(Category::Shoe, shoe, 0.0, &at_desk));
}
