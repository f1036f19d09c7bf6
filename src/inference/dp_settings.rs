//! The DP sampler's settings and a chain's state: what a chain is started with and
//! what it holds (Neal's algorithm 8; [`super::dp_gibbs`] runs the chains).

/// Sampler settings, validated by [`GibbsSettings::validate`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct GibbsSettings {
    /// DP concentration alpha (default 1.0).
    pub alpha: f64,
    /// Auxiliary poses z drawn from P0 per c update (default 3).
    pub auxiliary: usize,
    /// Sweeps discarded per chain (default 200).
    pub burn_in: usize,
    /// Sweeps kept per chain (default 600).
    pub samples: usize,
    /// Keep every `thin`-th sweep (default 1).
    pub thin: usize,
    /// Independent chains, run in parallel (default 2).
    pub chains: usize,
    /// Keep every kept state in [`super::Samples::states`] (tests; default false).
    pub keep_states: bool,
    /// After each sweep, try a Metropolis-Hastings jump of every free object to a
    /// placement drawn from a fixed proposal, in a new component (its pose
    /// marginalised) or another existing one (see [`crate::inference`]); lets a chain
    /// cross between surfaces. Keeps the same posterior (default true).
    pub jumps: bool,
}

impl Default for GibbsSettings {
    fn default() -> Self {
        GibbsSettings {
            alpha: 1.0,
            auxiliary: 3,
            burn_in: 200,
            samples: 600,
            thin: 1,
            chains: 2,
            keep_states: false,
            jumps: true,
        }
    }
}

impl GibbsSettings {
    /// An error naming the bad field, or Ok.
    pub fn validate(&self) -> crate::Result<()> {
        use crate::Error;
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return Err(Error::invalid(
                "alpha",
                format!(
                    "the DP concentration must be finite and > 0, got {}",
                    self.alpha
                ),
            ));
        }
        let positive = [
            ("auxiliary", self.auxiliary),
            ("samples", self.samples),
            ("thin", self.thin),
            ("chains", self.chains),
        ];
        for (name, v) in positive {
            if v == 0 {
                return Err(Error::invalid(name, "must be at least 1, got 0"));
            }
        }
        Ok(())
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
