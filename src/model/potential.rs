//! The potential Psi between an object and a human pose (paper Eq. 1; SPEC 4), in
//! log space: distance to a designated joint (log-normal), bearing relative to the
//! pose's facing (von Mises), relative orientation (von Mises), height relative to
//! the joint (normal), and the object-activity and pose-activity tables.

use super::{LogNormal, Normal, VonMises};
use crate::humans::{Activity, Joint, PoseCandidate};
use crate::math::Point3;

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
pub fn features(position: &Point3, yaw: f32, joint: Joint, pose: &PoseCandidate) -> Features {
    let _ = (position, yaw, joint, pose);
    unimplemented!("model helper")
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
        let _ = f;
        unimplemented!("model helper")
    }

    /// ln P(activity | category) (Psi_OA).
    pub fn ln_activity(&self, a: Activity) -> f64 {
        self.activity[a.index()].ln()
    }
}
