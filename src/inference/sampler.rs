//! What the DP's Gibbs chains and the FMM's EM restarts share: settings that validate
//! themselves, say how many independent chains a run has, and start chain `k` of a run
//! on its own stream (after nuts-rs's `Settings::new_chain`, which seeds chain `k` from
//! the run's seed and `k` alone).

use super::{GibbsSettings, Posterior, StopRule};
use crate::rng::{Rng, Stream};

/// A sampler's settings. A run is named by one [`Stream`]; chain `k` draws only from
/// [`SamplerSettings::chain_rng`], so the result is the same whatever the thread count.
/// Unlike nuts-rs, the settings run their chains themselves ([`Self::sample`]) rather
/// than hand out one chain at a time: the DP's [`StopRule`] steps its chains in
/// lockstep and stops them on checks across chains (split R-hat, stable modes).
pub trait SamplerSettings: Send + Sync {
    /// What a run gives: the DP's [`super::Samples`], the FMM's [`super::FmmResult`].
    type Output;
    /// The stage of the chains' streams: `"gibbs"` or `"fmm"`.
    const CHAIN_STAGE: &'static str;
    /// An error naming the bad field, or Ok.
    fn validate(&self) -> crate::Result<()>;
    /// Independent chains (DP) or restarts (FMM) per run.
    fn num_chains(&self) -> usize;
    /// The generator of chain `chain` of the run `run`.
    fn chain_rng(run: &Stream, chain: usize) -> Rng {
        run.child(Self::CHAIN_STAGE, chain as u64).rng()
    }
    /// Runs every chain on `post` and combines them.
    fn sample<P: Posterior>(&self, post: &P, run: Stream) -> crate::Result<Self::Output>;
}

/// The DP's chains with their length decided by a [`StopRule`]
/// ([`super::sample_posterior_with`]); [`GibbsSettings`] alone runs fixed lengths.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DpSampler {
    /// The chains (`burn_in` and `samples` are maxima under `stop`).
    pub gibbs: GibbsSettings,
    /// When the chains stop.
    pub stop: StopRule,
}

impl SamplerSettings for DpSampler {
    type Output = super::Samples;
    const CHAIN_STAGE: &'static str = GibbsSettings::CHAIN_STAGE;
    fn validate(&self) -> crate::Result<()> {
        self.gibbs.validate()?;
        self.stop.validate()
    }
    fn num_chains(&self) -> usize {
        self.gibbs.chains
    }
    fn sample<P: Posterior>(&self, post: &P, run: Stream) -> crate::Result<Self::Output> {
        super::sample_posterior_with(post, &self.gibbs, &self.stop, run)
    }
}

impl SamplerSettings for GibbsSettings {
    type Output = super::Samples;
    const CHAIN_STAGE: &'static str = "gibbs";
    fn validate(&self) -> crate::Result<()> {
        GibbsSettings::validate(self)
    }
    fn num_chains(&self) -> usize {
        self.chains
    }
    fn sample<P: Posterior>(&self, post: &P, run: Stream) -> crate::Result<Self::Output> {
        super::sample_posterior(post, self, run)
    }
}

impl SamplerSettings for super::FmmSettings {
    type Output = super::FmmResult;
    const CHAIN_STAGE: &'static str = "fmm";
    fn validate(&self) -> crate::Result<()> {
        super::FmmSettings::validate(self)
    }
    fn num_chains(&self) -> usize {
        self.restarts
    }
    fn sample<P: Posterior>(&self, post: &P, run: Stream) -> crate::Result<Self::Output> {
        super::fit_fmm(post, self, run)
    }
}
