//! Absolute plausibility of a placement (issue 12; SPEC 3.9), beside the sampler's
//! share: how well its height suits the best imagined person, as a percentile among the
//! training placements of its category.
//!
//! A placement's score is max over the room's candidate poses H of Eq. 1's height
//! term (how well its height suits the best pose's designated joint). [`Calibration`] holds, per category, the sorted
//! scores of the labelled placements of a benchmark under their own rooms' poses; the
//! plausibility of a new placement is the share of those scores at or below its own
//! (0-1). A laptop on the floor, far below every person's hands, scores under almost
//! every desk laptop the labellers placed.

use super::{HumanModel, TrainingScene};
use crate::humans::PoseSet;
use crate::math::Point3;
use crate::objects::Category;
use std::collections::BTreeMap;

/// The best height score of an object of `category` at (`position`, `yaw`) over
/// `poses`: max over H of Eq. 1's height term ln Normal(dz), dz the object's height
/// above the category's designated joint; None when there is no pose. The distance,
/// bearing, orientation and activity terms are left out: a real single view's few
/// poses stand farther from the furniture than a fused benchmark room's many, so
/// those terms score real places far below every training placement, while the
/// height of a place against a standing or sitting body carries over.
pub fn best_ln_psi(
    model: &HumanModel,
    category: Category,
    position: &Point3,
    yaw: f32,
    poses: &PoseSet,
) -> Option<f64> {
    let theta = model.theta(category);
    let mut best = f64::NEG_INFINITY;
    for pose in &poses.candidates {
        let f = super::features(position, yaw, theta.joint, pose);
        best = best.max(theta.height.ln_pdf(f.dz));
    }
    best.is_finite().then_some(best)
}

/// Per category, the sorted best-ln-Psi scores of training placements.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// `place-cloud/calibration@1`.
    pub format: String,
    /// What the scores were computed on.
    pub source: String,
    /// Category name -> ascending scores.
    pub scores: BTreeMap<String, Vec<f64>>,
}

impl Calibration {
    /// The `format` field.
    pub const FORMAT: &'static str = "place-cloud/calibration@1";

    /// The calibration of the embedded default model, on the default benchmark
    /// (`place-cloud calibrate`, `scripts/train_default_model.sh`).
    pub fn embedded() -> &'static Calibration {
        static CAL: std::sync::OnceLock<Calibration> = std::sync::OnceLock::new();
        CAL.get_or_init(|| {
            serde_json::from_str(include_str!("default_calibration.json"))
                .expect("the embedded calibration is valid (a test checks it)")
        })
    }

    /// Plausibility of `score` for `category`: the share of its training scores at or
    /// below it, (k + 0.5) / (n + 1) so neither 0 nor 1 is claimed from finite data;
    /// None when the category has no training placements.
    pub fn percentile(&self, category: Category, score: f64) -> Option<f64> {
        let s = self.scores.get(category.name())?;
        if s.is_empty() {
            return None;
        }
        let k = s.partition_point(|&v| v <= score);
        Some((k as f64 + 0.5) / (s.len() as f64 + 1.0))
    }
}

/// Scores every labelled object of `scenes` under its room's poses with `model`.
pub fn calibrate(model: &HumanModel, scenes: &[TrainingScene], source: &str) -> Calibration {
    use rayon::prelude::*;
    let per_scene: Vec<Vec<(Category, f64)>> = scenes
        .par_iter()
        .map(|scene| {
            scene
                .objects
                .iter()
                .filter_map(|o| {
                    let p = o.placements.first()?;
                    let s = best_ln_psi(model, o.category, &p.position, p.yaw, &scene.poses)?;
                    Some((o.category, s))
                })
                .collect()
        })
        .collect();
    let mut scores: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for (c, s) in per_scene.into_iter().flatten() {
        scores.entry(c.name().to_string()).or_default().push(s);
    }
    for v in scores.values_mut() {
        v.sort_by(f64::total_cmp);
        for x in v.iter_mut() {
            *x = (*x * 1e4).round() / 1e4;
        }
    }
    Calibration {
        format: Calibration::FORMAT.into(),
        source: source.into(),
        scores,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_count_the_scores_at_or_below() {
        let mut cal = Calibration::default();
        cal.scores
            .insert("laptop".into(), vec![-3.0, -2.0, -1.0, 0.0]);
        let p = |s| cal.percentile(Category::Laptop, s).unwrap();
        assert!((p(-10.0) - 0.1).abs() < 1e-12);
        assert!((p(-2.0) - 0.5).abs() < 1e-12);
        assert!((p(5.0) - 0.9).abs() < 1e-12);
        assert_eq!(cal.percentile(Category::Mouse, 0.0), None);
    }

    #[test]
    fn the_embedded_calibration_parses() {
        let cal = Calibration::embedded();
        assert_eq!(cal.format, Calibration::FORMAT);
    }
}
