//! What every baseline shares: the still-feasible candidates of an instance (the
//! room's feasible candidates of its category, minus those whose box overlaps a given
//! object or one already placed in this task) and the greedy choice that places each
//! instance, in request order, at its best-scoring still-feasible candidate.
//!
//! Ties: candidates whose primary score is within the scorer's tolerance of the best
//! tie; among them the best secondary score (a yaw preference) wins; what still ties
//! (within 1e-9) is broken uniformly at random with the task's rng.

use super::room_info::RoomInfo;
use super::{Outcome, PlacedObject, Placement, PlacementTask};
use crate::math::Vector3;
use crate::objects::{Candidate, CandidateSet, Category};
use crate::scene::{boxes_overlap, OrientedBox, STACK_GAP};
use rand::Rng as _;

/// A candidate's score: higher is better.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// The main criterion.
    pub primary: f64,
    /// Breaks ties of `primary` (within the scorer's tolerance).
    pub secondary: f64,
    /// A raw value the scorer's [`Ties::confidence`] turns into the reported
    /// confidence if this candidate is chosen (computed only for the chosen one).
    pub aux: f32,
}

/// How a scorer's choices tie and turn into a confidence.
#[derive(Debug, Clone, Copy)]
pub struct Ties {
    /// Primary scores within this of the best tie.
    pub tolerance: f64,
    /// The reported confidence (0-1) of a chosen candidate.
    pub confidence: fn(&Choice) -> f32,
}

/// The instance being placed.
#[derive(Debug, Clone, Copy)]
pub struct Instance<'a> {
    /// Its category.
    pub category: Category,
    /// Instance index within the category.
    pub instance: usize,
    /// Its box size, metres.
    pub size: Vector3,
    /// The room's candidates of its category.
    pub set: &'a CandidateSet,
}

/// What a scorer sees besides the candidates.
#[derive(Debug, Clone, Copy)]
pub struct ScoreContext<'a> {
    /// The task.
    pub task: &'a PlacementTask<'a>,
    /// The room's derived facts.
    pub info: &'a RoomInfo,
}

/// A baseline's criterion.
pub trait Scorer {
    /// Scores each candidate of `free` (one [`Choice`] each, pushed to `out` in
    /// order) for `inst`, with `others` the objects standing now (given, then placed
    /// in this task). Returns how they tie and map to a confidence.
    fn score(
        &self,
        ctx: &ScoreContext<'_>,
        inst: &Instance<'_>,
        free: &[&Candidate],
        others: &[PlacedObject],
        out: &mut Vec<Choice>,
    ) -> Ties;
}

/// A box with its axis-aligned bounds, for fast rejection before the exact test.
#[derive(Debug, Clone, Copy)]
struct Blocker {
    b: OrientedBox,
    lo: [f32; 3],
    hi: [f32; 3],
}

impl Blocker {
    fn new(b: OrientedBox) -> Blocker {
        let (lo, hi) = b.aabb();
        Blocker {
            b,
            lo: [lo.x, lo.y, lo.z],
            hi: [hi.x, hi.y, hi.z],
        }
    }

    /// True when `c` (a box of `size`, footprint within `r` of its centre) overlaps it.
    fn blocks(&self, c: &Candidate, size: Vector3, r: f32) -> bool {
        let p = c.position;
        if p.z >= self.hi[2] + STACK_GAP || p.z + size.z + STACK_GAP <= self.lo[2] {
            return false;
        }
        if p.x + r <= self.lo[0]
            || p.x - r >= self.hi[0]
            || p.y + r <= self.lo[1]
            || p.y - r >= self.hi[1]
        {
            return false;
        }
        boxes_overlap(&self.b, &c.oriented_box(size))
    }
}

/// True when a box of `size` at `c` overlaps none of `objects`.
pub fn is_free(c: &Candidate, size: Vector3, objects: &[PlacedObject]) -> bool {
    let r = 0.5 * (size.x * size.x + size.y * size.y).sqrt();
    objects
        .iter()
        .all(|o| !Blocker::new(o.oriented_box()).blocks(c, size, r))
}

/// Places every instance of `task.request` greedily by `scorer` (see the module doc):
/// one [`Placement`] per instance, in request order. Instances with no candidate set,
/// no feasible candidate, or none left free are unplaced with the reason.
pub fn place_greedy(
    task: &PlacementTask<'_>,
    rng: &mut crate::rng::Rng,
    scorer: &dyn Scorer,
) -> crate::Result<Vec<Placement>> {
    let info = RoomInfo::of(task.room);
    let ctx = ScoreContext { task, info: &info };
    let mut others: Vec<PlacedObject> = task.given.to_vec();
    let mut blockers: Vec<Blocker> = task
        .given
        .iter()
        .map(|o| Blocker::new(o.oriented_box()))
        .collect();
    let mut next_instance = [0usize; 19];
    let mut out = Vec::new();
    let mut free: Vec<&Candidate> = Vec::new();
    let mut scores: Vec<Choice> = Vec::new();
    for req in task.request {
        let cat = req.category;
        let set = task.room.candidates(cat);
        for _ in 0..req.count {
            let instance = next_instance[cat.index()];
            next_instance[cat.index()] += 1;
            let unplaced = |reason: String| Placement {
                category: cat,
                instance,
                outcome: Outcome::Unplaced { reason },
            };
            let Some(set) = set else {
                out.push(unplaced(format!(
                    "no candidates were computed for {} in {}",
                    cat.name(),
                    task.room.name
                )));
                continue;
            };
            let size = req.size.unwrap_or(set.size);
            if set.candidates.is_empty() {
                out.push(unplaced(format!(
                    "no feasible place for a {} ({:.2} x {:.2} x {:.2} m) in {}",
                    cat.name(),
                    size.x,
                    size.y,
                    size.z,
                    task.room.name
                )));
                continue;
            }
            let r = 0.5 * (size.x * size.x + size.y * size.y).sqrt();
            free.clear();
            free.extend(
                set.candidates
                    .iter()
                    .filter(|c| !blockers.iter().any(|b| b.blocks(c, size, r))),
            );
            if free.is_empty() {
                out.push(unplaced(format!(
                    "all {} feasible places for {} in {} overlap given or already placed objects",
                    set.candidates.len(),
                    cat.name(),
                    task.room.name
                )));
                continue;
            }
            let inst = Instance {
                category: cat,
                instance,
                size,
                set,
            };
            scores.clear();
            let ties = scorer.score(&ctx, &inst, &free, &others, &mut scores);
            if scores.len() != free.len() {
                return Err(crate::Error::invalid(
                    "placement scores",
                    format!(
                        "{} scores for {} candidates of {}",
                        scores.len(),
                        free.len(),
                        cat.name()
                    ),
                ));
            }
            let k = choose(&scores, ties.tolerance, rng);
            let c = free[k];
            out.push(Placement {
                category: cat,
                instance,
                outcome: Outcome::Placed {
                    position: c.position,
                    yaw: c.yaw,
                    surface: c.surface,
                    confidence: (ties.confidence)(&scores[k]).clamp(0.0, 1.0),
                },
            });
            let placed = PlacedObject {
                category: cat,
                instance,
                position: c.position,
                yaw: c.yaw,
                size,
            };
            blockers.push(Blocker::new(placed.oriented_box()));
            others.push(placed);
        }
    }
    Ok(out)
}

/// The index chosen among `scores` (non-empty): best primary within `tol`, then
/// best secondary, then uniformly at random. NaN scores count as the worst.
pub fn choose(scores: &[Choice], tol: f64, rng: &mut crate::rng::Rng) -> usize {
    let key = |v: f64| if v.is_nan() { f64::NEG_INFINITY } else { v };
    let best = scores
        .iter()
        .map(|s| key(s.primary))
        .fold(f64::NEG_INFINITY, f64::max);
    let tol = if tol.is_finite() { tol.max(0.0) } else { 0.0 };
    let tied = |s: &Choice| key(s.primary) >= best - tol;
    let best2 = scores
        .iter()
        .filter(|s| tied(s))
        .map(|s| key(s.secondary))
        .fold(f64::NEG_INFINITY, f64::max);
    let ties: Vec<usize> = scores
        .iter()
        .enumerate()
        .filter(|(_, s)| tied(s) && key(s.secondary) >= best2 - 1e-9)
        .map(|(i, _)| i)
        .collect();
    match ties.len() {
        0 => 0,
        1 => ties[0],
        n => ties[rng.random_range(0..n)],
    }
}

/// `impl Placer for $ty`: named `$name`, placing greedily by its [`Scorer`]
/// ([`place_greedy`]); every baseline is such a placer.
macro_rules! greedy_placer {
    ($ty:ty, $method:expr) => {
        impl $crate::placement::Placer for $ty {
            fn name(&self) -> &'static str {
                $method.name()
            }

            fn place(
                &self,
                task: &$crate::placement::PlacementTask<'_>,
                run: $crate::rng::Stream,
            ) -> $crate::Result<Vec<$crate::placement::Placement>> {
                $crate::placement::feasible::place_greedy(task, &mut run.rng(), self)
            }
        }
    };
}
pub(crate) use greedy_placer;

#[cfg(test)]
mod tests {
    use super::*;

    fn ch(p: f64, s: f64) -> Choice {
        Choice {
            primary: p,
            secondary: s,
            aux: 0.5,
        }
    }

    #[test]
    fn choose_respects_tolerance_then_secondary_then_rng() {
        let mut rng = crate::rng::stream(1, "test", 0);
        let s = [
            ch(1.0, 0.0),
            ch(0.95, 2.0),
            ch(0.5, 9.0),
            ch(f64::NAN, 99.0),
        ];
        assert_eq!(choose(&s, 0.0, &mut rng), 0);
        assert_eq!(choose(&s, 0.1, &mut rng), 1);
        // Exact ties: every tied index is drawn, nothing else.
        let t = [ch(1.0, 1.0), ch(0.0, 5.0), ch(1.0, 1.0), ch(1.0, 1.0)];
        let mut seen = [0; 4];
        for _ in 0..200 {
            seen[choose(&t, 0.0, &mut rng)] += 1;
        }
        assert_eq!(seen[1], 0);
        assert!(seen[0] > 30 && seen[2] > 30 && seen[3] > 30, "{seen:?}");
    }
}
