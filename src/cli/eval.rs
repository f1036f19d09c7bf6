//! `place-cloud eval`: cross-validates placement methods on a benchmark (Table 1).

use super::args::RawEval;
use super::progress::Bar;
use place_cloud::evaluation::{self, EvalSettings, RunFacts, Scenario};
use place_cloud::placement::{Method, MethodSettings};
use std::process::ExitCode;
use std::time::Instant;

fn usage(msg: String) -> anyhow::Error {
    super::Usage(msg).into()
}

fn bar(len: usize, what: &str) -> Bar {
    Bar::new(
        len as u64,
        "{msg:>12} [{bar:30}] {pos}/{len} {elapsed}",
        what,
    )
}

/// Validates the flags, runs the evaluation and writes Table 1.
pub fn run(args: &RawEval) -> anyhow::Result<ExitCode> {
    let scenarios =
        Scenario::parse_list(&args.scenario).map_err(|e| usage(format!("--scenario: {e}")))?;
    let settings = EvalSettings {
        folds: args.folds,
        scenarios,
        seed: args.seed,
    };
    let paths = evaluation::scene_paths(&args.dir)?;
    settings.validate(paths.len()).map_err(super::flag_error)?;
    let methods: Vec<Box<dyn MethodSettings>> = Method::parse_list(&args.methods)
        .map_err(|e| usage(format!("--methods: {e}")))?
        .into_iter()
        .map(Method::settings)
        .collect();

    let clock = Instant::now();
    let loading = bar(paths.len(), "rooms");
    let dataset = evaluation::load_benchmark(&args.dir, &loading)?;
    loading.finish();
    for (path, why) in &dataset.skipped {
        eprintln!("place-cloud: warning: skipped {}: {why}", path.display());
    }
    let load_wall_ms = clock.elapsed().as_secs_f64() * 1e3;

    let refs: Vec<&dyn MethodSettings> = methods.iter().map(|m| m.as_ref()).collect();
    let working = bar(0, "placing");
    let results = evaluation::evaluate(&dataset, &refs, &settings, &working)?;
    working.finish();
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
