//! `place-cloud calibrate BENCH --out FILE [--model M]` (hidden): the scores of a
//! benchmark's labelled placements under a model, from which each placement's
//! plausibility is a percentile. `scripts/train_default_model.sh` writes the embedded
//! one, `src/model/default_calibration.json`.

use super::args::RawCalibrate;
use super::train::load_training;
use anyhow::Context as _;
use place_cloud::evaluation::training_examples;
use place_cloud::model::{calibrate, HumanModel};
use place_cloud::placement::human::training_scenes;
use std::process::ExitCode;

/// Runs `calibrate`.
pub fn run(a: &RawCalibrate) -> anyhow::Result<ExitCode> {
    let model = match &a.model {
        Some(p) => HumanModel::load(p)?,
        None => HumanModel::embedded(),
    };
    let dataset = load_training(Some(&a.bench))?.context("no benchmark")?;
    let scenes = training_scenes(&training_examples(&dataset));
    let source = format!(
        "{} labelled arrangements of {} rooms of {} under the {} model",
        scenes.len(),
        dataset.rooms.len(),
        a.bench.display(),
        a.model
            .as_ref()
            .map_or("embedded".to_string(), |p| p.display().to_string())
    );
    let cal = calibrate(&model, &scenes, &source);
    let text = serde_json::to_string_pretty(&cal)? + "\n";
    place_cloud::atomic_write::write_atomic(&a.out, |w| w.write_all(text.as_bytes()))?;
    let n: usize = cal.scores.values().map(Vec::len).sum();
    println!(
        "{}: {n} placements of {} categories",
        a.out.display(),
        cal.scores.len()
    );
    Ok(ExitCode::SUCCESS)
}
