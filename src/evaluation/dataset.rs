//! Loading a benchmark folder for evaluation: every room's `scene.json` and scan, the
//! perception pipeline on the scan, the candidate sets of the room's categories, and
//! each labeller's arrangement converted into the perceived scene's canonical frame.

use super::validity::CandidateIndex;
use crate::cloud::ScanSource;
use crate::job;
use crate::math::{Point3, Rigid};
use crate::objects::{Catalogue, Category};
use crate::placement::{Example, PlacedObject, RoomContext};
use crate::synth::scene_file::rigid_from_row_major;
use crate::synth::{ObjectEntry, RoomType, SceneFile};
use crate::{Error, PerceptionConfig, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One labelled room, perceived and ready for every method.
#[derive(Debug)]
pub struct EvalRoom {
    /// Room name (its folder name).
    pub name: String,
    /// Kitchen, living room or office.
    pub room_type: RoomType,
    /// Its `scene.json`.
    pub scene_path: PathBuf,
    /// The perceived scene and the candidate sets of the room's categories.
    pub context: RoomContext,
    /// The room's object list.
    pub objects: Vec<ObjectEntry>,
    /// Labeller ids, in file order.
    pub labellers: Vec<usize>,
    /// Each labeller's arrangement, canonical frame, sorted by (category, instance);
    /// parallel to `labellers`.
    pub labellings: Vec<Vec<PlacedObject>>,
    /// Location penalty of an unplaced instance: the floor diagonal, metres.
    pub diagonal: f32,
    /// Height penalty of an unplaced instance: the wall height, metres.
    pub wall_height: f32,
    /// Maps the room's world frame (scene.json) into the canonical frame.
    pub canonical_from_world: Rigid,
    /// The candidate positions, indexed to check methods' placements.
    pub candidate_index: CandidateIndex,
    /// Time to read, perceive and compute candidates, milliseconds.
    pub load_ms: f64,
}

/// A loaded benchmark.
#[derive(Debug)]
pub struct Dataset {
    /// The benchmark folder.
    pub dir: PathBuf,
    /// Rooms, in index order (or sorted by name).
    pub rooms: Vec<EvalRoom>,
    /// Rooms that could not be loaded or perceived, with the error (SPEC 7: a batch
    /// goes on past a bad scan and reports it).
    pub skipped: Vec<(PathBuf, String)>,
}

/// The `scene.json` files of a benchmark folder: the rooms listed in `DIR/index.json`
/// (`{"rooms": ["office_00", ...]}` or `{"rooms": [{"name": ...}, ...]}`) if it
/// exists, else every `DIR/*/scene.json`, sorted by folder name.
pub fn scene_paths(dir: &Path) -> Result<Vec<PathBuf>> {
    if !dir.is_dir() {
        return Err(Error::content(
            dir,
            "not a folder (expected a benchmark written by `place-cloud synth`)",
        ));
    }
    let index = dir.join("index.json");
    let paths: Vec<PathBuf> = if index.is_file() {
        let text = std::fs::read_to_string(&index).map_err(|e| Error::io(&index, e))?;
        let value: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::format(&index, format!("not JSON: {e}")))?;
        let rooms = value
            .get("rooms")
            .and_then(|r| r.as_array())
            .ok_or_else(|| Error::format(&index, "no `rooms` array"))?;
        rooms
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let name = r
                    .as_str()
                    .or_else(|| r.get("name").and_then(|n| n.as_str()))
                    .or_else(|| r.get("dir").and_then(|n| n.as_str()))
                    .ok_or_else(|| {
                        Error::format(
                            &index,
                            format!("rooms[{k}] is neither a name nor {{\"name\": ...}}"),
                        )
                    })?;
                Ok(dir.join(name).join("scene.json"))
            })
            .collect::<Result<_>>()?
    } else {
        let mut found = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
            let entry = entry.map_err(|e| Error::io(dir, e))?;
            let p = entry.path().join("scene.json");
            if p.is_file() {
                found.push(p);
            }
        }
        found.sort();
        found
    };
    if paths.is_empty() {
        return Err(Error::content(
            dir,
            "no rooms: neither index.json nor any */scene.json",
        ));
    }
    Ok(paths)
}

/// Loads every room of `dir` in parallel (see [`load_room`]); `progress` advances by
/// one per room. A room that fails (malformed scene.json, unreadable scan, no floor)
/// is left out and listed in [`Dataset::skipped`]; it is an error only if no room
/// loads, or two rooms share a name.
pub fn load_benchmark(dir: &Path, progress: &dyn crate::Progress) -> Result<Dataset> {
    let paths = scene_paths(dir)?;
    let loaded: Vec<Result<EvalRoom>> = paths
        .par_iter()
        .map(|p| {
            let r = load_room(p);
            progress.advance(1);
            r
        })
        .collect();
    let mut rooms = Vec::new();
    let mut skipped = Vec::new();
    let mut first_error = None;
    for (p, r) in paths.iter().zip(loaded) {
        match r {
            Ok(room) => rooms.push(room),
            Err(e) => {
                skipped.push((p.clone(), e.to_string()));
                first_error.get_or_insert(e);
            }
        }
    }
    if rooms.is_empty() {
        return Err(first_error.unwrap_or_else(|| Error::content(dir, "no rooms")));
    }
    let mut names = std::collections::BTreeSet::new();
    for r in &rooms {
        if !names.insert(r.name.as_str()) {
            return Err(Error::content(
                &r.scene_path,
                format!("room name '{}' appears twice in the benchmark", r.name),
            ));
        }
    }
    Ok(Dataset {
        dir: dir.to_path_buf(),
        rooms,
        skipped,
    })
}

/// Reads one `scene.json` and its scan and, through the one per-scan path of
/// [`crate::job`] ([`job::read_source`], [`job::perceive`], [`job::candidates`]), perceives the scan with the default
/// [`PerceptionConfig`], computes candidate sets for the room's categories (catalogue
/// default sizes, default [`crate::objects::CandidateSettings`]) and converts the labellings into the
/// canonical frame.
pub fn load_room(scene_path: &Path) -> Result<EvalRoom> {
    let clock = Instant::now();
    let file = SceneFile::load(scene_path)?;
    let dir = scene_path.parent().unwrap_or(Path::new("."));
    let source = ScanSource::File(dir.join(&file.scan));
    let raw = job::read_source(&source, None, crate::cloud::DEFAULT_MAX_POINTS)?;
    let scene = job::perceive(&raw, &PerceptionConfig::default(), &file.scan)?;
    let catalogue = Catalogue::default();
    let sized: Vec<_> = file
        .objects
        .iter()
        .map(|o| (o.category, catalogue.size(o.category)))
        .collect();
    let candidate_sets = job::candidates(&scene, &sized)?;
    let canonical_from_world =
        scene.frame.canonical_from_sensor * rigid_from_row_major(&file.world_from_scan).inverse();
    let labellings = file
        .labellings
        .iter()
        .map(|l| {
            let mut out: Vec<PlacedObject> = l
                .placements
                .iter()
                .map(|p| PlacedObject {
                    category: p.category,
                    instance: p.instance,
                    position: world_to_canonical(&canonical_from_world, p.position),
                    yaw: yaw_to_canonical(&canonical_from_world, p.yaw),
                    size: catalogue.size(p.category),
                })
                .collect();
            out.sort_by_key(|o| (o.category, o.instance));
            out
        })
        .collect();
    let context = RoomContext {
        name: file.name.clone(),
        scene,
        candidate_sets,
    };
    Ok(EvalRoom {
        name: file.name.clone(),
        room_type: file.room_type,
        scene_path: scene_path.to_path_buf(),
        candidate_index: CandidateIndex::new(&context),
        context,
        objects: file.objects.clone(),
        labellers: file.labellings.iter().map(|l| l.labeller).collect(),
        labellings,
        diagonal: file.diagonal(),
        wall_height: file.wall_height,
        canonical_from_world,
        load_ms: clock.elapsed().as_secs_f64() * 1e3,
    })
}

/// A world-frame point in the canonical frame.
pub fn world_to_canonical(canonical_from_world: &Rigid, p: [f32; 3]) -> Point3 {
    let q = canonical_from_world * nalgebra::Point3::new(p[0] as f64, p[1] as f64, p[2] as f64);
    Point3::new(q.x as f32, q.y as f32, q.z as f32)
}

/// A world-frame yaw in the canonical frame: plus the map's rotation about z (the
/// bearing of the world x axis), wrapped to (-pi, pi].
pub fn yaw_to_canonical(canonical_from_world: &Rigid, yaw: f32) -> f32 {
    let x = canonical_from_world.rotation * nalgebra::Vector3::x();
    crate::math::wrap_angle(yaw as f64 + x.y.atan2(x.x)) as f32
}

impl EvalRoom {
    /// How many instances of `category` the room lists (0 if none).
    pub fn count(&self, category: Category) -> usize {
        self.objects
            .iter()
            .find(|o| o.category == category)
            .map_or(0, |o| o.count)
    }
}

/// Every labelling of every room of `dataset`, as training examples.
pub fn training_examples(dataset: &Dataset) -> Vec<Example<'_>> {
    dataset
        .rooms
        .iter()
        .flat_map(|room| {
            room.labellings.iter().map(move |l| Example {
                room: &room.context,
                arrangement: l,
            })
        })
        .collect()
}
