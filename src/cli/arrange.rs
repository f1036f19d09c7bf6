//! The main job, `place-cloud SCAN --objects LIST`: read and perceive the scan, place
//! the objects with the chosen method (the DP mixture of imagined people by default),
//! print a table of where each went and who explains it, and with `--out` write
//! `arrangement.json` (SPEC 6) and `arrangement.ply`. Everything is computed before
//! anything is written, and the files appear together or not at all.

use super::args::{check_out_dir, parse_objects, validate_scan, RawArrange};
use super::inspect::{ms, read, scan_path};
use super::progress::Progress;
use super::{arrange_text, Internal, Usage};
use anyhow::Context;
use place_cloud::cloud::{PointCloud, ScanSource};
use place_cloud::evaluation::load_benchmark;
use place_cloud::math::{Point3, Vector3};
use place_cloud::model::HumanModel;
use place_cloud::objects::{
    find_sized_candidates, CandidateSettings, Catalogue, Category, ObjectRequest,
};
use place_cloud::placement::human_context::Arrangement;
use place_cloud::placement::{
    self, Example, HumanContext, Outcome, PlacedObject, PlacementTask, RoomContext, Variant,
};
use place_cloud::report::{
    arrangement_cloud, pose_sensor, write_arrangement_ply, ArrangementReport, HumanJson,
    ObjectJson, PoseJson, ScanJson, SceneFields, Timings, ARRANGEMENT_FORMAT, OBJECT_COLORS,
};
use place_cloud::scene::OrientedBox;
use place_cloud::{Perception, PerceptionConfig};

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

/// Validated arguments of the main job.
struct ArrangeArgs {
    source: ScanSource,
    objects: Vec<ObjectRequest>,
    catalogue: Catalogue,
    out: Option<PathBuf>,
    method: String,
    model: Option<PathBuf>,
    train: Option<PathBuf>,
    existing: Option<PathBuf>,
    seed: u64,
    json: bool,
    units_scale: Option<f64>,
    config: PerceptionConfig,
}

fn validate(r: &RawArrange) -> anyhow::Result<ArrangeArgs> {
    let scan_path = r
        .scan
        .clone()
        .ok_or_else(|| Usage("no scan given".into()))?;
    let scan = validate_scan(&scan_path, r.seed, &r.scan_flags)?;
    let objects = match &r.objects {
        Some(list) => parse_objects(list)?,
        None => {
            return Err(Usage(format!(
                "what should be placed? give --objects LIST, e.g. `place-cloud {} --objects laptop,mouse,book:3`",
                scan_path.display()
            ))
            .into())
        }
    };
    if !placement::METHODS.contains(&r.method.as_str()) {
        return Err(Usage(format!(
            "--method {}: unknown; known methods: {}",
            r.method,
            placement::METHODS.join(", ")
        ))
        .into());
    }
    let needs_training = !matches!(r.method.as_str(), "dp" | "fmm");
    if needs_training && r.train.is_none() {
        return Err(Usage(format!(
            "--method {} learns from labelled rooms: add --train DIR (a benchmark written by \
             `place-cloud synth --out DIR`), or use dp or fmm, whose models are built in",
            r.method
        ))
        .into());
    }
    check_out_dir(r.out.as_deref())?;
    Ok(ArrangeArgs {
        source: scan.source,
        objects,
        catalogue: scan.catalogue,
        out: r.out.clone(),
        method: r.method.clone(),
        model: r.model.clone(),
        train: r.train.clone(),
        existing: r.existing.clone(),
        seed: r.seed,
        json: r.json,
        units_scale: scan.units_scale,
        config: scan.config,
    })
}

/// Runs the main job.
pub fn run(raw: &RawArrange) -> anyhow::Result<ExitCode> {
    let a = validate(raw)?;
    let progress = Progress::start();
    let mut timings = Timings::default();
    let path = scan_path(&a.source).to_path_buf();

    // Inputs that can fail fast come first: model, existing objects, training rooms.
    let clock = Instant::now();
    let (model, model_name) = match &a.model {
        Some(p) => (HumanModel::load(p)?, p.display().to_string()),
        None => (
            match a.method.as_str() {
                "fmm" => placement::human_context::default_model(Variant::Fmm),
                "dp+obj" => placement::human_context::default_model(Variant::DpObj),
                _ => placement::human_context::default_model(Variant::Dp),
            },
            "embedded".to_string(),
        ),
    };
    timings.push("model", ms(clock));

    progress.stage("reading the scan");
    let clock = Instant::now();
    let raw_cloud = read(&a.source, a.units_scale)?;
    timings.push("read", ms(clock));

    progress.stage("perceiving: down-sampling, normals, gravity, surfaces, voxels");
    let scene = Perception::new(&a.config)
        .run(&raw_cloud)
        .with_context(|| path.display().to_string())?;
    for (stage, t) in &scene.timings_ms {
        timings.push(stage, *t);
    }

    let given = match &a.existing {
        Some(p) => read_existing(p, &scene.frame.canonical_from_sensor, &a.catalogue)?,
        None => Vec::new(),
    };

    progress.stage("placement candidates");
    let clock = Instant::now();
    let mut sized: Vec<(Category, Vector3)> = Vec::new();
    for r in &a.objects {
        if !sized.iter().any(|(c, _)| *c == r.category) {
            sized.push((r.category, a.catalogue.size_of(r)));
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
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string()),
        scene,
        candidate_sets,
    };
    let request: Vec<_> = a.objects.clone();
    let task = PlacementTask {
        room: &room,
        given: &given,
        request: &request,
    };

    progress.stage("placing: imagined people and Gibbs sampling");
    let mut rng = place_cloud::rng::stream(a.seed, "arrange", 0);
    let arrangement = place(&a, model, &task, &mut rng, &progress)?;
    for (stage, t) in &arrangement.timings_ms {
        timings.push(stage, *t);
    }

    // Everything the outputs need, before any file is touched.
    let report = build_report(&a, &raw_cloud, &room, &arrangement, &model_name, timings);
    let json = serde_json::to_string_pretty(&report).context("serialising the arrangement")?;
    let drawn = a.out.as_ref().map(|_| {
        progress.stage("drawing the arrangement");
        let (cloud, canonical) = draw(&room, &raw_cloud, &task, &arrangement);
        let picture = picture(&room, &canonical, &task, &arrangement, &report);
        (cloud, picture)
    });
    if let (Some(dir), Some((cloud, picture))) = (&a.out, &drawn) {
        progress.stage("writing");
        write_outputs(dir, cloud, picture, &json)?;
    }
    drop(progress);
    if a.json {
        println!("{json}");
    } else {
        print!("{}", arrange_text::render(&report, a.out.as_deref()));
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs the method: the human-context ones through their rich `arrange`, the
/// baselines fitted on `--train`.
fn place(
    a: &ArrangeArgs,
    model: HumanModel,
    task: &PlacementTask<'_>,
    rng: &mut place_cloud::rng::Rng,
    progress: &Progress,
) -> anyhow::Result<Arrangement> {
    let dataset = match &a.train {
        Some(dir) => {
            progress.stage("reading the training rooms");
            let bar = indicatif::ProgressBar::hidden();
            Some(load_benchmark(dir, &bar).with_context(|| format!("--train {}", dir.display()))?)
        }
        None => None,
    };
    let examples: Vec<Example<'_>> = dataset
        .iter()
        .flat_map(|d| &d.rooms)
        .flat_map(|room| {
            room.labellings.iter().map(move |l| Example {
                room: &room.context,
                arrangement: l,
            })
        })
        .collect();
    let variant = match a.method.as_str() {
        "dp" => Some(Variant::Dp),
        "dp+obj" => Some(Variant::DpObj),
        "fmm" => Some(Variant::Fmm),
        _ => None,
    };
    match variant {
        Some(v) => {
            let placer =
                HumanContext::with_model(v, Arc::new(model)).fit_placer(&examples, a.seed)?;
            progress.stage("placing: imagined people and Gibbs sampling");
            Ok(placer.arrange(task, rng)?)
        }
        None => {
            let method = placement::method(&a.method)?;
            let placer = method.fit(&examples, a.seed)?;
            progress.stage("placing");
            let clock = Instant::now();
            let placements = placer.place(task, rng)?;
            let n = placements.len();
            Ok(Arrangement {
                placements,
                explanations: vec![None; n],
                poses: Vec::new(),
                pose_heat: Vec::new(),
                heat: vec![Vec::new(); n],
                pose_candidates: 0,
                sweeps: 0,
                timings_ms: vec![("place", ms(clock))],
            })
        }
    }
}

/// Objects already in the scene, canonical frame.
fn read_existing(
    path: &Path,
    canonical_from_sensor: &place_cloud::math::Rigid,
    catalogue: &Catalogue,
) -> anyhow::Result<Vec<PlacedObject>> {
    let bad = |msg: String| place_cloud::Error::format(path, msg);
    let text = std::fs::read_to_string(path).map_err(|e| place_cloud::Error::io(path, e))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let is_arrangement = v.get("format").and_then(|f| f.as_str()) == Some(ARRANGEMENT_FORMAT);
    let frame = if is_arrangement {
        "arrangement"
    } else {
        v.get("frame").and_then(|f| f.as_str()).unwrap_or("scan")
    };
    if !matches!(frame, "scan" | "canonical" | "arrangement") {
        return Err(bad(format!(
            "\"frame\" must be \"scan\" or \"canonical\", not \"{frame}\""
        ))
        .into());
    }
    let list = v
        .get("objects")
        .and_then(|o| o.as_array())
        .ok_or_else(|| bad("no \"objects\" list".into()))?;
    let mut out: Vec<PlacedObject> = Vec::new();
    for (k, o) in list.iter().enumerate() {
        let at = |msg: &str| bad(format!("objects[{k}]: {msg}"));
        if is_arrangement && o.get("placed").and_then(|p| p.as_bool()) != Some(true) {
            continue;
        }
        let name = o
            .get("category")
            .and_then(|c| c.as_str())
            .ok_or_else(|| at("no \"category\""))?;
        let category = Category::parse(name).map_err(|e| at(&e.to_string()))?;
        let nums = |key: &str, n: usize| -> Option<Vec<f64>> {
            let a = o.get(key)?.as_array()?;
            let v: Vec<f64> = a.iter().filter_map(|x| x.as_f64()).collect();
            (v.len() == n && v.iter().all(|x| x.is_finite())).then_some(v)
        };
        let size = match nums("size", 3) {
            Some(s) if s.iter().all(|&x| x > 0.0 && x <= 10.0) => {
                Vector3::new(s[0] as f32, s[1] as f32, s[2] as f32)
            }
            Some(_) => return Err(at("\"size\" must be three sizes in (0, 10] m").into()),
            None => catalogue.size(category),
        };
        let (position, yaw) = if frame == "arrangement" {
            let m = nums("pose_sensor", 16).ok_or_else(|| at("no 4x4 \"pose_sensor\""))?;
            let p = canonical_from_sensor * nalgebra::Point3::new(m[3], m[7], m[11]);
            let x = canonical_from_sensor * nalgebra::Vector3::new(m[0], m[4], m[8]);
            (
                Point3::new(p.x as f32, p.y as f32, p.z as f32),
                x.y.atan2(x.x) as f32,
            )
        } else {
            let p = nums("position", 3).ok_or_else(|| at("\"position\" must be [x, y, z]"))?;
            let yaw = o.get("yaw").and_then(|y| y.as_f64()).unwrap_or(0.0);
            if !yaw.is_finite() {
                return Err(at("\"yaw\" must be a finite number of radians").into());
            }
            if frame == "canonical" {
                (
                    Point3::new(p[0] as f32, p[1] as f32, p[2] as f32),
                    yaw as f32,
                )
            } else {
                let q = canonical_from_sensor * nalgebra::Point3::new(p[0], p[1], p[2]);
                // A scan-frame yaw is about the scan's up; map the front direction.
                let f = canonical_from_sensor * nalgebra::Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
                (
                    Point3::new(q.x as f32, q.y as f32, q.z as f32),
                    (-f.x).atan2(f.y) as f32,
                )
            }
        };
        let instance = out.iter().filter(|g| g.category == category).count();
        out.push(PlacedObject {
            category,
            instance,
            position,
            yaw,
            size,
        });
    }
    Ok(out)
}

fn human_json(e: &placement::human_context::Explanation) -> HumanJson {
    HumanJson {
        kind: e.kind.name().into(),
        activity: e.activity.name().into(),
        root: p3(&e.root),
        yaw: r4(e.yaw as f64),
        share: Some(r4(e.share as f64)),
    }
}

fn r4(x: f64) -> f64 {
    place_cloud::report::r4(x)
}

fn p3(p: &Point3) -> [f64; 3] {
    place_cloud::report::p3(p)
}

fn build_report(
    a: &ArrangeArgs,
    raw: &PointCloud,
    room: &RoomContext,
    arr: &Arrangement,
    model_name: &str,
    timings: Timings,
) -> ArrangementReport {
    let scene = &room.scene;
    let c_from_s = &scene.frame.canonical_from_sensor;
    let sizes = request_sizes(room, &a.objects);
    let objects = arr
        .placements
        .iter()
        .zip(&arr.explanations)
        .zip(&sizes)
        .map(|((p, e), size)| {
            let size_json = [size.x, size.y, size.z].map(|v| r4(v as f64));
            match &p.outcome {
                Outcome::Placed {
                    position,
                    yaw,
                    surface,
                    confidence,
                } => ObjectJson {
                    category: p.category.name().into(),
                    instance: p.instance,
                    placed: true,
                    position: Some(p3(position)),
                    yaw: Some(r4(*yaw as f64)),
                    size: size_json,
                    pose_sensor: Some(pose_sensor(c_from_s, position, *yaw)),
                    surface: Some(*surface),
                    confidence: Some(r4(*confidence as f64)),
                    human: e.as_ref().map(human_json),
                    reason: None,
                },
                Outcome::Unplaced { reason } => ObjectJson {
                    category: p.category.name().into(),
                    instance: p.instance,
                    placed: false,
                    position: None,
                    yaw: None,
                    size: size_json,
                    pose_sensor: None,
                    surface: None,
                    confidence: None,
                    human: None,
                    reason: Some(reason.clone()),
                },
            }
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
        scan: ScanJson::of(raw, scene, a.units_scale.unwrap_or(1.0)),
        method: a.method.clone(),
        seed: a.seed,
        model: model_name.into(),
        scene: SceneFields::of(scene),
        objects,
        poses,
        pose_candidates: arr.pose_candidates,
        warnings: scene.frame.warnings.clone(),
        timings_ms: timings,
    }
}

/// The box size of every requested instance, in request order (the room's
/// candidate size when the request gives none).
fn request_sizes(room: &RoomContext, request: &[ObjectRequest]) -> Vec<Vector3> {
    request
        .iter()
        .flat_map(|r| {
            let s = r
                .size
                .or_else(|| room.candidates(r.category).map(|c| c.size))
                .unwrap_or_default();
            std::iter::repeat_n(s, r.count)
        })
        .collect()
}

/// The scan (canonical) with the placed and given boxes and the explaining skeletons,
/// and the canonical scan itself.
fn draw(
    room: &RoomContext,
    raw: &PointCloud,
    task: &PlacementTask<'_>,
    arr: &Arrangement,
) -> (PointCloud, PointCloud) {
    let mut canonical = raw.clone();
    canonical.transform(&room.scene.frame.canonical_from_sensor);
    let sizes = request_sizes(room, task.request);
    let mut boxes = Vec::new();
    let mut skeletons = Vec::new();
    for (k, (p, e)) in arr.placements.iter().zip(&arr.explanations).enumerate() {
        if let Outcome::Placed { position, yaw, .. } = p.outcome {
            let color = OBJECT_COLORS[k % OBJECT_COLORS.len()];
            boxes.push((OrientedBox::new(position, yaw, sizes[k]), color));
            if let Some(e) = e {
                if !skeletons
                    .iter()
                    .any(|(s, _): &(place_cloud::humans::Skeleton, _)| *s == e.pose.skeleton)
                {
                    skeletons.push((e.pose.skeleton, color));
                }
            }
        }
    }
    for g in task.given {
        boxes.push((g.oriented_box(), [200, 200, 200]));
    }
    (arrangement_cloud(&canonical, &boxes, &skeletons), canonical)
}

/// The top-down picture: scan, surfaces, boxes, and the people who explain them.
fn picture(
    room: &RoomContext,
    canonical: &PointCloud,
    task: &PlacementTask<'_>,
    arr: &Arrangement,
    report: &ArrangementReport,
) -> place_cloud::render::Canvas {
    use place_cloud::render::{render_arrangement_topdown, ArrangementPicture, PictureObject};
    let sizes = request_sizes(room, task.request);
    let mut people: Vec<(place_cloud::humans::Skeleton, String)> = Vec::new();
    let mut objects = Vec::new();
    for (k, (p, e)) in arr.placements.iter().zip(&arr.explanations).enumerate() {
        if let Outcome::Placed { position, yaw, .. } = p.outcome {
            let person =
                e.as_ref().map(
                    |e| match people.iter().position(|(s, _)| *s == e.pose.skeleton) {
                        Some(i) => i,
                        None => {
                            people.push((
                                e.pose.skeleton,
                                format!(
                                    "{}, {}",
                                    e.kind.name().replace('_', " "),
                                    e.activity.name()
                                ),
                            ));
                            people.len() - 1
                        }
                    },
                );
            let count = task
                .request
                .iter()
                .filter(|r| r.category == p.category)
                .map(|r| r.count)
                .sum::<usize>();
            objects.push(PictureObject {
                label: if count > 1 {
                    format!("{} {}", p.category.name(), p.instance + 1)
                } else {
                    p.category.name().to_string()
                },
                b: OrientedBox::new(position, yaw, sizes[k]),
                color: OBJECT_COLORS[k % OBJECT_COLORS.len()],
                person,
            });
        }
    }
    for g in task.given {
        objects.push(PictureObject {
            label: format!("{} (given)", g.category.name()),
            b: g.oriented_box(),
            color: [170, 170, 170],
            person: None,
        });
    }
    let placed = report.objects.iter().filter(|o| o.placed).count();
    let pic = ArrangementPicture {
        title: format!(
            "{}: {placed} of {} objects, method {}, seed {}",
            room.name,
            report.objects.len(),
            report.method,
            report.seed
        ),
        cloud: canonical,
        surfaces: &room.scene.surfaces,
        objects,
        people,
    };
    render_arrangement_topdown(&pic, 200.0, 1600)
}

/// Writes DIR/arrangement.ply, DIR/topdown.png, then DIR/arrangement.json, together
/// or not at all.
fn write_outputs(
    dir: &Path,
    cloud: &PointCloud,
    picture: &place_cloud::render::Canvas,
    json: &str,
) -> anyhow::Result<()> {
    let internal = |what: String| move |source| Internal { what, source };
    std::fs::create_dir_all(dir)
        .map_err(|e| place_cloud::Error::io(dir, e))
        .map_err(internal(format!(
            "creating the output folder {}",
            dir.display()
        )))?;
    let ply_path = dir.join("arrangement.ply");
    let tmp_ply = dir.join(format!(".arrangement.ply.draw-{}", std::process::id()));
    write_arrangement_ply(&tmp_ply, cloud)
        .map_err(internal(format!("writing {}", ply_path.display())))?;
    let png = picture
        .png_bytes()
        .map_err(internal(format!("drawing {}/topdown.png", dir.display())))?;
    let staged_png = place_cloud::atomic::stage(&dir.join("topdown.png"), |w| w.write_all(&png));
    let staged_png = match staged_png {
        Ok(s) => s,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp_ply);
            return Err(internal(format!("writing {}/topdown.png", dir.display()))(e).into());
        }
    };
    let staged_json = place_cloud::atomic::stage(&dir.join("arrangement.json"), |w| {
        w.write_all(json.as_bytes())?;
        w.write_all(b"\n")
    });
    let staged_json = match staged_json {
        Ok(s) => s,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp_ply);
            return Err(internal(format!("writing {}/arrangement.json", dir.display()))(e).into());
        }
    };
    if let Err(e) = std::fs::rename(&tmp_ply, &ply_path) {
        let _ = std::fs::remove_file(&tmp_ply);
        return Err(
            internal(format!("writing {}", ply_path.display()))(place_cloud::Error::io(
                &ply_path, e,
            ))
            .into(),
        );
    }
    place_cloud::atomic::commit(vec![staged_png, staged_json]).map_err(internal(format!(
        "writing {}/arrangement.json",
        dir.display()
    )))?;
    Ok(())
}
