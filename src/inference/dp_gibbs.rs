//! Gibbs sampling of the DP mixture with auxiliary poses, Neal (2000) algorithm 8:
//! the assignments c (the equation under paper section 4.2), the poses H (Eq. 2) and
//! the placements O (Eq. 3), over several seeded chains in parallel.

use super::categorical::PoseTable;
use super::dp_chain::{Chain, ChainOutput, Shared};
pub use super::dp_settings::{ChainState, GibbsSettings};
use super::jump_proposal::JumpProposal;
use super::psi_rows::fixed_row;
use super::sampler::SamplerSettings;
use super::Posterior;
use crate::rng::Stream;
use rayon::prelude::*;

/// When the chains stop, and how often a kept sweep records its conditional: the
/// cost controls of [`sample_posterior_with`]. `burn_in` and `samples` of
/// [`GibbsSettings`] are then maxima. [`StopRule::FIXED`] (what [`sample_posterior`]
/// uses) runs exactly those counts and records every kept sweep.
///
/// Burn-in ends at a split R-hat check (Gelman et al., BDA3 section 11.4) over the
/// chains of two scalar summaries of the whole state, sum_i ln Psi(O_i, H_{c_i}) and
/// the number of components. Sampling ends when the estimate the final choice reads
/// is stable: each free object's mode of the pooled Rao-Blackwellised conditionals
/// has stayed put for all but a share `mode_changes` of the objects, `mode_checks`
/// checks in a row. A mode stays put when the new one's footprint overlaps the old
/// one's, or when the old one's pooled weight is within `mode_tolerance` of the new
/// one's (a near tie, which Monte Carlo error cannot settle and which the final
/// choice may break either way). Neither rule is in SPEC (section 4.2 fixes the
/// moves, not the run length); the maxima keep the fixed counts. Both rules
/// look at the state as a whole, so the number of sweeps does not grow with the
/// number of objects as a maximum over per-object statistics would. The chains run
/// in lockstep blocks of `check_every` sweeps and the checks are made between
/// blocks, on what the chains recorded only: the result is the same whatever the
/// thread count.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct StopRule {
    /// Stop on the checks (default true); false runs `burn_in` + `samples` sweeps.
    pub converge: bool,
    /// Sweeps each chain runs between two checks (default 25).
    pub check_every: usize,
    /// Fewest burn-in sweeps per chain (default 100). Burn-in ends at the first check
    /// where the second half of the burn-in so far has R-hat below `max_rhat`.
    pub min_burn_in: usize,
    /// Largest split R-hat taken as converged (default 1.05). On
    /// `clouds/office_small.ply` it is not reached (about 1.1 with 10 objects, 25-45
    /// with 100: the chains sit in different arrangements), so burn-in runs to its
    /// maximum there.
    pub max_rhat: f64,
    /// Fewest kept states per chain (default 200; shorter runs were seen to miss a
    /// surface that longer ones visit, e.g. the desk in `pcl/office1.pcd`).
    pub min_samples: usize,
    /// Consecutive checks at which the modes must have stayed put (default 2).
    pub mode_checks: usize,
    /// Share of the free objects whose mode may move at a check that still counts
    /// as stable (default 0.05, rounded down: none of 10, 5 of 100).
    pub mode_changes: f64,
    /// Largest gap between the new and the old mode's pooled weight, as a share of
    /// the object's recorded conditionals (each sums to 1), that still counts as
    /// staying put (default 0.05).
    pub mode_tolerance: f64,
    /// Record the Rao-Blackwellised conditional of O ([`Samples::placement_conditionals`])
    /// every `conditional_every`-th kept state (default 2; it costs a feasibility test
    /// per significant candidate, and neighbouring states are alike).
    pub conditional_every: usize,
}

impl Default for StopRule {
    fn default() -> Self {
        StopRule {
            converge: true,
            check_every: 25,
            min_burn_in: 100,
            max_rhat: 1.05,
            min_samples: 200,
            mode_checks: 2,
            mode_changes: 0.05,
            mode_tolerance: 0.05,
            conditional_every: 2,
        }
    }
}

impl StopRule {
    /// Exactly `burn_in` + `samples` sweeps, every kept one recorded in full.
    pub const FIXED: StopRule = StopRule {
        converge: false,
        check_every: 1,
        min_burn_in: 0,
        max_rhat: 1.0,
        min_samples: 0,
        mode_checks: 1,
        mode_changes: 0.0,
        mode_tolerance: 0.0,
        conditional_every: 1,
    };

    /// An error naming the bad field, or Ok.
    pub fn validate(&self) -> crate::Result<()> {
        use crate::Error;
        if self.check_every == 0 || self.conditional_every == 0 {
            return Err(Error::invalid(
                "stop rule",
                "check_every and conditional_every must be at least 1",
            ));
        }
        for (name, v) in [
            ("mode_changes", self.mode_changes),
            ("mode_tolerance", self.mode_tolerance),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::invalid(
                    name,
                    format!("must be a share in 0-1, got {v}"),
                ));
            }
        }
        if self.max_rhat.is_nan() || self.max_rhat < 1.0 {
            return Err(Error::invalid(
                "max_rhat",
                format!("must be at least 1, got {}", self.max_rhat),
            ));
        }
        Ok(())
    }
}

/// Split R-hat of one scalar over `traces` (one per chain, equal lengths, the
/// window to judge): each trace cut in two halves, then the potential scale
/// reduction sqrt(var+ / W) of BDA3 (11.3-11.4). 1 when every half is constant and
/// they agree; infinite when they are constant and disagree, or too short.
pub fn split_rhat(traces: &[&[f64]]) -> f64 {
    let n = traces.iter().map(|t| t.len()).min().unwrap_or(0) / 2;
    if n < 2 {
        return f64::INFINITY;
    }
    let halves: Vec<&[f64]> = traces
        .iter()
        .flat_map(|t| {
            let t = &t[t.len() - 2 * n..];
            [&t[..n], &t[n..]]
        })
        .collect();
    let m = halves.len() as f64;
    let nf = n as f64;
    let means: Vec<f64> = halves.iter().map(|h| h.iter().sum::<f64>() / nf).collect();
    let within: f64 = halves
        .iter()
        .zip(&means)
        .map(|(h, mu)| h.iter().map(|v| (v - mu) * (v - mu)).sum::<f64>() / (nf - 1.0))
        .sum::<f64>()
        / m;
    let grand = means.iter().sum::<f64>() / m;
    let between = nf
        * means
            .iter()
            .map(|mu| (mu - grand) * (mu - grand))
            .sum::<f64>()
        / (m - 1.0);
    if within.is_nan() || within <= 0.0 {
        return if between > 0.0 { f64::INFINITY } else { 1.0 };
    }
    let var_plus = (nf - 1.0) / nf * within + between / nf;
    (var_plus / within).sqrt()
}

/// The larger split R-hat of the two summaries over the last `window` entries of
/// each chain's trace.
fn max_rhat(traces: &[Vec<[f64; 2]>], window: usize) -> f64 {
    (0..2)
        .map(|k| {
            let cols: Vec<Vec<f64>> = traces
                .iter()
                .map(|t| {
                    t[t.len().saturating_sub(window)..]
                        .iter()
                        .map(|v| v[k])
                        .collect()
                })
                .collect();
            let refs: Vec<&[f64]> = cols.iter().map(|c| c.as_slice()).collect();
            split_rhat(&refs)
        })
        .fold(1.0, f64::max)
}

/// What the chains saw, summed over every kept sweep of every chain.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    /// Kept sweeps in total (over every chain).
    pub sweeps: usize,
    /// Burn-in sweeps each chain ran.
    pub burn_in: usize,
    /// Kept sweeps whose conditionals were recorded in `placement_conditionals`, in
    /// total (equal to `sweeps` under [`StopRule::FIXED`]).
    pub conditional_sweeps: usize,
    /// Per object, per placement: how many kept sweeps had it there (the paper's
    /// counting estimate of the placement distribution).
    pub placement_counts: Vec<Vec<u32>>,
    /// Per free object, per placement: the sum over the recorded kept sweeps
    /// (`conditional_sweeps` of them) of its full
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
/// `run.child("gibbs", k)` ([`SamplerSettings::chain_rng`]), for exactly `burn_in` + `samples` sweeps
/// each ([`StopRule::FIXED`]), and sums their samples. Identical for a run whatever
/// the thread count.
pub fn sample_posterior<P: Posterior>(
    post: &P,
    settings: &GibbsSettings,
    run: Stream,
) -> crate::Result<Samples> {
    sample_posterior_with(post, settings, &StopRule::FIXED, run)
}

/// [`sample_posterior`] with the chains' length decided by `stop` (`burn_in` and
/// `samples` then maxima). Identical for a run whatever the thread count.
pub fn sample_posterior_with<P: Posterior>(
    post: &P,
    settings: &GibbsSettings,
    stop: &StopRule,
    run: Stream,
) -> crate::Result<Samples> {
    settings.validate()?;
    stop.validate()?;
    let n = post.n_objects();
    if n == 0 {
        let kept = settings.chains * settings.samples;
        return Ok(Samples {
            sweeps: kept,
            conditional_sweeps: kept,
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
            let mut rng = run.child("gibbs-jumps", i as u64).rng();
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
    let every = stop.conditional_every;
    let (outputs, burn_in, kept): (Vec<ChainOutput>, usize, usize) = if !stop.converge {
        let outputs = (0..settings.chains)
            .into_par_iter()
            .map(|k| {
                let rng = GibbsSettings::chain_rng(&run, k);
                let mut chain = Chain::new(&shared, rng)?;
                let mut out = chain.output();
                chain.burn(settings.burn_in, None)?;
                chain.keep(settings.samples, every, &mut out)?;
                chain.finish(&mut out);
                Ok(out)
            })
            .collect::<crate::Result<_>>()?;
        (outputs, settings.burn_in, settings.samples)
    } else {
        run_until_converged(&shared, stop, run)?
    };
    let mut samples = merge(outputs, settings.chains * kept, fixed_evals);
    samples.burn_in = burn_in;
    Ok(samples)
}

/// The chains' summed conditionals of one object, in `sum` (resized), and the
/// placement of most weight there (the lowest on a tie); None when all are zero.
fn pooled_mode<'a>(chains: impl Iterator<Item = &'a [f64]>, sum: &mut Vec<f64>) -> Option<usize> {
    sum.clear();
    for c in chains {
        if sum.is_empty() {
            sum.extend_from_slice(c);
        } else {
            sum.iter_mut().zip(c).for_each(|(a, b)| *a += b);
        }
    }
    let mut best: Option<(usize, f64)> = None;
    for (o, &w) in sum.iter().enumerate() {
        if w > 0.0 && best.is_none_or(|(_, b)| w > b) {
            best = Some((o, w));
        }
    }
    best.map(|(o, _)| o)
}

/// True when placements `a` and `b` of object `i` are the same place: equal, or
/// with overlapping footprints when the posterior has them.
fn same_place<P: Posterior>(post: &P, i: usize, a: Option<usize>, b: Option<usize>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) if a != b => match (post.footprint(i, a), post.footprint(i, b)) {
            (Some(f), Some(g)) => f[0] < g[2] && g[0] < f[2] && f[1] < g[3] && g[1] < f[3],
            _ => false,
        },
        (a, b) => a == b,
    }
}

/// The chains in lockstep blocks of `stop.check_every` sweeps, burn-in then kept
/// states, each phase ending at its first passed check (see [`StopRule`]) or at its
/// maximum. Returns the outputs, the burn-in sweeps and the kept states per chain.
fn run_until_converged<P: Posterior>(
    shared: &Shared<'_, P>,
    stop: &StopRule,
    run: Stream,
) -> crate::Result<(Vec<ChainOutput>, usize, usize)> {
    let set = shared.settings;
    struct Run<'s, 'a, P: Posterior> {
        chain: Chain<'s, 'a, P>,
        out: ChainOutput,
        trace: Vec<[f64; 2]>,
    }
    let mut runs: Vec<Run<'_, '_, P>> = (0..set.chains)
        .into_par_iter()
        .map(|k| {
            let rng = GibbsSettings::chain_rng(&run, k);
            let chain = Chain::new(shared, rng)?;
            let out = chain.output();
            Ok(Run {
                chain,
                out,
                trace: Vec::new(),
            })
        })
        .collect::<crate::Result<_>>()?;
    let traces = |runs: &[Run<'_, '_, P>]| -> Vec<Vec<[f64; 2]>> {
        runs.iter().map(|r| r.trace.clone()).collect()
    };
    let mut burn_in = 0;
    while burn_in < set.burn_in {
        let b = stop.check_every.min(set.burn_in - burn_in);
        runs.par_iter_mut()
            .try_for_each(|r| r.chain.burn(b, Some(&mut r.trace)))?;
        burn_in += b;
        if burn_in >= stop.min_burn_in && max_rhat(&traces(&runs), burn_in / 2) < stop.max_rhat {
            break;
        }
    }
    runs.iter_mut().for_each(|r| r.trace.clear());
    let post = shared.post;
    let free: Vec<usize> = (0..post.n_objects())
        .filter(|&i| !post.is_given(i))
        .collect();
    let allowed = (stop.mode_changes * free.len() as f64).floor() as usize;
    let mut modes: Vec<Option<usize>> = vec![None; free.len()];
    let mut stable = 0;
    let mut kept = 0;
    let mut sum = Vec::new();
    while kept < set.samples {
        let b = stop.check_every.min(set.samples - kept);
        let every = stop.conditional_every;
        runs.par_iter_mut()
            .try_for_each(|r| r.chain.keep(b, every, &mut r.out))?;
        kept += b;
        // Each record's conditional sums to 1 (or 0), so `slack` is the tolerance in
        // the units of the pooled sums.
        let records: usize = runs.iter().map(|r| r.out.conditional_records).sum();
        let slack = stop.mode_tolerance * records as f64;
        let mut moved = 0;
        for (m, &i) in modes.iter_mut().zip(&free) {
            let new = pooled_mode(
                runs.iter().map(|r| &r.out.placement_conditionals[i][..]),
                &mut sum,
            );
            let tie = match (*m, new) {
                (Some(a), Some(b)) => sum[b] - sum[a] <= slack,
                _ => false,
            };
            if !tie && !same_place(post, i, *m, new) {
                moved += 1;
            }
            *m = new;
        }
        stable = if moved <= allowed { stable + 1 } else { 0 };
        if kept >= stop.min_samples && stable >= stop.mode_checks {
            break;
        }
    }
    let outputs = runs
        .into_iter()
        .map(|mut r| {
            r.chain.finish(&mut r.out);
            r.out
        })
        .collect();
    Ok((outputs, burn_in, kept))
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
    let mut conditional_sweeps = first.conditional_records;
    for out in it {
        conditional_sweeps += out.conditional_records;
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
        burn_in: 0,
        conditional_sweeps,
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

#[cfg(test)]
mod tests {
    use super::split_rhat;

    #[test]
    fn split_rhat_is_near_one_for_agreeing_chains_and_large_for_apart_ones() {
        // Deterministic, well mixed sequences with the same law.
        let wave = |phase: f64| -> Vec<f64> {
            (0..400)
                .map(|t| ((t as f64) * 2.399 + phase).sin())
                .collect()
        };
        let (a, b) = (wave(0.0), wave(1.0));
        let r = split_rhat(&[&a, &b]);
        assert!((r - 1.0).abs() < 0.02, "{r}");
        let shifted: Vec<f64> = b.iter().map(|v| v + 3.0).collect();
        assert!(split_rhat(&[&a, &shifted]) > 1.5);
        // A trend within each chain is caught by the split.
        let trend: Vec<f64> = (0..400).map(|t| t as f64 / 40.0).collect();
        assert!(split_rhat(&[&trend, &trend]) > 1.5);
        // Constant and agreeing: 1; constant and apart, or too short: infinite.
        assert_eq!(split_rhat(&[&[2.0; 10], &[2.0; 10]]), 1.0);
        assert!(split_rhat(&[&[2.0; 10], &[3.0; 10]]).is_infinite());
        assert!(split_rhat(&[&[1.0, 2.0, 3.0]]).is_infinite());
    }
}
