//! One scan through the main job: read and perceive it once ([`prepare_scan`]), then
//! place and explain its objects with a fitted method ([`PreparedScan::arrange`]).

use super::{read_existing, FittedMethod};
use crate::cloud::{read_scan_with, PointCloud, ReadOptions, ScanSource, Units};
use crate::math::Vector3;
use crate::objects::{
    find_sized_candidates, CandidateSettings, Catalogue, Category, ObjectRequest,
};
use crate::placement::{Arrangement, Explanation};
use crate::placement::{Outcome, PlacedObject, PlacementTask, RoomContext};
use crate::report::{
    p3, pose_sensor, r4, ArrangementReport, HumanJson, ObjectJson, PoseJson, ScanJson, SceneFields,
    Timings, ARRANGEMENT_FORMAT,
};
use crate::{Error, Perception, PerceptionConfig, Result};
use std::path::Path;
use std::time::Instant;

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

/// One method's result on a prepared scan.
#[derive(Debug, Clone)]
pub struct JobResult {
    /// The placements, their explanations and distributions.
    pub arrangement: Arrangement,
    /// arrangement.json's content (SPEC 6).
    pub report: ArrangementReport,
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
    let path = source.path().to_path_buf();
    progress.stage("reading the scan");
    let clock = Instant::now();
    let units = match settings.units_scale {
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
    let raw = read_scan_with(
        source,
        &ReadOptions {
            units,
            max_points: settings.max_points,
        },
    )?;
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
    let mut timings = Timings::default();
    let path = raw.provenance.path.clone();
    progress.stage("perceiving: down-sampling, normals, gravity, surfaces, voxels");
    let scene = Perception::new(&settings.config).run(&raw).map_err(|e| {
        e.in_file(if path.as_os_str().is_empty() {
            Path::new(name)
        } else {
            &path
        })
    })?;
    for (step, t) in &scene.timings_ms {
        timings.push(step, *t);
    }
    let given = match existing {
        Some(p) => read_existing(p, &scene.frame.canonical_from_sensor, &settings.catalogue)?,
        None => Vec::new(),
    };

    progress.stage("placement candidates");
    let clock = Instant::now();
    let mut sized: Vec<(Category, Vector3)> = Vec::new();
    for r in request {
        if !sized.iter().any(|(c, _)| *c == r.category) {
            sized.push((r.category, settings.catalogue.size_of(r)));
        }
    }
    let candidate_sets = find_sized_candidates(
        &scene.surfaces,
        &scene.voxels,
        &sized,
        &CandidateSettings::default(),
    )?;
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

impl PreparedScan {
    /// The placement task: the room, the given objects, the request.
    pub fn task(&self) -> PlacementTask<'_> {
        PlacementTask {
            room: &self.room,
            given: &self.given,
            request: &self.request,
        }
    }

    /// Places and explains the objects with `method`; `seed` seeds the method's one
    /// RNG stream (`arrange`, 0); `model_name` is recorded in the report.
    pub fn arrange(&self, method: &FittedMethod, seed: u64, model_name: &str) -> Result<JobResult> {
        let mut rng = crate::rng::stream(seed, "arrange", 0);
        let arrangement = method.arrange(&self.task(), &mut rng)?;
        let mut timings = self.timings.clone();
        for (name, t) in &arrangement.timings_ms {
            timings.push(name, *t);
        }
        let report = self.report(
            method.method().name(),
            seed,
            model_name,
            &arrangement,
            timings,
        );
        Ok(JobResult {
            arrangement,
            report,
        })
    }

    fn report(
        &self,
        method: &str,
        seed: u64,
        model_name: &str,
        arr: &Arrangement,
        timings: Timings,
    ) -> ArrangementReport {
        let scene = &self.room.scene;
        let c_from_s = &scene.frame.canonical_from_sensor;
        let names: Vec<Option<String>> = self
            .request
            .iter()
            .flat_map(|r| std::iter::repeat_n(r.name.clone(), r.count))
            .collect();
        let objects = arr
            .placements
            .iter()
            .zip(&arr.explanations)
            .zip(&self.sizes)
            .enumerate()
            .map(|(k, ((p, e), size))| {
                let size = [size.x, size.y, size.z].map(|v| r4(v as f64));
                let mut o = ObjectJson {
                    category: p.category.name().into(),
                    name: names.get(k).cloned().flatten(),
                    instance: p.instance,
                    placed: false,
                    position: None,
                    yaw: None,
                    size,
                    pose_sensor: None,
                    surface: None,
                    confidence: None,
                    sample_share: None,
                    plausibility: None,
                    human: None,
                    reason: None,
                };
                match &p.outcome {
                    Outcome::Placed {
                        position,
                        yaw,
                        surface,
                        confidence,
                    } => {
                        o.placed = true;
                        o.position = Some(p3(position));
                        o.yaw = Some(r4(*yaw as f64));
                        o.pose_sensor = Some(pose_sensor(c_from_s, position, *yaw));
                        o.surface = Some(*surface);
                        o.confidence = Some(r4(*confidence as f64));
                        o.sample_share = o.confidence;
                        o.plausibility = arr
                            .plausibility
                            .get(k)
                            .copied()
                            .flatten()
                            .map(|v| r4(v as f64));
                        o.human = e.as_ref().map(human_json);
                    }
                    Outcome::Unplaced { reason } => o.reason = Some(reason.clone()),
                }
                o
            })
            .collect();
        let total: u64 = arr.poses.iter().map(|p| p.count).sum::<u64>().max(1);
        let poses = arr
            .poses
            .iter()
            .map(|u| PoseJson {
                human: HumanJson {
                    kind: u.pose.kind.name().into(),
                    activity: u.activity.name().into(),
                    root: p3(&u.pose.root),
                    yaw: r4(u.pose.yaw as f64),
                    share: None,
                },
                usage: r4(u.count as f64 / total as f64),
                joints: u.pose.skeleton.joints.iter().map(p3).collect(),
            })
            .collect();
        ArrangementReport {
            format: ARRANGEMENT_FORMAT.into(),
            conventions: Default::default(),
            scan: ScanJson::of(&self.raw, scene, self.units_scale),
            method: method.into(),
            seed,
            model: model_name.into(),
            scene: SceneFields::of(scene),
            objects,
            poses,
            pose_candidates: arr.pose_candidates,
            warnings: scene
                .frame
                .warnings
                .iter()
                .chain(&arr.warnings)
                .cloned()
                .collect(),
            timings_ms: timings,
        }
    }
}

fn human_json(e: &Explanation) -> HumanJson {
    HumanJson {
        kind: e.kind.name().into(),
        activity: e.activity.name().into(),
        root: p3(&e.root),
        yaw: r4(e.yaw as f64),
        share: Some(r4(e.share as f64)),
    }
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
