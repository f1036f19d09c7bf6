//! `place-cloud rate export|summarize`: blind rating sheets (the paper's Table 2).
//! `export` runs each method on each scan and writes one self-contained HTML sheet
//! per scan with the arrangements under shuffled letters, the key apart; `summarize`
//! un-blinds the raters' CSVs into Table 2. The work is [`place_cloud::rating`]'s.

use super::args::{
    check_out_dir, parse_objects, validate_scan_flags, RawRate, RawScanFlags, ScanFlags,
};
use super::progress::Spinner;
use super::{Internal, Usage};
use anyhow::Context;
use place_cloud::atomic_write::{check_replaceable, FolderKind, StagedDir};
use place_cloud::job::setting_flags::as_flag;
use place_cloud::job::{
    export_sheets, is_frame_set, list_batch, write_export, BatchScan, Export, FittedMethod,
    ScanDefaults, ScanSettings,
};
use place_cloud::objects::ObjectRequest;
use place_cloud::placement::{method, Method};
use place_cloud::rating::{self, RatingKey};
use place_cloud::Progress as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// `rate export --out`'s folder, for [`StagedDir`].
const SHEET_FOLDER: FolderKind = FolderKind {
    what: "rate export",
    marker: rating::KEY_FILE,
    files: &["*.html", "README.txt"],
};

/// Runs `rate`.
pub fn run(raw: &RawRate) -> anyhow::Result<ExitCode> {
    match raw {
        RawRate::Export {
            scans,
            manifest,
            objects,
            methods,
            train,
            out,
            seed,
            scan_flags,
        } => export(
            scans,
            manifest.as_deref(),
            objects.as_deref(),
            methods,
            train.as_deref(),
            out,
            *seed,
            scan_flags,
        ),
        RawRate::Summarize {
            sheet,
            ratings,
            json,
        } => summarize(sheet, ratings, *json),
    }
}

fn is_scan(p: &Path) -> bool {
    p.extension()
        .map(|e| {
            matches!(
                e.to_string_lossy().to_ascii_lowercase().as_str(),
                "ply" | "pcd"
            )
        })
        .unwrap_or(false)
}

/// Expands `--scans` and `--manifest`: files as they are, folders to their scans,
/// frame sets to their frames, @FILE lists and the manifest to their lines.
fn expand_scans(
    given: &[PathBuf],
    manifest: Option<&Path>,
    flags: &ScanFlags,
    settings: &ScanSettings,
) -> anyhow::Result<Vec<BatchScan>> {
    let defaults = ScanDefaults {
        settings: settings.clone(),
        intrinsics: flags.intrinsics.clone(),
        color: flags.color.clone(),
        depth: flags.depth,
        has_objects: true,
    };
    let mut out = Vec::new();
    let mut lists: Vec<PathBuf> = manifest.map(Path::to_path_buf).into_iter().collect();
    for g in given {
        let text = g.to_string_lossy();
        if let Some(list) = text.strip_prefix('@') {
            lists.push(PathBuf::from(list));
        } else if g.is_dir() && is_frame_set(g) {
            out.extend(list_batch(g, &defaults)?);
        } else if g.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(g)
                .map_err(|e| Usage(format!("--scans {}: {e}", g.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && is_scan(p))
                .collect();
            found.sort();
            if found.is_empty() {
                return Err(Usage(format!(
                    "--scans {}: no .ply or .pcd file in it",
                    g.display()
                ))
                .into());
            }
            for p in found {
                out.push(one_scan(&p, flags)?);
            }
        } else {
            if !g.is_file() {
                return Err(Usage(format!("--scans: {} is not a file", g.display())).into());
            }
            out.push(one_scan(g, flags)?);
        }
    }
    for list in lists {
        if !list.exists() {
            return Err(Usage(format!("{}: no such manifest file", list.display())).into());
        }
        // A regular file only (FIFOs, devices and folders refused, unopened).
        place_cloud::input_file::regular_file_len(&list).map_err(|e| Usage(e.to_string()))?;
        out.extend(list_batch(&list, &defaults)?);
    }
    Ok(out)
}

/// A scan named on the command line, read with the command line's flags.
fn one_scan(p: &Path, flags: &ScanFlags) -> anyhow::Result<BatchScan> {
    let source = flags.source(p)?;
    Ok(BatchScan {
        path: p.to_path_buf(),
        name: p.display().to_string(),
        source,
        request: None,
        settings: None,
    })
}

/// Parses `--methods` and checks that --train is there when one needs it.
fn parse_methods(list: &str, train: Option<&Path>) -> anyhow::Result<Vec<Method>> {
    let methods = Method::parse_list(list).map_err(|e| Usage(format!("--methods: {e}")))?;
    method::check_training(&methods, train.is_some())
        .map_err(|e| Usage(as_flag("--methods", &e)))?;
    Ok(methods)
}

#[allow(clippy::too_many_arguments)]
fn export(
    scans: &[PathBuf],
    manifest: Option<&Path>,
    objects: Option<&str>,
    methods: &str,
    train: Option<&Path>,
    out: &Path,
    seed: u64,
    scan_flags: &RawScanFlags,
) -> anyhow::Result<ExitCode> {
    let methods = parse_methods(methods, train)?;
    let request = objects.map(parse_objects).transpose()?;
    check_out_dir(Some(out))?;
    // Refused before any work: the folder is replaced as a whole.
    check_replaceable(out, &SHEET_FOLDER).map_err(|e| Usage(format!("--out {e}")))?;
    let flags = validate_scan_flags(seed, scan_flags)?;
    let settings = flags.scan_settings();
    let scans = expand_scans(scans, manifest, &flags, &settings)?;
    // Each sheet's objects: its manifest line's, else --objects.
    let requests: Vec<Vec<ObjectRequest>> = scans
        .iter()
        .map(|s| match (&s.request, &request) {
            (Some(own), _) => Ok(own.clone()),
            (None, Some(all)) => Ok(all.clone()),
            (None, None) => Err(Usage(format!(
                "{}: no objects to place: give them on its manifest line or with --objects",
                s.name
            ))),
        })
        .collect::<Result<_, _>>()?;
    let clock = Instant::now();
    let progress = Spinner::start();

    if train.is_some() {
        progress.stage("reading the training rooms");
    }
    let dataset = super::train::load_training(train)?;
    let examples = dataset
        .as_ref()
        .map(place_cloud::evaluation::training_examples)
        .unwrap_or_default();
    let mut fitted = Vec::new();
    for m in &methods {
        progress.stage(&format!("fitting {m}"));
        fitted.push(FittedMethod::fit(*m, None, &examples, seed)?);
    }

    let done = export_sheets(&scans, &requests, &fitted, &settings, seed, &progress);
    for (name, objects) in &done.made {
        eprintln!(
            "{name}: {} arrangements of {objects} objects",
            methods.len()
        );
    }
    for (shown, why) in &done.failed {
        if why.contains(shown.as_str()) {
            eprintln!("place-cloud: rate export: {why}");
        } else {
            eprintln!("place-cloud: rate export: {shown}: {why}");
        }
    }
    let Export {
        sheets,
        key,
        failed,
        ..
    } = done;
    if sheets.is_empty() {
        return Err(Usage(format!(
            "no scan could be arranged, so no sheet was written: {}",
            failed
                .iter()
                .map(|(_, why)| why.as_str())
                .collect::<Vec<_>>()
                .join("; ")
        ))
        .into());
    }
    progress.stage("writing the sheets");
    // The sheet folder is written whole beside OUT and swapped in.
    let internal = |source| Internal {
        what: format!("writing the sheets to {}", out.display()),
        source,
    };
    let staged = StagedDir::create(out, &SHEET_FOLDER).map_err(internal)?;
    write_export(staged.path(), &sheets, &key).map_err(internal)?;
    staged.commit().map_err(internal)?;
    drop(progress);
    for (file, html) in &sheets {
        println!(
            "{} ({:.0} kB)",
            out.join(file).display(),
            html.len() as f64 / 1e3
        );
    }
    println!("{}", out.join("README.txt").display());
    println!(
        "{} (the key: which letter is which method; keep it from the raters)",
        out.join(rating::KEY_FILE).display()
    );
    println!(
        "{} sheet(s), {} method(s) each, in {:.1} s",
        sheets.len(),
        methods.len(),
        clock.elapsed().as_secs_f64()
    );
    for (scan, why) in &failed {
        println!("  failed: {scan}: {why}");
    }
    Ok(if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}

fn summarize(sheet: &Path, ratings: &[PathBuf], json: bool) -> anyhow::Result<ExitCode> {
    let key = RatingKey::load(sheet)?;
    let files = ratings
        .iter()
        .map(|p| rating::read_ratings(p))
        .collect::<place_cloud::Result<Vec<_>>>()?;
    let table = rating::summarize(&key, &files)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&table).context("serialising Table 2")?
        );
    } else {
        print!("{}", rating::render_table(&table));
    }
    Ok(ExitCode::SUCCESS)
}
