//! One scene's posterior for the samplers (an [`crate::inference::Posterior`]):
//! objects with their candidate placements, the scene's candidate poses crossed with
//! the activities, and the model's Psi (Eq. 1) and P0 between them.

use super::HumanModel;
use crate::humans::{Activity, PoseSet};
use crate::math::{Point3, Vector3};
use crate::objects::Category;

/// A candidate placement of one object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlotPlacement {
    /// Bottom centre, canonical frame, metres.
    pub position: Point3,
    /// Yaw, radians.
    pub yaw: f32,
    /// Supporting surface index.
    pub surface: usize,
}

/// One object of the scene: given (one placement) or free (its candidates).
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSlot {
    /// The category.
    pub category: Category,
    /// Box size (w, d, h), metres.
    pub size: Vector3,
    /// Given objects keep their single placement.
    pub given: bool,
    /// The candidates (exactly one when given).
    pub placements: Vec<SlotPlacement>,
}

/// A scene's posterior. Pose index `h` is candidate `h / 5` of the pose set doing
/// activity `Activity::ALL[h % 5]`; P0(h) = type_prior[type] / (candidates of that
/// type) / 5.
pub struct ScenePosterior<'a> {
    /// The model.
    pub model: &'a HumanModel,
    /// The scene's candidate poses.
    pub poses: &'a PoseSet,
    /// The objects.
    pub objects: Vec<ObjectSlot>,
}

impl<'a> ScenePosterior<'a> {
    /// Builds it (precomputes what it needs).
    pub fn new(model: &'a HumanModel, poses: &'a PoseSet, objects: Vec<ObjectSlot>) -> Self {
        ScenePosterior {
            model,
            poses,
            objects,
        }
    }

    /// The geometric candidate and the activity of pose index `h`.
    pub fn pose_of(&self, h: usize) -> (usize, Activity) {
        (h / 5, Activity::ALL[h % 5])
    }
}

impl crate::inference::Posterior for ScenePosterior<'_> {
    fn n_objects(&self) -> usize {
        self.objects.len()
    }
    fn is_given(&self, i: usize) -> bool {
        self.objects[i].given
    }
    fn n_placements(&self, i: usize) -> usize {
        self.objects[i].placements.len()
    }
    fn n_poses(&self) -> usize {
        self.poses.candidates.len() * 5
    }
    fn ln_p0(&self, pose: usize) -> f64 {
        let _ = pose;
        unimplemented!("model helper")
    }
    fn ln_psi(&self, i: usize, placement: usize, pose: usize) -> f64 {
        let _ = (i, placement, pose);
        unimplemented!("model helper")
    }
    fn conflicts(&self, i: usize, a: usize, j: usize, b: usize) -> bool {
        let _ = (i, a, j, b);
        unimplemented!("model helper")
    }
}
