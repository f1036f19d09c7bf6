//! Learning the human-context model (Eq. 4 for `dp`, Eq. 5's EM for `fmm`) and
//! choosing `dp+obj`'s omega and `human`'s support weight on held-out training tasks.

use super::{given_slot, HumanPlacer, HumanSettings, OMEGAS};
use crate::inference::fit_fmm;
use crate::model::{fit_theta, learn, HumanModel, Observation, ScenePosterior, TrainingScene};
use crate::placement::room_info::RoomInfo;
use crate::placement::{
    Arrangement, Example, Method, Outcome, PlacedObject, PlacementTask, Placer,
};
use crate::rng::Stream;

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

/// Learns `method`'s model from `examples`: Eq. 4 for `dp`, Eq. 5's EM for `fmm` (the
/// methods that are [`Method::trainable`]); any other method is an error.
pub fn train(
    method: Method,
    examples: &[Example<'_>],
    settings: &HumanSettings,
    seed: u64,
) -> crate::Result<HumanModel> {
    settings.validate()?;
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

pub(super) fn distinct_rooms(examples: &[Example<'_>]) -> usize {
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
                let run = Stream::root(seed ^ ((it as u64) << 32) ^ s as u64);
                let fit = fit_fmm(&post, &settings.fmm, run)?;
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

/// Held-out tasks of the training rooms, for choosing a weight on them: every other
/// object of up to `max` arrangements (evenly spread), placed alone with the rest of
/// its arrangement given. `place(task, k, target)` gets each task, a per-task index
/// for its RNG stream and the labelled object.
pub(super) fn for_each_held_out(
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
pub(super) fn held_out_error(out: &Arrangement, target: &PlacedObject) -> f64 {
    match &out.placements[0].outcome {
        Outcome::Placed { position, .. } => (position - target.position).norm() as f64,
        Outcome::Unplaced { .. } => 5.0,
    }
}

/// `dp+obj`'s omega, chosen on the training rooms: for up to 8 training
/// arrangements, each object in turn is placed with the others given; the omega of
/// [`OMEGAS`] with the smallest mean location error wins (ties: the larger omega).
/// The model was trained on these same rooms, which favours the human part a little.
pub(super) fn choose_omega(
    placer: &HumanPlacer,
    examples: &[Example<'_>],
    seed: u64,
) -> crate::Result<f64> {
    let mut errors = [0.0f64; OMEGAS.len()];
    let n = for_each_held_out(examples, 8, |task, k, target| {
        let run = Stream::root(seed).child("omega", k);
        let outs = placer.arrange_with(task, run, &OMEGAS)?;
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

/// The values of beta tried for `human` on the training rooms.
pub const SUPPORT_WEIGHTS: [f64; 4] = [0.0, 0.5, 1.0, 2.0];

/// `human`'s support weight beta, chosen on the training rooms as `dp+obj`'s omega
/// is (on 4 training arrangements, every other object): the beta of [`SUPPORT_WEIGHTS`] with the smallest mean location error when each
/// object is placed with the others given (ties: the larger beta).
pub(super) fn choose_support_weight(
    placer: &HumanPlacer,
    examples: &[Example<'_>],
    seed: u64,
) -> crate::Result<f64> {
    let mut errors = [0.0f64; SUPPORT_WEIGHTS.len()];
    for (w, &beta) in SUPPORT_WEIGHTS.iter().enumerate() {
        let mut p = placer.clone();
        p.settings.support_weight = beta;
        for_each_held_out(examples, 4, |task, k, target| {
            let run = Stream::root(seed).child("support-weight", k);
            errors[w] += held_out_error(&p.arrange(task, run)?, target);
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
