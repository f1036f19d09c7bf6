//! The finite mixture baseline (paper section 5, Eq. 5): K poses chosen among the
//! candidates with mixing weights P(c|H), fitted by EM with an iterated M-step over
//! the poses and the free placements. Unlike the DP it has no prior P0 over poses.

use super::Posterior;

/// FMM settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FmmSettings {
    /// Number of poses K (default 3).
    pub components: usize,
    /// EM iterations at most (default 50).
    pub iterations: usize,
    /// Random restarts; the best log-likelihood wins (default 3).
    pub restarts: usize,
}

impl Default for FmmSettings {
    fn default() -> Self {
        FmmSettings {
            components: 3,
            iterations: 50,
            restarts: 3,
        }
    }
}

/// A fitted finite mixture.
#[derive(Debug, Clone, Default)]
pub struct FmmResult {
    /// Pose index of each component.
    pub poses: Vec<usize>,
    /// Mixing weights P(c|H), summing to 1.
    pub weights: Vec<f64>,
    /// Per object, per placement: the placement distribution
    /// sum_c P(c|H) Psi(O, H_c), normalised over the object's candidates.
    pub placement_probs: Vec<Vec<f64>>,
    /// Per object: responsibilities over the components at the fitted placements.
    pub responsibilities: Vec<Vec<f64>>,
    /// Final log-likelihood (Eq. 5).
    pub log_likelihood: f64,
}

/// Fits Eq. 5 on `post` by EM; restart `r` draws from `crate::rng::stream(seed, "fmm", r)`.
pub fn fit_fmm<P: Posterior>(
    post: &P,
    settings: &FmmSettings,
    seed: u64,
) -> crate::Result<FmmResult> {
    let _ = (post, settings, seed);
    unimplemented!("inference helper")
}
