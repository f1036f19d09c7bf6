//! The fitted human-context placer: one task's slots and candidates, the posterior,
//! the DP's chains or the FMM's EM, and the conflict-free choice (SPEC 3.9).

use super::distributions::{
    heat_of, mixture, object_context_probs, uniform_distributions, viewer_distributions,
};
use super::support::{walkway_factor, RAISED_CATEGORIES, REACH_TOP};
use super::{free_pos, given_slot, spread, HumanPlacer, Slot, Variant};
use crate::humans::{PoseSet, PoseSettings};
use crate::inference::{DpSampler, Posterior};
use crate::model::{best_ln_psi, SupportPrior};
use crate::model::{ObjectSlot, ScenePosterior, SlotPlacement};
use crate::objects::{Candidate, Category};
use crate::placement::arrangement_choice::{choose_arrangement, Choice, Distribution};
use crate::placement::feasible::{is_free, ScoreContext};
use crate::placement::room_info::RoomInfo;
use crate::placement::{
    Arrangement, Explanation, Outcome, PlacedObject, Placement, PlacementTask, Placer, UsedPose,
    POSES_REPORTED,
};
use crate::rng::Stream;
use crate::scene::{Furniture, SurfaceKind};
use std::time::Instant;

impl HumanPlacer {
    /// [`Placer::arrange`] once per omega (`dp+obj`'s weight of the human part),
    /// sharing one run of the sampler.
    pub fn arrange_with(
        &self,
        task: &PlacementTask<'_>,
        run: Stream,
        omegas: &[f64],
    ) -> crate::Result<Vec<Arrangement>> {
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
        } else {
            let mixture = if self.variant == Variant::Fmm {
                mixture(
                    &self.settings.fmm,
                    &post,
                    n_given,
                    run,
                    &mut lap,
                    &mut timings,
                )?
            } else {
                let dp = DpSampler {
                    gibbs: self.settings.gibbs,
                    stop: self.settings.stop,
                };
                mixture(&dp, &post, n_given, run, &mut lap, &mut timings)?
            };
            used = mixture.used;
            (mixture.distributions, mixture.sweeps)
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
                crate::placement::companions::keep_together(&post, n_given, &dists, &mut chosen);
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
pub(super) fn placed_objects(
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

impl Placer for HumanPlacer {
    fn name(&self) -> &'static str {
        self.variant.method().name()
    }

    fn place(&self, task: &PlacementTask<'_>, run: Stream) -> crate::Result<Vec<Placement>> {
        Ok(self.arrange(task, run)?.placements)
    }

    /// Places `task` and explains each placement.
    fn arrange(&self, task: &PlacementTask<'_>, run: Stream) -> crate::Result<Arrangement> {
        let mut v = self.arrange_with(task, run, &[self.omega])?;
        Ok(v.remove(0))
    }

    fn set_min_plausibility(&mut self, floor: Option<f64>) {
        self.settings.min_plausibility = floor;
    }
}
