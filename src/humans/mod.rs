//! Imagined people (SPEC 3.7; paper section 4.4): the six skeleton types with 15
//! joints, their activities, and the candidate poses of a scene (the base
//! distribution P0 of the DP mixture).
//!
//! Yaw convention, shared with objects: a yaw `t` faces along `(-sin t, cos t)`
//! (local +y is the front), so yaw 0 faces +y.

pub mod activity;
pub mod body_capsules;
pub mod bvh;
pub mod pose_candidates;
pub mod pose_context;
pub mod skeleton;

pub use activity::Activity;
pub use pose_candidates::{find_pose_candidates, PoseCandidate, PoseSet, PoseSettings};
pub use skeleton::{bones, Body, Joint, PoseType, Skeleton};
