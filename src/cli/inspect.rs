//! `place-cloud inspect`: read a scan, perceive it (gravity, surfaces, voxels), count
//! feasible candidates for the requested objects, then print text or JSON and, with
//! `--out`, write the coloured-surfaces PLY and `inspect.json`. Everything is computed
//! before anything is written, so a failure leaves no output file.

use super::args::InspectArgs;
use super::progress::Spinner;
use super::{inspect_text, Internal, Usage};
use anyhow::Context;
use place_cloud::atomic_write::{check_replaceable, FolderKind, StagedDir};
use place_cloud::cloud::{PointCloud, ScanSource};
use place_cloud::job::{self, ms, ScanSettings};
use place_cloud::report::{color_surfaces, write_surfaces_ply};
use place_cloud::Progress as _;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// `inspect --out`'s folder, for [`StagedDir`].
const INSPECT_FOLDER: FolderKind = FolderKind {
    what: "inspect --out",
    marker: "inspect.json",
    files: &["surfaces.ply"],
};

/// Runs `inspect`.
pub fn run(a: &InspectArgs) -> anyhow::Result<ExitCode> {
    if let Some(out) = &a.out {
        // Refused before any work: the folder is replaced as a whole.
        check_replaceable(out, &INSPECT_FOLDER).map_err(|e| Usage(format!("--out {e}")))?;
    }
    let progress = Spinner::start();
    progress.stage("reading the scan");
    let clock = Instant::now();
    let raw = job::read_source(&a.source, a.units_scale, a.max_points).map_err(units_usage)?;
    let settings = ScanSettings {
        config: a.config,
        catalogue: a.catalogue.clone(),
        units_scale: a.units_scale,
        max_points: a.max_points,
    };
    let name = scan_path(&a.source).display().to_string();
    let (scene, report) =
        job::inspect_scan(&raw, &name, ms(clock), &a.objects, &settings, &progress)?;

    // Everything the outputs need, before any file is touched.
    let colored = a.out.as_ref().map(|_| {
        progress.stage("colouring surfaces");
        let mut canonical = raw.clone();
        canonical.transform(&scene.frame.canonical_from_sensor);
        color_surfaces(&canonical, &scene.surfaces)
    });
    let json = serde_json::to_string_pretty(&report).context("serialising the report")?;

    if let (Some(dir), Some(colored)) = (&a.out, &colored) {
        progress.stage("writing");
        write_outputs(dir, colored, &json)?;
    }
    drop(progress);

    if a.json {
        println!("{json}");
    } else {
        print!("{}", inspect_text::render(&report, a.out.as_deref()));
    }
    Ok(ExitCode::SUCCESS)
}

/// The file a scan source names (the depth PNG for RGB-D frames).
pub(super) fn scan_path(source: &ScanSource) -> &Path {
    match source {
        ScanSource::File(p) => p,
        ScanSource::Rgbd { depth, .. } => depth,
    }
}

/// A `--units` given for a depth PNG is a usage error; other errors are the file's.
fn units_usage(e: place_cloud::Error) -> anyhow::Error {
    match e {
        place_cloud::Error::Invalid { name: "units", .. } => Usage(e.to_string()).into(),
        other => other.into(),
    }
}

/// Writes DIR/surfaces.ply and DIR/inspect.json (last) to a staging folder that
/// then replaces DIR as a whole, so a failed run leaves the previous DIR as it was.
fn write_outputs(dir: &Path, colored: &PointCloud, json: &str) -> anyhow::Result<()> {
    let internal = |source| Internal {
        what: format!("writing the results to {}", dir.display()),
        source,
    };
    let staged = StagedDir::create(dir, &INSPECT_FOLDER).map_err(internal)?;
    write_surfaces_ply(&staged.path().join("surfaces.ply"), colored)
        .map_err(|e| match e {
            // Name the file asked for, not the staging one.
            place_cloud::Error::Io { source, .. } => {
                place_cloud::Error::io(dir.join("surfaces.ply"), source)
            }
            e => e,
        })
        .map_err(internal)?;
    staged
        .write("inspect.json", |w| {
            w.write_all(json.as_bytes())?;
            w.write_all(b"\n")
        })
        .map_err(internal)?;
    staged.commit().map_err(internal)?;
    Ok(())
}
