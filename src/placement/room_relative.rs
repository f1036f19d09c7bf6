//! The room-relative baseline (`room`, paper section 5, "Room - object context"):
//! where in the room, relative to its size, a category goes.
//!
//! Exact rule: each labelled object becomes a point (fu, fv, z): its folded relative
//! coordinates along the room's long and short axes ([`RoomFrame::relative`], 0 at a
//! wall, 1 on the centre line) and its height in metres. Per category, a diagonal
//! Gaussian over those (standard deviations floored at 0.1 and 0.05 m); a candidate's
//! score is its log density plus the learned yaw's von Mises log score
//! ([`YawModels`]); the best wins, exact ties by the task's rng. A category never seen
//! in training takes the Gaussian of all training objects. Rooms differ in layout, so
//! this is weak by design, as in the paper.
//!
//! [`RoomFrame::relative`]: super::room_frame::RoomFrame::relative

use super::feasible::{Choice, Instance, ScoreContext, Scorer, Ties};
use super::room_info::RoomInfo;
use super::yaw_model::YawModels;
use super::{Example, Method, MethodSettings, PlacedObject, Placer};
use crate::objects::Candidate;

/// Smallest standard deviation of a folded coordinate.
pub const MIN_SIGMA_REL: f64 = 0.1;
/// Smallest standard deviation of the height, metres.
pub const MIN_SIGMA_Z: f64 = 0.05;

/// A diagonal Gaussian over (fu, fv, z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoomGaussian {
    /// Means.
    pub mean: [f64; 3],
    /// Standard deviations (floored).
    pub sigma: [f64; 3],
    /// Training points.
    pub n: usize,
}

impl RoomGaussian {
    fn fit(points: &[[f64; 3]]) -> Option<RoomGaussian> {
        if points.is_empty() {
            return None;
        }
        let n = points.len() as f64;
        let mut mean = [0.0; 3];
        for p in points {
            for k in 0..3 {
                mean[k] += p[k] / n;
            }
        }
        let mut var = [0.0; 3];
        for p in points {
            for k in 0..3 {
                var[k] += (p[k] - mean[k]).powi(2) / n;
            }
        }
        let floor = [MIN_SIGMA_REL, MIN_SIGMA_REL, MIN_SIGMA_Z];
        Some(RoomGaussian {
            mean,
            sigma: std::array::from_fn(|k| var[k].sqrt().max(floor[k])),
            n: points.len(),
        })
    }

    /// Log density up to a constant (-0.5 Mahalanobis squared), and the squared
    /// Mahalanobis distance.
    pub fn log_density(&self, p: [f64; 3]) -> (f64, f64) {
        let m2: f64 = (0..3)
            .map(|k| ((p[k] - self.mean[k]) / self.sigma[k]).powi(2))
            .sum();
        (-0.5 * m2, m2)
    }
}

/// The `room` method (no settings).
#[derive(Debug, Clone, Copy, Default)]
pub struct RoomRelative;

/// A fitted `room` placer.
#[derive(Debug, Clone)]
pub struct RoomRelativePlacer {
    /// Per category, if seen.
    pub per: [Option<RoomGaussian>; 19],
    /// Over all training objects, if any.
    pub overall: Option<RoomGaussian>,
    yaws: YawModels,
}

impl MethodSettings for RoomRelative {
    fn name(&self) -> &'static str {
        Method::Room.name()
    }

    fn fit(&self, examples: &[Example<'_>], _seed: u64) -> crate::Result<Box<dyn Placer>> {
        let mut pts: Vec<Vec<[f64; 3]>> = vec![Vec::new(); 19];
        for ex in examples {
            let info = RoomInfo::of(ex.room);
            for o in ex.arrangement {
                let [fu, fv] = info.frame.relative(o.position.x, o.position.y);
                pts[o.category.index()].push([fu as f64, fv as f64, o.position.z as f64]);
            }
        }
        let all: Vec<[f64; 3]> = pts.iter().flatten().copied().collect();
        Ok(Box::new(RoomRelativePlacer {
            per: std::array::from_fn(|i| RoomGaussian::fit(&pts[i])),
            overall: RoomGaussian::fit(&all),
            yaws: YawModels::fit(examples),
        }))
    }
}

impl Scorer for RoomRelativePlacer {
    fn score(
        &self,
        ctx: &ScoreContext<'_>,
        inst: &Instance<'_>,
        free: &[&Candidate],
        _others: &[PlacedObject],
        out: &mut Vec<Choice>,
    ) -> Ties {
        let frame = &ctx.info.frame;
        let g = self.per[inst.category.index()].or(self.overall);
        // A position's yaws are consecutive: its density is computed once.
        let mut last: Option<[f32; 3]> = None;
        let (mut ld, mut m2) = (0.0, 0.0);
        for c in free {
            let (x, y) = (c.position.x, c.position.y);
            if last != Some([x, y, c.position.z]) {
                let [fu, fv] = frame.relative(x, y);
                (ld, m2) = g
                    .map(|g| g.log_density([fu as f64, fv as f64, c.position.z as f64]))
                    .unwrap_or((0.0, 0.0));
                last = Some([x, y, c.position.z]);
            }
            out.push(Choice {
                primary: ld + self.yaws.score(inst.category, frame, x, y, c.yaw),
                secondary: 0.0,
                aux: m2 as f32,
            });
        }
        Ties {
            tolerance: 1e-9,
            confidence: |c| (-0.5 * c.aux as f64).exp() as f32,
        }
    }
}

super::feasible::greedy_placer!(RoomRelativePlacer, super::Method::Room);
