//! The cross-validated evaluation (paper section 6; SPEC 5): per fold, fit every
//! method on the training rooms' labelled arrangements, then place the test rooms'
//! objects in the new-objects and empty-room scenarios and score them against each
//! labeller.
//!
//! Determinism: every task's randomness comes from
//! `crate::rng::stream(seed, "eval-task", task_index)` with the task's index in a fixed
//! enumeration (scenario, room, labeller, category), fits from
//! `stream(seed, "eval-fit", fold)`, and results are gathered in that order, so the
//! numbers do not depend on the thread count.

use super::dataset::{Dataset, EvalRoom};
use super::folds::assign_folds;
use super::matching::{match_category, InstanceError};
use super::metrics::Summary;
use super::validity::invalid_placements;
use crate::objects::{Category, ObjectRequest};
use crate::placement::{
    Example, MethodSettings, Outcome, PlacedObject, Placement, PlacementTask, Placer,
};
use crate::{Error, Result};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Instant;

/// The two placing scenarios of the paper.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, schemars::JsonSchema, serde::Serialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// For each test room, labeller and category: that labeller's placements of every
    /// other category are given, and that category is placed.
    NewObjects,
    /// Nothing given; the room's whole list is placed and scored against every
    /// labeller's arrangement.
    EmptyRoom,
}

impl Scenario {
    /// Both, in Table 1 order.
    pub const ALL: [Scenario; 2] = [Scenario::NewObjects, Scenario::EmptyRoom];

    /// The name in results files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::NewObjects => "new-objects",
            Scenario::EmptyRoom => "empty-room",
        }
    }

    /// Parses `new-objects`, `empty-room` or `both`.
    pub fn parse_list(s: &str) -> Result<Vec<Scenario>> {
        match s.trim() {
            "new-objects" => Ok(vec![Scenario::NewObjects]),
            "empty-room" => Ok(vec![Scenario::EmptyRoom]),
            "both" => Ok(Scenario::ALL.to_vec()),
            other => Err(Error::invalid(
                "scenario",
                format!("'{other}': expected new-objects, empty-room or both"),
            )),
        }
    }
}

/// Settings of an evaluation run.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize)]
pub struct EvalSettings {
    /// Cross-validation folds (default 5), 2..=rooms.
    pub folds: usize,
    /// Scenarios to run, in output order.
    pub scenarios: Vec<Scenario>,
    /// Seed of the fold split, the fits and every task.
    pub seed: u64,
}

impl EvalSettings {
    /// An error naming the bad setting, or Ok: 2-`rooms` folds
    /// ([`super::folds::check_folds`]), at least one scenario.
    pub fn validate(&self, rooms: usize) -> Result<()> {
        super::folds::check_folds(self.folds, rooms)?;
        if self.scenarios.is_empty() {
            return Err(Error::invalid("scenarios", "no scenario to run"));
        }
        Ok(())
    }
}

impl Default for EvalSettings {
    fn default() -> Self {
        EvalSettings {
            folds: 5,
            scenarios: Scenario::ALL.to_vec(),
            seed: 0,
        }
    }
}

/// One category's errors for one scenario and method.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize)]
pub struct CategoryResult {
    /// The category.
    pub category: Category,
    /// Location error (3D distance of bottom centres), metres.
    pub location: Summary,
    /// Height error |dz|, metres.
    pub height: Summary,
    /// Labelled instances left without a placed prediction (charged the penalties).
    pub unplaced: usize,
}

/// One scenario x method block of Table 1.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize)]
pub struct MethodResult {
    /// The scenario.
    pub scenario: Scenario,
    /// The method's name.
    pub method: String,
    /// Per category, in category order (categories with at least one sample).
    pub categories: Vec<CategoryResult>,
    /// AVG of the location errors ([`Summary::average`]).
    pub location_avg: Summary,
    /// AVG of the height errors.
    pub height_avg: Summary,
    /// Scored labelled instances left unplaced, all categories.
    pub unplaced: usize,
    /// Scored labelled instances, all categories.
    pub instances: usize,
    /// Instances the method placed (over all tasks).
    pub placed: usize,
    /// Placed instances that break the placer contract: not at a feasible candidate,
    /// or overlapping a given object or another placement of the same task.
    pub invalid: usize,
    /// Tasks run.
    pub tasks: usize,
    /// Tasks where the method returned an error (its instances count as unplaced).
    pub failed_tasks: usize,
    /// The first of those errors, in task order.
    pub first_failure: Option<String>,
    /// Time spent placing (summed over tasks and threads), milliseconds.
    pub place_ms: f64,
}

/// Everything an evaluation produced.
#[derive(Debug, Clone, schemars::JsonSchema, serde::Serialize)]
pub struct EvalResults {
    /// The settings.
    pub settings: EvalSettings,
    /// Room names, in dataset order.
    pub rooms: Vec<String>,
    /// Rooms left out because they failed to load: (scene.json, error).
    pub skipped: Vec<(std::path::PathBuf, String)>,
    /// Each room's fold, parallel to `rooms`.
    pub folds: Vec<usize>,
    /// Methods, in the order given.
    pub methods: Vec<String>,
    /// One block per scenario x method, scenario-major.
    pub results: Vec<MethodResult>,
    /// Fit time per method (summed over folds), milliseconds.
    pub fit_ms: Vec<(String, f64)>,
    /// Wall time of the fits and tasks, milliseconds.
    pub wall_ms: f64,
}

/// One unit of work: a scenario in a test room (and for new-objects, one labeller's
/// arrangement and one category).
#[derive(Debug, Clone, Copy)]
struct Task {
    scenario: Scenario,
    room: usize,
    /// New-objects: index into the room's labellings, and the category placed.
    held_out: Option<(usize, Category)>,
    /// Position in the fixed enumeration: the rng stream index.
    index: u64,
}

/// Every task of `scenarios` over `dataset`, in the fixed enumeration order. Indices
/// are positions in the enumeration of *both* scenarios, so a scenario's numbers do
/// not change when it is run alone.
fn tasks(dataset: &Dataset, scenarios: &[Scenario]) -> Vec<Task> {
    let mut out = Vec::new();
    for scenario in Scenario::ALL {
        for (r, room) in dataset.rooms.iter().enumerate() {
            match scenario {
                Scenario::NewObjects => {
                    for l in 0..room.labellings.len() {
                        for o in &room.objects {
                            out.push((scenario, r, Some((l, o.category))));
                        }
                    }
                }
                Scenario::EmptyRoom => out.push((scenario, r, None)),
            }
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(i, (scenario, room, held_out))| Task {
            scenario,
            room,
            held_out,
            index: i as u64,
        })
        .filter(|t| scenarios.contains(&t.scenario))
        .collect()
}

/// A task's result: per category, one error per scored labelled instance; and the
/// placed and contract-breaking instance counts.
struct TaskErrors {
    errors: Vec<(Category, Vec<InstanceError>)>,
    placed: usize,
    invalid: usize,
    /// The method's error, if it failed (every instance then counts as unplaced).
    failure: Option<String>,
}

/// Runs the cross-validated evaluation of `methods` over `dataset`. `progress`
/// advances once per fit and once per task. Deterministic for `settings.seed`
/// whatever the thread count. A method that fails to fit stops the run; one that
/// fails on a task is charged every instance of it as unplaced, and the failure is
/// counted in [`MethodResult::failed_tasks`].
pub fn evaluate(
    dataset: &Dataset,
    methods: &[&dyn MethodSettings],
    settings: &EvalSettings,
    progress: &dyn crate::Progress,
) -> Result<EvalResults> {
    let clock = Instant::now();
    settings.validate(dataset.rooms.len())?;
    let k = settings.folds;
    let types: Vec<_> = dataset.rooms.iter().map(|r| r.room_type).collect();
    let folds = assign_folds(&types, k, settings.seed)?;
    if methods.is_empty() {
        return Err(Error::invalid("methods", "no method to evaluate"));
    }
    let all_tasks = tasks(dataset, &settings.scenarios);
    progress.set_total((methods.len() * (k + all_tasks.len())) as u64);

    // Fit every method on every fold's training rooms.
    let fit_jobs: Vec<(usize, usize)> = (0..methods.len())
        .flat_map(|m| (0..k).map(move |f| (m, f)))
        .collect();
    let fitted: Vec<(Box<dyn Placer>, f64)> = fit_jobs
        .par_iter()
        .map(|&(m, f)| {
            let t = Instant::now();
            let examples: Vec<Example<'_>> = dataset
                .rooms
                .iter()
                .zip(&folds)
                .filter(|&(_, &rf)| rf != f)
                .flat_map(|(room, _)| {
                    room.labellings.iter().map(move |a| Example {
                        room: &room.context,
                        arrangement: a,
                    })
                })
                .collect();
            // A trained model records its seed: the key of the fold's stream.
            let fit_seed = crate::rng::Stream::root(settings.seed)
                .child("eval-fit", f as u64)
                .key();
            let placer = methods[m].fit(&examples, fit_seed).map_err(|e| {
                Error::invalid(
                    "method",
                    format!("{} failed to fit on fold {f}: {e}", methods[m].name()),
                )
            })?;
            progress.advance(1);
            Ok((placer, t.elapsed().as_secs_f64() * 1e3))
        })
        .collect::<Result<_>>()?;

    // Run every task of every method on the placer of the room's fold.
    let run_jobs: Vec<(usize, usize)> = (0..methods.len())
        .flat_map(|m| (0..all_tasks.len()).map(move |t| (m, t)))
        .collect();
    let outcomes: Vec<(TaskErrors, f64)> = run_jobs
        .par_iter()
        .map(|&(m, t)| {
            let task = &all_tasks[t];
            let placer = &fitted[m * k + folds[task.room]].0;
            let clock = Instant::now();
            let errors = run_task(dataset, task, placer.as_ref(), settings.seed)?;
            progress.advance(1);
            Ok((errors, clock.elapsed().as_secs_f64() * 1e3))
        })
        .collect::<Result<_>>()?;

    // Gather in the fixed order.
    let mut results = Vec::new();
    for &scenario in &settings.scenarios {
        for (m, method) in methods.iter().enumerate() {
            let mut by_cat: BTreeMap<Category, Vec<InstanceError>> = BTreeMap::new();
            let mut n_tasks = 0;
            let mut place_ms = 0.0;
            let (mut placed, mut invalid) = (0, 0);
            let mut failures = Vec::new();
            for (t, task) in all_tasks.iter().enumerate() {
                if task.scenario != scenario {
                    continue;
                }
                let (errors, ms) = &outcomes[m * all_tasks.len() + t];
                n_tasks += 1;
                place_ms += ms;
                placed += errors.placed;
                invalid += errors.invalid;
                failures.extend(errors.failure.clone());
                for (c, e) in &errors.errors {
                    by_cat.entry(*c).or_default().extend_from_slice(e);
                }
            }
            let mut r = summarise(scenario, method.name(), &by_cat, n_tasks, place_ms);
            r.placed = placed;
            r.invalid = invalid;
            r.failed_tasks = failures.len();
            r.first_failure = failures.into_iter().next();
            results.push(r);
        }
    }
    let fit_ms = methods
        .iter()
        .enumerate()
        .map(|(m, method)| {
            let ms: f64 = (0..k).map(|f| fitted[m * k + f].1).sum();
            (method.name().to_string(), ms)
        })
        .collect();
    Ok(EvalResults {
        settings: settings.clone(),
        rooms: dataset.rooms.iter().map(|r| r.name.clone()).collect(),
        skipped: dataset.skipped.clone(),
        folds,
        methods: methods.iter().map(|m| m.name().to_string()).collect(),
        results,
        fit_ms,
        wall_ms: clock.elapsed().as_secs_f64() * 1e3,
    })
}

fn summarise(
    scenario: Scenario,
    method: &str,
    by_cat: &BTreeMap<Category, Vec<InstanceError>>,
    tasks: usize,
    place_ms: f64,
) -> MethodResult {
    let categories: Vec<CategoryResult> = by_cat
        .iter()
        .filter(|(_, e)| !e.is_empty())
        .map(|(&category, e)| {
            let loc: Vec<f64> = e.iter().map(|x| x.location).collect();
            let h: Vec<f64> = e.iter().map(|x| x.height).collect();
            CategoryResult {
                category,
                location: Summary::of(&loc),
                height: Summary::of(&h),
                unplaced: e.iter().filter(|x| x.unplaced).count(),
            }
        })
        .collect();
    let loc: Vec<Summary> = categories.iter().map(|c| c.location).collect();
    let h: Vec<Summary> = categories.iter().map(|c| c.height).collect();
    MethodResult {
        scenario,
        method: method.to_string(),
        location_avg: Summary::average(&loc),
        height_avg: Summary::average(&h),
        unplaced: categories.iter().map(|c| c.unplaced).sum(),
        instances: categories.iter().map(|c| c.location.n).sum(),
        placed: 0,
        invalid: 0,
        failed_tasks: 0,
        first_failure: None,
        categories,
        tasks,
        place_ms,
    }
}

/// Places one task and scores it against the labelling(s).
fn run_task(dataset: &Dataset, task: &Task, placer: &dyn Placer, seed: u64) -> Result<TaskErrors> {
    let room = &dataset.rooms[task.room];
    let run = crate::rng::Stream::root(seed).child("eval-task", task.index);
    let mut failure = None;
    let mut fail = |e: Error| {
        failure = Some(format!(
            "{} failed in {} ({}, task {}): {e}",
            placer.name(),
            room.name,
            task.scenario.name(),
            task.index
        ));
        Vec::new()
    };
    match task.held_out {
        Some((l, category)) => {
            let arrangement = &room.labellings[l];
            let given: Vec<PlacedObject> = arrangement
                .iter()
                .filter(|o| o.category != category)
                .copied()
                .collect();
            let request = [ObjectRequest {
                category,
                count: room.count(category),
                size: None,
                typical: None,
                name: None,
            }];
            let placements = placer
                .place(
                    &PlacementTask {
                        room: &room.context,
                        given: &given,
                        request: &request,
                    },
                    run,
                )
                .unwrap_or_else(&mut fail);
            Ok(TaskErrors {
                errors: vec![(category, score(room, &placements, arrangement, category))],
                placed: placed_count(&placements),
                invalid: invalid_placements(
                    &room.context,
                    &room.candidate_index,
                    &given,
                    &placements,
                ),
                failure,
            })
        }
        None => {
            let request: Vec<ObjectRequest> = room
                .objects
                .iter()
                .map(|o| ObjectRequest {
                    category: o.category,
                    count: o.count,
                    size: None,
                    typical: None,
                    name: None,
                })
                .collect();
            let placements = placer
                .place(
                    &PlacementTask {
                        room: &room.context,
                        given: &[],
                        request: &request,
                    },
                    run,
                )
                .unwrap_or_else(&mut fail);
            let errors = room
                .objects
                .iter()
                .map(|o| {
                    let errors = room
                        .labellings
                        .iter()
                        .flat_map(|a| score(room, &placements, a, o.category))
                        .collect();
                    (o.category, errors)
                })
                .collect();
            Ok(TaskErrors {
                errors,
                placed: placed_count(&placements),
                invalid: invalid_placements(&room.context, &room.candidate_index, &[], &placements),
                failure,
            })
        }
    }
}

fn placed_count(placements: &[Placement]) -> usize {
    placements
        .iter()
        .filter(|p| matches!(p.outcome, Outcome::Placed { .. }))
        .count()
}

/// The errors of `category`'s labelled instances in `arrangement` against the placed
/// predictions of that category (at most one per requested instance: a placement of
/// an instance index out of range, or a repeated index, is ignored).
fn score(
    room: &EvalRoom,
    placements: &[Placement],
    arrangement: &[PlacedObject],
    category: Category,
) -> Vec<InstanceError> {
    let count = room.count(category);
    let mut seen = vec![false; count];
    let mut predicted = Vec::new();
    for p in placements.iter().filter(|p| p.category == category) {
        if p.instance >= count || std::mem::replace(&mut seen[p.instance], true) {
            continue;
        }
        if let Outcome::Placed { position, .. } = p.outcome {
            if position.iter().all(|v| v.is_finite()) {
                predicted.push(position);
            }
        }
    }
    let labelled: Vec<_> = arrangement
        .iter()
        .filter(|o| o.category == category)
        .map(|o| o.position)
        .collect();
    match_category(
        &predicted,
        &labelled,
        room.diagonal as f64,
        room.wall_height as f64,
    )
}
