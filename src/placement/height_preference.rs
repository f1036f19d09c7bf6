//! The height-preference baseline (`height`, paper section 5): the mean training
//! height of each category's placements; an instance goes to a still-feasible
//! candidate whose resting height is closest to it.
//!
//! Exact rule: primary score -|z - mean height|; candidates within
//! [`HEIGHT_TIE`] (2 cm) of the best tie (one surface, or surfaces of the same
//! height); among them the yaw closest to the learned orientation
//! ([`YawModels`]) wins; the rest is a uniform draw from the task's rng, so a shoe
//! lands anywhere on the floor. A category never seen in training takes the mean
//! height of all training objects (0.75 m, desk height, with no training at all).

use super::feasible::{Choice, Instance, ScoreContext, Scorer, Ties};
use super::yaw_model::YawModels;
use super::{Example, Method, MethodSettings, PlacedObject, Placer};
use crate::objects::{Candidate, Category};

/// Primary scores within this of the best tie, metres.
pub const HEIGHT_TIE: f64 = 0.02;
/// Height used when there is no training object at all, metres.
pub const DEFAULT_HEIGHT: f32 = 0.75;
/// Height difference at which the reported confidence falls to 1/e, metres.
const CONFIDENCE_SCALE: f64 = 0.10;

/// Mean training height per category.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightModel {
    /// Per category (by [`Category::index`]): mean bottom height, metres, and count.
    pub per: [(f32, usize); 19],
    /// Mean height over every training object (for unseen categories), metres.
    pub overall: f32,
}

impl HeightModel {
    /// Fits the mean bottom heights of every labelled object.
    pub fn fit(examples: &[Example<'_>]) -> HeightModel {
        let mut sum = [0.0f64; 19];
        let mut n = [0usize; 19];
        for o in examples.iter().flat_map(|e| e.arrangement) {
            if o.position.z.is_finite() {
                sum[o.category.index()] += o.position.z as f64;
                n[o.category.index()] += 1;
            }
        }
        let total: usize = n.iter().sum();
        let overall = if total == 0 {
            DEFAULT_HEIGHT
        } else {
            (sum.iter().sum::<f64>() / total as f64) as f32
        };
        HeightModel {
            per: std::array::from_fn(|i| {
                if n[i] == 0 {
                    (overall, 0)
                } else {
                    ((sum[i] / n[i] as f64) as f32, n[i])
                }
            }),
            overall,
        }
    }

    /// The preferred height of `category`, metres.
    pub fn height(&self, category: Category) -> f32 {
        self.per[category.index()].0
    }

    /// Height-preference choices for `free` (see the module doc).
    pub fn score(
        &self,
        yaw: &YawModels,
        ctx: &ScoreContext<'_>,
        inst: &Instance<'_>,
        free: &[&Candidate],
        out: &mut Vec<Choice>,
    ) -> Ties {
        let target = self.height(inst.category) as f64;
        let frame = &ctx.info.frame;
        for c in free {
            let dz = (c.position.z as f64 - target).abs();
            out.push(Choice {
                primary: -dz,
                secondary: yaw.score(inst.category, frame, c.position.x, c.position.y, c.yaw),
                aux: dz as f32,
            });
        }
        Ties {
            tolerance: HEIGHT_TIE,
            confidence: |c| (-(c.aux as f64) / CONFIDENCE_SCALE).exp() as f32,
        }
    }
}

/// The `height` method (no settings).
#[derive(Debug, Clone, Copy, Default)]
pub struct HeightPreference;

/// A fitted `height` placer.
#[derive(Debug, Clone)]
pub struct HeightPlacer {
    /// Mean heights.
    pub heights: HeightModel,
    /// Orientation preferences.
    pub yaws: YawModels,
}

impl MethodSettings for HeightPreference {
    fn name(&self) -> &'static str {
        Method::Height.name()
    }

    fn fit(&self, examples: &[Example<'_>], _seed: u64) -> crate::Result<Box<dyn Placer>> {
        Ok(Box::new(HeightPlacer {
            heights: HeightModel::fit(examples),
            yaws: YawModels::fit(examples),
        }))
    }
}

impl Scorer for HeightPlacer {
    fn score(
        &self,
        ctx: &ScoreContext<'_>,
        inst: &Instance<'_>,
        free: &[&Candidate],
        _others: &[PlacedObject],
        out: &mut Vec<Choice>,
    ) -> Ties {
        self.heights.score(&self.yaws, ctx, inst, free, out)
    }
}

super::feasible::greedy_placer!(HeightPlacer, super::Method::Height);
