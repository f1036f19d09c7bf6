//! `place-cloud inspect`: read a scan, perceive it (gravity, surfaces, voxels), count
//! feasible candidates for the requested objects, then print text or JSON and, with
//! `--out`, write the coloured-surfaces PLY and `inspect.json`. Everything is computed
//! before anything is written, so a failure leaves no output file.

use super::args::InspectArgs;
use super::progress::Spinner;
use super::{inspect_text, Internal, Usage};
use anyhow::Context;
use place_cloud::atomic::{check_replaceable, FolderKind, StagedDir};
use place_cloud::cloud::{self, PointCloud, ReadOptions, ScanSource, Units};
use place_cloud::objects::{Catalogue, ObjectRequest};
use place_cloud::report::{
    color_surfaces, write_surfaces_ply, CandidateCount, FrameJson, InspectReport, ScanJson,
    SceneFields, Timings, INSPECT_FORMAT,
};
use place_cloud::Progress as _;
use place_cloud::{Perception, Scene};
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
    let mut timings = Timings::default();

    progress.stage("reading the scan");
    let clock = Instant::now();
    let raw = read(&a.source, a.units_scale, a.max_points)?;
    timings.push("read", ms(clock));

    progress.stage("perceiving: down-sampling, normals, gravity, surfaces, voxels");
    let scene = Perception::new(&a.config)
        .run(&raw)
        .with_context(|| scan_path(&a.source).display().to_string())?;
    for (stage, t) in &scene.timings_ms {
        timings.push(stage, *t);
    }

    progress.stage("placement candidates");
    let clock = Instant::now();
    let candidates = count_candidates(&scene, &a.objects, &a.catalogue)?;
    if !a.objects.is_empty() {
        timings.push("candidates", ms(clock));
    }

    // Everything the outputs need, before any file is touched.
    let colored = a.out.as_ref().map(|_| {
        progress.stage("colouring surfaces");
        let mut canonical = raw.clone();
        canonical.transform(&scene.frame.canonical_from_sensor);
        color_surfaces(&canonical, &scene.surfaces)
    });
    let report = InspectReport {
        format: INSPECT_FORMAT.into(),
        scan: ScanJson::of(&raw, &scene, a.units_scale.unwrap_or(1.0)),
        seed: a.config.seed,
        frame: FrameJson::of(&scene),
        scene: SceneFields::of(&scene),
        candidates,
        warnings: scene.frame.warnings.clone(),
        timings_ms: timings,
    };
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

/// Milliseconds since `since`.
pub(super) fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// The file a scan source names (the depth PNG for RGB-D frames).
pub(super) fn scan_path(source: &ScanSource) -> &Path {
    match source {
        ScanSource::File(p) => p,
        ScanSource::Rgbd { depth, .. } => depth,
    }
}

/// Reads the scan; `units_scale` 0.001 (`--units mm`) scales millimetres to metres.
pub(super) fn read(
    source: &ScanSource,
    units_scale: Option<f64>,
    max_points: usize,
) -> anyhow::Result<PointCloud> {
    let units = match units_scale {
        Some(_) => {
            if matches!(source, ScanSource::Rgbd { .. }) {
                return Err(Usage(
                    "--units does not apply to a depth PNG: give its depth units per metre with \
                     --depth-scale N (Open3D's meaning; 1000 for millimetres, the default)"
                        .into(),
                )
                .into());
            }
            Units::Millimetres
        }
        None => Units::Metres,
    };
    Ok(cloud::read_scan_with(
        source,
        &ReadOptions { units, max_points },
    )?)
}

/// Feasible candidates per requested category and surface (the library's
/// [`place_cloud::report::count_candidates`]).
fn count_candidates(
    scene: &Scene,
    objects: &[ObjectRequest],
    catalogue: &Catalogue,
) -> anyhow::Result<Vec<CandidateCount>> {
    Ok(place_cloud::report::count_candidates(
        scene, objects, catalogue,
    )?)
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
