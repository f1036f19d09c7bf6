//! Each instance's distribution over its candidates: the DP's Rao-Blackwellised
//! marginal, the FMM's, `dp+obj`'s object context, and the heat maps people see.

use super::{free_pos, Slot};
use crate::inference::{FmmResult, Posterior, SamplerSettings, Samples};
use crate::model::ScenePosterior;
use crate::placement::arrangement_choice::Distribution;
use crate::placement::feasible::{Instance, ScoreContext, Scorer};
use crate::placement::object_context::ObjectContextPlacer;
use crate::placement::{HeatPoint, PlacedObject, UsedPose};

/// What the placer takes from a sampler's run: each free instance's distribution, the
/// poses that explain them, and the sweeps (DP) or restarts (FMM) it took.
pub(super) struct Mixture {
    pub distributions: Vec<Distribution>,
    pub used: Vec<UsedPose>,
    pub sweeps: usize,
}

/// A sampler's output, read as a [`Mixture`].
pub(super) trait MixtureOutput {
    fn mixture(&self, post: &ScenePosterior<'_>, n_given: usize, chains: usize) -> Mixture;
}

impl MixtureOutput for Samples {
    fn mixture(&self, post: &ScenePosterior<'_>, n_given: usize, _chains: usize) -> Mixture {
        Mixture {
            distributions: dp_distributions(post, self, n_given),
            used: used_poses(post, self),
            sweeps: self.sweeps,
        }
    }
}

impl MixtureOutput for FmmResult {
    fn mixture(&self, post: &ScenePosterior<'_>, n_given: usize, chains: usize) -> Mixture {
        let used = (self.poses.iter().zip(&self.weights))
            .map(|(&h, &w)| {
                let (g, activity) = post.pose_of(h);
                UsedPose {
                    pose: post.poses.candidates[g],
                    activity,
                    count: (w * 1000.0).round() as u64,
                }
            })
            .collect();
        Mixture {
            distributions: fmm_distributions(post, self, n_given),
            used,
            sweeps: chains,
        }
    }
}

/// Runs `sampler` on `post` as the run `run` (the DP's chains or the FMM's restarts,
/// the one path for both), timed as its chain stage.
pub(super) fn mixture<S>(
    sampler: &S,
    post: &ScenePosterior<'_>,
    n_given: usize,
    run: crate::rng::Stream,
    lap: &mut impl FnMut(&'static str, &mut Vec<(&'static str, f64)>),
    timings: &mut Vec<(&'static str, f64)>,
) -> crate::Result<Mixture>
where
    S: SamplerSettings,
    S::Output: MixtureOutput,
{
    let out = sampler.sample(post, run)?;
    lap(S::CHAIN_STAGE, timings);
    Ok(out.mixture(post, n_given, sampler.num_chains()))
}

/// The DP's per-instance distributions: the Rao-Blackwellised placement marginal
/// (each recorded kept sweep's full conditional of O given its pose, averaged), keeping the
/// candidates within a factor 1000 of the best and at most [`SUPPORT_MAX`] of them.
fn dp_distributions(post: &ScenePosterior<'_>, s: &Samples, n_given: usize) -> Vec<Distribution> {
    (n_given..post.n_objects())
        .map(|i| {
            let total = s.conditional_sweeps.max(1) as f64;
            let mut weights: Vec<f64> = s.placement_conditionals[i]
                .iter()
                .map(|&c| c / total)
                .collect();
            let tail = weights.clone();
            sparsify(&mut weights, SUPPORT_MAX);
            Distribution {
                weights,
                poses: s.joint_counts[i].clone(),
                mix: None,
                tail,
            }
        })
        .collect()
}

/// Every candidate alike, for a room with no candidate poses (P0 empty): the final
/// choice then takes the candidate with most candidates of its surface within Omega,
/// the most open stretch.
pub(super) fn uniform_distributions(
    post: &ScenePosterior<'_>,
    n_given: usize,
) -> Vec<Distribution> {
    (n_given..post.n_objects())
        .map(|i| {
            let n = post.n_placements(i);
            Distribution {
                weights: vec![1.0 / n.max(1) as f64; n],
                ..Distribution::default()
            }
        })
        .collect()
}

/// `human`'s distributions for a single view with no candidate poses (a tabletop
/// view, no floor seen): each candidate weighs exp(-d / [`VIEWER_REACH`]), d being its
/// horizontal distance from the sensor, so that objects go to the near side of the
/// support, in front of the person who held the sensor, not to its most open stretch.
/// This project's addition; the paper's methods keep [`uniform_distributions`].
pub(super) fn viewer_distributions(
    post: &ScenePosterior<'_>,
    n_given: usize,
    sensor: crate::math::Point3,
) -> Vec<Distribution> {
    (n_given..post.n_objects())
        .map(|i| {
            let d: Vec<f32> = post.objects[i]
                .placements
                .iter()
                .map(|p| (p.position.x - sensor.x).hypot(p.position.y - sensor.y))
                .collect();
            let near = d.iter().copied().fold(f32::INFINITY, f32::min);
            let mut weights: Vec<f64> = d
                .iter()
                .map(|&d| f64::from((-(d - near) / VIEWER_REACH).exp()))
                .collect();
            let total: f64 = weights.iter().sum();
            if total > 0.0 {
                weights.iter_mut().for_each(|w| *w /= total);
            }
            Distribution {
                weights,
                ..Distribution::default()
            }
        })
        .collect()
}

/// Distance over which a place's weight falls by e in [`viewer_distributions`],
/// metres (default 0.3: about half a forearm's reach beyond the nearest free place).
pub(super) const VIEWER_REACH: f32 = 0.3;

/// Candidates kept in a DP placement distribution.
pub const SUPPORT_MAX: usize = 400;

/// Zeroes the weights below 1/1000 of the largest, and all but the `max` largest.
pub(super) fn sparsify(w: &mut [f64], max: usize) {
    let top = w.iter().copied().fold(0.0, f64::max);
    let mut floor = top * 1e-3;
    if w.iter().filter(|&&v| v >= floor && v > 0.0).count() > max {
        let mut sorted: Vec<f64> = w.to_vec();
        sorted.sort_by(|a, b| b.total_cmp(a));
        floor = floor.max(sorted[max - 1]);
    }
    for v in w.iter_mut() {
        if *v < floor {
            *v = 0.0;
        }
    }
}

/// The FMM's per-instance distributions, with the best component as explanation.
fn fmm_distributions(
    post: &ScenePosterior<'_>,
    fit: &FmmResult,
    n_given: usize,
) -> Vec<Distribution> {
    (n_given..post.n_objects())
        .map(|i| {
            let weights = fit.placement_probs[i].clone();
            let mut poses = Vec::new();
            // The explaining component of each placement with non-negligible weight.
            for (o, &w) in weights.iter().enumerate() {
                if w < 1e-4 {
                    continue;
                }
                let best = fit
                    .poses
                    .iter()
                    .zip(&fit.weights)
                    .map(|(&h, &wk)| (h, wk.ln() + post.ln_psi(i, o, h)))
                    .max_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((h, _)) = best {
                    poses.push((o, h, (w * 1e6).round().max(1.0) as u32));
                }
            }
            Distribution {
                weights,
                poses,
                mix: None,
                tail: Vec::new(),
            }
        })
        .collect()
}

/// Most used poses over every object and kept sweep (at most 8).
/// Per slot, its final distribution over its candidates (non-zero weights only).
pub(super) fn heat_of(
    slots: &[Slot<'_>],
    free_index: &[Option<usize>],
    dists: &[Distribution],
) -> Vec<Vec<HeatPoint>> {
    slots
        .iter()
        .enumerate()
        .map(|(s, slot)| {
            if free_index[s].is_none() {
                return Vec::new();
            }
            let Some(d) = dists.get(free_pos(free_index, s)) else {
                return Vec::new();
            };
            let w: Vec<f64> = match &d.mix {
                Some((omega, p)) => d
                    .weights
                    .iter()
                    .zip(p)
                    .map(|(a, b)| omega * a + (1.0 - omega) * b)
                    .collect(),
                None => d.weights.clone(),
            };
            let total: f64 = w.iter().sum();
            if total <= 0.0 {
                return Vec::new();
            }
            w.iter()
                .zip(&slot.candidates)
                .filter(|(&w, _)| w > 0.0)
                .map(|(&w, c)| HeatPoint {
                    position: c.position,
                    yaw: c.yaw,
                    surface: c.surface,
                    weight: (w / total) as f32,
                })
                .collect()
        })
        .collect()
}

/// Every pose the samples used, most used first.
fn used_poses(post: &ScenePosterior<'_>, s: &Samples) -> Vec<UsedPose> {
    let mut counts: std::collections::BTreeMap<usize, u64> = Default::default();
    for per in &s.pose_counts {
        for &(h, c) in per {
            *counts.entry(h).or_default() += c as u64;
        }
    }
    let mut v: Vec<(usize, u64)> = counts.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    v.into_iter()
        .map(|(h, count)| {
            let (g, activity) = post.pose_of(h);
            UsedPose {
                pose: post.poses.candidates[g],
                activity,
                count,
            }
        })
        .collect()
}

/// The object context's distribution over `slot`'s candidates, or None when no
/// reference object stands in the task (then `dp+obj` is `dp`).
pub(super) fn object_context_probs(
    obj: &ObjectContextPlacer,
    ctx: &ScoreContext<'_>,
    slot: &Slot<'_>,
    given: &[PlacedObject],
) -> Option<Vec<f64>> {
    let has_reference = obj
        .references_of(slot.category)
        .iter()
        .any(|m| given.iter().any(|g| g.category == m.reference));
    if !has_reference || slot.candidates.is_empty() {
        return None;
    }
    let set = ctx.task.room.candidates(slot.category)?;
    let inst = Instance {
        category: slot.category,
        instance: slot.instance,
        size: slot.size,
        set,
    };
    let mut scores = Vec::new();
    obj.score(ctx, &inst, &slot.candidates, given, &mut scores);
    let best = scores
        .iter()
        .map(|c| c.primary)
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    if !best.is_finite() {
        return None;
    }
    let mut p: Vec<f64> = scores
        .iter()
        .map(|c| {
            if c.primary.is_finite() {
                (c.primary - best).exp()
            } else {
                0.0
            }
        })
        .collect();
    let sum: f64 = p.iter().sum();
    p.iter_mut().for_each(|v| *v /= sum);
    Some(p)
}
