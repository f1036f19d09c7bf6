//! The six skeleton types of the paper's Fig. 3 with 15 Kinect-style joints, built
//! from anthropometric segment ratios (SPEC Appendix A).

use crate::math::Point3;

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

/// The 3D joint positions of one pose, canonical frame, indexed by [`Joint::index`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skeleton {
    /// Joint positions, metres.
    pub joints: [Point3; 15],
}

impl Skeleton {
    /// The position of `joint`.
    pub fn joint(&self, joint: Joint) -> Point3 {
        self.joints[joint.index()]
    }

    /// Builds a pose of `kind` whose pelvis (hip centre) is at `root`, facing `yaw`
    /// (radians; faces `(-sin yaw, cos yaw)`).
    pub fn build(kind: PoseType, root: Point3, yaw: f32, body: &Body) -> Skeleton {
        let _ = (kind, root, yaw, body);
        unimplemented!("humans helper")
    }

    /// Pelvis height above the floor for `kind` standing on the floor; sitting types
    /// take the seat height instead.
    pub fn standing_pelvis_height(body: &Body) -> f32 {
        0.53 * body.height
    }
}

/// The 14 bones (joint pairs), for drawing and limb capsules.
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
