//! ScenePosterior (the samplers' view of a scene) against the direct potential of
//! HumanModel::ln_psi, P0's normalisation, and conflicts against the box test.

use super::fixtures::{random_pose, theta};
use place_cloud::humans::{Activity, Joint, PoseSet};
use place_cloud::inference::Posterior;
use place_cloud::math::Point3;
use place_cloud::model::{HumanModel, ObjectSlot, ScenePosterior, SlotPlacement};
use place_cloud::objects::Category;
use place_cloud::scene::{boxes_overlap, OrientedBox};
use rand::Rng;

/// A model with random parameters in every category (joints, kappas up to 50,
/// tight and loose sigmas, uneven tables), so no term is trivially constant.
fn random_model<R: Rng>(rng: &mut R) -> HumanModel {
    let mut m = HumanModel::prior();
    let row = |rng: &mut R| {
        let r: Vec<f64> = (0..5).map(|_| rng.random_range(0.05..1.0)).collect();
        let s: f64 = r.iter().sum();
        [r[0] / s, r[1] / s, r[2] / s, r[3] / s, r[4] / s]
    };
    for t in m.categories.iter_mut() {
        *t = theta(
            Joint::ALL[rng.random_range(0..15)],
            rng.random_range(0.1..3.0),
            rng.random_range(0.05..0.8),
            (rng.random_range(-3.1..3.1), rng.random_range(0.0..50.0)),
            (rng.random_range(-3.1..3.1), rng.random_range(0.0..50.0)),
            (rng.random_range(-1.0..1.0), rng.random_range(0.02..0.5)),
            row(rng),
        );
    }
    for r in m.pose_activity.iter_mut() {
        *r = row(rng);
    }
    let t: Vec<f64> = (0..6).map(|_| rng.random_range(0.05..1.0)).collect();
    let s: f64 = t.iter().sum();
    for (k, v) in t.iter().enumerate() {
        m.type_prior[k] = v / s;
    }
    m
}

fn random_scene<R: Rng>(
    rng: &mut R,
    n_poses: usize,
    n_objects: usize,
) -> (PoseSet, Vec<ObjectSlot>) {
    let poses = PoseSet {
        candidates: (0..n_poses).map(|_| random_pose(rng)).collect(),
    };
    let objects = (0..n_objects)
        .map(|_| {
            let category = Category::ALL[rng.random_range(0..19)];
            let size = category.info().size;
            let n = rng.random_range(1..30);
            ObjectSlot {
                category,
                size,
                given: n == 1,
                placements: (0..n)
                    .map(|_| SlotPlacement {
                        position: Point3::new(
                            rng.random_range(-1.5..1.5),
                            rng.random_range(-1.5..1.5),
                            rng.random_range(0.0..1.2),
                        ),
                        yaw: rng.random_range(-3.2..3.2),
                        surface: 0,
                    })
                    .collect(),
            }
        })
        .collect();
    (poses, objects)
}

#[test]
fn the_fast_potential_equals_the_direct_one() {
    let mut rng = place_cloud::rng::stream(5, "model-test-posterior", 0);
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let model = random_model(&mut rng);
        let (poses, objects) = random_scene(&mut rng, 40, 8);
        let post = ScenePosterior::new(&model, &poses, objects.clone());
        assert_eq!(post.n_poses(), 200);
        for _ in 0..2000 {
            let i = rng.random_range(0..objects.len());
            let p = rng.random_range(0..objects[i].placements.len());
            let h = rng.random_range(0..post.n_poses());
            let (g, a) = post.pose_of(h);
            let s = objects[i].placements[p];
            let want = model.ln_psi(
                objects[i].category,
                &s.position,
                s.yaw,
                &poses.candidates[g],
                a,
            );
            let got = post.ln_psi(i, p, h);
            let err = (got - want).abs() / (1.0 + want.abs());
            worst = worst.max(err);
            assert!(
                err < 1e-9,
                "object {i} placement {p} pose {h}: {got} vs {want}"
            );
        }
    }
    eprintln!("worst relative difference {worst:e}");
}

#[test]
fn a_row_equals_the_potential_pose_by_pose() {
    let mut rng = place_cloud::rng::stream(9, "model-test-posterior", 0);
    let model = random_model(&mut rng);
    let (poses, objects) = random_scene(&mut rng, 60, 6);
    let post = ScenePosterior::new(&model, &poses, objects.clone());
    let mut row = vec![0.0; post.n_poses()];
    for (i, o) in objects.iter().enumerate() {
        for p in 0..o.placements.len() {
            post.ln_psi_row(i, p, &mut row);
            for (h, &v) in row.iter().enumerate() {
                assert_eq!(v, post.ln_psi(i, p, h), "object {i} placement {p} pose {h}");
            }
        }
    }
}

#[test]
fn an_object_at_its_joint_is_impossible_not_nan() {
    let mut rng = place_cloud::rng::stream(6, "model-test-posterior", 0);
    let model = HumanModel::prior();
    let pose = random_pose(&mut rng);
    let c = Category::Mouse;
    let at = pose.skeleton.joint(model.theta(c).joint);
    let poses = PoseSet {
        candidates: vec![pose],
    };
    let slot = ObjectSlot {
        category: c,
        size: c.info().size,
        given: true,
        placements: vec![SlotPlacement {
            position: at,
            yaw: 0.0,
            surface: 0,
        }],
    };
    let post = ScenePosterior::new(&model, &poses, vec![slot]);
    assert_eq!(post.ln_psi(0, 0, 0), f64::NEG_INFINITY);
    assert_eq!(
        model.ln_psi(c, &at, 0.0, &pose, Activity::Reading),
        f64::NEG_INFINITY
    );
}

#[test]
fn p0_normalises_over_every_pose() {
    let mut rng = place_cloud::rng::stream(7, "model-test-posterior", 0);
    let model = random_model(&mut rng);
    // Enough poses that all six types occur, in uneven numbers.
    let (poses, objects) = random_scene(&mut rng, 300, 2);
    assert!(poses.type_counts().iter().all(|&n| n > 0));
    let post = ScenePosterior::new(&model, &poses, objects);
    let total: f64 = (0..post.n_poses()).map(|h| post.ln_p0(h).exp()).sum();
    assert!((total - 1.0).abs() < 1e-9, "sum P0 = {total}");
    // Within a type P0 is uniform; across types it follows the prior.
    let counts = poses.type_counts();
    for h in 0..post.n_poses() {
        let k = poses.candidates[h / 5].kind.index();
        let want = model.type_prior[k] / counts[k] as f64 / 5.0;
        assert!((post.ln_p0(h) - want.ln()).abs() < 1e-12);
    }
}

#[test]
fn conflicts_match_the_box_overlap_test() {
    let mut rng = place_cloud::rng::stream(8, "model-test-posterior", 0);
    let model = HumanModel::prior();
    let (poses, mut objects) = random_scene(&mut rng, 5, 6);
    // Crowd the placements so that about half the pairs overlap.
    for o in objects.iter_mut() {
        for p in o.placements.iter_mut() {
            p.position = Point3::new(
                rng.random_range(-0.4..0.4),
                rng.random_range(-0.4..0.4),
                rng.random_range(0.0..0.3),
            );
        }
    }
    let post = ScenePosterior::new(&model, &poses, objects.clone());
    let (mut yes, mut no) = (0, 0);
    for i in 0..objects.len() {
        for j in 0..objects.len() {
            for a in 0..objects[i].placements.len() {
                for b in 0..objects[j].placements.len() {
                    let bx = |k: usize, q: usize| {
                        let s = objects[k].placements[q];
                        OrientedBox::new(s.position, s.yaw, objects[k].size)
                    };
                    let want = i != j && boxes_overlap(&bx(i, a), &bx(j, b));
                    assert_eq!(post.conflicts(i, a, j, b), want, "{i}/{a} vs {j}/{b}");
                    if want {
                        yes += 1
                    } else {
                        no += 1
                    }
                }
            }
        }
    }
    assert!(yes > 100 && no > 100, "{yes} overlapping, {no} not");
}
