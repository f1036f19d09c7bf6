//! The open-area baseline (`open`; Schuster et al. 2010, paper section 5): place an
//! object where it is farthest from existing clutter, in the orientation closest to
//! those in the training set.
//!
//! Exact rule: primary score = clearance of the candidate's centre, capped at
//! [`OpenArea::cap`] (1 m): the distance to the nearest obstacle on its surface
//! (the surface's edge, anything the scan shows standing on it, see
//! [`super::open_space`]) or to the footprint of a given or already placed object on
//! that surface. Candidates within [`OpenArea::tie`] (2 cm) of the best tie; among
//! them the learned yaw ([`YawModels`], relative to the room centre) wins; then a
//! uniform draw from the task's rng. Training only learns the yaws, so the height of
//! the chosen surface is whatever is most open (often the floor).

use super::feasible::{Choice, Instance, ScoreContext, Scorer, Ties};
use super::yaw_model::YawModels;
use super::{Example, Method, MethodSettings, PlacedObject, Placer};
use crate::objects::Candidate;

/// The `open` method's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpenArea {
    /// Largest clearance that still counts, metres (default 1.0): beyond it, all
    /// places are equally open.
    pub cap: f32,
    /// Clearances within this of the best tie, metres (default 0.02).
    pub tie: f32,
}

impl Default for OpenArea {
    fn default() -> Self {
        OpenArea {
            cap: 1.0,
            tie: 0.02,
        }
    }
}

/// A fitted `open` placer.
#[derive(Debug, Clone)]
pub struct OpenAreaPlacer {
    settings: OpenArea,
    yaws: YawModels,
}

impl MethodSettings for OpenArea {
    fn name(&self) -> &'static str {
        Method::Open.name()
    }

    fn fit(&self, examples: &[Example<'_>], _seed: u64) -> crate::Result<Box<dyn Placer>> {
        if !(self.cap.is_finite() && self.cap > 0.0 && self.tie.is_finite() && self.tie >= 0.0) {
            return Err(crate::Error::invalid(
                "open-area settings",
                format!(
                    "cap {} must be > 0 and tie {} >= 0 metres",
                    self.cap, self.tie
                ),
            ));
        }
        Ok(Box::new(OpenAreaPlacer {
            settings: *self,
            yaws: YawModels::fit(examples),
        }))
    }
}

impl Scorer for OpenAreaPlacer {
    fn score(
        &self,
        ctx: &ScoreContext<'_>,
        inst: &Instance<'_>,
        free: &[&Candidate],
        others: &[PlacedObject],
        out: &mut Vec<Choice>,
    ) -> Ties {
        let cap = self.settings.cap;
        let frame = &ctx.info.frame;
        // A position's yaws are consecutive: its clearance is computed once.
        let mut last: Option<(usize, f32, f32)> = None;
        let mut clear = 0.0;
        for c in free {
            let (x, y) = (c.position.x, c.position.y);
            if last != Some((c.surface, x, y)) {
                clear = ctx
                    .info
                    .field(c.surface)
                    .map(|f| f.clearance(x, y, others))
                    .unwrap_or(0.0)
                    .min(cap);
                last = Some((c.surface, x, y));
            }
            out.push(Choice {
                primary: clear as f64,
                secondary: self.yaws.score(inst.category, frame, x, y, c.yaw),
                aux: clear / cap,
            });
        }
        Ties {
            tolerance: self.settings.tie as f64,
            confidence: |c| c.aux,
        }
    }
}

super::feasible::greedy_placer!(OpenAreaPlacer, super::Method::Open);
