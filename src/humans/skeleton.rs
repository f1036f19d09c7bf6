//! The six skeleton types of the paper's Fig. 3 with 15 Kinect-style joints, built
//! from anthropometric segment ratios (SPEC Appendix A).

use crate::math::{Point3, Vector3};

/// A skeleton type (paper Fig. 3).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum PoseType {
    /// Standing, one arm raised forward and up.
    Reaching,
    /// Upright, arms hanging.
    Standing,
    /// Standing, torso pitched ~30 degrees toward a counter.
    LeaningForward,
    /// Pelvis on a seat, thighs level, forearms forward (typing).
    SittingUpright,
    /// Torso back 20-25 degrees, legs forward, hands on the lap.
    SittingReclined,
    /// Torso forward ~20 degrees, forearms on the table.
    SittingForward,
}

impl PoseType {
    /// Every type, in the paper's order.
    pub const ALL: [PoseType; 6] = [
        PoseType::Reaching,
        PoseType::Standing,
        PoseType::LeaningForward,
        PoseType::SittingUpright,
        PoseType::SittingReclined,
        PoseType::SittingForward,
    ];

    /// Index 0-5 in [`PoseType::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The file name (`sitting_upright`, ...).
    pub fn name(self) -> &'static str {
        match self {
            PoseType::Reaching => "reaching",
            PoseType::Standing => "standing",
            PoseType::LeaningForward => "leaning_forward",
            PoseType::SittingUpright => "sitting_upright",
            PoseType::SittingReclined => "sitting_reclined",
            PoseType::SittingForward => "sitting_forward",
        }
    }

    /// True for the three sitting types.
    pub fn is_sitting(self) -> bool {
        matches!(
            self,
            PoseType::SittingUpright | PoseType::SittingReclined | PoseType::SittingForward
        )
    }
}

/// The 15 joints, Kinect order.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum Joint {
    Head,
    Neck,
    Torso,
    LeftShoulder,
    LeftElbow,
    LeftHand,
    RightShoulder,
    RightElbow,
    RightHand,
    LeftHip,
    LeftKnee,
    LeftFoot,
    RightHip,
    RightKnee,
    RightFoot,
}

impl Joint {
    /// Every joint, in index order.
    pub const ALL: [Joint; 15] = [
        Joint::Head,
        Joint::Neck,
        Joint::Torso,
        Joint::LeftShoulder,
        Joint::LeftElbow,
        Joint::LeftHand,
        Joint::RightShoulder,
        Joint::RightElbow,
        Joint::RightHand,
        Joint::LeftHip,
        Joint::LeftKnee,
        Joint::LeftFoot,
        Joint::RightHip,
        Joint::RightKnee,
        Joint::RightFoot,
    ];

    /// Index 0-14 in [`Joint::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Segment ratios and landmark heights as fractions of standing height H (SPEC
/// Appendix A, Drillis & Contini).
pub mod ratios {
    /// Top of the head.
    pub const HEAD_TOP: f32 = 1.000;
    /// Eye height; the head joint (head centre, as Kinect tracks it) sits here.
    pub const EYE: f32 = 0.936;
    /// Shoulder height; the neck joint (Kinect "shoulder centre") sits here too.
    pub const SHOULDER: f32 = 0.818;
    /// Elbow height.
    pub const ELBOW: f32 = 0.630;
    /// Wrist height; the hand joint is the wrist.
    pub const WRIST: f32 = 0.485;
    /// Hip (greater trochanter) height; the pelvis (root) and hip joints.
    pub const HIP: f32 = 0.530;
    /// Knee height.
    pub const KNEE: f32 = 0.285;
    /// Ankle height; the foot joint is the ankle.
    pub const ANKLE: f32 = 0.039;
    /// Shoulder width (joint to joint).
    pub const SHOULDER_WIDTH: f32 = 0.259;
    /// Hip width (trochanter to trochanter).
    pub const HIP_WIDTH: f32 = 0.191;
    /// Upper arm.
    pub const UPPER_ARM: f32 = 0.186;
    /// Forearm.
    pub const FOREARM: f32 = 0.146;
    /// Hand.
    pub const HAND: f32 = 0.108;
    /// Thigh.
    pub const THIGH: f32 = 0.245;
    /// Shank.
    pub const SHANK: f32 = 0.246;
    /// Foot length.
    pub const FOOT: f32 = 0.152;
    /// Hip joint centres are this share of the hip width apart (the trochanters lie
    /// outside the joint centres; CMU mocap subject 131 has 0.137 m joint spacing at
    /// ~1.7 m stature, 0.08 H, vs 0.191 H trochanter width).
    pub const HIP_JOINT_SHARE: f32 = 0.5;
}

/// Height of the pelvis (hip joint centre) above the seat surface when sitting,
/// metres: compressed buttock tissue under the ischial tuberosities (default 0.08).
pub const SEAT_TO_PELVIS: f32 = 0.08;

/// Body size: standing height H, metres (default 1.75); segment lengths are
/// fractions of it (SPEC Appendix A).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Body {
    /// Standing height, metres.
    pub height: f32,
}

impl Default for Body {
    fn default() -> Self {
        Body { height: 1.75 }
    }
}

impl Body {
    /// Upper arm length, metres.
    pub fn upper_arm(&self) -> f32 {
        ratios::UPPER_ARM * self.height
    }
    /// Forearm length (elbow to wrist), metres.
    pub fn forearm(&self) -> f32 {
        ratios::FOREARM * self.height
    }
    /// Thigh length, metres.
    pub fn thigh(&self) -> f32 {
        ratios::THIGH * self.height
    }
    /// Shank length (knee to ankle), metres.
    pub fn shank(&self) -> f32 {
        ratios::SHANK * self.height
    }
    /// Pelvis to neck along the spine, metres.
    pub fn spine(&self) -> f32 {
        (ratios::SHOULDER - ratios::HIP) * self.height
    }
    /// Neck to head centre, metres.
    pub fn neck(&self) -> f32 {
        (ratios::EYE - ratios::SHOULDER) * self.height
    }
    /// Half the shoulder width, metres.
    pub fn half_shoulders(&self) -> f32 {
        0.5 * ratios::SHOULDER_WIDTH * self.height
    }
    /// Half the hip joint spacing, metres.
    pub fn half_hips(&self) -> f32 {
        0.5 * ratios::HIP_JOINT_SHARE * ratios::HIP_WIDTH * self.height
    }
    /// Ankle height above the floor, metres.
    pub fn ankle(&self) -> f32 {
        ratios::ANKLE * self.height
    }
}

/// The 14 bones joining the 15 joints (Kinect's skeleton tree), for drawing and
/// for the limb capsules.
pub fn bones() -> &'static [(Joint, Joint)] {
    use Joint::*;
    &[
        (Head, Neck),
        (Neck, Torso),
        (Neck, LeftShoulder),
        (LeftShoulder, LeftElbow),
        (LeftElbow, LeftHand),
        (Neck, RightShoulder),
        (RightShoulder, RightElbow),
        (RightElbow, RightHand),
        (Torso, LeftHip),
        (LeftHip, LeftKnee),
        (LeftKnee, LeftFoot),
        (Torso, RightHip),
        (RightHip, RightKnee),
        (RightKnee, RightFoot),
    ]
}

/// The 3D joint positions of one pose, canonical frame, indexed by [`Joint::index`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skeleton {
    /// Joint positions, metres.
    pub joints: [Point3; 15],
}

/// Body-local frame: x to the person's right, y forward, z up; origin at the pelvis.
type Local = Vector3;

/// The elbow (or knee) of a two-link chain from `s` toward `t` with links `l1`, `l2`,
/// bending toward `hint`; when `t` is out of reach the chain points straight at it.
fn two_link(s: Local, t: Local, l1: f32, l2: f32, hint: Local) -> Local {
    let st = t - s;
    let d = st.norm();
    if d < 1e-6 {
        return s + hint.normalize() * l1;
    }
    let u = st / d;
    let d = d.clamp((l1 - l2).abs() + 1e-4, l1 + l2 - 1e-4);
    let a = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d);
    let h = (l1 * l1 - a * a).max(0.0).sqrt();
    let v = hint - u * hint.dot(&u);
    let v = if v.norm() > 1e-6 {
        v.normalize()
    } else {
        Vector3::z()
    };
    s + u * a + v * h
}

/// The end of a link of length `l` from `from` toward `to`.
fn toward(from: Local, to: Local, l: f32) -> Local {
    from + (to - from).normalize() * l
}

/// A unit vector pitched `deg` degrees from straight down toward forward (+y).
fn down_forward(deg: f32) -> Local {
    let r = deg.to_radians();
    Vector3::new(0.0, r.sin(), -r.cos())
}

impl Skeleton {
    /// The position of `joint`.
    pub fn joint(&self, joint: Joint) -> Point3 {
        self.joints[joint.index()]
    }

    /// Builds a pose of `kind` whose pelvis (hip centre) is at `root`, facing `yaw`
    /// (radians; faces `(-sin yaw, cos yaw)`, the right hand side is
    /// `(cos yaw, sin yaw)`).
    ///
    /// Bone lengths come from `body` and are the same in every pose (a rigid body):
    /// head joint = head centre at eye height, neck = shoulder centre at shoulder
    /// height, torso = midway along the spine, hands = wrists, feet = ankles.
    /// Standing types keep the legs straight (feet at `root.z - (0.530 - 0.039) H`,
    /// on the floor when `root.z` is [`Skeleton::standing_pelvis_height`]). Sitting
    /// types assume the floor at z = 0 (the canonical frame) and the pelvis
    /// [`SEAT_TO_PELVIS`] above the seat: each foot is aimed at ankle height at a
    /// type-specific distance ahead and the knee angle is solved for it, so the
    /// thighs are level when the seat is at knee height (~0.43 m for H = 1.75 m),
    /// slope down on higher seats and rise on lower ones; on seats too high to
    /// reach the floor the feet hang.
    pub fn build(kind: PoseType, root: Point3, yaw: f32, body: &Body) -> Skeleton {
        let h = body.height;
        let (ua, fa, th, sh) = (body.upper_arm(), body.forearm(), body.thigh(), body.shank());
        // Torso pitch forward (positive) in degrees.
        let pitch: f32 = match kind {
            PoseType::Reaching | PoseType::Standing | PoseType::SittingUpright => 0.0,
            PoseType::LeaningForward => 30.0,
            PoseType::SittingReclined => -22.0,
            PoseType::SittingForward => 20.0,
        };
        let p = pitch.to_radians();
        let spine_dir = Vector3::new(0.0, p.sin(), p.cos());
        let pelvis = Vector3::zeros();
        let neck = spine_dir * body.spine();
        let torso = spine_dir * (0.5 * body.spine());
        // The head stays closer to upright than the trunk (gaze kept level).
        let hp = (0.5 * pitch).to_radians();
        let head = neck + Vector3::new(0.0, hp.sin(), hp.cos()) * body.neck();
        let right = Vector3::x();
        let (hs, hh) = (body.half_shoulders(), body.half_hips());
        let shoulder = [neck - right * hs, neck + right * hs];
        let hip = [pelvis - right * hh, pelvis + right * hh];
        let side = [-1.0f32, 1.0];

        // Arms: (elbow, hand) per side, left then right.
        let mut arms = [(Vector3::zeros(), Vector3::zeros()); 2];
        for k in 0..2 {
            let s = shoulder[k];
            let out = right * side[k];
            arms[k] = match kind {
                PoseType::Standing => {
                    let e = s + down_forward(0.0) * ua;
                    (e, e + down_forward(0.0) * fa)
                }
                PoseType::Reaching if k == 1 => {
                    // Right arm straight, raised 35 degrees above horizontal, ahead.
                    let r = 35f32.to_radians();
                    let dir = Vector3::new(0.0, r.cos(), r.sin());
                    let e = s + dir * ua;
                    (e, e + dir * fa)
                }
                PoseType::Reaching => {
                    let e = s + down_forward(0.0) * ua;
                    (e, e + down_forward(0.0) * fa)
                }
                PoseType::LeaningForward => {
                    // Hands 0.26 H (0.45 m) ahead of the pelvis at 0.543 H above the
                    // feet (0.95 m: just above a 0.9 m counter), a little inward.
                    let floor = -(ratios::HIP) * h;
                    let t = Vector3::new(side[k] * 0.8 * hs, 0.26 * h, floor + 0.543 * h);
                    let e = two_link(s, t, ua, fa, out - Vector3::y() * 0.3);
                    (e, toward(e, t, fa))
                }
                PoseType::SittingUpright => {
                    // Upper arm hanging, forearm level and forward (typing).
                    let e = s + down_forward(10.0) * ua;
                    (e, e + Vector3::y() * fa)
                }
                PoseType::SittingReclined => {
                    // Hands on the lap: over the thigh, 60 % toward the knee.
                    let t = hip[k] + Vector3::new(-side[k] * 0.02 * h, 0.6 * th, 0.05 * h);
                    let e = two_link(s, t, ua, fa, out - Vector3::y() - Vector3::z() * 0.5);
                    (e, toward(e, t, fa))
                }
                PoseType::SittingForward => {
                    // Forearms on the table: upper arm 40 degrees forward of hanging,
                    // forearm level, hands a little inward.
                    let e = s + down_forward(40.0) * ua;
                    let dir = Vector3::new(-side[k] * 0.25, 1.0, 0.0).normalize();
                    (e, e + dir * fa)
                }
            };
        }

        // Legs: (knee, foot) per side.
        let mut legs = [(Vector3::zeros(), Vector3::zeros()); 2];
        for k in 0..2 {
            let hp = hip[k];
            legs[k] = if kind.is_sitting() {
                let ahead = match kind {
                    PoseType::SittingReclined => th + 0.35 * sh,
                    PoseType::SittingForward => th - 0.1 * sh,
                    _ => th,
                };
                let foot_z = body.ankle() - root.z;
                let t = Vector3::new(hp.x, ahead, foot_z.min(-0.05 * h));
                let knee = two_link(hp, t, th, sh, Vector3::new(0.0, 0.3, 1.0));
                (knee, toward(knee, t, sh))
            } else {
                let knee = hp - Vector3::z() * th;
                (knee, knee - Vector3::z() * sh)
            };
        }

        let local = [
            head,
            neck,
            torso,
            shoulder[0],
            arms[0].0,
            arms[0].1,
            shoulder[1],
            arms[1].0,
            arms[1].1,
            hip[0],
            legs[0].0,
            legs[0].1,
            hip[1],
            legs[1].0,
            legs[1].1,
        ];
        let (sy, cy) = yaw.sin_cos();
        // Local x (right) -> (cos, sin); local y (forward) -> (-sin, cos).
        let joints = local.map(|v| {
            Point3::new(
                root.x + v.x * cy - v.y * sy,
                root.y + v.x * sy + v.y * cy,
                root.z + v.z,
            )
        });
        Skeleton { joints }
    }

    /// Pelvis height above the floor for `kind` standing on the floor; sitting types
    /// take the seat height instead.
    pub fn standing_pelvis_height(body: &Body) -> f32 {
        0.53 * body.height
    }

    /// Pelvis height for sitting on a seat whose surface is at `seat_height`, metres.
    pub fn sitting_pelvis_height(seat_height: f32) -> f32 {
        seat_height + SEAT_TO_PELVIS
    }

    /// The pelvis (hip centre).
    pub fn pelvis(&self) -> Point3 {
        nalgebra::center(&self.joint(Joint::LeftHip), &self.joint(Joint::RightHip))
    }

    /// Points along every bone, about `spacing` metres apart (both ends included),
    /// for drawing skeletons into a point cloud.
    pub fn points_along_bones(&self, spacing: f32) -> Vec<Point3> {
        let spacing = if spacing.is_finite() && spacing > 1e-4 {
            spacing
        } else {
            0.01
        };
        let mut out = Vec::new();
        for &(a, b) in bones() {
            let (pa, pb) = (self.joint(a), self.joint(b));
            let n = (((pb - pa).norm() / spacing).ceil() as usize).clamp(1, 10_000);
            out.extend((0..=n).map(|i| pa + (pb - pa) * (i as f32 / n as f32)));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bone_lengths(s: &Skeleton) -> Vec<f32> {
        bones()
            .iter()
            .map(|&(a, b)| (s.joint(a) - s.joint(b)).norm())
            .collect()
    }

    #[test]
    fn standing_heights_match_appendix_a() {
        for h in [1.55f32, 1.75, 1.95] {
            let body = Body { height: h };
            let root = Point3::new(0.3, -1.0, Skeleton::standing_pelvis_height(&body));
            let s = Skeleton::build(PoseType::Standing, root, 0.7, &body);
            let z = |j: Joint| s.joint(j).z;
            for (j, f) in [
                (Joint::Head, ratios::EYE),
                (Joint::Neck, ratios::SHOULDER),
                (Joint::LeftShoulder, ratios::SHOULDER),
                (Joint::RightShoulder, ratios::SHOULDER),
                (Joint::LeftElbow, ratios::ELBOW),
                (Joint::RightHand, ratios::WRIST),
                (Joint::LeftHip, ratios::HIP),
                (Joint::RightKnee, ratios::KNEE),
                (Joint::LeftFoot, ratios::ANKLE),
                (Joint::RightFoot, ratios::ANKLE),
            ] {
                assert!((z(j) - f * h).abs() < 0.01, "{j:?}: {} vs {}", z(j), f * h);
            }
            let sw = (s.joint(Joint::LeftShoulder) - s.joint(Joint::RightShoulder)).norm();
            assert!((sw - ratios::SHOULDER_WIDTH * h).abs() < 0.01);
        }
    }

    #[test]
    fn every_pose_is_the_same_rigid_body() {
        let body = Body::default();
        let h = body.height;
        let want = [
            (ratios::EYE - ratios::SHOULDER) * h,
            0.5 * (ratios::SHOULDER - ratios::HIP) * h,
            0.5 * ratios::SHOULDER_WIDTH * h,
            ratios::UPPER_ARM * h,
            ratios::FOREARM * h,
            0.5 * ratios::SHOULDER_WIDTH * h,
            ratios::UPPER_ARM * h,
            ratios::FOREARM * h,
            f32::NAN,
            ratios::THIGH * h,
            ratios::SHANK * h,
            f32::NAN,
            ratios::THIGH * h,
            ratios::SHANK * h,
        ];
        let reference = bone_lengths(&Skeleton::build(
            PoseType::Standing,
            Point3::new(0.0, 0.0, 0.53 * h),
            0.0,
            &body,
        ));
        for (i, w) in want.iter().enumerate() {
            if w.is_finite() {
                assert!(
                    (reference[i] - w).abs() < 1e-3,
                    "bone {i}: {} vs {w}",
                    reference[i]
                );
            }
        }
        for kind in PoseType::ALL {
            for (seat, yaw) in [(0.35f32, 0.0f32), (0.45, 1.0), (0.55, -2.5), (0.75, 3.0)] {
                let z = if kind.is_sitting() {
                    Skeleton::sitting_pelvis_height(seat)
                } else {
                    0.53 * h
                };
                let s = Skeleton::build(kind, Point3::new(1.0, 2.0, z), yaw, &body);
                for (i, (a, b)) in bone_lengths(&s).iter().zip(&reference).enumerate() {
                    assert!(
                        (a - b).abs() < 1e-3,
                        "{kind:?} seat {seat} bone {i}: {a} vs {b}"
                    );
                }
                assert!((s.pelvis() - Point3::new(1.0, 2.0, z)).norm() < 1e-4);
            }
        }
    }

    #[test]
    fn facing_follows_yaw() {
        let body = Body::default();
        for k in 0..16 {
            let yaw = -3.0 + k as f32 * 0.4;
            let fwd = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
            let right = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
            for kind in PoseType::ALL {
                let s = Skeleton::build(kind, Point3::new(0.0, 0.0, 0.5), yaw, &body);
                let rs = s.joint(Joint::RightShoulder) - s.joint(Joint::LeftShoulder);
                assert!(rs.dot(&right) > 0.4, "{kind:?} yaw {yaw}");
                let rh = s.joint(Joint::RightHip) - s.joint(Joint::LeftHip);
                assert!(rh.dot(&right) > 0.1);
                let hand = s.joint(Joint::RightHand) - s.pelvis();
                if kind != PoseType::Standing && kind != PoseType::SittingReclined {
                    assert!(hand.dot(&fwd) > 0.2, "{kind:?}: hand not ahead");
                }
                if kind.is_sitting() {
                    let knee = s.joint(Joint::LeftKnee) - s.pelvis();
                    assert!(knee.dot(&fwd) > 0.3, "{kind:?}: knee not ahead");
                }
            }
        }
    }

    #[test]
    fn seated_feet_reach_the_floor() {
        let body = Body::default();
        for kind in [
            PoseType::SittingUpright,
            PoseType::SittingReclined,
            PoseType::SittingForward,
        ] {
            for seat in [0.35f32, 0.40, 0.45, 0.50, 0.55, 0.60] {
                let root = Point3::new(0.0, 0.0, Skeleton::sitting_pelvis_height(seat));
                let s = Skeleton::build(kind, root, 0.3, &body);
                for f in [Joint::LeftFoot, Joint::RightFoot] {
                    let z = s.joint(f).z;
                    assert!(
                        (z - body.ankle()).abs() < 0.01,
                        "{kind:?} seat {seat}: foot {z}"
                    );
                }
                for kn in [Joint::LeftKnee, Joint::RightKnee] {
                    // The knee stays between the feet and just above the pelvis.
                    let z = s.joint(kn).z;
                    assert!(
                        z < root.z + 0.2 && z > body.ankle() + 0.2,
                        "{kind:?} seat {seat}"
                    );
                }
            }
        }
        // Upright at knee height: thighs level, shanks vertical.
        let seat = body.shank() + body.ankle() - SEAT_TO_PELVIS;
        let s = Skeleton::build(
            PoseType::SittingUpright,
            Point3::new(0.0, 0.0, seat + SEAT_TO_PELVIS),
            0.0,
            &body,
        );
        let (hp, kn, ft) = (
            s.joint(Joint::LeftHip),
            s.joint(Joint::LeftKnee),
            s.joint(Joint::LeftFoot),
        );
        assert!((kn.z - hp.z).abs() < 0.01 && (kn.y - ft.y).abs() < 0.01);
    }

    #[test]
    fn reaching_and_leaning_hands() {
        let body = Body::default();
        let root = Point3::new(0.0, 0.0, 0.53 * body.height);
        let r = Skeleton::build(PoseType::Reaching, root, 0.0, &body);
        let hand = r.joint(Joint::RightHand);
        assert!(hand.z > 1.6 && hand.y > 0.4, "{hand:?}");
        let l = Skeleton::build(PoseType::LeaningForward, root, 0.0, &body);
        for j in [Joint::LeftHand, Joint::RightHand] {
            let p = l.joint(j);
            assert!(
                (p.z - 0.95).abs() < 0.02 && (p.y - 0.45).abs() < 0.02,
                "{p:?}"
            );
        }
        let pts = l.points_along_bones(0.02);
        assert!(pts.len() > 100);
        assert!(pts.iter().all(|p| p.z > 0.0 && p.z < 1.75));
    }
}
