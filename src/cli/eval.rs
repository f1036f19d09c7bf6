//! `place-cloud eval`: cross-validates placement methods on a benchmark (Table 1).

use super::args::RawEval;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use place_cloud::evaluation::{self, EvalSettings, RunFacts, Scenario};
use place_cloud::placement::Method;
use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::Instant;

/// The method names `--methods all` stands for, in Table 1 order.
const ALL_METHODS: [&str; 9] = place_cloud::placement::METHODS;

/// The one place that turns a method name into a method: the registry of
/// `place_cloud::placement` (baselines and the human-context methods).
fn lookup(name: &str) -> Option<Box<dyn Method>> {
    place_cloud::placement::method(name).ok()
}

/// The names that resolve, in Table 1 order.
fn known_methods() -> Vec<&'static str> {
    ALL_METHODS
        .iter()
        .copied()
        .filter(|n| lookup(n).is_some())
        .collect()
}

fn usage(msg: String) -> anyhow::Error {
    super::Usage(msg).into()
}

/// Parses `--methods`: `all` or a comma-separated list of known names.
fn parse_methods(list: &str) -> anyhow::Result<Vec<Box<dyn Method>>> {
    let known = known_methods();
    let names: Vec<&str> = if list.trim() == "all" {
        known.clone()
    } else {
        list.split(',').map(str::trim).collect()
    };
    if names.is_empty() {
        return Err(usage(format!(
            "--methods: no method named; give `all` or some of {}",
            known.join(", ")
        )));
    }
    let mut out: Vec<Box<dyn Method>> = Vec::new();
    for n in names {
        if n.is_empty() {
            return Err(usage(format!("--methods '{list}': empty name in the list")));
        }
        let m = lookup(n).ok_or_else(|| {
            usage(format!(
                "--methods: unknown method '{n}'; known: {}",
                if known.is_empty() {
                    "none yet".to_string()
                } else {
                    known.join(", ")
                }
            ))
        })?;
        if out.iter().any(|o| o.name() == m.name()) {
            return Err(usage(format!("--methods: '{n}' is listed twice")));
        }
        out.push(m);
    }
    Ok(out)
}

fn bar(len: usize, what: &'static str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{msg:>12} [{bar:30}] {pos}/{len} {elapsed}") {
        b.set_style(style.progress_chars("=> "));
    }
    b.set_message(what);
    b
}

/// Validates the flags, runs the evaluation and writes Table 1.
pub fn run(args: &RawEval) -> anyhow::Result<ExitCode> {
    let scenarios =
        Scenario::parse_list(&args.scenario).map_err(|e| usage(format!("--scenario: {e}")))?;
    if args.folds < 2 {
        return Err(usage(format!(
            "--folds {}: cross-validation needs at least 2 folds",
            args.folds
        )));
    }
    let paths = evaluation::scene_paths(&args.dir)?;
    if args.folds > paths.len() {
        return Err(usage(format!(
            "--folds {}: the benchmark has only {} rooms (at most one fold per room)",
            args.folds,
            paths.len()
        )));
    }
    let methods = parse_methods(&args.methods)?;

    let clock = Instant::now();
    let loading = bar(paths.len(), "rooms");
    let dataset = evaluation::load_benchmark(&args.dir, &loading)?;
    loading.finish_and_clear();
    for (path, why) in &dataset.skipped {
        eprintln!("place-cloud: warning: skipped {}: {why}", path.display());
    }
    let load_wall_ms = clock.elapsed().as_secs_f64() * 1e3;

    let settings = EvalSettings {
        folds: args.folds,
        scenarios,
        seed: args.seed,
    };
    let refs: Vec<&dyn Method> = methods.iter().map(|m| m.as_ref()).collect();
    let working = bar(0, "placing");
    let results = evaluation::evaluate(&dataset, &refs, &settings, &working)?;
    working.finish_and_clear();
    for r in results.results.iter().filter(|r| r.failed_tasks > 0) {
        eprintln!(
            "place-cloud: warning: {} failed on {} of {} {} tasks (charged as unplaced); first: {}",
            r.method,
            r.failed_tasks,
            r.tasks,
            r.scenario.name(),
            r.first_failure.as_deref().unwrap_or("")
        );
    }

    let facts = RunFacts {
        benchmark: args.dir.clone(),
        room_load_ms: dataset
            .rooms
            .iter()
            .map(|r| (r.name.clone(), r.load_ms))
            .collect(),
        load_wall_ms,
    };
    let written =
        evaluation::write_results(&args.out, &results, &facts).map_err(|e| super::Internal {
            what: format!("writing results to {}", args.out.display()),
            source: e,
        })?;
    print!("{}", evaluation::text_summary(&results));
    println!(
        "{} rooms, {} folds, {:.1} s (load {:.1} s); wrote {}",
        dataset.rooms.len(),
        args.folds,
        clock.elapsed().as_secs_f64(),
        load_wall_ms / 1e3,
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(ExitCode::SUCCESS)
}
