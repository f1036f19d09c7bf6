//! The final arrangement (SPEC 3.9): from each instance's distribution over its
//! candidates, pick a placement by the mode of the sample counts pooled over a small
//! neighbourhood (the paper's Omega, section 4.2), so that placed objects never
//! overlap each other.
//!
//! Exact rule. An instance's score of candidate o is the share of samples within
//! Omega(o): same surface, bottom centres within `radius` horizontally (any yaw). For
//! `dp+obj` the score is omega * that + (1 - omega) * P_obj(o). Instances are served
//! in order of their best score (ties: request order); each takes its best-scoring
//! candidate that overlaps no instance served before it. An instance whose sampled
//! candidates are all taken falls back to the candidate of highest Psi under its most
//! used pose; one with no free candidate at all is unplaced, with the reason.

use crate::inference::Posterior;
use crate::model::ScenePosterior;

/// One instance's distribution over its candidates.
#[derive(Debug, Clone, Default)]
pub struct Distribution {
    /// Per candidate: share of the samples (or probability) there.
    pub weights: Vec<f64>,
    /// (candidate, pose index, count) of the samples, for explanations.
    pub poses: Vec<(usize, usize, u32)>,
    /// `dp+obj`: omega and the object context's probability per candidate.
    pub mix: Option<(f64, Vec<f64>)>,
}

/// What an instance got.
#[derive(Debug, Clone, PartialEq)]
pub enum Choice {
    /// A candidate.
    Placed {
        /// Index among the instance's candidates.
        placement: usize,
        /// Its score (share of samples in Omega, or the mixture), 0-1.
        confidence: f32,
        /// The pose index that explains it most often, and its share of the
        /// samples in Omega.
        pose: Option<(usize, f32)>,
    },
    /// Nothing free.
    Unplaced(String),
}

/// Chooses every free instance's placement. `dists[d]` belongs to object
/// `n_given + d` of `post`.
pub fn choose_arrangement(
    post: &ScenePosterior<'_>,
    n_given: usize,
    dists: &[Distribution],
    radius: f32,
) -> Vec<Choice> {
    let r2 = radius * radius;
    let near = |i: usize, a: usize, b: usize| {
        let pl = &post.objects[i].placements;
        let (p, q) = (&pl[a], &pl[b]);
        p.surface == q.surface && {
            let (dx, dy) = (p.position.x - q.position.x, p.position.y - q.position.y);
            dx * dx + dy * dy <= r2
        }
    };
    // Ranked candidates per instance.
    let ranked: Vec<Vec<(usize, f64)>> = dists
        .iter()
        .enumerate()
        .map(|(d, dist)| {
            let i = n_given + d;
            let support: Vec<usize> = (0..dist.weights.len())
                .filter(|&o| dist.weights[o] > 0.0)
                .collect();
            let pooled = |o: usize| -> f64 {
                support
                    .iter()
                    .filter(|&&k| near(i, o, k))
                    .map(|&k| dist.weights[k])
                    .sum()
            };
            let mut scores: Vec<(usize, f64)> = match &dist.mix {
                None => support.iter().map(|&o| (o, pooled(o))).collect(),
                Some((omega, p)) => (0..dist.weights.len())
                    .map(|o| {
                        let h = if support.is_empty() { 0.0 } else { pooled(o) };
                        (
                            o,
                            omega * h + (1.0 - omega) * p.get(o).copied().unwrap_or(0.0),
                        )
                    })
                    .filter(|s| s.1 > 0.0)
                    .collect(),
            };
            scores.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            scores
        })
        .collect();
    let mut order: Vec<usize> = (0..dists.len()).collect();
    order.sort_by(|&a, &b| {
        let top = |d: usize| ranked[d].first().map(|s| s.1).unwrap_or(0.0);
        top(b).total_cmp(&top(a)).then(a.cmp(&b))
    });

    let mut chosen: Vec<Option<Choice>> = vec![None; dists.len()];
    let mut taken: Vec<(usize, usize)> = Vec::new(); // (object, placement)
    for &d in &order {
        let i = n_given + d;
        let free = |o: usize, taken: &[(usize, usize)]| {
            taken.iter().all(|&(j, b)| !post.conflicts(i, o, j, b))
        };
        let pick = ranked[d]
            .iter()
            .find(|&&(o, _)| free(o, &taken))
            .map(|&(o, s)| (o, s as f32))
            .or_else(|| fallback(post, i, &dists[d], &taken).map(|o| (o, 0.0)));
        chosen[d] = Some(match pick {
            Some((o, confidence)) => {
                taken.push((i, o));
                Choice::Placed {
                    placement: o,
                    confidence: confidence.clamp(0.0, 1.0),
                    pose: explaining_pose(&dists[d], |k| near(i, o, k)),
                }
            }
            None => Choice::Unplaced(format!(
                "all {} candidate places of {} overlap the other placed objects",
                post.n_placements(i),
                post.objects[i].category.name()
            )),
        });
    }
    chosen
        .into_iter()
        .map(|c| c.expect("every instance served"))
        .collect()
}

/// The free candidate of highest Psi under the instance's most used pose.
fn fallback(
    post: &ScenePosterior<'_>,
    i: usize,
    dist: &Distribution,
    taken: &[(usize, usize)],
) -> Option<usize> {
    let mut per_pose: std::collections::BTreeMap<usize, u64> = Default::default();
    for &(_, h, c) in &dist.poses {
        *per_pose.entry(h).or_default() += c as u64;
    }
    let h = per_pose
        .iter()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
        .map(|(&h, _)| h);
    (0..post.n_placements(i))
        .filter(|&o| taken.iter().all(|&(j, b)| !post.conflicts(i, o, j, b)))
        .map(|o| (o, h.map(|h| post.ln_psi(i, o, h)).unwrap_or(0.0)))
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(o, _)| o)
}

/// The pose with most samples among those at candidates `in_omega`, and its share.
fn explaining_pose(dist: &Distribution, in_omega: impl Fn(usize) -> bool) -> Option<(usize, f32)> {
    let mut per_pose: std::collections::BTreeMap<usize, u64> = Default::default();
    let mut total = 0u64;
    for &(o, h, c) in &dist.poses {
        if in_omega(o) {
            *per_pose.entry(h).or_default() += c as u64;
            total += c as u64;
        }
    }
    if total == 0 {
        // Fall back to the most used pose overall.
        for &(_, h, c) in &dist.poses {
            *per_pose.entry(h).or_default() += c as u64;
            total += c as u64;
        }
    }
    per_pose
        .into_iter()
        .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(h, c)| (h, c as f32 / total.max(1) as f32))
}
