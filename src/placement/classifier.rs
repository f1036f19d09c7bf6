//! The discriminative-classifier baseline (`class`, paper section 5): a logistic
//! regression per category on placement features ([`placement_features`]); an
//! instance goes to the still-feasible candidate of highest probability.
//!
//! Exact rule. Training, per category c and training arrangement: positives are the
//! labelled instances of c, each snapped to its nearest feasible candidate of c in
//! that room (dropped beyond [`Classifier::snap`]); negatives are
//! [`Classifier::negatives`] candidates per positive drawn uniformly from the same
//! room's candidates of c (at least [`Classifier::exclusion`] from every labelled
//! instance of c), from the rng stream `(seed, "class-negatives", c)`. Features are
//! computed with the arrangement's objects of the other categories standing (as in
//! the new-objects scenario). Positives are weighted so both classes weigh the same;
//! the fit is L2-regularised Newton ([`Logistic`]). Placing: the highest logit wins,
//! exact ties by the task's rng; a category without a model (never seen, or no
//! usable candidates) falls back to the height preference ([`HeightModel`]).

use super::feasible::{Choice, Instance, ScoreContext, Scorer, Ties};
use super::height_preference::HeightModel;
use super::logistic::{sigmoid, Logistic, LogisticSettings};
use super::placement_features::{
    candidate_dependent, candidate_features, placement_features, position_features, FEATURES,
};
use super::room_info::RoomInfo;
use super::yaw_model::YawModels;
use super::{Example, Method, MethodSettings, PlacedObject, Placer};
use crate::objects::{Candidate, Category};
use rand::Rng as _;
use rayon::prelude::*;

/// The `class` method's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Classifier {
    /// Negatives drawn per positive (default 10).
    pub negatives: usize,
    /// Largest distance from a label to the candidate it is snapped to, metres
    /// (default 0.3).
    pub snap: f32,
    /// Negatives are at least this far from every labelled instance, metres
    /// (default 0.3).
    pub exclusion: f32,
    /// The regression's settings (L2 penalty 1 on standardised weights).
    pub logistic: LogisticSettings,
}

impl Default for Classifier {
    fn default() -> Self {
        Classifier {
            negatives: 10,
            snap: 0.3,
            exclusion: 0.3,
            logistic: LogisticSettings::default(),
        }
    }
}

/// A fitted `class` placer.
#[derive(Debug, Clone)]
pub struct ClassifierPlacer {
    /// Per category, its model if it could be fitted.
    pub models: Vec<Option<Logistic>>,
    heights: HeightModel,
    yaws: YawModels,
}

impl MethodSettings for Classifier {
    fn name(&self) -> &'static str {
        Method::Class.name()
    }

    fn fit(&self, examples: &[Example<'_>], seed: u64) -> crate::Result<Box<dyn Placer>> {
        if self.negatives == 0 || !(self.snap >= 0.0 && self.exclusion >= 0.0) {
            return Err(crate::Error::invalid(
                "classifier settings",
                "negatives must be >= 1, snap and exclusion >= 0 metres",
            ));
        }
        let models = Category::ALL
            .par_iter()
            .map(|&c| self.fit_category(examples, c, seed))
            .collect::<crate::Result<Vec<_>>>()?;
        Ok(Box::new(ClassifierPlacer {
            models,
            heights: HeightModel::fit(examples),
            yaws: YawModels::fit(examples),
        }))
    }
}

impl Classifier {
    /// The training rows of `category` and its model, `None` without positives or
    /// negatives.
    fn fit_category(
        &self,
        examples: &[Example<'_>],
        category: Category,
        seed: u64,
    ) -> crate::Result<Option<Logistic>> {
        let mut rng = crate::rng::stream(seed, "class-negatives", category.index() as u64);
        let mut x: Vec<Vec<f64>> = Vec::new();
        let mut y: Vec<bool> = Vec::new();
        for ex in examples {
            let labels: Vec<&PlacedObject> = ex
                .arrangement
                .iter()
                .filter(|o| o.category == category)
                .collect();
            if labels.is_empty() {
                continue;
            }
            let Some(set) = ex.room.candidates(category) else {
                continue;
            };
            if set.candidates.is_empty() {
                continue;
            }
            let info = RoomInfo::of(ex.room);
            let others: Vec<PlacedObject> = ex
                .arrangement
                .iter()
                .filter(|o| o.category != category)
                .copied()
                .collect();
            let mut positives = 0;
            for l in &labels {
                let nearest = set
                    .candidates
                    .iter()
                    .map(|c| {
                        let d = (c.position - l.position).norm();
                        let dyaw = crate::math::wrap_angle((c.yaw - l.yaw) as f64).abs();
                        (d, dyaw, c)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
                if let Some((d, _, c)) = nearest {
                    if d <= self.snap {
                        x.push(placement_features(ex.room, &info, category, c, &others).to_vec());
                        y.push(true);
                        positives += 1;
                    }
                }
            }
            let far: Vec<&Candidate> = set
                .candidates
                .iter()
                .filter(|c| {
                    labels
                        .iter()
                        .all(|l| (c.position - l.position).norm() >= self.exclusion)
                })
                .collect();
            if far.is_empty() {
                continue;
            }
            for _ in 0..positives * self.negatives {
                let c = far[rng.random_range(0..far.len())];
                x.push(placement_features(ex.room, &info, category, c, &others).to_vec());
                y.push(false);
            }
        }
        let npos = y.iter().filter(|&&b| b).count();
        let nneg = y.len() - npos;
        if npos == 0 || nneg == 0 {
            return Ok(None);
        }
        let wpos = nneg as f64 / npos as f64;
        let w: Vec<f64> = y.iter().map(|&b| if b { wpos } else { 1.0 }).collect();
        Logistic::fit(&x, &y, &w, &self.logistic).map(Some)
    }
}

impl Scorer for ClassifierPlacer {
    fn score(
        &self,
        ctx: &ScoreContext<'_>,
        inst: &Instance<'_>,
        free: &[&Candidate],
        others: &[PlacedObject],
        out: &mut Vec<Choice>,
    ) -> Ties {
        let Some(model) = &self.models[inst.category.index()] else {
            return self.heights.score(&self.yaws, ctx, inst, free, out);
        };
        let others: Vec<PlacedObject> = others
            .iter()
            .filter(|o| o.category != inst.category)
            .copied()
            .collect();
        // logit = offset + a . x, with a = weights / std and the means folded into
        // the offset; split into the (x, y) part, computed once per position (a
        // position's yaws are consecutive), and the candidate's own part.
        let a: Vec<f64> = model
            .weights
            .iter()
            .zip(&model.inv_std)
            .map(|(w, s)| w * s)
            .collect();
        let offset = model.bias - a.iter().zip(&model.mean).map(|(a, m)| a * m).sum::<f64>();
        let (pos_idx, yaw_idx): (Vec<usize>, Vec<usize>) =
            (0..FEATURES).partition(|&i| !candidate_dependent(i));
        let mut row = [0.0; FEATURES];
        let mut near = [None; 19];
        let mut last: Option<(usize, f32, f32)> = None;
        let mut pos_logit = 0.0;
        for c in free {
            let key = (c.surface, c.position.x, c.position.y);
            if last != Some(key) {
                position_features(ctx.task.room, ctx.info, c, &others, &mut row, &mut near);
                pos_logit = offset + pos_idx.iter().map(|&i| a[i] * row[i]).sum::<f64>();
                last = Some(key);
            }
            candidate_features(ctx.info, inst.category, c, &near, &mut row);
            let z = pos_logit + yaw_idx.iter().map(|&i| a[i] * row[i]).sum::<f64>();
            out.push(Choice {
                primary: z,
                secondary: 0.0,
                aux: 0.0,
            });
        }
        Ties {
            tolerance: 1e-9,
            confidence: |c| sigmoid(c.primary) as f32,
        }
    }
}

super::feasible::greedy_placer!(ClassifierPlacer, super::Method::Class);
