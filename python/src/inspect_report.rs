//! The inspect report of a cloud in memory, as `place-cloud inspect --json` builds
//! it from a file (the CLI's `src/cli/inspect.rs`): scan facts, frame, surfaces and
//! the feasible candidates per requested category.

use place_cloud::cloud::PointCloud;
use place_cloud::job::ScanSettings;
use place_cloud::objects::ObjectRequest;
use place_cloud::report::{
    FrameJson, InspectReport, ScanJson, SceneFields, Timings, INSPECT_FORMAT,
};
use place_cloud::Perception;
use std::path::Path;
use std::time::Instant;

/// Perceives `raw` and counts candidates; `name` names it in errors, `read_ms` is
/// the time its conversion took.
pub fn inspect(
    raw: &PointCloud,
    name: &str,
    read_ms: f64,
    objects: &[ObjectRequest],
    settings: &ScanSettings,
) -> place_cloud::Result<InspectReport> {
    let mut timings = Timings::default();
    timings.push("read", read_ms); // already rounded
    let scene = Perception::new(&settings.config)
        .run(raw)
        .map_err(|e| e.in_file(Path::new(name)))?;
    for (stage, t) in &scene.timings_ms {
        timings.push(stage, *t);
    }
    let clock = Instant::now();
    let candidates = place_cloud::report::count_candidates(&scene, objects, &settings.catalogue)?;
    if !objects.is_empty() {
        timings.push("candidates", clock.elapsed().as_secs_f64() * 1e3);
    }
    Ok(InspectReport {
        format: INSPECT_FORMAT.into(),
        scan: ScanJson::of(raw, &scene, settings.units_scale.unwrap_or(1.0)),
        seed: settings.config.seed,
        frame: FrameJson::of(&scene),
        scene: SceneFields::of(&scene),
        candidates,
        warnings: scene.frame.warnings.clone(),
        timings_ms: timings,
    })
}
