//! A placement method fitted once and used for any number of scans: the
//! human-context methods (`dp`, `dp+obj`, `fmm`) with their model, or a baseline
//! fitted on labelled rooms.

use crate::evaluation::Dataset;
use crate::model::HumanModel;
use crate::placement::human_context::{default_model, Arrangement};
use crate::placement::{self, Example, HumanContext, HumanPlacer, PlacementTask, Placer, Variant};
use crate::{Error, Result};
use std::sync::Arc;
use std::time::Instant;

/// A fitted method.
pub enum FittedMethod {
    /// `dp`, `dp+obj` or `fmm`: places and explains.
    Human(Box<HumanPlacer>),
    /// A baseline: places only.
    Baseline(Box<dyn Placer>),
}

impl std::fmt::Debug for FittedMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FittedMethod({})", self.name())
    }
}

/// Whether method `name` learns from labelled rooms (the baselines, and `dp+obj`'s
/// object context); `dp` and `fmm` have embedded models.
pub fn needs_training(name: &str) -> bool {
    !matches!(name, "dp" | "fmm" | "human")
}

/// Every labelling of every room of `dataset`, as training examples.
pub fn training_examples(dataset: &Dataset) -> Vec<Example<'_>> {
    dataset
        .rooms
        .iter()
        .flat_map(|room| {
            room.labellings.iter().map(move |l| Example {
                room: &room.context,
                arrangement: l,
            })
        })
        .collect()
}

impl FittedMethod {
    /// Fits method `name` (one of [`placement::METHODS`]). `model` replaces the
    /// embedded model of a human-context method; `examples` are the labelled rooms a
    /// baseline or `dp+obj` learns from (an error when they are needed and empty).
    pub fn fit(
        name: &str,
        model: Option<Arc<HumanModel>>,
        examples: &[Example<'_>],
        seed: u64,
    ) -> Result<FittedMethod> {
        let variant = match name {
            "dp" => Some(Variant::Dp),
            "dp+obj" => Some(Variant::DpObj),
            "fmm" => Some(Variant::Fmm),
            "human" => Some(Variant::Human),
            _ => None,
        };
        if needs_training(name) && examples.is_empty() {
            return Err(Error::invalid(
                "method",
                format!(
                    "{name} learns from labelled rooms: give it a benchmark written by \
                     `place-cloud synth --out DIR` (--train DIR), or use dp or fmm, whose \
                     models are built in"
                ),
            ));
        }
        match variant {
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
                Ok(FittedMethod::Human(Box::new(placer)))
            }
            None => Ok(FittedMethod::Baseline(
                placement::method(name)?.fit(examples, seed)?,
            )),
        }
    }

    /// Refuses places whose plausibility is below `floor` (`--min-plausibility`);
    /// None (the default, and `--place-anyway`) keeps every candidate. Baselines
    /// have no plausibility and ignore it.
    pub fn set_min_plausibility(&mut self, floor: Option<f64>) {
        if let FittedMethod::Human(p) = self {
            p.settings.min_plausibility = floor;
        }
    }

    /// The method's name.
    pub fn name(&self) -> &'static str {
        match self {
            FittedMethod::Human(p) => p.variant.name(),
            FittedMethod::Baseline(p) => p.name(),
        }
    }

    /// Places `task`; a baseline's arrangement has no explanations, poses or heat.
    pub fn arrange(
        &self,
        task: &PlacementTask<'_>,
        rng: &mut crate::rng::Rng,
    ) -> Result<Arrangement> {
        match self {
            FittedMethod::Human(p) => p.arrange(task, rng),
            FittedMethod::Baseline(p) => {
                let clock = Instant::now();
                let placements = p.place(task, rng)?;
                let n = placements.len();
                Ok(Arrangement {
                    placements,
                    explanations: vec![None; n],
                    poses: Vec::new(),
                    pose_heat: Vec::new(),
                    heat: vec![Vec::new(); n],
                    pose_candidates: 0,
                    sweeps: 0,
                    timings_ms: vec![("place", clock.elapsed().as_secs_f64() * 1e3)],
                    warnings: Vec::new(),
                    plausibility: vec![None; n],
                })
            }
        }
    }
}
