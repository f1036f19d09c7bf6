//! The whole benchmark generator behind `place-cloud synth` (SPEC 5): per room,
//! generate the layout, scan it, run perception on the scan, build the validity check
//! the labellers must pass (support and collision *as the pipeline sees the scan*),
//! draw the object list and the labellers' placements, and write `scan.ply`,
//! `scene.json` and `topdown.png`; then `index.json` for the whole set.
//!
//! Every room draws from its own rng streams, derived from the benchmark seed, its
//! type and its index within the type, so a room does not depend on how many rooms are
//! made, in which order, or on how many threads make them. Output goes to a staging
//! folder that replaces `DIR` only when every room succeeded: nothing partial is left.

use super::furniture::Furniture;
use super::labellers::{self, Validity};
use super::layout::{self, GENERATOR_VERSION};
use super::room::{BenchRoom, RoomType};
use super::scan_room::{self, RoomScanSettings};
use super::scene_file::{
    FrameFiles, FurnitureRecord, Labelling, ObjectEntry, SceneFile, SCENE_FORMAT,
};
use crate::cloud::{Intrinsics, PlyEncoding, PointCloud};
use crate::math::{Point3, Rigid};
use crate::objects::{blocking_unknown, check_placement, CandidateSettings};
use crate::scene::OrientedBox;
use crate::synth::office_clouds::{write_color_png, write_depth_png, PartRecord};
use crate::{Error, Perception, PerceptionConfig, Result, Scene};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The `format` of `index.json`.
pub const INDEX_FORMAT: &str = "place-cloud/benchmark@1";
/// File names inside a room folder.
pub const SCAN_FILE: &str = "scan.ply";
/// See [`SCAN_FILE`].
pub const SCENE_FILE: &str = "scene.json";
/// See [`SCAN_FILE`].
pub const TOPDOWN_FILE: &str = "topdown.png";
/// The benchmark's index file in `DIR`.
pub const INDEX_FILE: &str = "index.json";

/// Settings of the whole generator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SynthSettings {
    /// Seed of every room, scan and labeller (default 0).
    pub seed: u64,
    /// Rooms to make (default 20: 7 kitchens, 6 living rooms, 7 offices).
    pub rooms: usize,
    /// The virtual sensor.
    pub scan: RoomScanSettings,
    /// Also write one organised RGB-D frame per viewpoint (default false).
    pub frames: bool,
    /// Also write `topdown.png` per room (default true).
    pub pictures: bool,
    /// Perception run on each scan for the validity check.
    pub perception: PerceptionConfig,
    /// Support and collision rules of the validity check.
    pub candidates: CandidateSettings,
    /// A box is valid on a perceived surface only if its bottom lies within this of
    /// the surface's local height, metres (default 0.03).
    pub height_tolerance: f32,
}

impl SynthSettings {
    /// Most rooms one benchmark holds.
    pub const MAX_ROOMS: usize = 1000;
    /// Smallest and largest side of a view, pixels.
    pub const RESOLUTION_RANGE: std::ops::RangeInclusive<u32> = 16..=1280;

    /// An error naming the bad setting, or Ok: `rooms` 1-[`Self::MAX_ROOMS`], each side
    /// of `scan.resolution` within [`Self::RESOLUTION_RANGE`], a valid `perception`.
    pub fn validate(&self) -> Result<()> {
        if !(1..=Self::MAX_ROOMS).contains(&self.rooms) {
            return Err(Error::invalid(
                "rooms",
                format!("must be 1-{}, got {}", Self::MAX_ROOMS, self.rooms),
            ));
        }
        let [w, h] = self.scan.resolution;
        let (lo, hi) = Self::RESOLUTION_RANGE.into_inner();
        if !Self::RESOLUTION_RANGE.contains(&w) || !Self::RESOLUTION_RANGE.contains(&h) {
            return Err(Error::invalid(
                "resolution",
                format!("each side must be {lo}-{hi} pixels, got {w}x{h}"),
            ));
        }
        self.perception.validate()
    }
}

impl Default for SynthSettings {
    fn default() -> Self {
        SynthSettings {
            seed: 0,
            rooms: 20,
            scan: RoomScanSettings::default(),
            frames: false,
            pictures: true,
            perception: PerceptionConfig::default(),
            candidates: CandidateSettings::default(),
            height_tolerance: 0.03,
        }
    }
}

/// One room to make: its type, index within the type and folder name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RoomSlot {
    /// Kitchen, living room or office.
    pub room_type: RoomType,
    /// Index within its type (0..).
    pub index: usize,
    /// Folder name: `kitchen_00`, `living_room_03`, ...
    pub name: String,
}

/// The rooms of an `n`-room benchmark: the proportions of 7 kitchens, 6 living rooms
/// and 7 offices in 20 (largest remainders), kitchens first.
pub fn room_plan(n: usize) -> Vec<RoomSlot> {
    let shares = [7usize, 6, 7];
    let mut counts: Vec<usize> = shares.iter().map(|s| s * n / 20).collect();
    let mut rest: Vec<(usize, usize)> = shares
        .iter()
        .enumerate()
        .map(|(k, s)| (s * n % 20, k))
        .collect();
    // Largest remainder first, ties in type order.
    rest.sort_by_key(|&(r, k)| (std::cmp::Reverse(r), k));
    let mut left = n - counts.iter().sum::<usize>();
    for &(_, k) in &rest {
        if left == 0 {
            break;
        }
        counts[k] += 1;
        left -= 1;
    }
    let mut out = Vec::new();
    for (t, &c) in RoomType::ALL.iter().zip(&counts) {
        for i in 0..c {
            out.push(RoomSlot {
                room_type: *t,
                index: i,
                name: format!("{}_{:02}", t.name(), i),
            });
        }
    }
    out
}

/// The seed of one room (recorded in its scene file): the key of the benchmark's
/// stream for its type and index.
pub fn room_seed(seed: u64, room_type: RoomType, index: usize) -> u64 {
    crate::rng::Stream::root(seed)
        .child(&format!("synth-{}", room_type.name()), index as u64)
        .key()
}

/// Places a room's objects: returns the object list and the labellings. The default,
/// [`rulebook_labeller`], is `labellers::object_list` + `labellers::label_room`.
pub type Labeller =
    dyn Fn(&BenchRoom, Validity<'_>, u64) -> Result<(Vec<ObjectEntry>, Vec<Labelling>)> + Sync;

/// The rulebook's labellers: the object list from `stream(seed, "synth-objects", 0)`,
/// the placements from `stream(seed, "synth-labels", 0)`.
pub fn rulebook_labeller(
    room: &BenchRoom,
    valid: Validity<'_>,
    seed: u64,
) -> Result<(Vec<ObjectEntry>, Vec<Labelling>)> {
    let objects = labellers::object_list(room, &mut crate::rng::stream(seed, "synth-objects", 0));
    // An instance the perceived scene cannot hold anywhere is dropped from the list.
    let (objects, labels, _dropped) = labellers::label_room_fitting(
        room,
        &objects,
        valid,
        &mut crate::rng::stream(seed, "synth-labels", 0),
    )?;
    Ok((objects, labels))
}

/// The labellers' extra check: a world-frame object box is valid when, mapped into the
/// perceived scene's canonical frame, it rests on a perceived surface at its bottom's
/// height (within `height_tolerance`), supported and free of the scan's occupied (and
/// nearby unknown) voxels by [`check_placement`].
pub struct PerceivedValidity<'a> {
    scene: &'a Scene,
    canonical_from_world: Rigid,
    yaw_offset: f32,
    blocking: Option<Vec<u64>>,
    settings: CandidateSettings,
    tolerance: f32,
}

impl<'a> PerceivedValidity<'a> {
    /// The check for `scene`, perceived from a scan whose coordinates map to the world
    /// by `world_from_scan`.
    pub fn new(
        scene: &'a Scene,
        world_from_scan: &Rigid,
        settings: &CandidateSettings,
        tolerance: f32,
    ) -> Self {
        let canonical_from_world = scene.frame.canonical_from_sensor * world_from_scan.inverse();
        let x = canonical_from_world.rotation * nalgebra::Vector3::x();
        PerceivedValidity {
            scene,
            canonical_from_world,
            yaw_offset: x.y.atan2(x.x) as f32,
            blocking: blocking_unknown(&scene.voxels, &scene.surfaces, settings),
            settings: *settings,
            tolerance,
        }
    }

    /// Maps canonical = canonical_from_world * world.
    pub fn canonical_from_world(&self) -> &Rigid {
        &self.canonical_from_world
    }

    /// `b` (world frame) in the canonical frame.
    pub fn to_canonical(&self, b: &OrientedBox) -> OrientedBox {
        let p = b.bottom_center;
        let q =
            self.canonical_from_world * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64);
        OrientedBox::new(
            Point3::new(q.x as f32, q.y as f32, q.z as f32),
            b.yaw + self.yaw_offset,
            b.size,
        )
    }

    /// The perceived surface `b` (world frame) validly rests on, if any.
    pub fn surface_for(&self, b: &OrientedBox) -> Option<usize> {
        let c = self.to_canonical(b);
        let z = c.bottom_center.z;
        self.scene
            .surfaces
            .iter()
            .filter(|s| (s.height - z).abs() <= self.tolerance + 0.02)
            .find_map(|s| {
                check_placement(
                    s,
                    &self.scene.voxels,
                    self.blocking.as_deref(),
                    &c,
                    &self.settings,
                )
                .filter(|cand| (cand.position.z - z).abs() <= self.tolerance)
                .map(|_| s.id)
            })
    }

    /// Whether `b` (world frame) is valid.
    pub fn check(&self, b: &OrientedBox) -> bool {
        self.surface_for(b).is_some()
    }
}

/// Milliseconds per stage of one room.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RoomTimings {
    /// Layout generation.
    pub layout: f64,
    /// Ray casting and fusion.
    pub scan: f64,
    /// Perception of the scan.
    pub perception: f64,
    /// Object list and labellers.
    pub labels: f64,
}

/// One generated room, in memory.
#[derive(Debug, Clone)]
pub struct SynthRoom {
    /// Its slot.
    pub slot: RoomSlot,
    /// The room.
    pub room: BenchRoom,
    /// The fused scan, viewpoint 0's camera frame.
    pub scan: PointCloud,
    /// The scene file.
    pub scene: SceneFile,
    /// Organised frames (with `frames`), one per viewpoint, Kinect noise.
    pub frames: Vec<crate::synth::DepthFrame>,
    /// The perceived scene of the scan.
    pub perceived: Scene,
    /// Where the time went (the attempt that worked).
    pub timings: RoomTimings,
    /// Layouts drawn until the labeller succeeded (1 = the first).
    pub attempts: usize,
}

/// The record of a piece for `scene.json`.
pub fn furniture_record(f: &Furniture) -> FurnitureRecord {
    FurnitureRecord {
        id: f.id,
        kind: f.kind,
        bottom_center: f.bottom_center.coords.into(),
        yaw: f.yaw,
        size: f.size.into(),
        serves: f.serves,
        parts: f.parts.iter().map(PartRecord::from).collect(),
        supports: f.supports.clone(),
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Layouts tried per room before its labeller's failure is the benchmark's.
pub const MAX_ATTEMPTS: u64 = 6;

/// Makes one room (nothing is written): layout, scan, perception, labels. When the
/// labeller cannot place the room's list (a perceived surface it needs is missing), the
/// room is redrawn from the next seed of its own stream, up to [`MAX_ATTEMPTS`] times;
/// `SceneFile::seed` is the seed that worked.
pub fn synth_room(
    slot: &RoomSlot,
    settings: &SynthSettings,
    labeller: &Labeller,
) -> Result<SynthRoom> {
    let mut last = None;
    for attempt in 0..MAX_ATTEMPTS {
        let seed = if attempt == 0 {
            room_seed(settings.seed, slot.room_type, slot.index)
        } else {
            crate::rng::Stream::root(settings.seed)
                .child(
                    &format!("synth-{}-retry", slot.room_type.name()),
                    slot.index as u64 * MAX_ATTEMPTS + attempt,
                )
                .key()
        };
        match synth_room_from_seed(slot, seed, settings, labeller) {
            Ok(mut room) => {
                room.attempts = attempt as usize + 1;
                return Ok(room);
            }
            Err(e) => last = Some(e),
        }
    }
    let e = last.expect("at least one attempt");
    Err(Error::content(
        format!("generated room {}", slot.name),
        format!("{MAX_ATTEMPTS} layouts failed; the last: {e}"),
    ))
}

/// [`synth_room`] for one room seed, no retries.
pub fn synth_room_from_seed(
    slot: &RoomSlot,
    seed: u64,
    settings: &SynthSettings,
    labeller: &Labeller,
) -> Result<SynthRoom> {
    let mut timings = RoomTimings::default();
    let t = Instant::now();
    let room = layout::generate_room(
        slot.room_type,
        &mut crate::rng::stream(seed, "synth-layout", 0),
    );
    timings.layout = ms(t);

    let t = Instant::now();
    let views = scan_room::room_viewpoints(
        &room,
        &settings.scan,
        &mut crate::rng::stream(seed, "synth-views", 0),
    );
    let scan = scan_room::fused_room_scan(&room, &views, &settings.scan, seed);
    let frames = if settings.frames {
        let sensor = settings.scan.frame_sensor();
        scan_room::scan_frames(
            &scan_room::scanner_room(&room),
            &sensor,
            &views,
            seed ^ 0x5eed,
        )
    } else {
        Vec::new()
    };
    timings.scan = ms(t);

    let t = Instant::now();
    let config = PerceptionConfig {
        seed,
        ..settings.perception
    };
    let perceived = Perception::new(&config)?.run(&scan).map_err(|e| {
        Error::content(
            format!("generated room {}", slot.name),
            format!("perception failed on its scan: {e}"),
        )
    })?;
    timings.perception = ms(t);

    let t = Instant::now();
    let world_from_scan = views[0].world_from_camera();
    let validity = PerceivedValidity::new(
        &perceived,
        &world_from_scan,
        &settings.candidates,
        settings.height_tolerance,
    );
    let check = |b: &OrientedBox| validity.check(b);
    let (objects, labellings) = labeller(&room, &check, seed)?;
    timings.labels = ms(t);

    let frame_files = frames
        .iter()
        .enumerate()
        .map(|(k, _)| FrameFiles {
            depth: format!("frame_{k}_depth.png"),
            color: format!("frame_{k}_rgb.png"),
            intrinsics: format!("frame_{k}_intrinsics.json"),
            world_from_camera: crate::math::row_major(
                &views[k].world_from_camera().to_homogeneous(),
            ),
        })
        .collect();
    let scene = SceneFile {
        format: SCENE_FORMAT.into(),
        name: slot.name.clone(),
        room_type: slot.room_type,
        seed,
        scan: SCAN_FILE.into(),
        frames: frame_files,
        world_from_scan: crate::math::row_major(&world_from_scan.to_homogeneous()),
        viewpoints: views,
        room_size: room.size,
        wall_height: room.wall_height,
        furniture: room.furniture.iter().map(furniture_record).collect(),
        objects,
        labellings,
    };
    Ok(SynthRoom {
        slot: slot.clone(),
        room,
        scan,
        scene,
        frames,
        perceived,
        timings,
        attempts: 1,
    })
}

/// Writes `value` as pretty JSON, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    crate::atomic_write::write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })
}

/// Writes one room's files into `dir` (created): scan.ply, scene.json, topdown.png
/// (with `pictures`) and the organised frames (with `frames`).
pub fn write_room(dir: &Path, room: &SynthRoom, settings: &SynthSettings) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    crate::cloud::write_ply(
        &dir.join(SCAN_FILE),
        &room.scan,
        PlyEncoding::BinaryLittleEndian,
    )?;
    write_json(&dir.join(SCENE_FILE), &room.scene)?;
    let sensor = settings.scan.frame_sensor();
    let depth_scale = 0.001;
    for (frame, files) in room.frames.iter().zip(&room.scene.frames) {
        write_depth_png(&dir.join(&files.depth), frame, depth_scale)?;
        write_color_png(&dir.join(&files.color), frame)?;
        let intrinsics = Intrinsics {
            fx: sensor.fx,
            fy: sensor.fy,
            cx: sensor.cx,
            cy: sensor.cy,
            depth_scale,
        };
        write_json(&dir.join(&files.intrinsics), &intrinsics)?;
    }
    if settings.pictures {
        super::room_picture::write_room_topdown(&room.scene, &room.scan, &dir.join(TOPDOWN_FILE))?;
    }
    Ok(())
}

/// `index.json`: what a benchmark folder holds.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchmarkIndex {
    /// Always [`INDEX_FORMAT`].
    pub format: String,
    /// The generator's version.
    pub generator: String,
    /// The benchmark seed.
    pub seed: u64,
    /// The rooms, in order.
    pub rooms: Vec<IndexEntry>,
}

/// One room of the index.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IndexEntry {
    /// Folder name.
    pub name: String,
    /// Kitchen, living room or office.
    pub room_type: RoomType,
    /// `name/scene.json`.
    pub scene: String,
    /// Points in the fused scan.
    pub points: usize,
    /// Object instances in its list.
    pub objects: usize,
    /// Labellers.
    pub labellers: usize,
}

/// What one room took, for the command's report.
#[derive(Debug, Clone)]
pub struct RoomReport {
    /// Its index entry.
    pub entry: IndexEntry,
    /// Where the time went.
    pub timings: RoomTimings,
    /// Perceived support surfaces.
    pub surfaces: usize,
    /// Layouts drawn (1 = the first worked).
    pub attempts: usize,
}

/// Whether `dir` may be written: absent, empty, or a previous benchmark (it has an
/// `index.json` of [`INDEX_FORMAT`]).
pub fn check_output_dir(dir: &Path) -> Result<()> {
    if !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() {
        return Err(Error::invalid(
            "output folder",
            format!("{} exists and is not a folder", dir.display()),
        ));
    }
    let mut entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    if entries.next().is_none() {
        return Ok(());
    }
    let index = dir.join(INDEX_FILE);
    let ok = std::fs::read_to_string(&index)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v.get("format").and_then(|f| f.as_str()) == Some(INDEX_FORMAT));
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(
            "output folder",
            format!(
                "{} is not empty and holds no benchmark ({INDEX_FILE} of {INDEX_FORMAT}); refusing to write into it",
                dir.display()
            ),
        ))
    }
}

fn sibling(dir: &Path, tag: &str) -> Result<PathBuf> {
    let name = dir.file_name().ok_or_else(|| {
        Error::invalid(
            "output folder",
            format!("{} names no folder", dir.display()),
        )
    })?;
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok(parent.join(format!(
        ".{}.{tag}-{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Makes the whole benchmark into `dir`: rooms in parallel (rayon), each written into a
/// staging folder beside `dir` that replaces it only when every room succeeded.
/// `progress` hears each finished room's name and advances by one. Deterministic for a seed, whatever
/// the thread count.
pub fn write_benchmark(
    dir: &Path,
    settings: &SynthSettings,
    labeller: &Labeller,
    progress: &dyn crate::Progress,
) -> Result<Vec<RoomReport>> {
    settings.validate()?;
    check_output_dir(dir)?;
    let staging = sibling(dir, "synth-tmp")?;
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
    }
    std::fs::create_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
    let result = (|| -> Result<Vec<RoomReport>> {
        let plan = room_plan(settings.rooms);
        let reports: Vec<Result<RoomReport>> = plan
            .par_iter()
            .map(|slot| {
                let room = synth_room(slot, settings, labeller)?;
                write_room(&staging.join(&slot.name), &room, settings)?;
                let report = RoomReport {
                    entry: IndexEntry {
                        name: slot.name.clone(),
                        room_type: slot.room_type,
                        scene: format!("{}/{SCENE_FILE}", slot.name),
                        points: room.scan.len(),
                        objects: room.scene.objects.iter().map(|o| o.count).sum(),
                        labellers: room.scene.labellings.len(),
                    },
                    timings: room.timings.clone(),
                    surfaces: room.perceived.surfaces.len(),
                    attempts: room.attempts,
                };
                progress.stage(&report.entry.name);
                progress.advance(1);
                Ok(report)
            })
            .collect();
        let reports: Vec<RoomReport> = reports.into_iter().collect::<Result<_>>()?;
        let index = BenchmarkIndex {
            format: INDEX_FORMAT.into(),
            generator: GENERATOR_VERSION.into(),
            seed: settings.seed,
            rooms: reports.iter().map(|r| r.entry.clone()).collect(),
        };
        write_json(&staging.join(INDEX_FILE), &index)?;
        Ok(reports)
    })();
    let reports = match result {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&staging);
            return Err(e);
        }
    };
    // Swap the staging folder in.
    if dir.exists() {
        let old = sibling(dir, "synth-old")?;
        std::fs::rename(dir, &old).map_err(|e| Error::io(dir, e))?;
        std::fs::rename(&staging, dir).map_err(|e| Error::io(dir, e))?;
        let _ = std::fs::remove_dir_all(&old);
    } else {
        std::fs::rename(&staging, dir).map_err(|e| Error::io(dir, e))?;
    }
    Ok(reports)
}
