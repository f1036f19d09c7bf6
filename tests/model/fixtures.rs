//! Hand-made skeletons and sampling objects from a known Theta, so that each
//! object's Eq. 1 features are exactly the sampled ones.

use place_cloud::humans::{Activity, Joint, PoseCandidate, PoseType, Skeleton};
use place_cloud::math::Point3;
use place_cloud::model::{CategoryTheta, LogNormal, Normal, VonMises};
use place_cloud::objects::Category;
use rand::Rng;

/// Joint offsets (right, forward, up) from the pelvis, metres, for H = 1.75 m.
fn offsets(kind: PoseType) -> [[f32; 3]; 15] {
    let sitting = kind.is_sitting();
    let (knee, foot) = if sitting {
        ([0.09, 0.43, 0.0], [0.09, 0.45, -0.43])
    } else {
        ([0.09, 0.0, -0.43], [0.09, 0.05, -0.86])
    };
    let (elbow, hand) = if sitting || kind == PoseType::LeaningForward {
        ([0.20, 0.10, 0.20], [0.20, 0.38, 0.22])
    } else {
        ([0.22, 0.0, 0.20], [0.22, 0.05, -0.08])
    };
    let lean = if kind == PoseType::SittingReclined {
        -0.15
    } else {
        0.0
    };
    let m = |p: [f32; 3]| [-p[0], p[1], p[2]];
    [
        [0.0, 0.03 + lean, 0.70],
        [0.0, lean, 0.55],
        [0.0, 0.5 * lean, 0.30],
        m([0.20, lean, 0.50]),
        m(elbow),
        m(hand),
        [0.20, lean, 0.50],
        elbow,
        hand,
        m([0.09, 0.0, 0.0]),
        m(knee),
        m(foot),
        [0.09, 0.0, 0.0],
        knee,
        foot,
    ]
}

/// A pose of `kind` with its pelvis at `root`, facing `yaw` (faces (-sin, cos)).
pub fn pose(kind: PoseType, root: Point3, yaw: f32) -> PoseCandidate {
    scaled_pose(kind, root, yaw, 1.0)
}

/// [`pose`] for a body `scale` times the 1.75 m one.
pub fn scaled_pose(kind: PoseType, root: Point3, yaw: f32, scale: f32) -> PoseCandidate {
    let (s, c) = yaw.sin_cos();
    let joints = offsets(kind).map(|o| {
        let [x, y, z] = o.map(|v| v * scale);
        // Local x is the right (cos t, sin t), local y the front (-sin t, cos t).
        Point3::new(root.x + x * c - y * s, root.y + x * s + y * c, root.z + z)
    });
    PoseCandidate {
        kind,
        root,
        yaw,
        surface: 0,
        skeleton: Skeleton { joints },
    }
}

/// A random pose of a random type in a 6 x 6 m room, of a body 1.55-1.95 m tall
/// (so the joints' relative heights vary between poses, as between people).
pub fn random_pose<R: Rng>(rng: &mut R) -> PoseCandidate {
    let kind = PoseType::ALL[rng.random_range(0..6)];
    let scale = rng.random_range(0.89..1.11);
    let z = if kind.is_sitting() {
        rng.random_range(0.42..0.52)
    } else {
        0.93 * scale
    };
    scaled_pose(
        kind,
        Point3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), z),
        rng.random_range(-3.1..3.1),
        scale,
    )
}

/// A Theta from plain numbers: joint, distance median (m) and log-sigma, rel (mu,
/// kappa), ori (mu, kappa), height (mu, sigma).
pub fn theta(
    joint: Joint,
    median: f64,
    log_sigma: f64,
    rel: (f64, f64),
    ori: (f64, f64),
    height: (f64, f64),
    activity: [f64; 5],
) -> CategoryTheta {
    CategoryTheta {
        joint,
        dist: LogNormal::new(median.ln(), log_sigma).unwrap(),
        rel: VonMises::new(rel.0, rel.1).unwrap(),
        ori: VonMises::new(ori.0, ori.1).unwrap(),
        height: Normal::new(height.0, height.1).unwrap(),
        activity,
    }
}

/// The known Thetas of the recovery tests: each distinct in joint, distance and
/// angles; the shoe's and the book's joints differ from the prior's.
pub fn truths() -> Vec<(Category, CategoryTheta)> {
    use std::f64::consts::PI;
    vec![
        (
            Category::Monitor,
            theta(
                Joint::Head,
                0.65,
                0.10,
                (0.0, 8.0),
                (PI, 10.0),
                (-0.45, 0.05),
                [0.1, 0.6, 0.1, 0.1, 0.1],
            ),
        ),
        (
            Category::Mouse,
            theta(
                Joint::RightHand,
                0.30,
                0.15,
                (-0.5, 25.0),
                (3.0, 6.0),
                (-0.02, 0.03),
                [0.05, 0.8, 0.05, 0.05, 0.05],
            ),
        ),
        (
            Category::Tv,
            theta(
                Joint::Head,
                2.5,
                0.08,
                (0.0, 12.0),
                (-3.0, 8.0),
                (-0.3, 0.10),
                [0.1, 0.0, 0.2, 0.0, 0.7],
            ),
        ),
        (
            Category::Shoe,
            theta(
                Joint::LeftFoot,
                0.50,
                0.20,
                (0.2, 6.0),
                (0.0, 2.0),
                (-0.05, 0.03),
                [0.2, 0.2, 0.2, 0.2, 0.2],
            ),
        ),
        (
            Category::Book,
            theta(
                Joint::LeftHand,
                0.40,
                0.15,
                (0.45, 12.0),
                (1.0, 1.5),
                (0.05, 0.04),
                [0.5, 0.1, 0.1, 0.2, 0.1],
            ),
        ),
    ]
}

/// An object position and yaw whose features against `pose` are exactly `d`, `rel`,
/// `ori`, `dz` for `joint` (up to f32 rounding), or `None` when no such position
/// exists (the bearing ray from the root misses the sphere around the joint).
pub fn place(
    pose: &PoseCandidate,
    joint: Joint,
    d: f64,
    rel: f64,
    ori: f64,
    dz: f64,
) -> Option<(Point3, f32)> {
    if d <= dz.abs() {
        return None;
    }
    let hj = (d * d - dz * dz).sqrt();
    let j = pose.skeleton.joint(joint);
    let t = pose.yaw as f64 + rel;
    let u = (-t.sin(), t.cos());
    let w = (
        pose.root.x as f64 - j.x as f64,
        pose.root.y as f64 - j.y as f64,
    );
    let wu = w.0 * u.0 + w.1 * u.1;
    let disc = wu * wu - (w.0 * w.0 + w.1 * w.1) + hj * hj;
    if disc < 0.0 {
        return None;
    }
    let s = -wu + disc.sqrt();
    // Too near the root and the bearing is ill-conditioned in f32.
    if s < 0.02 {
        return None;
    }
    let p = Point3::new(
        (pose.root.x as f64 + s * u.0) as f32,
        (pose.root.y as f64 + s * u.1) as f32,
        (j.z as f64 + dz) as f32,
    );
    Some((p, (pose.yaw as f64 + ori) as f32))
}

/// An object drawn from `theta` against `pose`: features from the four densities,
/// an activity from its row; `None` when the draw cannot be placed (rare).
pub fn sample_object<R: Rng>(
    theta: &CategoryTheta,
    pose: &PoseCandidate,
    rng: &mut R,
) -> Option<(Point3, f32, Activity)> {
    let z: f64 = standard_normal(rng);
    let d = (theta.dist.mu() + theta.dist.sigma() * z).exp();
    let dz = theta.height.mu() + theta.height.sigma() * standard_normal(rng);
    let rel = theta.rel.sample(rng);
    let ori = theta.ori.sample(rng);
    let (p, yaw) = place(pose, theta.joint, d, rel, ori, dz)?;
    let u: f64 = rng.random();
    let mut acc = 0.0;
    let mut a = Activity::Resting;
    for act in Activity::ALL {
        acc += theta.activity[act.index()];
        if u < acc {
            a = act;
            break;
        }
    }
    Some((p, yaw, a))
}

/// A standard normal draw (Box-Muller).
pub fn standard_normal<R: Rng>(rng: &mut R) -> f64 {
    let u1: f64 = rng.random_range(1e-12..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The recovery errors of one category: (median distance error m, height mean error
/// m, rel angle error deg, ori angle error deg, relative rel-kappa error, relative
/// ori-kappa error, joint right).
#[derive(Debug, Clone, Copy)]
pub struct Errors {
    pub median_m: f64,
    pub height_m: f64,
    pub rel_deg: f64,
    pub ori_deg: f64,
    pub rel_kappa: f64,
    pub ori_kappa: f64,
    pub joint_ok: bool,
}

pub fn errors(got: &CategoryTheta, want: &CategoryTheta) -> Errors {
    let ang = |a: f64, b: f64| place_cloud::math::wrap_angle(a - b).abs().to_degrees();
    Errors {
        median_m: (got.dist.median() - want.dist.median()).abs(),
        height_m: (got.height.mu() - want.height.mu()).abs(),
        rel_deg: ang(got.rel.mu(), want.rel.mu()),
        ori_deg: ang(got.ori.mu(), want.ori.mu()),
        rel_kappa: (got.rel.kappa() / want.rel.kappa() - 1.0).abs(),
        ori_kappa: (got.ori.kappa() / want.ori.kappa() - 1.0).abs(),
        joint_ok: got.joint == want.joint,
    }
}

/// The tolerances: distances within 5 cm, angles within 10 degrees, kappa
/// within 30 %, and the right joint.
pub fn assert_recovered(name: &str, e: &Errors) {
    eprintln!("{name}: {e:?}");
    assert!(e.joint_ok, "{name}: wrong joint ({e:?})");
    assert!(
        e.median_m < 0.05 && e.height_m < 0.05,
        "{name}: distance off ({e:?})"
    );
    assert!(
        e.rel_deg < 10.0 && e.ori_deg < 10.0,
        "{name}: angle off ({e:?})"
    );
    assert!(
        e.rel_kappa < 0.3 && e.ori_kappa < 0.3,
        "{name}: kappa off ({e:?})"
    );
}
