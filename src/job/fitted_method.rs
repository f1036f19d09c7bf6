//! A placement method fitted once and used for any number of scans: a human-context
//! method with its model, or a baseline fitted on labelled rooms.

use crate::model::HumanModel;
use crate::placement::human::default_model;
use crate::placement::{Arrangement, Example, HumanContext, Method, PlacementTask, Placer};
use crate::Result;
use std::sync::Arc;

/// A fitted method, ready for any number of scans.
pub struct FittedMethod {
    method: Method,
    placer: Box<dyn Placer>,
}

impl std::fmt::Debug for FittedMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FittedMethod({})", self.method())
    }
}

impl FittedMethod {
    /// Fits `method`. `model` replaces the embedded model of a human-context method;
    /// `examples` are the labelled rooms a baseline or `dp+obj` learns from (an error
    /// when they are needed and empty).
    pub fn fit(
        method: Method,
        model: Option<Arc<HumanModel>>,
        examples: &[Example<'_>],
        seed: u64,
    ) -> Result<FittedMethod> {
        crate::placement::method::check_training(&[method], !examples.is_empty())?;
        match method.human_variant() {
            Some(v) => {
                let default = model.is_none();
                let model = model.unwrap_or_else(|| Arc::new(default_model(v)));
                let context = HumanContext::with_model(v, model);
                let mut placer = context.fit_placer(examples, seed)?;
                if default {
                    // The embedded model's calibration, on the benchmark it was trained on.
                    placer.calibration =
                        Some(Arc::new(crate::model::Calibration::embedded().clone()));
                }
                Ok(FittedMethod {
                    method,
                    placer: Box::new(placer),
                })
            }
            None => Ok(FittedMethod {
                method,
                placer: method.settings().fit(examples, seed)?,
            }),
        }
    }

    /// Refuses places whose plausibility is below `floor` (`--min-plausibility`);
    /// None (the default, and `--place-anyway`) keeps every candidate. Baselines
    /// have no plausibility and ignore it.
    pub fn set_min_plausibility(&mut self, floor: Option<f64>) {
        self.placer.set_min_plausibility(floor);
    }

    /// Which method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Places `task`; a baseline's arrangement has no explanations, poses or heat.
    pub fn arrange(
        &self,
        task: &PlacementTask<'_>,
        run: crate::rng::Stream,
    ) -> Result<Arrangement> {
        self.placer.arrange(task, run)
    }
}
