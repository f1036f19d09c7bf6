//! The learned human-context model as a versioned JSON file (SPEC 6): Theta per
//! category, the pose-activity table, P0's type prior, alpha and training facts.

use super::CategoryTheta;
use crate::humans::{Activity, PoseCandidate, PoseType};
use crate::math::Point3;
use crate::objects::Category;
use std::path::Path;

/// What a model was trained on.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainingFacts {
    /// Training rooms.
    pub rooms: usize,
    /// Labelled arrangements (one labeller's room each).
    pub examples: usize,
    /// Learning iterations run (Eq. 4 alternations).
    pub iterations: usize,
    /// Final mean log-likelihood per object.
    pub log_likelihood: f64,
    /// The seed.
    pub seed: u64,
    /// Free text: where the data came from.
    pub source: String,
}

/// The whole model.
#[derive(Debug, Clone, PartialEq)]
pub struct HumanModel {
    /// DP concentration alpha.
    pub alpha: f64,
    /// Theta per category, indexed by [`Category::index`].
    pub categories: Vec<CategoryTheta>,
    /// P(activity | pose type) (Psi_PA), rows by [`PoseType::index`].
    pub pose_activity: [[f64; 5]; 6],
    /// P0's prior over pose types, summing to 1.
    pub type_prior: [f64; 6],
    /// Training facts.
    pub training: TrainingFacts,
}

impl HumanModel {
    /// The `format` field of the JSON file.
    pub const FORMAT: &'static str = "place-cloud/model@1";

    /// A hand-set starting model (learning's initial Theta): designated joints and
    /// loose densities from Appendix A's ergonomics, uniform tables.
    pub fn prior() -> HumanModel {
        unimplemented!("model helper")
    }

    /// The default model, trained on the default benchmark, embedded in the binary.
    pub fn embedded() -> HumanModel {
        unimplemented!("model helper")
    }

    /// Theta of `c`.
    pub fn theta(&self, c: Category) -> &CategoryTheta {
        &self.categories[c.index()]
    }

    /// ln Psi(O, H) of Eq. 1, every term: an object of category `c` at `position`
    /// (bottom centre) with `yaw`, against `pose` doing `activity`.
    pub fn ln_psi(
        &self,
        c: Category,
        position: &Point3,
        yaw: f32,
        pose: &PoseCandidate,
        activity: Activity,
    ) -> f64 {
        let _ = (c, position, yaw, pose, activity);
        unimplemented!("model helper")
    }

    /// ln P(activity | type) (Psi_PA).
    pub fn ln_pose_activity(&self, kind: PoseType, a: Activity) -> f64 {
        self.pose_activity[kind.index()][a.index()].ln()
    }

    /// Reads and validates a model file; errors name the file and the problem.
    pub fn load(path: &Path) -> crate::Result<HumanModel> {
        let _ = path;
        unimplemented!("model helper")
    }

    /// [`HumanModel::load`] on text already read.
    pub fn from_json(text: &str, path: &Path) -> crate::Result<HumanModel> {
        let _ = (text, path);
        unimplemented!("model helper")
    }

    /// The JSON text, with `format` first.
    pub fn to_json(&self) -> String {
        unimplemented!("model helper")
    }
}
