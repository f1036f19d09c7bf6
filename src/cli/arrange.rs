//! The main job, `place-cloud SCAN --objects LIST`: read and perceive the scan, place
//! the objects with the chosen method (the DP mixture of imagined people by default),
//! print a table of where each went and who explains it, and with `--out` write
//! `arrangement.json` (SPEC 6), `arrangement.ply` and the pictures. The work is the
//! library's [`place_cloud::job`]; this file validates flags and prints.

use super::args::{check_method, check_out_dir, parse_objects, validate_scan, RawArrange};
use super::progress::Spinner;
use super::train::load_training;
use super::{arrange_text, Internal, Usage};
use anyhow::Context;
use place_cloud::atomic_write::check_replaceable;
use place_cloud::cloud::ScanSource;
use place_cloud::job::ms;
use place_cloud::job::{
    prepare_scan, write_outputs, FittedMethod, OutputSettings, ScanSettings, JOB_FOLDER,
};
use place_cloud::model::HumanModel;
use place_cloud::objects::{Catalogue, ObjectRequest};
use place_cloud::placement::Method;
use place_cloud::PerceptionConfig;
use place_cloud::Progress as _;

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

/// Validated arguments of the main job.
struct ArrangeArgs {
    source: ScanSource,
    objects: Vec<ObjectRequest>,
    catalogue: Catalogue,
    out: Option<PathBuf>,
    pictures: bool,
    min_plausibility: Option<f64>,
    method: Method,
    model: Option<PathBuf>,
    train: Option<PathBuf>,
    existing: Option<PathBuf>,
    seed: u64,
    json: bool,
    units_scale: Option<f64>,
    config: PerceptionConfig,
    max_points: usize,
}

fn validate(r: &RawArrange) -> anyhow::Result<ArrangeArgs> {
    let scan_path = r
        .scan
        .clone()
        .ok_or_else(|| Usage("no scan given".into()))?;
    let scan = validate_scan(&scan_path, r.run.seed, &r.scan_flags)?;
    let objects = match &r.objects {
        Some(list) => parse_objects(list)?,
        None => {
            return Err(Usage(format!(
                "what should be placed? give --objects LIST, e.g. `place-cloud {} --objects laptop,mouse,book:3`",
                scan_path.display()
            ))
            .into())
        }
    };
    check_method(r.run.method, r.run.train.as_deref())?;
    check_out_dir(r.out.as_deref())?;
    if let Some(out) = &r.out {
        // Refused before any work: the folder is replaced as a whole.
        check_replaceable(out, &JOB_FOLDER).map_err(|e| Usage(format!("--out {e}")))?;
    }
    Ok(ArrangeArgs {
        source: scan.source,
        objects,
        catalogue: scan.catalogue,
        out: r.out.clone(),
        pictures: !r.no_pictures,
        min_plausibility: match (r.place_anyway, r.min_plausibility) {
            (true, _) | (false, None) => None,
            (false, Some(p)) if (0.0..=100.0).contains(&p) => Some(p / 100.0),
            (false, Some(p)) => {
                return Err(Usage(format!(
                    "--min-plausibility {p}: give a percentage from 0 to 100"
                ))
                .into())
            }
        },
        method: r.run.method,
        model: r.run.model.clone(),
        train: r.run.train.clone(),
        existing: r.existing.clone(),
        seed: r.run.seed,
        json: r.json,
        units_scale: scan.units_scale,
        config: scan.config,
        max_points: scan.max_points,
    })
}

/// Runs the main job.
pub fn run(raw: &RawArrange) -> anyhow::Result<ExitCode> {
    let a = validate(raw)?;
    let progress = Spinner::start();
    let clock = Instant::now();

    // Inputs that can fail fast come first: the model and the training rooms.
    let (model, model_name) = match &a.model {
        Some(p) => (
            Some(Arc::new(HumanModel::load(p)?)),
            p.display().to_string(),
        ),
        None => (None, "embedded".to_string()),
    };
    if a.train.is_some() {
        progress.stage("reading the training rooms");
    }
    let dataset = load_training(a.train.as_deref())?;
    let examples = dataset
        .as_ref()
        .map(place_cloud::evaluation::training_examples)
        .unwrap_or_default();
    progress.stage("fitting the method");
    let mut method = FittedMethod::fit(a.method, model, &examples, a.seed)?;
    method.set_min_plausibility(a.min_plausibility);
    let model_ms = ms(clock);

    let settings = ScanSettings {
        config: a.config,
        catalogue: a.catalogue.clone(),
        units_scale: a.units_scale,
        max_points: a.max_points,
    };
    let scan = prepare_scan(
        &a.source,
        &a.objects,
        a.existing.as_deref(),
        &settings,
        &progress,
    )?;
    progress.stage("placing: imagined people and Gibbs sampling");
    let mut result = scan.arrange(&method, a.seed, &model_name)?;
    result
        .report
        .timings_ms
        .0
        .insert(0, ("model".into(), model_ms));

    let mut written = Vec::new();
    if let Some(dir) = &a.out {
        progress.stage("drawing and writing");
        let settings = OutputSettings {
            pictures: a.pictures,
            ..OutputSettings::default()
        };
        written = write_outputs(dir, &scan, &result, &settings).map_err(|source| Internal {
            what: format!("writing the results to {}", dir.display()),
            source,
        })?;
    }
    drop(progress);
    if a.json {
        let json =
            serde_json::to_string_pretty(&result.report).context("serialising the arrangement")?;
        println!("{json}");
    } else {
        let out = a.out.as_deref().map(|d| (d, written.as_slice()));
        print!("{}", arrange_text::render(&result.report, out));
    }
    Ok(ExitCode::SUCCESS)
}
