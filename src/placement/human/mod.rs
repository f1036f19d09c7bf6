//! The human-context methods (paper sections 4-5; SPEC 4): `dp`, the DP mixture of
//! imagined people (Eqs. 1-4); `dp+obj`, its mixture with object context; `fmm`, the
//! finite mixture of K poses (Eq. 5).
//!
//! Placing one task: the room's candidate poses (P0's support, [`crate::humans`]) and
//! each requested instance's feasible candidates, minus those overlapping a given
//! object, become a [`crate::model::ScenePosterior`]; the DP's Gibbs chains (or the FMM's EM) give
//! each instance a distribution over its candidates; [`crate::placement::arrangement_choice::choose_arrangement`] then picks
//! the conflict-free arrangement (SPEC 3.9).

mod distributions;
mod placer;
mod support;
mod training;

pub use distributions::SUPPORT_MAX;
use training::choose_omega;
use training::choose_support_weight;
pub use training::SUPPORT_WEIGHTS;
pub use training::{train, train_dp, train_fmm, training_scenes};

use crate::humans::PoseSettings;
use crate::inference::{FmmSettings, GibbsSettings, StopRule};
use crate::model::Calibration;
use crate::model::{HumanModel, LearnSettings, ObjectSlot, SlotPlacement};
use crate::objects::{Candidate, Category};
use crate::placement::object_context::{ObjectContext, ObjectContextPlacer};
use crate::placement::{Example, Method, MethodSettings, PlacedObject, Placer};
use std::sync::Arc;

/// Which human-context method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Variant {
    /// `dp`: the DP mixture (paper section 4).
    Dp,
    /// `dp+obj`: omega Psi_human + (1 - omega) Psi_obj (paper section 5).
    DpObj,
    /// `fmm`: K fixed poses fitted by EM (Eq. 5).
    Fmm,
    /// `human`: `dp` with the support prior of real human judgements (Housekeep)
    /// beside Psi; an addition to the paper (SPEC 4, "Beyond the paper").
    Human,
}

impl Variant {
    /// The method it is.
    pub fn method(self) -> Method {
        Method::from(self)
    }
}

/// Every setting of the human-context methods, with defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HumanSettings {
    /// Candidate poses (P0's support). Only the default settings are cached per room.
    pub poses: PoseSettings,
    /// The DP sampler when placing (its `burn_in` and `samples` are maxima under
    /// `stop`).
    pub gibbs: GibbsSettings,
    /// When the placing sampler's chains stop (default: on the checks of
    /// [`StopRule`]), so its cost follows the scene rather than a fixed count.
    #[serde(default)]
    pub stop: StopRule,
    /// Learning (Eq. 4), with its own, lighter sampler.
    pub learn: LearnSettings,
    /// The finite mixture.
    pub fmm: FmmSettings,
    /// Radius of the neighbourhood Omega over which sample counts are pooled, metres
    /// (default 0.20).
    pub neighbourhood: f32,
    /// Candidates kept per instance, spread evenly over the feasible ones
    /// (default 3000).
    pub max_placements: usize,
    /// `human`: the exponent beta of the support prior's acceptability in the
    /// placement score (default 1; chosen on the training rooms when `fit` has them).
    pub support_weight: f64,
    /// Candidates whose plausibility (a percentile among training placements, 0-1)
    /// is below this are not placed at; None (the default, and the paper's methods
    /// in evaluation) keeps every candidate. The main job uses 0.05.
    pub min_plausibility: Option<f64>,
}

impl HumanSettings {
    /// An error naming the bad setting, or Ok: the samplers' and learning's own checks,
    /// `neighbourhood` finite and > 0, `max_placements` at least 1, `support_weight`
    /// finite and >= 0, `min_plausibility` within 0-1.
    pub fn validate(&self) -> crate::Result<()> {
        self.gibbs.validate()?;
        self.stop.validate()?;
        self.learn.validate()?;
        self.fmm.validate()?;
        let bad =
            |name: &'static str, what: &str| Err(crate::Error::invalid(name, what.to_string()));
        if !(self.neighbourhood.is_finite() && self.neighbourhood > 0.0) {
            return bad(
                "neighbourhood",
                &format!("must be finite and > 0 metres, got {}", self.neighbourhood),
            );
        }
        if self.max_placements == 0 {
            return bad("max_placements", "must be at least 1, got 0");
        }
        if !(self.support_weight.is_finite() && self.support_weight >= 0.0) {
            return bad(
                "support_weight",
                &format!("must be finite and >= 0, got {}", self.support_weight),
            );
        }
        if let Some(p) = self.min_plausibility {
            if !(0.0..=1.0).contains(&p) {
                return bad("min_plausibility", &format!("must be within 0-1, got {p}"));
            }
        }
        Ok(())
    }
}

impl Default for HumanSettings {
    fn default() -> Self {
        HumanSettings {
            poses: PoseSettings::default(),
            gibbs: GibbsSettings::default(),
            stop: StopRule::default(),
            learn: LearnSettings {
                gibbs: GibbsSettings {
                    burn_in: 20,
                    samples: 40,
                    chains: 1,
                    ..GibbsSettings::default()
                },
                iterations: 6,
                ..LearnSettings::default()
            },
            fmm: FmmSettings::default(),
            neighbourhood: 0.20,
            max_placements: 3000,
            support_weight: 1.0,
            min_plausibility: None,
        }
    }
}

/// The values of omega tried for `dp+obj` on the training rooms.
pub const OMEGAS: [f64; 5] = [0.1, 0.3, 0.5, 0.7, 0.9];

/// A human-context method: its variant, settings and, optionally, a model already
/// trained (then `fit` learns nothing and only `dp+obj` fits its object context).
#[derive(Debug, Clone)]
pub struct HumanContext {
    /// Which method.
    pub variant: Variant,
    /// Its settings.
    pub settings: HumanSettings,
    /// A trained model to use instead of learning one.
    pub model: Option<Arc<HumanModel>>,
}

impl HumanContext {
    /// The method with default settings, learning its model in `fit`.
    pub fn new(variant: Variant) -> Self {
        HumanContext {
            variant,
            settings: HumanSettings::default(),
            model: None,
        }
    }

    /// The method using `model` as it is.
    pub fn with_model(variant: Variant, model: Arc<HumanModel>) -> Self {
        HumanContext {
            model: Some(model),
            ..HumanContext::new(variant)
        }
    }

    /// Fits the concrete placer.
    pub fn fit_placer(&self, examples: &[Example<'_>], seed: u64) -> crate::Result<HumanPlacer> {
        let model = match &self.model {
            Some(m) => m.clone(),
            None => Arc::new(match self.variant {
                Variant::Fmm => train_fmm(examples, &self.settings, seed)?,
                _ => train_dp(examples, &self.settings, seed)?,
            }),
        };
        let calibration = match (&self.model, examples.is_empty()) {
            (None, false) | (Some(_), false) => Some(Arc::new(crate::model::calibrate(
                &model,
                &training_scenes(examples),
                "the training rooms",
            ))),
            (None, true) => Some(Arc::new(Calibration::embedded().clone())),
            (Some(_), true) => None,
        };
        let mut placer = HumanPlacer {
            variant: self.variant,
            settings: self.settings,
            model,
            object_context: None,
            omega: 1.0,
            calibration,
        };
        if self.variant == Variant::Human && !examples.is_empty() {
            placer.settings.support_weight = choose_support_weight(&placer, examples, seed)?;
        }
        if self.variant == Variant::DpObj {
            placer.object_context = Some(ObjectContext.fit_placer(examples));
            placer.omega = choose_omega(&placer, examples, seed)?;
        }
        Ok(placer)
    }
}

impl MethodSettings for HumanContext {
    fn name(&self) -> &'static str {
        self.variant.method().name()
    }

    fn fit(&self, examples: &[Example<'_>], seed: u64) -> crate::Result<Box<dyn Placer>> {
        Ok(Box::new(self.fit_placer(examples, seed)?))
    }
}

/// The model a method uses when none is given: the one embedded in the binary,
/// trained on the default benchmark (`scripts/train_default_model.sh`).
pub fn default_model(variant: Variant) -> HumanModel {
    match variant {
        Variant::Fmm => embedded_fmm().clone(),
        Variant::Dp | Variant::DpObj | Variant::Human => HumanModel::embedded(),
    }
}

/// The FMM's default model (Eq. 5's EM on the default benchmark), parsed once.
fn embedded_fmm() -> &'static HumanModel {
    static MODEL: std::sync::OnceLock<HumanModel> = std::sync::OnceLock::new();
    MODEL.get_or_init(|| {
        HumanModel::from_json(
            include_str!("../../model/default_fmm_model.json"),
            std::path::Path::new("src/model/default_fmm_model.json"),
        )
        .expect("the embedded FMM model is valid (a test checks it)")
    })
}

/// A fitted human-context placer.
#[derive(Debug, Clone)]
pub struct HumanPlacer {
    /// Which method.
    pub variant: Variant,
    /// Its settings.
    pub settings: HumanSettings,
    /// The model.
    pub model: Arc<HumanModel>,
    /// `dp+obj`'s object context.
    pub object_context: Option<ObjectContextPlacer>,
    /// `dp+obj`'s weight of the human part (1 for `dp`).
    pub omega: f64,
    /// Scores of training placements, for each placement's absolute plausibility
    /// (None: plausibility is not reported and nothing is refused for it).
    pub calibration: Option<Arc<Calibration>>,
}

/// One requested instance with its kept candidates.
pub(super) struct Slot<'a> {
    pub(super) category: Category,
    pub(super) instance: usize,
    pub(super) size: crate::math::Vector3,
    pub(super) candidates: Vec<&'a Candidate>,
    pub(super) reason: Option<String>,
}

/// Position of slot `s` among the placeable slots.
pub(super) fn free_pos(free_index: &[Option<usize>], s: usize) -> usize {
    free_index[..s].iter().filter(|f| f.is_some()).count()
}

/// At most `max` of `items`, evenly spread (every k-th by a fixed stride pattern
/// that does not align with the 8 yaws of a cell).
pub(super) fn spread<T: Copy>(items: Vec<T>, max: usize) -> Vec<T> {
    if items.len() <= max || max == 0 {
        return items;
    }
    let n = items.len();
    (0..max)
        .map(|k| items[((k as u128 * n as u128) / max as u128) as usize])
        .collect()
}

pub(super) fn given_slot(o: &PlacedObject) -> ObjectSlot {
    ObjectSlot {
        category: o.category,
        size: o.size,
        given: true,
        placements: vec![SlotPlacement {
            position: o.position,
            yaw: o.yaw,
            surface: usize::MAX,
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_models_parse() {
        for v in [Variant::Dp, Variant::DpObj, Variant::Fmm] {
            assert_eq!(default_model(v).categories.len(), 19);
        }
    }

    #[test]
    fn spread_keeps_at_most_max_evenly() {
        let v: Vec<usize> = (0..1000).collect();
        let s = spread(v.clone(), 100);
        assert_eq!(s.len(), 100);
        assert_eq!(s[0], 0);
        assert!(s.windows(2).all(|w| w[1] - w[0] == 10));
        assert_eq!(spread(v, 2000).len(), 1000);
    }
}
