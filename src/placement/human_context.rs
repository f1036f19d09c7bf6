//! The human-context methods (paper sections 4-5; SPEC 4): `dp`, the DP mixture of
//! imagined people (Eqs. 1-4); `dp+obj`, its mixture with object context; `fmm`, the
//! finite mixture of K poses (Eq. 5).
//!
//! Placing one task: the room's candidate poses (P0's support, [`crate::humans`]) and
//! each requested instance's feasible candidates, minus those overlapping a given
//! object, become a [`ScenePosterior`]; the DP's Gibbs chains (or the FMM's EM) give
//! each instance a distribution over its candidates; [`choose_arrangement`] then picks
//! the conflict-free arrangement (SPEC 3.9).

use super::arrangement_choice::{choose_arrangement, Choice, Distribution};
use super::feasible::{is_free, Instance, ScoreContext, Scorer};
use super::object_context::{ObjectContext, ObjectContextPlacer};
use super::room_info::RoomInfo;
use super::{
    Arrangement, Example, Explanation, HeatPoint, Method, MethodSettings, Outcome, PlacedObject,
    Placement, PlacementTask, Placer, UsedPose, POSES_REPORTED,
};
use crate::humans::{PoseSet, PoseSettings};
use crate::inference::{
    fit_fmm, sample_posterior_with, FmmSettings, GibbsSettings, Posterior, Samples, StopRule,
};
use crate::model::{best_ln_psi, Calibration, SupportPrior};
use crate::model::{
    fit_theta, learn, HumanModel, LearnSettings, ObjectSlot, Observation, ScenePosterior,
    SlotPlacement, TrainingScene,
};
use crate::objects::{Candidate, Category};
use crate::scene::{Furniture, SurfaceKind};
use rand::Rng as _;
use std::sync::Arc;
use std::time::Instant;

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
    /// (default 0.10).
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
            include_str!("default_fmm_model.json"),
            std::path::Path::new("src/placement/default_fmm_model.json"),
        )
        .expect("the embedded FMM model is valid (a test checks it)")
    })
}

/// The labelled objects of `examples` as training scenes (every object given).
pub fn training_scenes(examples: &[Example<'_>]) -> Vec<TrainingScene> {
    examples
        .iter()
        .map(|ex| TrainingScene {
            poses: RoomInfo::of(ex.room).poses(ex.room).clone(),
            objects: ex.arrangement.iter().map(given_slot).collect(),
        })
        .collect()
}

fn given_slot(o: &PlacedObject) -> ObjectSlot {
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

/// Learns `method`'s model from `examples`: Eq. 4 for `dp`, Eq. 5's EM for `fmm` (the
/// methods that are [`Method::trainable`]); any other method is an error.
pub fn train(
    method: Method,
    examples: &[Example<'_>],
    settings: &HumanSettings,
    seed: u64,
) -> crate::Result<HumanModel> {
    match method {
        Method::Dp => train_dp(examples, settings, seed),
        Method::Fmm => train_fmm(examples, settings, seed),
        other => Err(crate::Error::invalid(
            "method",
            format!(
                "{other}: only {} and {} models are trained",
                Method::Dp,
                Method::Fmm
            ),
        )),
    }
}

/// Learns the DP's model on `examples` (Eq. 4) from [`HumanModel::prior`].
pub fn train_dp(
    examples: &[Example<'_>],
    settings: &HumanSettings,
    seed: u64,
) -> crate::Result<HumanModel> {
    let scenes = training_scenes(examples);
    let mut model = learn(&scenes, &HumanModel::prior(), &settings.learn, seed)?;
    model.training.rooms = distinct_rooms(examples);
    Ok(model)
}

fn distinct_rooms(examples: &[Example<'_>]) -> usize {
    let mut names: Vec<&str> = examples.iter().map(|e| e.room.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    names.len()
}

/// Learns the FMM's model (paper section 5, the EM of Eq. 5's training): alternate
/// fitting K poses per scene by EM with Theta fixed, and Theta by maximum likelihood
/// on the responsibilities.
pub fn train_fmm(
    examples: &[Example<'_>],
    settings: &HumanSettings,
    seed: u64,
) -> crate::Result<HumanModel> {
    use rayon::prelude::*;
    let scenes = training_scenes(examples);
    let prior = HumanModel::prior();
    let mut model = prior.clone();
    let mut last = f64::NEG_INFINITY;
    let mut iterations = 0;
    for it in 0..settings.learn.iterations {
        iterations = it + 1;
        let per_scene: Vec<(Vec<Observation>, f64, usize)> = scenes
            .par_iter()
            .enumerate()
            .map(|(s, scene)| {
                let post = ScenePosterior::new(&model, &scene.poses, scene.objects.clone());
                let fit_seed = seed ^ ((it as u64) << 32) ^ s as u64;
                let fit = fit_fmm(&post, &settings.fmm, fit_seed)?;
                let mut obs = Vec::new();
                for (i, slot) in scene.objects.iter().enumerate() {
                    let p = slot.placements[0];
                    for (k, &h) in fit.poses.iter().enumerate() {
                        let r = fit.responsibilities.get(i).and_then(|r| r.get(k)).copied();
                        let r = r.unwrap_or(0.0);
                        if r > 1e-6 {
                            let (g, activity) = post.pose_of(h);
                            obs.push(Observation {
                                category: slot.category,
                                position: p.position,
                                yaw: p.yaw,
                                pose: scene.poses.candidates[g],
                                activity,
                                weight: r,
                            });
                        }
                    }
                }
                Ok((obs, fit.log_likelihood, scene.objects.len()))
            })
            .collect::<crate::Result<_>>()?;
        let n: usize = per_scene.iter().map(|s| s.2).sum();
        let ll = per_scene.iter().map(|s| s.1).sum::<f64>() / n.max(1) as f64;
        let obs: Vec<Observation> = per_scene.into_iter().flat_map(|s| s.0).collect();
        model = fit_theta(&obs, &prior, &settings.learn);
        if ll - last < settings.learn.tolerance {
            last = last.max(ll);
            break;
        }
        last = ll;
    }
    model.training.iterations = iterations;
    model.training.log_likelihood = last;
    model.training.examples = examples.len();
    model.training.rooms = distinct_rooms(examples);
    model.training.seed = seed;
    model.training.source = "fmm (Eq. 5 EM)".into();
    Ok(model)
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
struct Slot<'a> {
    category: Category,
    instance: usize,
    size: crate::math::Vector3,
    candidates: Vec<&'a Candidate>,
    reason: Option<String>,
}

impl HumanPlacer {
    /// [`Placer::arrange`] once per omega (`dp+obj`'s weight of the human part),
    /// sharing one run of the sampler.
    pub fn arrange_with(
        &self,
        task: &PlacementTask<'_>,
        rng: &mut crate::rng::Rng,
        omegas: &[f64],
    ) -> crate::Result<Vec<Arrangement>> {
        let seed: u64 = rng.random();
        let mut timings = Vec::new();
        let mut clock = Instant::now();
        let mut lap = |name: &'static str, t: &mut Vec<(&'static str, f64)>| {
            t.push((name, clock.elapsed().as_secs_f64() * 1e3));
            clock = Instant::now();
        };
        let info = RoomInfo::of(task.room);
        let owned_poses;
        let poses: &PoseSet = if self.settings.poses == PoseSettings::default() {
            info.poses(task.room)
        } else {
            owned_poses =
                crate::humans::find_pose_candidates(&task.room.scene, &self.settings.poses);
            &owned_poses
        };
        lap("poses", &mut timings);

        let mut slots = self.slots(task);
        self.refuse_implausible(&mut slots, task, poses);
        // The posterior: given objects first, then the instances that can be placed.
        let mut objects: Vec<ObjectSlot> = task.given.iter().map(given_slot).collect();
        let n_given = objects.len();
        let mut free_index = Vec::new(); // slot -> object index
        for s in &slots {
            if s.reason.is_some() {
                free_index.push(None);
                continue;
            }
            free_index.push(Some(objects.len()));
            objects.push(ObjectSlot {
                category: s.category,
                size: s.size,
                given: false,
                placements: s
                    .candidates
                    .iter()
                    .map(|c| SlotPlacement {
                        position: c.position,
                        yaw: c.yaw,
                        surface: c.surface,
                    })
                    .collect(),
            });
        }
        let post = ScenePosterior::new(&self.model, poses, objects);
        let mut used = Vec::new();
        let mut warnings = Vec::new();
        let (dists, sweeps) = if post.n_objects() == n_given {
            (Vec::new(), 0)
        } else if let (true, Variant::Human, Some(sensor)) = (
            poses.candidates.is_empty(),
            self.variant,
            task.room.scene.sensor,
        ) {
            // `human` with no P0 support but a single view: the person who held the
            // sensor is the human context left.
            warnings.push(format!(
                "no place where a person could stand or sit was found in {}, so each \
                 object goes to a free place nearest where the sensor was held, within \
                 reach of the person who took the scan",
                task.room.name
            ));
            (viewer_distributions(&post, n_given, sensor), 0)
        } else if poses.candidates.is_empty() {
            // No P0 support: Psi scores nothing, so every feasible place is alike.
            warnings.push(format!(
                "no place where a person could stand or sit was found in {}, so no human \
                 context explains the placements: each object goes to the most open \
                 stretch of its feasible places",
                task.room.name
            ));
            (uniform_distributions(&post, n_given), 0)
        } else if self.variant == Variant::Fmm {
            let fit = fit_fmm(&post, &self.settings.fmm, seed)?;
            lap(Method::Fmm.name(), &mut timings);
            let d = fmm_distributions(&post, &fit, n_given);
            for (k, &h) in fit.poses.iter().enumerate() {
                let (g, activity) = post.pose_of(h);
                used.push(UsedPose {
                    pose: poses.candidates[g],
                    activity,
                    count: (fit.weights[k] * 1000.0).round() as u64,
                });
            }
            (d, self.settings.fmm.restarts)
        } else {
            let samples =
                sample_posterior_with(&post, &self.settings.gibbs, &self.settings.stop, seed)?;
            lap("gibbs", &mut timings);
            used = used_poses(&post, &samples);
            (dp_distributions(&post, &samples, n_given), samples.sweeps)
        };

        let mut dists = dists;
        if self.variant == Variant::Human {
            self.weigh_support(&mut dists, &slots, &free_index, task);
        }
        // dp+obj: the object context where a reference object stands.
        let mut obj_probs: Vec<Option<Vec<f64>>> = vec![None; dists.len()];
        if let (Some(obj), Variant::DpObj) = (&self.object_context, self.variant) {
            let ctx = ScoreContext { task, info: &info };
            for (s, slot) in slots.iter().enumerate() {
                if free_index[s].is_some() {
                    if let Some(p) = obj_probs.get_mut(free_pos(&free_index, s)) {
                        *p = object_context_probs(obj, &ctx, slot, task.given);
                    }
                }
            }
        }
        let mut out = Vec::with_capacity(omegas.len());
        for &omega in omegas {
            let mut dists = dists.clone();
            for (d, p) in dists.iter_mut().zip(&obj_probs) {
                d.mix = p.clone().map(|p| (omega, p));
            }
            let mut chosen =
                choose_arrangement(&post, n_given, &dists, self.settings.neighbourhood);
            // dp+obj in a room where nothing is given: the object context of an
            // instance whose reference category is requested is scored against that
            // reference's chosen place, and the arrangement chosen once more.
            if let (Some(obj), Variant::DpObj) = (&self.object_context, self.variant) {
                let placed = placed_objects(&slots, &free_index, &chosen);
                let ctx = ScoreContext { task, info: &info };
                let mut changed = false;
                for (s, slot) in slots.iter().enumerate() {
                    if free_index[s].is_none() {
                        continue;
                    }
                    let d = free_pos(&free_index, s);
                    if obj_probs.get(d).is_none_or(|p| p.is_some()) {
                        continue;
                    }
                    let mut context: Vec<PlacedObject> = task.given.to_vec();
                    context.extend(
                        placed.iter().filter(|o| {
                            !(o.category == slot.category && o.instance == slot.instance)
                        }),
                    );
                    if let Some(p) = object_context_probs(obj, &ctx, slot, &context) {
                        dists[d].mix = Some((omega, p));
                        changed = true;
                    }
                }
                if changed {
                    chosen =
                        choose_arrangement(&post, n_given, &dists, self.settings.neighbourhood);
                }
            }
            if self.variant == Variant::Human {
                super::companions::keep_together(&post, n_given, &dists, &mut chosen);
            }
            let mut timings = timings.clone();
            lap("arrangement", &mut timings);
            let mut arrangement = self.finish(
                task,
                &slots,
                &free_index,
                &chosen,
                &post,
                poses,
                &used,
                sweeps,
                timings,
            );
            arrangement.heat = heat_of(&slots, &free_index, &dists);
            arrangement.warnings = warnings.clone();
            arrangement.plausibility = self.plausibility_of(&arrangement.placements, poses);
            out.push(arrangement);
        }
        Ok(out)
    }

    /// The arrangement of `chosen`, with explanations.
    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        task: &PlacementTask<'_>,
        slots: &[Slot<'_>],
        free_index: &[Option<usize>],
        chosen: &[Choice],
        post: &ScenePosterior<'_>,
        poses: &PoseSet,
        used: &[UsedPose],
        sweeps: usize,
        timings: Vec<(&'static str, f64)>,
    ) -> Arrangement {
        let mut placements = Vec::with_capacity(slots.len());
        let mut explanations = Vec::with_capacity(slots.len());
        for (s, slot) in slots.iter().enumerate() {
            let outcome = match (&slot.reason, free_index[s]) {
                (Some(r), _) => Outcome::Unplaced { reason: r.clone() },
                (None, Some(_)) => match chosen.get(free_pos(free_index, s)) {
                    None => Outcome::Unplaced {
                        reason: format!(
                            "no distribution was computed for it in {}",
                            task.room.name
                        ),
                    },
                    Some(Choice::Placed {
                        placement,
                        confidence,
                        pose,
                    }) => {
                        let c = slot.candidates[*placement];
                        explanations.push(pose.map(|(h, share)| {
                            let (g, activity) = post.pose_of(h);
                            let pc = poses.candidates[g];
                            Explanation {
                                kind: pc.kind,
                                activity,
                                root: pc.root,
                                yaw: pc.yaw,
                                share,
                                pose: pc,
                            }
                        }));
                        placements.push(Placement {
                            category: slot.category,
                            instance: slot.instance,
                            outcome: Outcome::Placed {
                                position: c.position,
                                yaw: c.yaw,
                                surface: c.surface,
                                confidence: *confidence,
                            },
                        });
                        continue;
                    }
                    Some(Choice::Unplaced(reason)) => Outcome::Unplaced {
                        reason: format!("{reason} in {}", task.room.name),
                    },
                },
                (None, None) => Outcome::Unplaced {
                    reason: "internal: no slot".into(),
                },
            };
            explanations.push(None);
            placements.push(Placement {
                category: slot.category,
                instance: slot.instance,
                outcome,
            });
        }
        Arrangement {
            placements,
            explanations,
            poses: used.iter().take(POSES_REPORTED).copied().collect(),
            pose_heat: used.to_vec(),
            heat: Vec::new(),
            pose_candidates: poses.candidates.len(),
            sweeps,
            timings_ms: timings,
            warnings: Vec::new(),
            plausibility: Vec::new(),
        }
    }

    /// Plausibility (0-1) of each placed object's place, None where not placed, with
    /// no calibration or no candidate pose.
    fn plausibility_of(&self, placements: &[Placement], poses: &PoseSet) -> Vec<Option<f32>> {
        placements
            .iter()
            .map(|p| match (&p.outcome, &self.calibration) {
                (Outcome::Placed { position, yaw, .. }, Some(cal)) => {
                    let s = best_ln_psi(&self.model, p.category, position, *yaw, poses)?;
                    cal.percentile(p.category, s).map(|v| v as f32)
                }
                _ => None,
            })
            .collect()
    }

    /// Drops every candidate below `min_plausibility`; a slot left with none is
    /// unplaced, its reason naming the best place it rejected.
    fn refuse_implausible(
        &self,
        slots: &mut [Slot<'_>],
        task: &PlacementTask<'_>,
        poses: &PoseSet,
    ) {
        let (Some(floor), Some(cal)) = (self.settings.min_plausibility, &self.calibration) else {
            return;
        };
        if poses.candidates.is_empty() {
            return;
        }
        for slot in slots.iter_mut().filter(|s| s.reason.is_none()) {
            let scored: Vec<(f64, &Candidate)> = slot
                .candidates
                .iter()
                .filter_map(|c| {
                    let s = best_ln_psi(&self.model, slot.category, &c.position, c.yaw, poses)?;
                    Some((cal.percentile(slot.category, s)?, *c))
                })
                .collect();
            if scored.len() < slot.candidates.len() {
                continue; // no calibration for this category: keep every place
            }
            let best = scored
                .iter()
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|&(p, c)| (p, *c));
            slot.candidates = scored
                .into_iter()
                .filter(|&(p, _)| p >= floor)
                .map(|(_, c)| c)
                .collect();
            if slot.candidates.is_empty() {
                if let Some((p, c)) = best {
                    let kind = task
                        .room
                        .scene
                        .surfaces
                        .get(c.surface)
                        .map(|s| s.furniture.name().replace('_', " "))
                        .unwrap_or_else(|| "surface".into());
                    slot.reason = Some(format!(
                        "no plausible place for a {} in {}: the best, on the {kind} at {:.2} m, \
                         has plausibility {:.1} %, below {:.0} % (--place-anyway places it)",
                        slot.category.name(),
                        task.room.name,
                        c.position.z,
                        p * 100.0,
                        floor * 100.0
                    ));
                }
            }
        }
    }

    /// `human`: each distribution times the support prior's acceptability^beta of the
    /// candidate's surface kind and, for floor objects, [`walkway_factor`];
    /// renormalised.
    fn weigh_support(
        &self,
        dists: &mut [Distribution],
        slots: &[Slot<'_>],
        free_index: &[Option<usize>],
        task: &PlacementTask<'_>,
    ) {
        let beta = self.settings.support_weight;
        if beta == 0.0 {
            return;
        }
        let prior = SupportPrior::embedded();
        let info = RoomInfo::of(task.room);
        let info = &*info;
        for (s, slot) in slots.iter().enumerate() {
            if free_index[s].is_none() {
                continue;
            }
            let Some(d) = dists.get_mut(free_pos(free_index, s)) else {
                continue;
            };
            let factor: Vec<f64> = slot
                .candidates
                .iter()
                .map(|c| {
                    let surface = task.room.scene.surfaces.get(c.surface);
                    let support = surface.map_or(1.0, |s| {
                        prior
                            .acceptability(slot.category, s.furniture)
                            .max(1e-3)
                            .powf(beta)
                    });
                    support * walkway_factor(info, slot, c, surface.map(|s| s.kind))
                })
                .collect();
            for w in [&mut d.weights, &mut d.tail] {
                if w.len() != factor.len() {
                    continue;
                }
                w.iter_mut().zip(&factor).for_each(|(v, f)| *v *= f);
                let total: f64 = w.iter().sum();
                if total > 0.0 {
                    w.iter_mut().for_each(|v| *v /= total);
                }
            }
        }
    }

    /// `human`: the free candidates a person would use. None above [`REACH_TOP`]
    /// (out of a standing person's reach); for the [`RAISED_CATEGORIES`] none on the
    /// floor, and none on a chair seat while another place is free (a cushion may go
    /// on a seat); when nothing is left, none, and `slot.reason` says why.
    fn within_reach<'a>(
        &self,
        slot: &mut Slot<'_>,
        free: Vec<&'a Candidate>,
        task: &PlacementTask<'_>,
    ) -> Vec<&'a Candidate> {
        let surfaces = &task.room.scene.surfaces;
        let n = free.len();
        let raised = RAISED_CATEGORIES.contains(&slot.category);
        let (mut on_floor, mut too_high) = (0usize, 0usize);
        let kept: Vec<&Candidate> = free
            .into_iter()
            .filter(|c| {
                let Some(s) = surfaces.get(c.surface) else {
                    return true;
                };
                if s.height > REACH_TOP {
                    too_high += 1;
                    false
                } else if raised && s.kind == SurfaceKind::Floor {
                    on_floor += 1;
                    false
                } else {
                    true
                }
            })
            .collect();
        // Nor on a chair seat, where another raised place is free (people sit there).
        let on_seat = |c: &&Candidate| {
            surfaces
                .get(c.surface)
                .is_some_and(|s| s.furniture == Furniture::Seat)
        };
        let kept = if raised && slot.category != Category::Cushion && !kept.iter().all(on_seat) {
            kept.into_iter().filter(|c| !on_seat(c)).collect()
        } else {
            kept
        };
        if kept.is_empty() && n > 0 {
            let (w, d) = (slot.size.x, slot.size.y);
            let (room, cat) = (task.room.name.as_str(), slot.category.name());
            // A cushion belongs on a seat, sofa or bed as much as on a table.
            let raised_place = if slot.category == Category::Cushion {
                "seat, sofa, bed or table"
            } else {
                "table-height surface"
            };
            slot.reason = Some(if too_high == 0 {
                format!(
                    "no {raised_place} in {room} has room for a {cat} ({w:.2} x {d:.2} m): its \
                     {n} free places are all on the floor, where people would not put it"
                )
            } else {
                format!(
                    "no surface in {room} within reach has room for a {cat} ({w:.2} x {d:.2} m): \
                     of its {n} free places, {too_high} are above {REACH_TOP} m, out of a \
                     standing person's reach, and {on_floor} on the floor"
                )
            });
        }
        kept
    }

    /// Each requested instance with its candidates (feasible, free of the given
    /// objects, at most `max_placements` spread evenly), or why it has none.
    fn slots<'a>(&self, task: &PlacementTask<'a>) -> Vec<Slot<'a>> {
        let mut next_instance = [0usize; 19];
        let mut out = Vec::new();
        for req in task.request {
            let cat = req.category;
            let set = task.room.candidates(cat);
            for _ in 0..req.count {
                let instance = next_instance[cat.index()];
                next_instance[cat.index()] += 1;
                let mut slot = Slot {
                    category: cat,
                    instance,
                    size: set.map(|s| req.size.unwrap_or(s.size)).unwrap_or_default(),
                    candidates: Vec::new(),
                    reason: None,
                };
                match set {
                    None => {
                        slot.reason = Some(format!(
                            "no candidates were computed for {} in {}",
                            cat.name(),
                            task.room.name
                        ))
                    }
                    Some(set) if set.candidates.is_empty() => {
                        slot.reason = Some(format!(
                            "no feasible place for a {} ({:.2} x {:.2} x {:.2} m) in {}: no \
                             surface supports it with its box free of scan points",
                            cat.name(),
                            slot.size.x,
                            slot.size.y,
                            slot.size.z,
                            task.room.name
                        ))
                    }
                    Some(set) => {
                        let free: Vec<&Candidate> = set
                            .candidates
                            .iter()
                            .filter(|c| is_free(c, slot.size, task.given))
                            .collect();
                        if free.is_empty() {
                            slot.reason = Some(format!(
                                "all {} feasible places for {} in {} overlap given objects",
                                set.candidates.len(),
                                cat.name(),
                                task.room.name
                            ));
                        }
                        let free = if self.variant == Variant::Human {
                            self.within_reach(&mut slot, free, task)
                        } else {
                            free
                        };
                        slot.candidates = spread(free, self.settings.max_placements);
                    }
                }
                out.push(slot);
            }
        }
        out
    }
}

/// The placed instances of `chosen`, as objects standing in the room.
fn placed_objects(
    slots: &[Slot<'_>],
    free_index: &[Option<usize>],
    chosen: &[Choice],
) -> Vec<PlacedObject> {
    slots
        .iter()
        .enumerate()
        .filter(|(s, _)| free_index[*s].is_some())
        .filter_map(|(s, slot)| match chosen.get(free_pos(free_index, s))? {
            Choice::Placed { placement, .. } => {
                let c = slot.candidates[*placement];
                Some(PlacedObject {
                    category: slot.category,
                    instance: slot.instance,
                    position: c.position,
                    yaw: c.yaw,
                    size: slot.size,
                })
            }
            Choice::Unplaced(_) => None,
        })
        .collect()
}

/// Categories that people put on a table, desk, shelf or seat, never on the floor (a
/// mug is `dishware`): the desk objects of issue 12, and the other things used or kept
/// at hand height (remote, phone, food, cushion...). The `human` method drops their
/// floor candidates and leaves them unplaced, with the reason, where no other surface
/// has room. Floor objects (shoe, floor light, cleaning tool) and decorations (a plant
/// may stand on the floor) are not among them.
const RAISED_CATEGORIES: [Category; 15] = [
    Category::Monitor,
    Category::Keyboard,
    Category::Mouse,
    Category::Laptop,
    Category::Pen,
    Category::Phone,
    Category::Dishware,
    Category::Book,
    Category::Remote,
    Category::Utensil,
    Category::Food,
    Category::Pan,
    Category::Tv,
    Category::DeskLight,
    Category::Cushion,
];

/// Highest surface a standing person puts things on by hand, metres: an adult's
/// overhead reach is about 2.0-2.1 m, and a surface above 2.0 m needs a step.
const REACH_TOP: f32 = 2.0;

/// Categories that stand on the floor and keep walkways clear.
const FLOOR_CATEGORIES: [Category; 3] = [Category::Shoe, Category::FloorLight, Category::CleanTool];

/// Distance from a wall or furniture over which a floor object's weight falls by e,
/// metres (beyond its own half footprint).
const WALKWAY_FALLOFF: f32 = 0.25;

/// `human`: floor objects keep walkways clear, against walls and furniture. A floor
/// candidate of a floor category weighs exp(-gap / [`WALKWAY_FALLOFF`]), gap being
/// the distance from its centre to the nearest solid obstacle (a wall or furniture,
/// [`super::open_space::OpenField::solid_distance`]; not the edge of the floor the
/// sensor saw) less half its footprint's smaller side; every other candidate, and
/// every candidate of a floor with no solid obstacle, weighs 1.
fn walkway_factor(
    info: &RoomInfo,
    slot: &Slot<'_>,
    c: &Candidate,
    kind: Option<SurfaceKind>,
) -> f64 {
    if kind != Some(SurfaceKind::Floor) || !FLOOR_CATEGORIES.contains(&slot.category) {
        return 1.0;
    }
    let Some(field) = info.field(c.surface) else {
        return 1.0;
    };
    let half = 0.5 * slot.size.x.min(slot.size.y);
    let gap = (field.solid_distance(c.position.x, c.position.y) - half).max(0.0);
    if !gap.is_finite() {
        return 1.0;
    }
    f64::from((-gap / WALKWAY_FALLOFF).exp())
}

/// `human`'s support weight beta, chosen on the training rooms as `dp+obj`'s omega
/// is (on 4 training arrangements, every other object): the beta of [`SUPPORT_WEIGHTS`] with the smallest mean location error when each
/// object is placed with the others given (ties: the larger beta).
fn choose_support_weight(
    placer: &HumanPlacer,
    examples: &[Example<'_>],
    seed: u64,
) -> crate::Result<f64> {
    let mut errors = [0.0f64; SUPPORT_WEIGHTS.len()];
    for (w, &beta) in SUPPORT_WEIGHTS.iter().enumerate() {
        let mut p = placer.clone();
        p.settings.support_weight = beta;
        for_each_held_out(examples, 4, |task, k, target| {
            let mut rng = crate::rng::stream(seed, "support-weight", k);
            errors[w] += held_out_error(&p.arrange(task, &mut rng)?, target);
            Ok(())
        })?;
    }
    let mut best = 0;
    for w in 0..SUPPORT_WEIGHTS.len() {
        if errors[w] <= errors[best] + 1e-9 {
            best = w;
        }
    }
    Ok(SUPPORT_WEIGHTS[best])
}

/// The values of beta tried for `human` on the training rooms.
pub const SUPPORT_WEIGHTS: [f64; 4] = [0.0, 0.5, 1.0, 2.0];

/// Position of slot `s` among the placeable slots.
fn free_pos(free_index: &[Option<usize>], s: usize) -> usize {
    free_index[..s].iter().filter(|f| f.is_some()).count()
}

/// At most `max` of `items`, evenly spread (every k-th by a fixed stride pattern
/// that does not align with the 8 yaws of a cell).
fn spread<T: Copy>(items: Vec<T>, max: usize) -> Vec<T> {
    if items.len() <= max || max == 0 {
        return items;
    }
    let n = items.len();
    (0..max)
        .map(|k| items[((k as u128 * n as u128) / max as u128) as usize])
        .collect()
}

/// The DP's per-instance distributions: the Rao-Blackwellised placement marginal
/// (each recorded kept sweep's full conditional of O given its pose, averaged), keeping the
/// candidates within a factor 1000 of the best and at most [`SUPPORT_MAX`] of them.
fn dp_distributions(post: &ScenePosterior<'_>, s: &Samples, n_given: usize) -> Vec<Distribution> {
    (n_given..post.n_objects())
        .map(|i| {
            let total = s.conditional_sweeps.max(1) as f64;
            let mut weights: Vec<f64> = s.placement_conditionals[i]
                .iter()
                .map(|&c| c / total)
                .collect();
            let tail = weights.clone();
            sparsify(&mut weights, SUPPORT_MAX);
            Distribution {
                weights,
                poses: s.joint_counts[i].clone(),
                mix: None,
                tail,
            }
        })
        .collect()
}

/// Every candidate alike, for a room with no candidate poses (P0 empty): the final
/// choice then takes the candidate with most candidates of its surface within Omega,
/// the most open stretch.
fn uniform_distributions(post: &ScenePosterior<'_>, n_given: usize) -> Vec<Distribution> {
    (n_given..post.n_objects())
        .map(|i| {
            let n = post.n_placements(i);
            Distribution {
                weights: vec![1.0 / n.max(1) as f64; n],
                ..Distribution::default()
            }
        })
        .collect()
}

/// `human`'s distributions for a single view with no candidate poses (a tabletop
/// view, no floor seen): each candidate weighs exp(-d / [`VIEWER_REACH`]), d being its
/// horizontal distance from the sensor, so that objects go to the near side of the
/// support, in front of the person who held the sensor, not to its most open stretch.
/// This project's addition; the paper's methods keep [`uniform_distributions`].
fn viewer_distributions(
    post: &ScenePosterior<'_>,
    n_given: usize,
    sensor: crate::math::Point3,
) -> Vec<Distribution> {
    (n_given..post.n_objects())
        .map(|i| {
            let d: Vec<f32> = post.objects[i]
                .placements
                .iter()
                .map(|p| (p.position.x - sensor.x).hypot(p.position.y - sensor.y))
                .collect();
            let near = d.iter().copied().fold(f32::INFINITY, f32::min);
            let mut weights: Vec<f64> = d
                .iter()
                .map(|&d| f64::from((-(d - near) / VIEWER_REACH).exp()))
                .collect();
            let total: f64 = weights.iter().sum();
            if total > 0.0 {
                weights.iter_mut().for_each(|w| *w /= total);
            }
            Distribution {
                weights,
                ..Distribution::default()
            }
        })
        .collect()
}

/// Distance over which a place's weight falls by e in [`viewer_distributions`],
/// metres (default 0.3: about half a forearm's reach beyond the nearest free place).
const VIEWER_REACH: f32 = 0.3;

/// Candidates kept in a DP placement distribution.
pub const SUPPORT_MAX: usize = 400;

/// Zeroes the weights below 1/1000 of the largest, and all but the `max` largest.
fn sparsify(w: &mut [f64], max: usize) {
    let top = w.iter().copied().fold(0.0, f64::max);
    let mut floor = top * 1e-3;
    if w.iter().filter(|&&v| v >= floor && v > 0.0).count() > max {
        let mut sorted: Vec<f64> = w.to_vec();
        sorted.sort_by(|a, b| b.total_cmp(a));
        floor = floor.max(sorted[max - 1]);
    }
    for v in w.iter_mut() {
        if *v < floor {
            *v = 0.0;
        }
    }
}

/// The FMM's per-instance distributions, with the best component as explanation.
fn fmm_distributions(
    post: &ScenePosterior<'_>,
    fit: &crate::inference::FmmResult,
    n_given: usize,
) -> Vec<Distribution> {
    (n_given..post.n_objects())
        .map(|i| {
            let weights = fit.placement_probs[i].clone();
            let mut poses = Vec::new();
            // The explaining component of each placement with non-negligible weight.
            for (o, &w) in weights.iter().enumerate() {
                if w < 1e-4 {
                    continue;
                }
                let best = fit
                    .poses
                    .iter()
                    .zip(&fit.weights)
                    .map(|(&h, &wk)| (h, wk.ln() + post.ln_psi(i, o, h)))
                    .max_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((h, _)) = best {
                    poses.push((o, h, (w * 1e6).round().max(1.0) as u32));
                }
            }
            Distribution {
                weights,
                poses,
                mix: None,
                tail: Vec::new(),
            }
        })
        .collect()
}

/// Most used poses over every object and kept sweep (at most 8).
/// Per slot, its final distribution over its candidates (non-zero weights only).
fn heat_of(
    slots: &[Slot<'_>],
    free_index: &[Option<usize>],
    dists: &[Distribution],
) -> Vec<Vec<HeatPoint>> {
    slots
        .iter()
        .enumerate()
        .map(|(s, slot)| {
            if free_index[s].is_none() {
                return Vec::new();
            }
            let Some(d) = dists.get(free_pos(free_index, s)) else {
                return Vec::new();
            };
            let w: Vec<f64> = match &d.mix {
                Some((omega, p)) => d
                    .weights
                    .iter()
                    .zip(p)
                    .map(|(a, b)| omega * a + (1.0 - omega) * b)
                    .collect(),
                None => d.weights.clone(),
            };
            let total: f64 = w.iter().sum();
            if total <= 0.0 {
                return Vec::new();
            }
            w.iter()
                .zip(&slot.candidates)
                .filter(|(&w, _)| w > 0.0)
                .map(|(&w, c)| HeatPoint {
                    position: c.position,
                    yaw: c.yaw,
                    surface: c.surface,
                    weight: (w / total) as f32,
                })
                .collect()
        })
        .collect()
}

/// Every pose the samples used, most used first.
fn used_poses(post: &ScenePosterior<'_>, s: &Samples) -> Vec<UsedPose> {
    let mut counts: std::collections::BTreeMap<usize, u64> = Default::default();
    for per in &s.pose_counts {
        for &(h, c) in per {
            *counts.entry(h).or_default() += c as u64;
        }
    }
    let mut v: Vec<(usize, u64)> = counts.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    v.into_iter()
        .map(|(h, count)| {
            let (g, activity) = post.pose_of(h);
            UsedPose {
                pose: post.poses.candidates[g],
                activity,
                count,
            }
        })
        .collect()
}

/// The object context's distribution over `slot`'s candidates, or None when no
/// reference object stands in the task (then `dp+obj` is `dp`).
fn object_context_probs(
    obj: &ObjectContextPlacer,
    ctx: &ScoreContext<'_>,
    slot: &Slot<'_>,
    given: &[PlacedObject],
) -> Option<Vec<f64>> {
    let has_reference = obj
        .references_of(slot.category)
        .iter()
        .any(|m| given.iter().any(|g| g.category == m.reference));
    if !has_reference || slot.candidates.is_empty() {
        return None;
    }
    let set = ctx.task.room.candidates(slot.category)?;
    let inst = Instance {
        category: slot.category,
        instance: slot.instance,
        size: slot.size,
        set,
    };
    let mut scores = Vec::new();
    obj.score(ctx, &inst, &slot.candidates, given, &mut scores);
    let best = scores
        .iter()
        .map(|c| c.primary)
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    if !best.is_finite() {
        return None;
    }
    let mut p: Vec<f64> = scores
        .iter()
        .map(|c| {
            if c.primary.is_finite() {
                (c.primary - best).exp()
            } else {
                0.0
            }
        })
        .collect();
    let sum: f64 = p.iter().sum();
    p.iter_mut().for_each(|v| *v /= sum);
    Some(p)
}

/// Held-out tasks of the training rooms, for choosing a weight on them: every other
/// object of up to `max` arrangements (evenly spread), placed alone with the rest of
/// its arrangement given. `place(task, k, target)` gets each task, a per-task index
/// for its RNG stream and the labelled object.
fn for_each_held_out(
    examples: &[Example<'_>],
    max: usize,
    mut place: impl FnMut(&PlacementTask<'_>, u64, &PlacedObject) -> crate::Result<()>,
) -> crate::Result<usize> {
    let mut n = 0;
    let step = (examples.len() / max).max(1);
    for (e, ex) in examples.iter().enumerate().step_by(step).take(max) {
        let objs = ex.arrangement;
        for (k, target) in objs.iter().enumerate().step_by(2) {
            let given: Vec<PlacedObject> = objs
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != k)
                .map(|(_, o)| *o)
                .collect();
            let request = [crate::objects::ObjectRequest {
                category: target.category,
                count: 1,
                size: None,
                typical: None,
                name: None,
            }];
            let task = PlacementTask {
                room: ex.room,
                given: &given,
                request: &request,
            };
            place(&task, (e * 1000 + k) as u64, target)?;
            n += 1;
        }
    }
    Ok(n)
}

/// Location error of a held-out placement, metres (5 when unplaced).
fn held_out_error(out: &Arrangement, target: &PlacedObject) -> f64 {
    match &out.placements[0].outcome {
        Outcome::Placed { position, .. } => (position - target.position).norm() as f64,
        Outcome::Unplaced { .. } => 5.0,
    }
}

/// `dp+obj`'s omega, chosen on the training rooms: for up to 8 training
/// arrangements, each object in turn is placed with the others given; the omega of
/// [`OMEGAS`] with the smallest mean location error wins (ties: the larger omega).
/// The model was trained on these same rooms, which favours the human part a little.
fn choose_omega(placer: &HumanPlacer, examples: &[Example<'_>], seed: u64) -> crate::Result<f64> {
    let mut errors = [0.0f64; OMEGAS.len()];
    let n = for_each_held_out(examples, 8, |task, k, target| {
        let mut rng = crate::rng::stream(seed, "omega", k);
        let outs = placer.arrange_with(task, &mut rng, &OMEGAS)?;
        for (w, out) in outs.iter().enumerate() {
            errors[w] += held_out_error(out, target);
        }
        Ok(())
    })?;
    if n == 0 {
        return Ok(0.5);
    }
    let mut best = 0;
    for w in 0..OMEGAS.len() {
        if errors[w] <= errors[best] + 1e-9 {
            best = w;
        }
    }
    Ok(OMEGAS[best])
}

impl Placer for HumanPlacer {
    fn name(&self) -> &'static str {
        self.variant.method().name()
    }

    fn place(
        &self,
        task: &PlacementTask<'_>,
        rng: &mut crate::rng::Rng,
    ) -> crate::Result<Vec<Placement>> {
        Ok(self.arrange(task, rng)?.placements)
    }

    /// Places `task` and explains each placement.
    fn arrange(
        &self,
        task: &PlacementTask<'_>,
        rng: &mut crate::rng::Rng,
    ) -> crate::Result<Arrangement> {
        let mut v = self.arrange_with(task, rng, &[self.omega])?;
        Ok(v.remove(0))
    }

    fn set_min_plausibility(&mut self, floor: Option<f64>) {
        self.settings.min_plausibility = floor;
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
