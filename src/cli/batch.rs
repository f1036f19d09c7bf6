//! `place-cloud batch DIR|LIST --objects LIST --out OUT`: the main job on many scans,
//! in parallel across scans, resumable (complete outputs are skipped) and shardable
//! across machines. A bad scan is reported and the others go on; the exit status is
//! 2 when any scan failed.

use super::args::{check_method, check_out_dir, parse_objects, validate_scan_flags, RawBatch};
use super::progress::Bar;
use super::train::load_training;
use super::{Internal, Usage};
use anyhow::Context;
use place_cloud::job::{
    list_batch, run_batch, summary_csv, BatchSettings, FittedMethod, OutputSettings, ScanDefaults,
    ScanOutcome, Shard,
};
use place_cloud::job::{BatchSummary, BATCH_SUMMARY_FORMAT};
use place_cloud::model::HumanModel;
use place_cloud::Progress as _;
use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;

/// Runs `batch`.
pub fn run(raw: &RawBatch) -> anyhow::Result<ExitCode> {
    if raw.scan_flags.color.is_some() {
        return Err(Usage(
            "--color names one frame's colour image: a frame set pairs colour by file stem, \
             and a manifest line takes its own --color"
                .into(),
        )
        .into());
    }
    let request = match &raw.objects {
        Some(list) => parse_objects(list)?,
        None => Vec::new(),
    };
    check_method(raw.run.method, raw.run.train.as_deref())?;
    let shard = match &raw.shard {
        Some(s) => Shard::parse(s).map_err(|e| Usage(format!("--shard: {e}")))?,
        None => Shard::default(),
    };
    if raw.jobs == Some(0) {
        return Err(Usage("--jobs 0: give at least 1".into()).into());
    }
    check_out_dir(Some(&raw.out))?;
    let flags = validate_scan_flags(raw.run.seed, &raw.scan_flags)?;
    let scan_settings = flags.scan_settings();
    let defaults = ScanDefaults {
        settings: scan_settings.clone(),
        intrinsics: flags.intrinsics,
        color: None,
        depth: flags.depth,
        has_objects: raw.objects.is_some(),
    };
    if !raw.scans.is_file() && raw.objects.is_none() {
        return Err(Usage(format!(
            "{}: --objects LIST is needed (only a manifest's lines can carry their own)",
            raw.scans.display()
        ))
        .into());
    }
    let all = list_batch(&raw.scans, &defaults)?;
    let total = all.len();
    let scans = shard.select(all);

    let (model, model_name) = match &raw.run.model {
        Some(p) => (
            Some(Arc::new(HumanModel::load(p)?)),
            p.display().to_string(),
        ),
        None => (None, "embedded".to_string()),
    };
    let dataset = load_training(raw.run.train.as_deref())?;
    let examples = dataset
        .as_ref()
        .map(place_cloud::evaluation::training_examples)
        .unwrap_or_default();
    let method = FittedMethod::fit(raw.run.method, model, &examples, raw.run.seed)?;
    let settings = BatchSettings {
        request: &request,
        scan: scan_settings,
        method: &method,
        model_name: &model_name,
        seed: raw.run.seed,
        outputs: OutputSettings {
            pictures: !raw.no_pictures,
            cloud: true,
        },
        force: raw.force,
    };
    std::fs::create_dir_all(&raw.out)
        .map_err(|e| place_cloud::Error::io(&raw.out, e))
        .map_err(|source| Internal {
            what: format!("creating the output folder {}", raw.out.display()),
            source,
        })?;

    let bar = Bar::new(
        scans.len() as u64,
        "scans [{bar:30}] {pos}/{len} {elapsed} eta {eta}",
        "",
    );
    let report_failure = |o: &ScanOutcome| {
        if let Some(e) = &o.error {
            bar.println(&format!("place-cloud: batch: {}: {e}", o.scan));
        }
        bar.advance(1);
    };
    let threads = raw.jobs.unwrap_or(0);
    let outcomes = run_batch(&scans, &raw.out, &settings, threads, &report_failure)?;
    bar.finish();

    let (stem, label) = if shard.count > 1 {
        (
            format!("summary-{}-of-{}", shard.index, shard.count),
            format!(
                "shard {}/{} ({} of {total} scans)",
                shard.index,
                shard.count,
                scans.len()
            ),
        )
    } else {
        ("summary".to_string(), format!("{total} scans"))
    };
    write_summary(&raw.out, &stem, raw, &request, &shard, &outcomes)?;
    let count = |s: &str| outcomes.iter().filter(|o| o.status == s).count();
    let (done, skipped, failed) = (count("done"), count("skipped"), count("failed"));
    let placed: usize = outcomes.iter().map(|o| o.placed).sum();
    let unplaced: usize = outcomes.iter().map(|o| o.unplaced.len()).sum();
    println!(
        "{label}: {done} done, {skipped} skipped (complete), {failed} failed; \
         {placed} objects placed, {unplaced} unplaced"
    );
    for o in outcomes.iter().filter(|o| o.status == "failed") {
        println!("  failed: {}: {}", o.scan, o.error.as_deref().unwrap_or(""));
    }
    println!(
        "summary: {}",
        raw.out.join(format!("{stem}.json")).display()
    );
    Ok(if failed > 0 {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    })
}

/// Writes the batch summary, JSON and CSV.
fn write_summary(
    out: &Path,
    stem: &str,
    raw: &RawBatch,
    request: &[place_cloud::objects::ObjectRequest],
    shard: &Shard,
    outcomes: &[ScanOutcome],
) -> anyhow::Result<()> {
    let count = |s: &str| outcomes.iter().filter(|o| o.status == s).count();
    let summary = BatchSummary {
        format: BATCH_SUMMARY_FORMAT,
        method: raw.run.method.name(),
        seed: raw.run.seed,
        objects: request
            .iter()
            .map(|r| format!("{}:{}", r.category.name(), r.count))
            .collect(),
        shard: [shard.index, shard.count],
        scans: outcomes.len(),
        done: count("done"),
        skipped: count("skipped"),
        failed: count("failed"),
        outcomes,
    };
    let json = serde_json::to_string_pretty(&summary).context("serialising the summary")?;
    let csv = summary_csv(outcomes);
    let internal = |what: String| move |source| Internal { what, source };
    let j = place_cloud::atomic_write::stage(&out.join(format!("{stem}.json")), |w| {
        w.write_all(json.as_bytes())?;
        w.write_all(b"\n")
    })
    .map_err(internal(format!(
        "writing the summary in {}",
        out.display()
    )))?;
    let c = place_cloud::atomic_write::stage(&out.join(format!("{stem}.csv")), |w| {
        w.write_all(csv.as_bytes())
    })
    .map_err(internal(format!(
        "writing the summary in {}",
        out.display()
    )))?;
    place_cloud::atomic_write::commit(vec![c, j]).map_err(internal(format!(
        "writing the summary in {}",
        out.display()
    )))?;
    Ok(())
}
