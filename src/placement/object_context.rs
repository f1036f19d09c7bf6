//! The object-context baseline (`obj`, paper section 5, Psi_obj): a Gaussian over an
//! object's placement relative to a reference object, the reference category being
//! the one whose relative placement varies least in training.
//!
//! Exact rule. Training: for every labelled object o and every other category r
//! present in the same arrangement (r may be o's own category, other instances), the
//! nearest instance of r (3D, bottom centres) gives a sample: o's position in r's
//! frame (dx, dy along r's local x and front, dz) when r has a front, else the
//! rotation-free (horizontal distance, 0, dz); and, when both have a front, the
//! relative yaw yaw_o - yaw_r. Per (category, reference): a diagonal Gaussian
//! (standard deviations floored at 3 cm) and a von Mises on the relative yaw. The
//! references of a category are ranked by spread = the sum of the three variances
//! (plus the squared mean distance for a rotation-free reference: a ring around it
//! does not fix a place), those with fewer than [`MIN_SAMPLES`] samples last.
//!
//! Placing: the first reference in that ranking with an instance standing in the
//! task (given, or placed earlier in it); a candidate's score is the best, over the
//! reference's instances, of the Gaussian's log density plus the yaw's von Mises log
//! score; exact ties by the task's rng. With no reference standing (an empty room's
//! first objects) or a category never seen, the height preference decides
//! ([`HeightModel`]).

use super::feasible::{Choice, Instance, ScoreContext, Scorer, Ties};
use super::height_preference::HeightModel;
use super::yaw_model::{fit_yaws, log_score, VonMises, YawModels};
use super::{Example, Method, MethodSettings, PlacedObject, Placer};
use crate::math::{wrap_angle, Point3};
use crate::objects::{Candidate, Category};

/// Smallest standard deviation of a relative coordinate, metres.
pub const MIN_SIGMA: f64 = 0.03;
/// References seen fewer times than this rank after all others.
pub const MIN_SAMPLES: usize = 3;

/// The placement of a category relative to one reference category.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceModel {
    /// The reference category.
    pub reference: Category,
    /// Training samples.
    pub n: usize,
    /// Mean of (dx, dy, dz), metres.
    pub mean: [f64; 3],
    /// Standard deviations (floored), metres.
    pub sigma: [f64; 3],
    /// Whether positions are rotation-free (the reference has no front).
    pub radial: bool,
    /// Relative yaw, when both have a front.
    pub yaw: Option<VonMises>,
    /// The ranking key (see the module doc), m².
    pub spread: f64,
}

impl ReferenceModel {
    /// Log density (up to a constant) of placing at `p` with `yaw` relative to `r`,
    /// and the squared Mahalanobis distance of the position.
    pub fn log_score(&self, p: &Point3, yaw: f32, r: &PlacedObject) -> (f64, f64) {
        let d = relative_position(p, r, self.radial);
        let m2: f64 = (0..3)
            .map(|k| ((d[k] - self.mean[k]) / self.sigma[k]).powi(2))
            .sum();
        let y = self
            .yaw
            .map(|v| log_score(&v, wrap_angle(yaw as f64 - r.yaw as f64)))
            .unwrap_or(0.0);
        (-0.5 * m2 + y, m2)
    }
}

/// Position of `p` relative to `r`: in r's frame (dx, dy, dz), or rotation-free
/// (horizontal distance, 0, dz) when `radial`.
pub fn relative_position(p: &Point3, r: &PlacedObject, radial: bool) -> [f64; 3] {
    let (dx, dy) = ((p.x - r.position.x) as f64, (p.y - r.position.y) as f64);
    let dz = (p.z - r.position.z) as f64;
    if radial {
        [(dx * dx + dy * dy).sqrt(), 0.0, dz]
    } else {
        let (s, c) = (r.yaw as f64).sin_cos();
        [c * dx + s * dy, -s * dx + c * dy, dz]
    }
}

/// The `obj` method (no settings).
#[derive(Debug, Clone, Copy, Default)]
pub struct ObjectContext;

/// A fitted `obj` placer.
#[derive(Debug, Clone)]
pub struct ObjectContextPlacer {
    /// Per category, its references in ranking order.
    pub references: Vec<Vec<ReferenceModel>>,
    heights: HeightModel,
    yaws: YawModels,
}

impl ObjectContextPlacer {
    /// The references of `category`, best first.
    pub fn references_of(&self, category: Category) -> &[ReferenceModel] {
        &self.references[category.index()]
    }
}

impl MethodSettings for ObjectContext {
    fn name(&self) -> &'static str {
        Method::Obj.name()
    }

    fn fit(&self, examples: &[Example<'_>], _seed: u64) -> crate::Result<Box<dyn Placer>> {
        Ok(Box::new(self.fit_placer(examples)))
    }
}

impl ObjectContext {
    /// [`MethodSettings::fit`] with the concrete placer type (its references can be read).
    pub fn fit_placer(&self, examples: &[Example<'_>]) -> ObjectContextPlacer {
        // samples[c][r] = (relative positions, relative yaws)
        let mut samples: Vec<Vec<Samples>> = vec![vec![Samples::default(); 19]; 19];
        for ex in examples {
            let objs = ex.arrangement;
            for (i, o) in objs.iter().enumerate() {
                for r in Category::ALL {
                    let nearest = objs
                        .iter()
                        .enumerate()
                        .filter(|(j, q)| *j != i && q.category == r)
                        .map(|(_, q)| q)
                        .min_by(|a, b| {
                            (a.position - o.position)
                                .norm_squared()
                                .total_cmp(&(b.position - o.position).norm_squared())
                        });
                    let Some(q) = nearest else { continue };
                    let radial = !r.info().has_front;
                    let s = &mut samples[o.category.index()][r.index()];
                    s.positions.push(relative_position(&o.position, q, radial));
                    if !radial && o.category.info().has_front {
                        s.yaws.push(wrap_angle(o.yaw as f64 - q.yaw as f64));
                    }
                }
            }
        }
        let references = Category::ALL
            .iter()
            .map(|&c| {
                let mut refs: Vec<ReferenceModel> = Category::ALL
                    .iter()
                    .filter_map(|&r| {
                        let s = &samples[c.index()][r.index()];
                        fit_reference(r, &s.positions, &s.yaws)
                    })
                    .collect();
                refs.sort_by(|a, b| {
                    (a.n < MIN_SAMPLES)
                        .cmp(&(b.n < MIN_SAMPLES))
                        .then(a.spread.total_cmp(&b.spread))
                        .then(a.reference.cmp(&b.reference))
                });
                refs
            })
            .collect();
        ObjectContextPlacer {
            references,
            heights: HeightModel::fit(examples),
            yaws: YawModels::fit(examples),
        }
    }
}

/// Training samples of one (category, reference) pair.
#[derive(Debug, Clone, Default)]
struct Samples {
    /// Relative positions (see [`relative_position`]).
    positions: Vec<[f64; 3]>,
    /// Relative yaws, radians.
    yaws: Vec<f64>,
}

fn fit_reference(reference: Category, pos: &[[f64; 3]], yaws: &[f64]) -> Option<ReferenceModel> {
    if pos.is_empty() {
        return None;
    }
    let n = pos.len() as f64;
    let mut mean = [0.0; 3];
    for p in pos {
        for k in 0..3 {
            mean[k] += p[k] / n;
        }
    }
    let mut var = [0.0; 3];
    for p in pos {
        for k in 0..3 {
            var[k] += (p[k] - mean[k]).powi(2) / n;
        }
    }
    let sigma: [f64; 3] = std::array::from_fn(|k| var[k].sqrt().max(MIN_SIGMA));
    let radial = !reference.info().has_front;
    let spread =
        sigma.iter().map(|s| s * s).sum::<f64>() + if radial { mean[0] * mean[0] } else { 0.0 };
    Some(ReferenceModel {
        reference,
        n: pos.len(),
        mean,
        sigma,
        radial,
        yaw: fit_yaws(yaws),
        spread,
    })
}

impl Scorer for ObjectContextPlacer {
    fn score(
        &self,
        ctx: &ScoreContext<'_>,
        inst: &Instance<'_>,
        free: &[&Candidate],
        others: &[PlacedObject],
        out: &mut Vec<Choice>,
    ) -> Ties {
        let chosen = self.references_of(inst.category).iter().find_map(|m| {
            let refs: Vec<&PlacedObject> = others
                .iter()
                .filter(|o| o.category == m.reference)
                .collect();
            (!refs.is_empty()).then_some((m, refs))
        });
        let Some((model, refs)) = chosen else {
            return self.heights.score(&self.yaws, ctx, inst, free, out);
        };
        for c in free {
            let (best, m2) = refs
                .iter()
                .map(|r| model.log_score(&c.position, c.yaw, r))
                .fold((f64::NEG_INFINITY, f64::INFINITY), |a, b| {
                    if b.0 > a.0 {
                        b
                    } else {
                        a
                    }
                });
            out.push(Choice {
                primary: best,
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

super::feasible::greedy_placer!(ObjectContextPlacer, super::Method::Obj);
