//! The inspect report of a cloud in memory, as `place-cloud inspect --json` builds
//! it from a file (the CLI's `src/cli/inspect.rs`): scan facts, frame, surfaces and
//! the feasible candidates per requested category.

use place_cloud::cloud::PointCloud;
use place_cloud::job::ScanSettings;
use place_cloud::math::Vector3;
use place_cloud::objects::{find_sized_candidates, CandidateSettings, Category, ObjectRequest};
use place_cloud::report::{
    CandidateCount, FrameJson, InspectReport, ScanJson, SceneFields, SurfaceCount, Timings,
    INSPECT_FORMAT,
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
    let mut candidates = Vec::new();
    if !objects.is_empty() {
        let sized: Vec<(Category, Vector3)> = objects
            .iter()
            .map(|r| (r.category, settings.catalogue.size_of(r)))
            .collect();
        let sets = find_sized_candidates(
            &scene.surfaces,
            &scene.voxels,
            &sized,
            &CandidateSettings::default(),
        )?;
        candidates = objects
            .iter()
            .zip(&sets)
            .map(|(req, set)| CandidateCount {
                category: req.category.name().to_string(),
                count: req.count,
                size: [set.size.x, set.size.y, set.size.z].map(|v| v as f64),
                total: set.candidates.len(),
                per_surface: set
                    .per_surface(&scene.surfaces)
                    .into_iter()
                    .map(|(surface, count)| SurfaceCount { surface, count })
                    .collect(),
            })
            .collect();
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
