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
//! candidates are all taken is then served first (each such instance once), and
//! that order kept when it leaves fewer instances unplaced or, as many, when the
//! product of the scores is larger (an instance off its sampled candidates counts
//! its fallback's weight, at least 1e-9). One still
//! displaced falls back to its free candidate of most weight in the whole
//! distribution (before faint candidates were dropped), then to the candidate of
//! highest Psi under its most used pose; one with no free candidate at all is
//! unplaced, with the reason.

use crate::inference::{ConflictIndex, Posterior};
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
    /// Per candidate, the whole distribution before `weights` dropped its faint
    /// candidates (empty when nothing was dropped); where conflicts leave none of
    /// `weights` free, the free candidate of most weight here is taken.
    pub tail: Vec<f64>,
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

    // The placements taken so far, in a grid: a test costs the instances nearby.
    let mut taken = ConflictIndex::new(post);
    // (choices, unplaced count, ln of the product of the scores, displaced).
    let mut serve = |order: &[usize]| -> (Vec<Choice>, usize, f64, Vec<usize>) {
        let mut chosen: Vec<Option<Choice>> = vec![None; dists.len()];
        taken.clear(post);
        let mut ln_score = 0.0;
        let mut unplaced = 0;
        let mut displaced = Vec::new();
        for &d in order {
            let i = n_given + d;
            let pick = ranked[d]
                .iter()
                .find(|&&(o, _)| !taken.conflicts(post, i, o))
                .map(|&(o, s)| (o, s as f32));
            if pick.is_none() && !ranked[d].is_empty() {
                displaced.push(d);
            }
            let pick = pick.or_else(|| fallback(post, i, &dists[d], &taken));
            ln_score += f64::from(pick.map_or(0.0, |p| p.1)).max(FAINT).ln();
            chosen[d] = Some(match pick {
                Some((o, confidence)) => {
                    taken.set(post, i, o);
                    Choice::Placed {
                        placement: o,
                        confidence: confidence.clamp(0.0, 1.0),
                        pose: explaining_pose(&dists[d], |k| near(i, o, k)),
                    }
                }
                None => {
                    unplaced += 1;
                    Choice::Unplaced(format!(
                        "all {} candidate places of {} overlap the other placed objects",
                        post.n_placements(i),
                        post.objects[i].category.name()
                    ))
                }
            });
        }
        let chosen = chosen
            .into_iter()
            .map(|c| c.expect("every instance served"))
            .collect();
        (chosen, unplaced, ln_score, displaced)
    };
    // An instance pushed off all its sampled candidates by those served before it
    // is served first instead, kept when fewer are left unplaced or, as many, the
    // product of the scores grows.
    let (mut best, mut best_unplaced, mut best_ln, mut displaced) = serve(&order);
    let mut tried = vec![false; dists.len()];
    while let Some(&d) = displaced.iter().find(|&&d| !tried[d]) {
        tried[d] = true;
        let mut again = vec![d];
        again.extend(order.iter().copied().filter(|&e| e != d));
        let (c, unplaced, ln, disp) = serve(&again);
        if unplaced < best_unplaced || (unplaced == best_unplaced && ln > best_ln) {
            (best, best_unplaced, best_ln, displaced, order) = (c, unplaced, ln, disp, again);
        }
    }
    best
}

/// Least score counted for an instance placed off its sampled candidates (or
/// unplaced) when service orders are compared.
const FAINT: f64 = 1e-9;

/// For an instance none of whose sampled candidates is free: its free candidate of
/// most weight in `tail`, else the free candidate of highest Psi under its most used
/// pose (score 0).
fn fallback(
    post: &ScenePosterior<'_>,
    i: usize,
    dist: &Distribution,
    taken: &ConflictIndex,
) -> Option<(usize, f32)> {
    let free = |o: usize| !taken.conflicts(post, i, o);
    let faint = dist
        .tail
        .iter()
        .enumerate()
        .filter(|&(o, &w)| w > 0.0 && free(o))
        .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)));
    if let Some((o, &w)) = faint {
        return Some((o, w as f32));
    }
    let mut per_pose: std::collections::BTreeMap<usize, u64> = Default::default();
    for &(_, h, c) in &dist.poses {
        *per_pose.entry(h).or_default() += c as u64;
    }
    let h = per_pose
        .iter()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
        .map(|(&h, _)| h);
    (0..post.n_placements(i))
        .filter(|&o| free(o))
        .map(|o| (o, h.map(|h| post.ln_psi(i, o, h)).unwrap_or(0.0)))
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(o, _)| (o, 0.0))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::humans::PoseSet;
    use crate::math::{Point3, Vector3};
    use crate::model::{HumanModel, ObjectSlot, SlotPlacement};
    use crate::objects::Category;

    /// A free slot with candidates at these x (y = 0, yaw 0, surface 1).
    fn slot(category: Category, size: [f32; 3], xs: &[f32]) -> ObjectSlot {
        ObjectSlot {
            category,
            size: Vector3::new(size[0], size[1], size[2]),
            given: false,
            placements: xs
                .iter()
                .map(|&x| SlotPlacement {
                    position: Point3::new(x, 0.0, 0.75),
                    yaw: 0.0,
                    surface: 1,
                })
                .collect(),
        }
    }

    fn dist(weights: &[f64], tail: &[f64]) -> Distribution {
        Distribution {
            weights: weights.to_vec(),
            tail: tail.to_vec(),
            ..Distribution::default()
        }
    }

    fn placed(c: &Choice) -> usize {
        match c {
            Choice::Placed { placement, .. } => *placement,
            Choice::Unplaced(r) => panic!("unplaced: {r}"),
        }
    }

    #[test]
    fn an_instance_pushed_off_its_samples_is_served_first_when_that_scores_more() {
        let (model, poses) = (HumanModel::prior(), PoseSet::default());
        // The keyboard's favourite (x = 0, 0.6) overlaps the monitor's only sampled
        // place; its second (x = 2, 0.4) is free. Served by top score, the keyboard
        // would take x = 0 and push the monitor to x = 5, never sampled.
        let objects = vec![
            slot(Category::Keyboard, [0.45, 0.15, 0.03], &[0.0, 2.0]),
            slot(Category::Monitor, [0.55, 0.20, 0.45], &[0.1, 5.0]),
        ];
        let post = ScenePosterior::new(&model, &poses, objects);
        let dists = [dist(&[0.6, 0.4], &[]), dist(&[0.5, 0.0], &[0.5, 1e-6])];
        let c = choose_arrangement(&post, 0, &dists, 0.1);
        assert_eq!((placed(&c[0]), placed(&c[1])), (1, 0), "{c:?}");
        // Without the conflict, each takes its mode.
        let objects = vec![
            slot(Category::Keyboard, [0.45, 0.15, 0.03], &[0.0, 2.0]),
            slot(Category::Monitor, [0.55, 0.20, 0.45], &[3.0, 5.0]),
        ];
        let post = ScenePosterior::new(&model, &poses, objects);
        let c = choose_arrangement(&post, 0, &dists, 0.1);
        assert_eq!((placed(&c[0]), placed(&c[1])), (0, 0), "{c:?}");
    }

    #[test]
    fn a_displaced_instance_falls_back_on_its_faint_candidates() {
        let (model, poses) = (HumanModel::prior(), PoseSet::default());
        // The monitor's only place (x = 0) overlaps the laptop's sampled one; serving
        // the laptop first would leave the monitor nowhere, so the monitor keeps x = 0
        // and the laptop takes the heavier of its faint candidates (x = 4, 0.08).
        let objects = vec![
            slot(Category::Monitor, [0.55, 0.20, 0.45], &[0.0]),
            slot(Category::Laptop, [0.34, 0.24, 0.23], &[0.05, 2.0, 4.0]),
        ];
        let post = ScenePosterior::new(&model, &poses, objects);
        let dists = [
            dist(&[1.0], &[]),
            dist(&[0.9, 0.0, 0.0], &[0.9, 0.02, 0.08]),
        ];
        let c = choose_arrangement(&post, 0, &dists, 0.1);
        assert_eq!((placed(&c[0]), placed(&c[1])), (0, 2), "{c:?}");
        match &c[1] {
            Choice::Placed { confidence, .. } => assert!((confidence - 0.08).abs() < 1e-6),
            other => panic!("{other:?}"),
        }
    }
}
