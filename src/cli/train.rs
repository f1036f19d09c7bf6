//! `place-cloud train DIR --out model.json`: learns the human-context model from every
//! labelled arrangement of a benchmark (Eq. 4 for `dp`, Eq. 5's EM for `fmm`) and
//! writes it as a versioned JSON file (SPEC 6), atomically.

use super::args::RawTrain;
use super::progress::Spinner;
use super::{Internal, Usage};
use anyhow::Context;
use place_cloud::evaluation::load_benchmark;
use place_cloud::humans::Joint;
use place_cloud::objects::Category;
use place_cloud::placement::human::train;
use place_cloud::placement::{HumanSettings, Method};
use place_cloud::Progress as _;
use std::process::ExitCode;
use std::time::Instant;

/// Runs `train`.
pub fn run(a: &RawTrain) -> anyhow::Result<ExitCode> {
    if !a.method.trainable() {
        return Err(Usage(format!(
            "--method {}: train learns {} or {} models",
            a.method,
            Method::Dp,
            Method::Fmm
        ))
        .into());
    }
    let mut settings = HumanSettings::default();
    settings.learn.iterations = a.iterations;
    settings.validate().map_err(super::flag_error)?;
    if a.out.is_dir() {
        return Err(Usage(format!(
            "--out {}: is a folder; give a file name such as model.json",
            a.out.display()
        ))
        .into());
    }
    let clock = Instant::now();
    let reading = Spinner::start();
    reading.stage(&format!("reading the benchmark {}", a.dir.display()));
    let dataset = load_benchmark(&a.dir, &place_cloud::Silent)
        .with_context(|| format!("reading the benchmark {}", a.dir.display()))?;
    drop(reading);
    let examples = place_cloud::evaluation::training_examples(&dataset);
    if examples.is_empty() {
        return Err(Usage(format!(
            "{}: no labelled arrangement to learn from",
            a.dir.display()
        ))
        .into());
    }
    eprintln!(
        "training {} on {} arrangements of {} rooms ({} skipped)",
        a.method,
        examples.len(),
        dataset.rooms.len(),
        dataset.skipped.len()
    );
    // A spinner on a terminal; the lines above and below otherwise.
    let progress = Spinner::start();
    progress.stage(&format!(
        "learning {} ({}), at most {} iterations",
        a.method,
        if a.method == Method::Fmm {
            "Eq. 5, EM"
        } else {
            "Eq. 4"
        },
        a.iterations
    ));
    let mut model = train(a.method, &examples, &settings, a.seed)?;
    drop(progress);
    model.training.source = format!(
        "{} trained on {} ({} rooms, {} arrangements) with seed {}",
        a.method,
        a.dir.display(),
        dataset.rooms.len(),
        examples.len(),
        a.seed
    );
    let json = model.to_json();
    place_cloud::atomic_write::write_atomic(&a.out, |w| w.write_all(json.as_bytes())).map_err(
        |source| Internal {
            what: format!("writing {}", a.out.display()),
            source,
        },
    )?;
    println!(
        "{}: {} iterations, mean log-likelihood {:.3} per object, {:.1} s",
        a.out.display(),
        model.training.iterations,
        model.training.log_likelihood,
        clock.elapsed().as_secs_f64()
    );
    println!(
        "  {:<12} {:<15} {:>7} {:>7} {:>6} {:>7} {:>6} {:>6}",
        "category", "joint", "dist m", "rel°", "κ_rel", "ori°", "κ_ori", "dz m"
    );
    for c in Category::ALL {
        let t = model.theta(c);
        println!(
            "  {:<12} {:<15} {:>7.2} {:>7.0} {:>6.1} {:>7.0} {:>6.1} {:>6.2}",
            c.name(),
            joint_name(t.joint),
            t.dist.median(),
            t.rel.mu().to_degrees(),
            t.rel.kappa(),
            t.ori.mu().to_degrees(),
            t.ori.kappa(),
            t.height.mu()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn joint_name(j: Joint) -> String {
    serde_json::to_value(j)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The labelled rooms of `--train DIR`, if given, read once for every method that
/// learns from them.
pub(super) fn load_training(
    dir: Option<&std::path::Path>,
) -> anyhow::Result<Option<place_cloud::evaluation::Dataset>> {
    match dir {
        Some(dir) => Ok(Some(
            load_benchmark(dir, &place_cloud::Silent)
                .with_context(|| format!("--train {}", dir.display()))?,
        )),
        None => Ok(None),
    }
}
