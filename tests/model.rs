//! The human-context model (issue 4, SPEC 4): Theta recovered from known and latent
//! poses, the guards of rare categories, the model file, and the scene posterior's
//! fast potential against the direct one.

mod fixtures;
mod latent_recovery;
mod model_file;
mod recovery;
mod scene_posterior;
