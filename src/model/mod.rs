//! The human-context model (paper section 4; SPEC 4): the distributions of the
//! potential Psi (Eq. 1) in log space with their maximum-likelihood fits, the
//! potential itself, the model file, a scene's posterior for the samplers, and
//! learning (Eq. 4).
//!
//! - [`bessel`]: log I0 and the ratio A(kappa) = I1/I0, stable for every kappa >= 0;
//! - [`von_mises`]: the von Mises distribution of the angle terms, fitted by inverting
//!   A(kappa);
//! - [`normal`]: the normal (height term) and log-normal (distance term);
//! - [`potential`]: Theta per category and ln Psi's geometric terms;
//! - [`human_model`]: the whole model and its hand-set prior;
//! - [`model_file`]: the model's JSON file, strictly validated;
//! - [`scene_posterior`]: one scene as an [`crate::inference::Posterior`];
//! - [`learning`]: Eq. 4.

pub mod bessel;
pub mod human_model;
pub mod learning;
pub mod model_file;
pub mod normal;
pub mod plausibility;
pub mod potential;
pub mod scene_posterior;
pub mod support_prior;
pub mod von_mises;

pub use human_model::{HumanModel, TrainingFacts};
pub use learning::{
    fit_theta, learn, learn_with, mean_log_likelihood, LearnSettings, Observation, TrainingScene,
};
pub use normal::{LogNormal, Normal};
pub use plausibility::{best_ln_psi, calibrate, Calibration};
pub use potential::{features, CategoryTheta, Features};
pub use scene_posterior::{ObjectSlot, ScenePosterior, SlotPlacement};
pub use support_prior::SupportPrior;
pub use von_mises::VonMises;
