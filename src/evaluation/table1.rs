//! Table 1 writers: `table1.csv` (SPEC 6 columns), `table1.md` (the paper's Table 1,
//! transposed so the 19 categories are rows and the methods columns), `eval.json`
//! (settings, rooms, folds, timings, unplaced counts) and a short text table.

use super::metrics::Summary;
use super::run::{EvalResults, MethodResult, Scenario};
use crate::objects::Category;
use crate::Result;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The header of `table1.csv` (SPEC 6).
pub const CSV_HEADER: &str = "scenario,method,category,metric,mean,stderr,n";

/// The two metrics, in file order.
const METRICS: [&str; 2] = ["location", "height"];

/// The summary of `metric` for `category` (`None`: AVG) in `r`, if it has samples.
fn summary(r: &MethodResult, category: Option<Category>, metric: &str) -> Option<Summary> {
    let s = match category {
        None => {
            if metric == "location" {
                r.location_avg
            } else {
                r.height_avg
            }
        }
        Some(c) => {
            let c = r.categories.iter().find(|x| x.category == c)?;
            if metric == "location" {
                c.location
            } else {
                c.height
            }
        }
    };
    (s.n > 0).then_some(s)
}

/// Every category with samples in any block of `scenario`, in category order.
fn categories(results: &EvalResults, scenario: Scenario) -> Vec<Category> {
    let mut out: Vec<Category> = results
        .results
        .iter()
        .filter(|r| r.scenario == scenario)
        .flat_map(|r| r.categories.iter().map(|c| c.category))
        .collect();
    out.sort();
    out.dedup();
    out
}

/// The csv text: one row per scenario, method, category (then `AVG`) and metric,
/// written by [`crate::csv_text`]; means and standard errors to 4 decimals.
pub fn csv(results: &EvalResults) -> String {
    let mut rows: Vec<Vec<String>> = vec![CSV_HEADER.split(',').map(String::from).collect()];
    for r in &results.results {
        let cats = categories(results, r.scenario);
        for metric in METRICS {
            for c in cats.iter().map(|&c| Some(c)).chain([None]) {
                if let Some(s) = summary(r, c, metric) {
                    let name = c.map_or("AVG", |c| c.name());
                    rows.push(vec![
                        r.scenario.name().to_string(),
                        r.method.clone(),
                        name.to_string(),
                        metric.to_string(),
                        format!("{:.4}", s.mean),
                        format!("{:.4}", s.stderr),
                        s.n.to_string(),
                    ]);
                }
            }
        }
    }
    crate::csv_text::to_text(rows)
}

fn cell(s: Option<Summary>) -> String {
    match s {
        Some(s) => format!("{:.2} ± {:.2}", s.mean, s.stderr),
        None => "–".into(),
    }
}

/// The markdown text: per scenario, a location block and a height block (rows:
/// categories and AVG; columns: methods; cells mean ± standard error, metres), the
/// unplaced counts, and how the numbers were computed.
pub fn markdown(results: &EvalResults) -> String {
    let s = &results.settings;
    let mut out = String::from("# Table 1: placement errors on the generated benchmark\n\n");
    let _ = writeln!(
        out,
        "{} rooms, {}-fold cross-validation by room, seed {}. Errors in metres, mean ± \
         standard error over labelled instances (each labeller's arrangement of each \
         test room counts). Location: 3D distance between predicted and labelled bottom \
         centres, instances matched by the Hungarian method within a category; height: \
         |dz|. An instance a method leaves unplaced is charged the room's floor \
         diagonal (location) and wall height (height). AVG is the unweighted mean over \
         categories, with standard error sqrt(sum of squared category standard \
         errors) / categories.\n",
        results.rooms.len(),
        s.folds,
        s.seed
    );
    for (path, why) in &results.skipped {
        let _ = writeln!(out, "Skipped {}: {why}\n", path.display());
    }
    for &scenario in &s.scenarios {
        let blocks: Vec<&MethodResult> = results
            .results
            .iter()
            .filter(|r| r.scenario == scenario)
            .collect();
        let title = match scenario {
            Scenario::NewObjects => "Arranging new objects",
            Scenario::EmptyRoom => "Arranging empty rooms",
        };
        let _ = writeln!(out, "## {title} (`{}`)\n", scenario.name());
        let cats = categories(results, scenario);
        for metric in METRICS {
            let _ = writeln!(out, "### {metric} (m)\n");
            let head: Vec<&str> = blocks.iter().map(|r| r.method.as_str()).collect();
            let _ = writeln!(out, "| category | {} |", head.join(" | "));
            let _ = writeln!(out, "|---|{}", "---|".repeat(head.len()));
            for c in cats.iter().map(|&c| Some(c)).chain([None]) {
                let name = c.map_or("**AVG**".to_string(), |c| c.name().to_string());
                let cells: Vec<String> =
                    blocks.iter().map(|r| cell(summary(r, c, metric))).collect();
                let _ = writeln!(out, "| {name} | {} |", cells.join(" | "));
            }
            out.push('\n');
        }
        let unplaced: Vec<String> = blocks
            .iter()
            .map(|r| format!("{}: {} of {}", r.method, r.unplaced, r.instances))
            .collect();
        let _ = writeln!(
            out,
            "Unplaced instances (scored): {}.\n",
            unplaced.join("; ")
        );
        let invalid: Vec<String> = blocks
            .iter()
            .map(|r| format!("{}: {} of {}", r.method, r.invalid, r.placed))
            .collect();
        let _ = writeln!(
            out,
            "Placements off the feasible candidates or overlapping another object: {}.\n",
            invalid.join("; ")
        );
        for r in blocks.iter().filter(|r| r.failed_tasks > 0) {
            let _ = writeln!(
                out,
                "**{} failed on {} of {} tasks** (charged as unplaced), first: {}\n",
                r.method,
                r.failed_tasks,
                r.tasks,
                r.first_failure.as_deref().unwrap_or("")
            );
        }
    }
    out
}

/// A short text table for the terminal: AVG location / height per scenario and method.
pub fn text_summary(results: &EvalResults) -> String {
    let mut out = format!(
        "{:<12} {:<8} {:>16} {:>16} {:>10} {:>10}\n",
        "scenario", "method", "location (m)", "height (m)", "unplaced", "invalid"
    );
    for r in &results.results {
        let _ = writeln!(
            out,
            "{:<12} {:<8} {:>16} {:>16} {:>10} {:>10}",
            r.scenario.name(),
            r.method,
            format!("{:.2} ± {:.2}", r.location_avg.mean, r.location_avg.stderr),
            format!("{:.2} ± {:.2}", r.height_avg.mean, r.height_avg.stderr),
            format!("{}/{}", r.unplaced, r.instances),
            format!("{}/{}", r.invalid, r.placed)
        );
    }
    out
}

/// Extra facts for `eval.json`.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RunFacts {
    /// The benchmark folder.
    pub benchmark: PathBuf,
    /// Per room: name and load time (read + perception + candidates), milliseconds.
    pub room_load_ms: Vec<(String, f64)>,
    /// Wall time of loading the benchmark, milliseconds.
    pub load_wall_ms: f64,
}

/// The `format` field of `eval.json`.
pub const EVAL_FORMAT: &str = "place-cloud/eval@1";

/// `eval.json` (`place-cloud/eval@1`): the settings, rooms, folds, unplaced counts,
/// timings and every scenario x method block of Table 1.
#[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
pub struct EvalFile<'a> {
    /// `place-cloud/eval@1`.
    pub format: &'static str,
    /// The benchmark folder.
    pub benchmark: &'a Path,
    /// Folds, scenarios and seed.
    pub settings: &'a super::run::EvalSettings,
    /// Room names, in dataset order.
    pub rooms: &'a [String],
    /// Rooms left out because they failed to load.
    pub skipped: Vec<SkippedRoom<'a>>,
    /// Each room's fold, parallel to `rooms`.
    pub folds: &'a [usize],
    /// Methods, in the order given.
    pub methods: &'a [String],
    /// Unplaced and invalid counts per scenario x method.
    pub unplaced: Vec<UnplacedCounts<'a>>,
    /// Wall and per-stage times, milliseconds.
    pub timings_ms: EvalTimings<'a>,
    /// One block per scenario x method, scenario-major.
    pub results: &'a [MethodResult],
}

/// A room left out of an evaluation.
#[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
pub struct SkippedRoom<'a> {
    /// Its scene.json.
    pub scene: &'a Path,
    /// Why it failed to load.
    pub error: &'a str,
}

/// Unplaced and invalid counts of one scenario x method.
#[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
pub struct UnplacedCounts<'a> {
    /// `new-objects` or `empty-room`.
    pub scenario: Scenario,
    /// The method.
    pub method: &'a str,
    /// Scored labelled instances left unplaced.
    pub unplaced: usize,
    /// Scored labelled instances.
    pub instances: usize,
    /// Instances placed.
    pub placed: usize,
    /// Placed instances that break the placer contract.
    pub invalid: usize,
    /// Tasks where the method returned an error.
    pub failed_tasks: usize,
    /// The first of those errors.
    pub first_failure: Option<&'a str>,
    /// Unplaced instances per category (categories with none left out).
    pub by_category: std::collections::BTreeMap<&'static str, usize>,
}

/// Times of an evaluation, milliseconds.
#[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
pub struct EvalTimings<'a> {
    /// Loading the benchmark (wall).
    pub load_wall: f64,
    /// Per room: (name, load ms).
    pub rooms: &'a [(String, f64)],
    /// Per method: (name, fit ms summed over folds).
    pub fit: &'a [(String, f64)],
    /// Per `scenario/method`: placing ms summed over tasks and threads.
    pub place: Vec<(String, f64)>,
    /// The fits and tasks (wall).
    pub eval_wall: f64,
}

impl<'a> EvalFile<'a> {
    /// The file of `results` and `facts`.
    pub fn of(results: &'a EvalResults, facts: &'a RunFacts) -> Self {
        EvalFile {
            format: EVAL_FORMAT,
            benchmark: &facts.benchmark,
            settings: &results.settings,
            rooms: &results.rooms,
            skipped: results
                .skipped
                .iter()
                .map(|(p, e)| SkippedRoom { scene: p, error: e })
                .collect(),
            folds: &results.folds,
            methods: &results.methods,
            unplaced: results
                .results
                .iter()
                .map(|r| UnplacedCounts {
                    scenario: r.scenario,
                    method: &r.method,
                    unplaced: r.unplaced,
                    instances: r.instances,
                    placed: r.placed,
                    invalid: r.invalid,
                    failed_tasks: r.failed_tasks,
                    first_failure: r.first_failure.as_deref(),
                    by_category: r
                        .categories
                        .iter()
                        .filter(|c| c.unplaced > 0)
                        .map(|c| (c.category.name(), c.unplaced))
                        .collect(),
                })
                .collect(),
            timings_ms: EvalTimings {
                load_wall: facts.load_wall_ms,
                rooms: &facts.room_load_ms,
                fit: &results.fit_ms,
                place: results
                    .results
                    .iter()
                    .map(|r| (format!("{}/{}", r.scenario.name(), r.method), r.place_ms))
                    .collect(),
                eval_wall: results.wall_ms,
            },
            results: &results.results,
        }
    }
}

/// Writes `table1.csv`, `table1.md` and `eval.json` into `dir` (created if missing),
/// each atomically; returns the paths written.
pub fn write_results(dir: &Path, results: &EvalResults, facts: &RunFacts) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| crate::Error::io(dir, e))?;
    let csv_path = dir.join("table1.csv");
    let text = csv(results);
    crate::atomic_write::write_atomic(&csv_path, |w| w.write_all(text.as_bytes()))?;
    let md_path = dir.join("table1.md");
    let text = markdown(results);
    crate::atomic_write::write_atomic(&md_path, |w| w.write_all(text.as_bytes()))?;
    let json_path = dir.join("eval.json");
    // a Value first: its keys come out sorted, as before the typed file
    let value = serde_json::to_value(EvalFile::of(results, facts))
        .map_err(|e| crate::Error::invalid("eval.json", format!("cannot serialise: {e}")))?;
    crate::atomic_write::write_atomic(&json_path, |w| {
        serde_json::to_writer_pretty(&mut *w, &value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })?;
    Ok(vec![csv_path, md_path, json_path])
}
