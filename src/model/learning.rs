//! Learning Theta (paper section 4.3, Eq. 4): the maximum-likelihood M-step over
//! weighted (object, pose) observations, and the alternation with DP sampling of the
//! latent poses until the log-likelihood stops improving.

use super::scene_posterior::ObjectSlot;
use super::HumanModel;
use crate::humans::{Activity, PoseCandidate, PoseSet};
use crate::inference::GibbsSettings;
use crate::math::Point3;
use crate::objects::Category;

/// One weighted observation for Eq. 4: an object and the pose (with activity) it was
/// assigned to in a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// The object's category.
    pub category: Category,
    /// Its bottom centre.
    pub position: Point3,
    /// Its yaw.
    pub yaw: f32,
    /// The pose.
    pub pose: PoseCandidate,
    /// The pose's activity.
    pub activity: Activity,
    /// Weight (share of samples), > 0.
    pub weight: f64,
}

/// Settings of learning, with defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LearnSettings {
    /// Floor on sigma of the distance and height terms (default 0.02 m / log-units).
    pub sigma_min: f64,
    /// Cap on kappa (default 400, [`super::von_mises::KAPPA_MAX`]).
    pub kappa_max: f64,
    /// Laplace pseudo-count on the activity and type tables (default 1).
    pub laplace: f64,
    /// Pseudo-observations of the prior per category, so a rare category cannot
    /// collapse (default 2).
    pub prior_weight: f64,
    /// Alternations at most (default 10).
    pub iterations: usize,
    /// Stop when the mean log-likelihood per object improves by less (default 1e-3).
    pub tolerance: f64,
    /// The DP sampler of the E-like step.
    pub gibbs: GibbsSettings,
}

impl Default for LearnSettings {
    fn default() -> Self {
        LearnSettings {
            sigma_min: 0.02,
            kappa_max: super::von_mises::KAPPA_MAX,
            laplace: 1.0,
            prior_weight: 2.0,
            iterations: 10,
            tolerance: 1e-3,
            gibbs: GibbsSettings::default(),
        }
    }
}

/// One training scene: its candidate poses and its labelled objects (all given).
#[derive(Debug, Clone)]
pub struct TrainingScene {
    /// Candidate poses of the scene.
    pub poses: PoseSet,
    /// The labelled objects, each `given` with one placement.
    pub objects: Vec<ObjectSlot>,
}

/// The M-step of Eq. 4: Theta, the tables and the type prior maximising the weighted
/// log-likelihood of `observations`, guarded by `prior` (pseudo-observations) so a
/// rarely seen category cannot collapse. The designated joint of each category is
/// the one with the highest likelihood.
pub fn fit_theta(
    observations: &[Observation],
    prior: &HumanModel,
    settings: &LearnSettings,
) -> HumanModel {
    let _ = (observations, prior, settings);
    unimplemented!("model helper")
}

/// Eq. 4's alternation: from `init`, sample (c, H) per scene with the DP (O fixed),
/// refit Theta on all samples, until the mean log-likelihood stops improving.
pub fn learn(
    scenes: &[TrainingScene],
    init: &HumanModel,
    settings: &LearnSettings,
    seed: u64,
) -> crate::Result<HumanModel> {
    let _ = (scenes, init, settings, seed);
    unimplemented!("model helper")
}
