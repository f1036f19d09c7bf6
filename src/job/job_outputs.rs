//! The output folder of one scan (SPEC 6): `arrangement.ply` (the scan with the
//! boxes and the explaining skeletons drawn in), the pictures, and `arrangement.json`.
//! The folder is written whole under a staging name beside it and swapped in
//! ([`crate::atomic_write::StagedDir`]), so a reused folder holds only the new run's
//! files, and a failed or interrupted run leaves the previous one as it was.

use super::{JobResult, PreparedScan};
use crate::atomic_write::{FolderKind, StagedDir};
use crate::cloud::PointCloud;
use crate::humans::Skeleton;
use crate::humans::{Activity, Joint, PoseType};
use crate::model::HumanModel;
use crate::objects::Category;
use crate::placement::human::default_model;
use crate::placement::Outcome;
use crate::placement::{Method, Variant};
use crate::render::potential_density::standard_pose;
use crate::render::{
    render_arrangement_perspective, render_arrangement_topdown, scan_camera, ArrangementPicture,
    Canvas, PerspectiveSettings, PictureObject, PlacementHeatmap, PoseHeatmap, Viewpoint,
};
use crate::render::{
    render_placement_heatmaps, render_pose_heatmap, render_potential_density, PotentialPicture,
};
use crate::report::{arrangement_cloud, ArrangementReport, ARRANGEMENT_FORMAT, OBJECT_COLORS};
use crate::report::{index_html, INDEX_FILE};
use crate::report::{write_arrangement_ply, write_objects_mesh, Drawing, TriangleMesh};
use crate::report::{GIVEN_ID_BASE, OBJECTS_MESH_FILE, SKELETON_ID_BASE};
use crate::scene::OrientedBox;
use crate::{Error, Result};
use rayon::prelude::*;
use std::path::Path;

/// The file whose presence marks a complete output folder.
pub const ARRANGEMENT_FILE: &str = "arrangement.json";

/// The main job's output folder, for [`StagedDir`]: replaced as a whole when it
/// holds `arrangement.json` or only these files. Add a file here when the job
/// starts writing it.
pub const JOB_FOLDER: FolderKind = FolderKind {
    what: "the main job's output",
    marker: ARRANGEMENT_FILE,
    files: &[
        "arrangement.ply",
        "arrangement_objects.ply",
        "index.html",
        "*.png",
    ],
};

/// What to write besides arrangement.json.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputSettings {
    /// The PNG pictures (default true).
    pub pictures: bool,
    /// arrangement.ply (default true).
    pub cloud: bool,
}

impl Default for OutputSettings {
    fn default() -> Self {
        OutputSettings {
            pictures: true,
            cloud: true,
        }
    }
}

/// Whether `dir` holds a complete output: an `arrangement.json` that parses as one.
pub fn outputs_complete(dir: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(dir.join(ARRANGEMENT_FILE)) else {
        return false;
    };
    serde_json::from_str::<ArrangementReport>(&text)
        .map(|r| r.format == ARRANGEMENT_FORMAT)
        .unwrap_or(false)
}

/// Whether `dir` holds everything a run with `settings` writes: a complete
/// [`outputs_complete`] `arrangement.json`, `index.html`, `arrangement.ply` when
/// `settings.cloud` and `topdown.png` when `settings.pictures`. With the folder
/// swap a folder is whole or absent; this also catches folders from older runs.
pub fn folder_complete(dir: &Path, settings: &OutputSettings) -> bool {
    let has = |f: &str| dir.join(f).is_file();
    outputs_complete(dir)
        && has(INDEX_FILE)
        && (!settings.cloud || has("arrangement.ply"))
        && (!settings.pictures || has("topdown.png"))
}

/// Writes `dir`'s files for `result` on `scan`: all of them or, on any failure,
/// none. They go to a staging folder beside `dir` that replaces `dir` as a whole
/// (so no file of an earlier run survives), `arrangement.json` last. Returns the
/// names of the files written, in order.
pub fn write_outputs(
    dir: &Path,
    scan: &PreparedScan,
    result: &JobResult,
    settings: &OutputSettings,
) -> Result<Vec<String>> {
    let json = serde_json::to_string_pretty(&result.report)
        .map_err(|e| Error::invalid("arrangement", format!("cannot serialise: {e}")))?;
    let mut canonical = scan.raw.clone();
    canonical.transform(&scan.room.scene.frame.canonical_from_sensor);
    // Drawn before the folder is touched.
    let encoded: Vec<(String, Result<Vec<u8>>)> = if settings.pictures {
        pictures(scan, result, &canonical)
            .into_par_iter()
            .map(|(name, canvas)| {
                let png = canvas.png_bytes();
                (name, png)
            })
            .collect()
    } else {
        Vec::new()
    };
    let staged = StagedDir::create(dir, &JOB_FOLDER)?;
    let mut files = vec![ARRANGEMENT_FILE.to_string()];
    if settings.cloud {
        let drawing = drawing(scan, result);
        let cloud = arrangement_cloud(&canonical, &drawing);
        staged.write("arrangement.ply", |w| write_arrangement_ply(w, &cloud))?;
        let mesh = TriangleMesh::of(&drawing);
        staged.write(OBJECTS_MESH_FILE, |w| write_objects_mesh(w, &mesh))?;
        files.push("arrangement.ply".into());
        files.push(OBJECTS_MESH_FILE.into());
    }
    let mut names = Vec::new();
    for (name, png) in encoded {
        let png = png?;
        staged.write(&name, |w| w.write_all(&png))?;
        names.push(name);
    }
    let page = index_html(&result.report, &names);
    staged.write(INDEX_FILE, |w| w.write_all(page.as_bytes()))?;
    staged.write(ARRANGEMENT_FILE, |w| {
        w.write_all(json.as_bytes())?;
        w.write_all(b"\n")
    })?;
    staged.commit()?;
    files.push(INDEX_FILE.into());
    files.extend(names);
    Ok(files)
}

/// The placed and given boxes and the explaining skeletons, with their colours and
/// `object_id`s (object k: k; its person: 1000 + k; given object g: 2000 + g).
fn drawing(scan: &PreparedScan, result: &JobResult) -> Drawing {
    let arr = &result.arrangement;
    let mut d = Drawing::default();
    for (k, (p, e)) in arr.placements.iter().zip(&arr.explanations).enumerate() {
        if let Outcome::Placed { position, yaw, .. } = p.outcome {
            let color = OBJECT_COLORS[k % OBJECT_COLORS.len()];
            let id = k as i32 + 1;
            d.boxes
                .push((OrientedBox::new(position, yaw, scan.sizes[k]), color, id));
            if let Some(e) = e {
                if !d.skeletons.iter().any(|(s, _, _)| *s == e.pose.skeleton) {
                    d.skeletons
                        .push((e.pose.skeleton, color, SKELETON_ID_BASE + id));
                }
            }
        }
    }
    for (g, given) in scan.given.iter().enumerate() {
        d.boxes.push((
            given.oriented_box(),
            [200, 200, 200],
            GIVEN_ID_BASE + g as i32 + 1,
        ));
    }
    d
}

/// The placed objects as labelled, coloured boxes (in request order, then the given
/// objects in grey), and the explaining people with a caption each
/// (`sitting upright, working`); `PictureObject::person` indexes the people.
pub fn picture_objects(
    scan: &PreparedScan,
    result: &JobResult,
) -> (Vec<PictureObject>, Vec<(Skeleton, String)>) {
    let arr = &result.arrangement;
    let mut people: Vec<(Skeleton, String)> = Vec::new();
    let mut objects = Vec::new();
    let labels = crate::objects::instance_labels(&scan.request);
    for (k, (p, e)) in arr.placements.iter().zip(&arr.explanations).enumerate() {
        let Outcome::Placed { position, yaw, .. } = p.outcome else {
            continue;
        };
        let person =
            e.as_ref().map(
                |e| match people.iter().position(|(s, _)| *s == e.pose.skeleton) {
                    Some(i) => i,
                    None => {
                        let caption =
                            format!("{}, {}", e.kind.name().replace('_', " "), e.activity.name());
                        people.push((e.pose.skeleton, caption));
                        people.len() - 1
                    }
                },
            );
        objects.push(PictureObject {
            label: labels.get(k).cloned().unwrap_or_default(),
            b: OrientedBox::new(position, yaw, scan.sizes[k]),
            color: OBJECT_COLORS[k % OBJECT_COLORS.len()],
            person,
        });
    }
    for g in &scan.given {
        objects.push(PictureObject {
            label: format!("{} (given)", g.category.name()),
            b: g.oriented_box(),
            color: [170, 170, 170],
            person: None,
        });
    }
    (objects, people)
}

/// Every picture of `result` on `scan`, by file name (`topdown.png`,
/// `perspective.png`, `heatmap_<category>.png`, `poses_heatmap.png`,
/// `potential.png`), as [`write_outputs`] writes them beside arrangement.json.
pub fn arrangement_pictures(scan: &PreparedScan, result: &JobResult) -> Vec<(String, Canvas)> {
    let mut canonical = scan.raw.clone();
    canonical.transform(&scan.room.scene.frame.canonical_from_sensor);
    pictures(scan, result, &canonical)
}

/// One picture of [`pictures`].
#[derive(Debug, Clone, Copy)]
enum Picture {
    Topdown,
    Perspective,
    /// The placement heatmaps (of every instance with a distribution).
    Heat,
    Poses,
    Potential,
}

/// The pictures, by file name, rendered in parallel (each is a pure function of
/// its inputs, so the result does not depend on the thread count).
fn pictures(
    scan: &PreparedScan,
    result: &JobResult,
    canonical: &PointCloud,
) -> Vec<(String, Canvas)> {
    let report = &result.report;
    let arr = &result.arrangement;
    let (objects, people) = picture_objects(scan, result);
    let placed = report.objects.iter().filter(|o| o.placed).count();
    let pic = ArrangementPicture {
        title: format!(
            "{}: {placed} of {} objects, method {}, seed {}",
            scan.room.name,
            report.objects.len(),
            report.method,
            report.seed
        ),
        cloud: canonical,
        surfaces: &scan.room.scene.surfaces,
        objects,
        people,
    };
    let mut jobs = vec![Picture::Topdown, Picture::Perspective];
    jobs.push(Picture::Heat);
    if !arr.pose_heat.is_empty() {
        jobs.push(Picture::Poses);
    }
    jobs.push(Picture::Potential);
    let mut out: Vec<Vec<(String, Canvas)>> = jobs
        .par_iter()
        .map(|job| match *job {
            Picture::Topdown => vec![(
                "topdown.png".to_string(),
                render_arrangement_topdown(&pic, 200.0, 1600),
            )],
            Picture::Perspective => perspective(scan, &pic).into_iter().collect(),
            Picture::Heat => placement_heatmaps(scan, result, canonical),
            Picture::Poses => vec![pose_heatmap(scan, result, canonical)],
            Picture::Potential => potential(scan, result).into_iter().collect(),
        })
        .collect();
    out.drain(..).flatten().collect()
}

/// `perspective.png`: from the sensor of a single view, else from a room corner.
fn perspective(scan: &PreparedScan, pic: &ArrangementPicture<'_>) -> Option<(String, Canvas)> {
    // what the view is about: the objects and the people who explain them
    let mut focus: Vec<_> = pic.objects.iter().map(|o| o.b.bottom_center).collect();
    for (sk, _) in &pic.people {
        focus.push(sk.joint(Joint::Head));
    }
    let scene = &scan.room.scene;
    let (camera, viewpoint) = scan_camera(
        scene.sensor,
        &scene.frame.canonical_from_sensor,
        pic.cloud,
        &focus,
        960,
    )?;
    let settings = PerspectiveSettings {
        cut_ceiling: viewpoint == Viewpoint::Corner,
        ..PerspectiveSettings::default()
    };
    let pic = ArrangementPicture {
        title: format!("{}, {}", pic.title, viewpoint.describe()),
        ..pic.clone()
    };
    Some((
        "perspective.png".to_string(),
        render_arrangement_perspective(&pic, &camera, &settings),
    ))
}

/// `heatmap_<category>[_<instance + 1>].png` of every instance with a distribution.
fn placement_heatmaps(
    scan: &PreparedScan,
    result: &JobResult,
    canonical: &PointCloud,
) -> Vec<(String, Canvas)> {
    let arr = &result.arrangement;
    let mut files = Vec::new();
    let mut pics = Vec::new();
    let labels = crate::objects::instance_labels(&scan.request);
    for (k, (p, heat)) in arr.placements.iter().zip(&arr.heat).enumerate() {
        if heat.is_empty() {
            continue;
        }
        let several = scan
            .request
            .iter()
            .filter(|r| r.category == p.category)
            .map(|r| r.count)
            .sum::<usize>()
            > 1;
        let file = if several {
            format!("heatmap_{}_{}.png", p.category.name(), p.instance + 1)
        } else {
            format!("heatmap_{}.png", p.category.name())
        };
        let label = labels.get(k).cloned().unwrap_or_default();
        let chosen = match p.outcome {
            Outcome::Placed { position, yaw, .. } => {
                Some(OrientedBox::new(position, yaw, scan.sizes[k]))
            }
            Outcome::Unplaced { .. } => None,
        };
        files.push(file);
        pics.push(PlacementHeatmap {
            title: format!(
                "{}: where the {label} could go ({} candidates, method {})",
                scan.room.name,
                heat.len(),
                result.report.method
            ),
            cloud: canonical,
            surfaces: &scan.room.scene.surfaces,
            heat,
            chosen,
            label,
        });
    }
    files
        .into_iter()
        .zip(render_placement_heatmaps(&pics, 200.0, 1400))
        .collect()
}

/// `poses_heatmap.png`.
fn pose_heatmap(
    scan: &PreparedScan,
    result: &JobResult,
    canonical: &PointCloud,
) -> (String, Canvas) {
    let arr = &result.arrangement;
    let total: u64 = arr.pose_heat.iter().map(|p| p.count).sum();
    let ph = PoseHeatmap {
        title: format!(
            "{}: the imagined people ({} poses, {total} object samples, method {})",
            scan.room.name,
            arr.pose_heat.len(),
            result.report.method
        ),
        cloud: canonical,
        surfaces: &scan.room.scene.surfaces,
        poses: &arr.pose_heat,
        figures: 6,
    };
    (
        "poses_heatmap.png".to_string(),
        render_pose_heatmap(&ph, 200.0, 1400),
    )
}

/// `potential.png`: the requested categories' potentials around the most used pose
/// (a standard sitting-upright worker when there is none, as for the baselines).
fn potential(scan: &PreparedScan, result: &JobResult) -> Option<(String, Canvas)> {
    let report = &result.report;
    let model = picture_model(&report.method, &report.model)?;
    let (kind, activity) = result
        .arrangement
        .pose_heat
        .first()
        .map(|u| (u.pose.kind, u.activity))
        .unwrap_or((PoseType::SittingUpright, Activity::Working));
    let mut categories: Vec<Category> = Vec::new();
    for r in &scan.request {
        if !categories.contains(&r.category) {
            categories.push(r.category);
        }
    }
    let pic = PotentialPicture {
        title: format!(
            "Psi(object | {}, {}) of Eq. 1, model {}",
            kind.name().replace('_', " "),
            activity.name(),
            report.model
        ),
        model: &model,
        pose: standard_pose(kind),
        activity,
        categories,
    };
    Some(("potential.png".to_string(), render_potential_density(&pic)))
}

/// The model whose potential `potential.png` shows: the method's embedded model
/// (`fmm`'s for fmm, the DP's for every other method, baselines included, as the
/// reference), or the model file the job used; `None` when that file no longer reads.
fn picture_model(method: &str, model: &str) -> Option<HumanModel> {
    if model == "embedded" {
        let v = if method == Method::Fmm.name() {
            Variant::Fmm
        } else {
            Variant::Dp
        };
        Some(default_model(v))
    } else {
        HumanModel::load(Path::new(model)).ok()
    }
}
