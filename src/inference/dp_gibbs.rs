//! Gibbs sampling of the DP mixture with auxiliary poses, Neal (2000) algorithm 8:
//! the assignments c (the equation under paper section 4.2), the poses H (Eq. 2) and
//! the placements O (Eq. 3), over several seeded chains in parallel.

use super::Posterior;

/// Sampler settings, validated by [`GibbsSettings::validate`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GibbsSettings {
    /// DP concentration alpha (default 1.0).
    pub alpha: f64,
    /// Auxiliary poses z drawn from P0 per c update (default 3).
    pub auxiliary: usize,
    /// Sweeps discarded per chain (default 100).
    pub burn_in: usize,
    /// Sweeps kept per chain (default 200).
    pub samples: usize,
    /// Keep every `thin`-th sweep (default 1).
    pub thin: usize,
    /// Independent chains, run in parallel (default 2).
    pub chains: usize,
    /// Keep every kept state in [`Samples::states`] (tests; default false).
    pub keep_states: bool,
}

impl Default for GibbsSettings {
    fn default() -> Self {
        GibbsSettings {
            alpha: 1.0,
            auxiliary: 3,
            burn_in: 100,
            samples: 200,
            thin: 1,
            chains: 2,
            keep_states: false,
        }
    }
}

impl GibbsSettings {
    /// An error naming the bad field, or Ok.
    pub fn validate(&self) -> crate::Result<()> {
        unimplemented!("inference helper")
    }
}

/// One state of a chain.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChainState {
    /// c: component of each object.
    pub assignment: Vec<usize>,
    /// H: pose index of each component (indexed by the values of `assignment`).
    pub poses: Vec<usize>,
    /// O: placement index of each object (0 for given objects).
    pub placements: Vec<usize>,
}

/// What the chains saw, summed over every kept sweep of every chain.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    /// Kept sweeps in total.
    pub sweeps: usize,
    /// Per object, per placement: how many kept sweeps had it there (the paper's
    /// counting estimate of the placement distribution).
    pub placement_counts: Vec<Vec<u32>>,
    /// Per object: (pose index, count) of the pose H_{c_i} it was assigned to, sorted
    /// by pose index (Eq. 4's observations when learning).
    pub pose_counts: Vec<Vec<(usize, u32)>>,
    /// Per object: (placement, pose, count) for explaining the final choice, sorted.
    pub joint_counts: Vec<Vec<(usize, usize, u32)>>,
    /// Histogram of the number of used components per kept sweep.
    pub components: Vec<u32>,
    /// Every kept state, chain by chain, when `keep_states` is set.
    pub states: Vec<ChainState>,
}

/// Runs `settings.chains` chains on `post`, chain `k` drawing from
/// `crate::rng::stream(seed, "gibbs", k)`, and sums their samples. Identical for a
/// seed whatever the thread count.
pub fn sample_posterior<P: Posterior>(
    post: &P,
    settings: &GibbsSettings,
    seed: u64,
) -> crate::Result<Samples> {
    let _ = (post, settings, seed);
    unimplemented!("inference helper")
}
