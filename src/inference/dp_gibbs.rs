//! Gibbs sampling of the DP mixture with auxiliary poses, Neal (2000) algorithm 8:
//! the assignments c (the equation under paper section 4.2), the poses H (Eq. 2) and
//! the placements O (Eq. 3), over several seeded chains in parallel.

use super::categorical::PoseTable;
use super::dp_chain::{Chain, ChainOutput, Shared};
use super::jump_proposal::JumpProposal;
use super::psi_rows::fixed_row;
use super::Posterior;
use rayon::prelude::*;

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
    /// Keep every kept state in [`Samples::states`] (tests; default false).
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

/// What the chains saw, summed over every kept sweep of every chain.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    /// Kept sweeps in total.
    pub sweeps: usize,
    /// Per object, per placement: how many kept sweeps had it there (the paper's
    /// counting estimate of the placement distribution).
    pub placement_counts: Vec<Vec<u32>>,
    /// Per free object, per placement: the sum over kept sweeps of its full
    /// conditional given its pose, Psi(o, H_{c_i}) normalised over its candidates (a
    /// Rao-Blackwellised estimate of the same distribution as `placement_counts`, with
    /// far less variance; empty for given objects).
    pub placement_conditionals: Vec<Vec<f64>>,
    /// Per object: (pose index, count) of the pose H_{c_i} it was assigned to, sorted
    /// by pose index (Eq. 4's observations when learning).
    pub pose_counts: Vec<Vec<(usize, u32)>>,
    /// Per object: (placement, pose, count) for explaining the final choice, sorted.
    pub joint_counts: Vec<Vec<(usize, usize, u32)>>,
    /// Histogram of the number of used components per kept sweep.
    pub components: Vec<u32>,
    /// Every kept state, chain by chain, when `keep_states` is set.
    pub states: Vec<ChainState>,
    /// Psi evaluations made, burn-in included (rows of the pose step count
    /// `n_poses` each; the given objects' rows and the jump proposals are computed
    /// once per run).
    pub psi_evaluations: u64,
    /// Placement jumps proposed (to another placement) and accepted, burn-in included.
    pub jumps_tried: u64,
    /// See `jumps_tried`.
    pub jumps_taken: u64,
}

impl Samples {
    /// Object `i`'s placement distribution by counting (the paper's Omega estimate
    /// with a neighbourhood of one candidate): counts / sweeps.
    pub fn placement_frequencies(&self, i: usize) -> Vec<f64> {
        let n = self.sweeps.max(1) as f64;
        self.placement_counts[i]
            .iter()
            .map(|&c| c as f64 / n)
            .collect()
    }

    /// The pose that most often explained object `i` at `placement`, with the
    /// fraction of those sweeps it did (the lowest pose index on a tie); `None` when
    /// the object was never there.
    pub fn explaining_pose(&self, i: usize, placement: usize) -> Option<(usize, f64)> {
        let mut total = 0u32;
        let mut best: Option<(usize, u32)> = None;
        for &(o, h, c) in &self.joint_counts[i] {
            if o != placement {
                continue;
            }
            total += c;
            if best.is_none_or(|(_, b)| c > b) {
                best = Some((h, c));
            }
        }
        best.map(|(h, c)| (h, c as f64 / total as f64))
    }
}

/// Runs `settings.chains` chains on `post`, chain `k` drawing from
/// `crate::rng::stream(seed, "gibbs", k)`, and sums their samples. Identical for a
/// seed whatever the thread count.
pub fn sample_posterior<P: Posterior>(
    post: &P,
    settings: &GibbsSettings,
    seed: u64,
) -> crate::Result<Samples> {
    settings.validate()?;
    let n = post.n_objects();
    let kept = settings.chains * settings.samples;
    if n == 0 {
        return Ok(Samples {
            sweeps: kept,
            components: vec![kept as u32],
            ..Samples::default()
        });
    }
    let p0 = PoseTable::new(post)?;
    let given: Vec<usize> = (0..n).filter(|&i| post.is_given(i)).collect();
    let rows: Vec<(usize, Vec<f32>)> = given
        .par_iter()
        .map(|&i| fixed_row(post, i).map(|r| (i, r)))
        .collect::<crate::Result<_>>()?;
    let mut fixed_rows = vec![Vec::new(); n];
    for (i, r) in rows {
        fixed_rows[i] = r;
    }
    let mut fixed_evals = (given.len() * post.n_poses()) as u64;
    let jumps: Vec<Option<JumpProposal>> = (0..n)
        .into_par_iter()
        .map(|i| {
            if !settings.jumps || post.is_given(i) || post.n_placements(i) < 2 {
                return Ok(None);
            }
            let mut rng = crate::rng::stream(seed, "gibbs-jumps", i as u64);
            JumpProposal::new(post, &p0, i, &mut rng).map(Some)
        })
        .collect::<crate::Result<_>>()?;
    for (i, q) in jumps.iter().enumerate() {
        if q.is_some() {
            fixed_evals += JumpProposal::evaluations(post.n_placements(i));
        }
    }
    let shared = Shared {
        post,
        settings: *settings,
        p0,
        fixed_rows,
        jumps,
    };
    let outputs: Vec<ChainOutput> = (0..settings.chains)
        .into_par_iter()
        .map(|k| {
            let rng = crate::rng::stream(seed, "gibbs", k as u64);
            Chain::new(&shared, rng)?.run()
        })
        .collect::<crate::Result<_>>()?;
    Ok(merge(outputs, kept, fixed_evals))
}

/// Sums the chains' outputs in chain order.
fn merge(outputs: Vec<ChainOutput>, sweeps: usize, fixed_evals: u64) -> Samples {
    let mut it = outputs.into_iter();
    let first = it.next().expect("chains >= 1");
    let mut placement_counts = first.placement_counts;
    let mut placement_conditionals = first.placement_conditionals;
    let mut pose_counts = first.pose_counts;
    let mut joint_counts = first.joint_counts;
    let mut components = first.components;
    let mut states = first.states;
    let mut psi_evaluations = fixed_evals + first.psi_evals;
    let mut jumps_tried = first.jumps_tried;
    let mut jumps_taken = first.jumps_taken;
    for out in it {
        for (a, b) in placement_counts.iter_mut().zip(out.placement_counts) {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
        }
        for (a, b) in placement_conditionals
            .iter_mut()
            .zip(out.placement_conditionals)
        {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
        }
        for (a, b) in pose_counts.iter_mut().zip(out.pose_counts) {
            for (h, c) in b {
                *a.entry(h).or_insert(0) += c;
            }
        }
        for (a, b) in joint_counts.iter_mut().zip(out.joint_counts) {
            for (k, c) in b {
                *a.entry(k).or_insert(0) += c;
            }
        }
        for (x, y) in components.iter_mut().zip(out.components) {
            *x += y;
        }
        states.extend(out.states);
        psi_evaluations += out.psi_evals;
        jumps_tried += out.jumps_tried;
        jumps_taken += out.jumps_taken;
    }
    Samples {
        sweeps,
        placement_counts,
        placement_conditionals,
        pose_counts: pose_counts
            .into_iter()
            .map(|m| m.into_iter().collect())
            .collect(),
        joint_counts: joint_counts
            .into_iter()
            .map(|m| m.into_iter().map(|((o, h), c)| (o, h, c)).collect())
            .collect(),
        components,
        states,
        psi_evaluations,
        jumps_tried,
        jumps_taken,
    }
}
