//! `place-cloud batch DIR|LIST --objects LIST --out OUT`: the main job on many scans,
//! in parallel across scans, resumable (complete outputs are skipped) and shardable
//! across machines. A bad scan is reported and the others go on; the exit status is
//! 2 when any scan failed.

use super::args::{
    check_method, check_out_dir, parse_objects, validate_scan_flags, MethodFlags, RawScanFlags,
};
use super::progress::Bar;
use super::train::load_training;
use super::{Internal, Usage};
use anyhow::Context;
use clap::Args;
use place_cloud::job::{
    list_batch, run_batch, summary_csv, BatchSettings, FittedMethod, OutputSettings, ScanDefaults,
    ScanOutcome, ScanSettings, Shard,
};
use place_cloud::job::{BatchSummary, BATCH_SUMMARY_FORMAT};
use place_cloud::model::HumanModel;
use place_cloud::Progress as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

/// Raw flags of `batch`.
#[derive(Debug, Args)]
#[command(after_help = "\
Examples:
  place-cloud batch scans/ --objects laptop,mouse,book:3 --out results/
  place-cloud batch list.txt --objects @objects.txt --out results/ --jobs 2
  place-cloud batch manifest.txt --out results/     (each line: PATH [--objects LIST] [flags])
  place-cloud batch rgbd/ --objects laptop,book --out results/  (depth/ and color/ frames)
  place-cloud batch scans/ --objects monitor,keyboard --out results/ --shard $SLURM_ARRAY_TASK_ID/8

Each scan gets OUT/<its path, with the extension's dot made _>/ holding arrangement.json,
arrangement.ply and the pictures; OUT/summary.json and OUT/summary.csv (summary-I-of-N.* with
--shard) say what happened to every scan. Re-running skips scans whose arrangement.json is
complete and was made with the same method, model, seed and objects (--force redoes them).
Exit status: 0 when every scan succeeded, 2 when any failed (the others are still done).")]
pub struct RawBatch {
    /// A folder of scans (searched recursively for .ply and .pcd files), an RGB-D frame
    /// set (a folder with depth/ and color/, frames matched by file stem), or a manifest:
    /// one scan per line, `PATH [flags]`, or `depth color` associations (relative to
    /// its folder; # comments).
    #[arg(value_name = "DIR|MANIFEST")]
    pub scans: PathBuf,
    /// Objects to place in every scan: `name[:count]` comma-separated, or @FILE; a
    /// manifest line's own --objects wins.
    #[arg(long, value_name = "LIST")]
    pub objects: Option<String>,
    /// Output folder: one sub-folder per scan, and the summary.
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
    /// Scans run at once [default: the number of cores].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only shard I of N (0-based: scan k of the sorted list belongs to shard k mod N),
    /// for a Slurm array, a Kubernetes indexed job or GNU parallel.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// The method, its model and training rooms, and the seed.
    #[command(flatten)]
    pub run: MethodFlags,
    /// Redo scans whose output is already complete.
    #[arg(long)]
    pub force: bool,
    /// Write only arrangement.json and arrangement.ply, no pictures.
    #[arg(long)]
    pub no_pictures: bool,
    /// Scan flags shared with the main job (--intrinsics for frame sets and depth PNGs).
    #[command(flatten)]
    pub scan_flags: RawScanFlags,
}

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
    let scan_settings = ScanSettings {
        config: flags.config,
        catalogue: flags.catalogue,
        units_scale: flags.units_scale,
        max_points: flags.max_points,
    };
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
