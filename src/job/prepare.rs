//! The one path every scan takes before placement: read ([`read_source`]), perceive
//! ([`perceive`]) and find the feasible candidates of each category ([`candidates`]).
//! The main job, `batch`, `rate export` ([`prepare_scan`], [`prepare_cloud`]), the
//! benchmark's rooms and `inspect` all go through it.

use super::read_existing;
use crate::cloud::{read_scan_with, PointCloud, ReadOptions, ScanSource, Units};
use crate::math::Vector3;
use crate::objects::{
    find_sized_candidates, CandidateSet, CandidateSettings, Catalogue, Category, ObjectRequest,
};
use crate::placement::{PlacedObject, RoomContext};
use crate::report::{
    candidate_counts, FrameJson, InspectReport, ScanJson, SceneFields, Timings, INSPECT_FORMAT,
};
use crate::{Error, Perception, PerceptionConfig, Result, Scene};
use std::path::Path;
use std::time::Instant;

/// The progress stage of perception.
pub const PERCEIVING: &str = "perceiving: down-sampling, normals, gravity, surfaces, voxels";
/// The progress stage of the candidates.
pub const CANDIDATES: &str = "placement candidates";

/// How a scan is read and perceived.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanSettings {
    /// Perception (down-sampling 0.02 m, seed 0, gravity hint none by default).
    pub config: PerceptionConfig,
    /// Object sizes.
    pub catalogue: Catalogue,
    /// 0.001 when the file's coordinates are millimetres; None for metres.
    pub units_scale: Option<f64>,
    /// Most points the scan may declare (`--max-points`, default
    /// [`crate::cloud::DEFAULT_MAX_POINTS`]).
    pub max_points: usize,
}

impl Default for ScanSettings {
    fn default() -> Self {
        ScanSettings {
            config: PerceptionConfig::default(),
            catalogue: Catalogue::default(),
            units_scale: None,
            max_points: crate::cloud::DEFAULT_MAX_POINTS,
        }
    }
}

impl ScanSettings {
    /// An error naming the bad setting, or Ok: a valid perception config
    /// ([`PerceptionConfig::validate`]), `max_points` at least 1, `units_scale`
    /// finite and > 0.
    pub fn validate(&self) -> Result<()> {
        self.config.validate()?;
        if self.max_points == 0 {
            return Err(Error::invalid("max_points", "must be at least 1, got 0"));
        }
        if let Some(u) = self.units_scale {
            if !(u.is_finite() && u > 0.0) {
                return Err(Error::invalid(
                    "units_scale",
                    format!("must be finite and > 0, got {u}"),
                ));
            }
        }
        Ok(())
    }
}

/// A scan read, perceived, with its placement candidates: ready for any method.
#[derive(Debug)]
pub struct PreparedScan {
    /// What was read.
    pub source: ScanSource,
    /// The raw cloud, sensor frame, metres.
    pub raw: PointCloud,
    /// The perceived scene and candidates; `name` is the scan's file name.
    pub room: RoomContext,
    /// Objects already in the scene (`--existing`), canonical frame.
    pub given: Vec<PlacedObject>,
    /// The requested objects.
    pub request: Vec<ObjectRequest>,
    /// Per requested instance (request order): its box size, metres.
    pub sizes: Vec<Vector3>,
    /// Scale applied to the file's coordinates (1 for metres).
    pub units_scale: f64,
    /// Milliseconds per stage so far (read, perception, candidates).
    pub timings: Timings,
}

/// Reads `source`, perceives it and finds the candidates of every requested
/// category ([`prepare_cloud`] after reading). `existing` is an `--existing` file;
/// `progress` hears each stage's name as it starts (for a progress line).
pub fn prepare_scan(
    source: &ScanSource,
    request: &[ObjectRequest],
    existing: Option<&Path>,
    settings: &ScanSettings,
    progress: &dyn crate::Progress,
) -> Result<PreparedScan> {
    settings.validate()?;
    let path = source.path().to_path_buf();
    progress.stage("reading the scan");
    let clock = Instant::now();
    let raw = read_source(source, settings.units_scale, settings.max_points)?;
    let read_ms = ms(clock);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string());
    let mut scan = prepare_cloud(raw, &name, request, existing, settings, progress)?;
    scan.source = source.clone();
    let mut timings = Timings::default();
    timings.push("read", read_ms);
    timings.0.append(&mut scan.timings.0);
    scan.timings = timings;
    Ok(scan)
}

/// [`prepare_scan`] for a cloud already in memory (sensor frame, metres, finite
/// points; e.g. from Python): perceives it and finds the candidates. `name` names
/// the scan in errors and the room; `settings.units_scale` is only recorded, the
/// cloud is not scaled.
pub fn prepare_cloud(
    raw: PointCloud,
    name: &str,
    request: &[ObjectRequest],
    existing: Option<&Path>,
    settings: &ScanSettings,
    progress: &dyn crate::Progress,
) -> Result<PreparedScan> {
    settings.validate()?;
    let mut timings = Timings::default();
    let path = raw.provenance.path.clone();
    progress.stage(PERCEIVING);
    let scene = perceive(&raw, &settings.config, name)?;
    for (step, t) in &scene.timings_ms {
        timings.push(step, *t);
    }
    let given = match existing {
        Some(p) => read_existing(p, &scene.frame.canonical_from_sensor, &settings.catalogue)?,
        None => Vec::new(),
    };

    progress.stage(CANDIDATES);
    let clock = Instant::now();
    let mut sized: Vec<(Category, Vector3)> = Vec::new();
    for r in request {
        if !sized.iter().any(|(c, _)| *c == r.category) {
            sized.push((r.category, settings.catalogue.size_of(r)));
        }
    }
    let candidate_sets = candidates(&scene, &sized)?;
    timings.push("candidates", ms(clock));
    let room = RoomContext {
        name: name.to_string(),
        scene,
        candidate_sets,
    };
    let sizes = request
        .iter()
        .flat_map(|r| {
            let s = r
                .size
                .or_else(|| room.candidates(r.category).map(|c| c.size))
                .unwrap_or_default();
            std::iter::repeat_n(s, r.count)
        })
        .collect();
    Ok(PreparedScan {
        source: ScanSource::File(path),
        raw,
        room,
        given,
        request: request.to_vec(),
        sizes,
        units_scale: settings.units_scale.unwrap_or(1.0),
        timings,
    })
}

/// Reads `source`; `units_scale` (0.001 for `--units mm`) reads the file's coordinates
/// as millimetres. A depth PNG has its own depth scale, so a units scale is an error.
pub fn read_source(
    source: &ScanSource,
    units_scale: Option<f64>,
    max_points: usize,
) -> Result<PointCloud> {
    let units = match units_scale {
        Some(_) if matches!(source, ScanSource::Rgbd { .. }) => {
            return Err(Error::invalid(
                "units",
                "--units does not apply to a depth PNG: give its depth units per metre with \
                 --depth-scale N (Open3D's meaning; 1000 for millimetres, the default)",
            ))
        }
        Some(_) => Units::Millimetres,
        None => Units::Metres,
    };
    read_scan_with(source, &ReadOptions { units, max_points })
}

/// Perceives `raw` (SPEC 3); an error names the cloud's file, or `name` for a cloud
/// from memory.
pub fn perceive(raw: &PointCloud, config: &PerceptionConfig, name: &str) -> Result<Scene> {
    let path = &raw.provenance.path;
    Perception::new(config)?.run(raw).map_err(|e| {
        e.in_file(if path.as_os_str().is_empty() {
            Path::new(name)
        } else {
            path
        })
    })
}

/// The feasible candidates of each (category, box size) in `scene` (SPEC 3.6, default
/// [`CandidateSettings`]).
pub fn candidates(scene: &Scene, sized: &[(Category, Vector3)]) -> Result<Vec<CandidateSet>> {
    find_sized_candidates(
        &scene.surfaces,
        &scene.voxels,
        sized,
        &CandidateSettings::default(),
    )
}

/// Milliseconds since `since`.
pub fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// `place-cloud inspect`'s report of `raw` (sensor frame, metres): perceived with
/// `settings.config`, and the feasible candidates per category of `objects`, counted
/// per surface. `name` names the cloud in errors; `read_ms` is the time reading took.
/// Also gives the perceived scene.
pub fn inspect_scan(
    raw: &PointCloud,
    name: &str,
    read_ms: f64,
    objects: &[ObjectRequest],
    settings: &ScanSettings,
    progress: &dyn crate::Progress,
) -> Result<(Scene, InspectReport)> {
    settings.validate()?;
    let mut timings = Timings::default();
    timings.push("read", read_ms);
    progress.stage(PERCEIVING);
    let scene = perceive(raw, &settings.config, name)?;
    for (stage, t) in &scene.timings_ms {
        timings.push(stage, *t);
    }
    progress.stage(CANDIDATES);
    let clock = Instant::now();
    let mut counts = Vec::new();
    if !objects.is_empty() {
        let sized: Vec<_> = objects
            .iter()
            .map(|r| (r.category, settings.catalogue.size_of(r)))
            .collect();
        counts = candidate_counts(&scene, objects, &candidates(&scene, &sized)?);
        timings.push("candidates", ms(clock));
    }
    let report = InspectReport {
        format: INSPECT_FORMAT.into(),
        scan: ScanJson::of(raw, &scene, settings.units_scale.unwrap_or(1.0)),
        seed: settings.config.seed,
        frame: FrameJson::of(&scene),
        scene: SceneFields::of(&scene),
        candidates: counts,
        warnings: scene.frame.warnings.clone(),
        timings_ms: timings,
    };
    Ok((scene, report))
}
