//! The potential Psi between an object and a human pose (paper Eq. 1; SPEC 4), in
//! log space: distance to a designated joint (log-normal), bearing relative to the
//! pose's facing (von Mises), relative orientation (von Mises), height relative to
//! the joint (normal), and the object-activity and pose-activity tables.

use super::{LogNormal, Normal, VonMises};
use crate::humans::{Activity, Joint, PoseCandidate};
use crate::math::{wrap_angle, Point3};

/// The geometric features of Eq. 1 for one object and one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Features {
    /// d = |p_O - joint|, metres.
    pub d: f64,
    /// rel = bearing of O seen from the pose's root, minus the pose's yaw, radians.
    pub rel: f64,
    /// ori = yaw_O - yaw_H, radians.
    pub ori: f64,
    /// dz = z_O - z of the joint, metres.
    pub dz: f64,
}

/// The features of an object at `position` (bottom centre) with `yaw`, against
/// `joint` of `pose`.
///
/// Conventions (issue 4 plan): a yaw `t` faces `(-sin t, cos t)`; the bearing of a
/// horizontal direction `(dx, dy)` is `atan2(-dx, dy)`; `rel` is the bearing of the
/// object seen from the pose's root (pelvis) in the horizontal plane, minus the
/// pose's yaw; angles are wrapped to (-pi, pi]. Computed in f64 from the f32 inputs.
pub fn features(position: &Point3, yaw: f32, joint: Joint, pose: &PoseCandidate) -> Features {
    let j = pose.skeleton.joint(joint);
    let (px, py, pz) = (position.x as f64, position.y as f64, position.z as f64);
    let (dx, dy, dz) = (px - j.x as f64, py - j.y as f64, pz - j.z as f64);
    let d = (dx * dx + dy * dy + dz * dz).sqrt();
    let (rx, ry) = (px - pose.root.x as f64, py - pose.root.y as f64);
    let pose_yaw = pose.yaw as f64;
    Features {
        d,
        rel: wrap_angle(bearing(rx, ry) - pose_yaw),
        ori: wrap_angle(yaw as f64 - pose_yaw),
        dz,
    }
}

/// The bearing of the horizontal direction `(dx, dy)`: the yaw that faces it,
/// `atan2(-dx, dy)` (0 for the zero vector).
pub fn bearing(dx: f64, dy: f64) -> f64 {
    (-dx).atan2(dy)
}

/// Theta_c: the parameters of Eq. 1 for one category.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CategoryTheta {
    /// The designated joint j_c.
    pub joint: Joint,
    /// Distance term.
    pub dist: LogNormal,
    /// Relative-bearing term.
    pub rel: VonMises,
    /// Orientation term.
    pub ori: VonMises,
    /// Height term.
    pub height: Normal,
    /// P(activity | category), indexed by [`Activity::index`], summing to 1.
    pub activity: [f64; 5],
}

impl CategoryTheta {
    /// The geometric part of ln Psi: the four density terms of Eq. 1.
    pub fn ln_geometric(&self, f: &Features) -> f64 {
        self.dist.ln_pdf(f.d)
            + self.rel.ln_pdf(f.rel)
            + self.ori.ln_pdf(f.ori)
            + self.height.ln_pdf(f.dz)
    }

    /// ln P(activity | category) (Psi_OA).
    pub fn ln_activity(&self, a: Activity) -> f64 {
        self.activity[a.index()].ln()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::humans::{PoseType, Skeleton};
    use std::f64::consts::{FRAC_PI_2, PI};

    /// A pose whose every joint is at `joint_at`, root at `root`, facing `yaw`.
    fn pose(root: Point3, yaw: f32, joint_at: Point3) -> PoseCandidate {
        PoseCandidate {
            kind: PoseType::SittingUpright,
            root,
            yaw,
            surface: 0,
            skeleton: Skeleton {
                joints: [joint_at; 15],
            },
        }
    }

    #[test]
    fn a_monitor_in_front_of_a_seated_person_faces_them() {
        // Seated at the origin facing +y (yaw 0), head at 1.2 m; a monitor 0.6 m in
        // front on a 0.75 m desk, its front turned back toward the person (yaw pi).
        let p = pose(
            Point3::new(0.0, 0.0, 0.45),
            0.0,
            Point3::new(0.0, 0.05, 1.2),
        );
        let f = features(
            &Point3::new(0.0, 0.6, 0.75),
            std::f32::consts::PI,
            Joint::Head,
            &p,
        );
        assert!(f.rel.abs() < 1e-9, "rel {}", f.rel);
        assert!((f.ori.abs() - PI).abs() < 1e-6, "ori {}", f.ori);
        assert!((f.dz - (-0.45)).abs() < 1e-6);
        assert!((f.d - (0.55f64.powi(2) + 0.45f64.powi(2)).sqrt()).abs() < 1e-6);
    }

    #[test]
    fn bearings_follow_the_yaw_convention() {
        // Facing yaw pi/2 is facing -x; an object at -x is straight ahead.
        let p = pose(
            Point3::new(1.0, 1.0, 0.9),
            FRAC_PI_2 as f32,
            Point3::new(1.0, 1.0, 0.9),
        );
        let ahead = features(
            &Point3::new(0.0, 1.0, 0.9),
            FRAC_PI_2 as f32,
            Joint::Torso,
            &p,
        );
        assert!(ahead.rel.abs() < 1e-6 && ahead.ori.abs() < 1e-6);
        assert!((ahead.d - 1.0).abs() < 1e-6 && ahead.dz.abs() < 1e-6);
        // Right of facing (-sin t, cos t) is (cos t, sin t): here +y, rel -pi/2.
        let right = features(&Point3::new(1.0, 2.0, 0.9), 0.0, Joint::Torso, &p);
        assert!((right.rel + FRAC_PI_2).abs() < 1e-6, "rel {}", right.rel);
        assert!((right.ori + FRAC_PI_2).abs() < 1e-6, "ori {}", right.ori);
        // Behind wraps to pi, never -pi.
        let behind = features(&Point3::new(2.0, 1.0, 0.9), 0.0, Joint::Torso, &p);
        assert!((behind.rel - PI).abs() < 1e-6, "rel {}", behind.rel);
        assert_eq!(bearing(0.0, 1.0), 0.0);
        assert!((bearing(-1.0, 0.0) - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn the_geometric_term_sums_the_four_log_densities() {
        let t = CategoryTheta {
            joint: Joint::Head,
            dist: LogNormal::new(0.6f64.ln(), 0.3).unwrap(),
            rel: VonMises::new(0.0, 2.0).unwrap(),
            ori: VonMises::new(PI, 3.0).unwrap(),
            height: Normal::new(-0.45, 0.1).unwrap(),
            activity: [0.2; 5],
        };
        let f = Features {
            d: 0.6,
            rel: 0.0,
            ori: PI,
            dz: -0.45,
        };
        // By hand: ln LogNormal(0.6; ln 0.6, 0.3) = -ln 0.6 - ln 0.3 - ln(2 pi)/2;
        // von Mises at its mode: kappa - ln(2 pi I0(kappa)); normal at its mean:
        // -ln 0.1 - ln(2 pi)/2. I0(2) = 2.2795853023, I0(3) = 4.8807925859.
        let half_ln_2pi = 0.5 * (2.0 * PI).ln();
        let want = (-(0.6f64.ln()) - 0.3f64.ln() - half_ln_2pi)
            + (2.0 - (2.0 * PI * 2.279_585_302_3).ln())
            + (3.0 - (2.0 * PI * 4.880_792_585_9).ln())
            + (-(0.1f64.ln()) - half_ln_2pi);
        assert!(
            (t.ln_geometric(&f) - want).abs() < 1e-8,
            "{} vs {want}",
            t.ln_geometric(&f)
        );
        assert!((t.ln_activity(Activity::Resting) - 0.2f64.ln()).abs() < 1e-12);
    }
}
