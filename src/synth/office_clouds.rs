//! The small generated clouds committed in `clouds/`: a fused multi-view scan of an
//! office (binary PLY with colours) and one organised view of it (16-bit depth PNG,
//! colour PNG and intrinsics JSON), each with a `.scene.json` of the generator's facts.
//!
//! Regenerate with `scripts/make_clouds.sh` (`place-cloud make-clouds clouds`).

use super::depth_sensor::{scan, DepthFrame, DepthSensor, Viewpoint};
use super::parts::{OfficeSettings, Part, Room, RoomFacts};
use crate::cloud::{self, Intrinsics, PlyEncoding, PointCloud};
use crate::math::{Point3, Real};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The fused scan's file name in `clouds/`.
pub const FUSED_NAME: &str = "office_small.ply";
/// The organised view's depth PNG in `clouds/`.
pub const VIEW_DEPTH_NAME: &str = "office_view_depth.png";
/// The organised view's colour PNG in `clouds/`.
pub const VIEW_COLOR_NAME: &str = "office_view_rgb.png";
/// The organised view's intrinsics in `clouds/`.
pub const VIEW_INTRINSICS_NAME: &str = "office_view_intrinsics.json";

/// Settings of the committed clouds.
#[derive(
    Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
pub struct CloudSettings {
    /// Seed of the room and every scan (default 2012).
    pub seed: u64,
    /// Fused scan: pixels per view (default 320 x 240).
    pub fused_resolution: [u32; 2],
    /// Fused scan: voxel size of the down-sampling, metres (default 0.02).
    pub fused_voxel: Real,
    /// Fused scan: frames integrated per viewpoint, as a fusion system averages them;
    /// depth noise shrinks by its square root (default 16).
    pub fused_frames: u32,
    /// Organised view: pixels (default 320 x 240).
    pub view_resolution: [u32; 2],
}

impl Default for CloudSettings {
    fn default() -> Self {
        CloudSettings {
            seed: 2012,
            fused_resolution: [320, 240],
            fused_voxel: 0.02,
            fused_frames: 16,
            view_resolution: [320, 240],
        }
    }
}

/// What the generator knows about a cloud it wrote (the `.scene.json` beside it).
#[derive(Debug, Clone, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct SceneFacts {
    /// "place-cloud/generated-scene@1".
    pub format: String,
    /// The cloud (or depth PNG) this describes.
    pub scan: String,
    /// Seed of the room and the scans.
    pub seed: u64,
    /// The frame the cloud's coordinates are in.
    pub cloud_frame: String,
    /// Maps cloud coordinates to the room's world frame (z up, floor z = 0), 4x4
    /// row-major: the ground truth of `canonical_from_sensor` up to a yaw and shift.
    pub world_from_cloud: [f64; 16],
    /// Height of the cloud frame's origin above the floor, metres.
    pub sensor_height: Real,
    /// The floor normal (world +z) in cloud coordinates.
    pub up_in_cloud: [f64; 3],
    /// Room facts (desk, seat and shelf heights), world frame.
    pub room: RoomFacts,
    /// Every box, world frame: kind, bottom centre, yaw, size.
    pub parts: Vec<PartRecord>,
    /// The sensor model.
    pub sensor: DepthSensor,
    /// Viewpoints, world frame; the first defines the cloud frame.
    pub viewpoints: Vec<Viewpoint>,
    /// Down-sampling voxel, metres (0 for none).
    pub voxel: Real,
    /// Points written.
    pub points: usize,
}

/// A box of the room, for the facts file.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct PartRecord {
    /// What it belongs to.
    pub kind: super::parts::PartKind,
    /// Bottom-face centre, metres.
    pub bottom_center: [Real; 3],
    /// Yaw about z, radians.
    pub yaw: Real,
    /// (w, d, h), metres.
    pub size: [Real; 3],
}

impl From<&Part> for PartRecord {
    fn from(p: &Part) -> Self {
        PartRecord {
            kind: p.kind,
            bottom_center: p.shape.bottom_center.coords.into(),
            yaw: p.shape.yaw,
            size: p.shape.size.into(),
        }
    }
}

/// The office every committed cloud shows.
pub fn office_room(seed: u64) -> Room {
    Room::office(
        &OfficeSettings::default(),
        &mut crate::rng::stream(seed, "bench-room", 0),
    )
}

/// Five viewpoints at eye height (1.45-1.55 m), looking a little down, jittered by the
/// seed: two close to the desk (the first defines the cloud frame), three over the room.
pub fn fused_viewpoints(room: &Room, seed: u64) -> Vec<Viewpoint> {
    use rand::Rng;
    let mut rng = crate::rng::stream(seed, "bench-viewpoints", 0);
    let [sx, sy] = room.size;
    let [dx, dy] = room.facts.desk_center;
    let mut j = |r: Real| rng.random_range(-r..r);
    let mut views = vec![
        // Walking up to the desk: close views from both sides, looking down at the top.
        Viewpoint {
            eye: [dx - 0.5 + j(0.1), dy - 1.6 + j(0.1), 1.55 + j(0.05)],
            target: [dx + 0.1, dy, 0.6],
        },
        Viewpoint {
            eye: [dx + 0.9 + j(0.1), dy - 1.5 + j(0.1), 1.50 + j(0.05)],
            target: [dx - 0.2, dy, 0.6],
        },
        // The room: from the door corner, toward the bookcase, and back toward the door.
        Viewpoint {
            eye: [0.5 + j(0.1), 0.5 + j(0.1), 1.50 + j(0.05)],
            target: [sx * 0.6, sy * 0.7, 0.6],
        },
        Viewpoint {
            eye: [0.6 + j(0.1), sy / 2.0 + j(0.2), 1.45 + j(0.05)],
            target: [sx, sy / 2.5, 0.9],
        },
        Viewpoint {
            eye: [sx - 0.8 + j(0.1), sy - 0.6 + j(0.1), 1.50 + j(0.05)],
            target: [0.6, 0.4, 0.5],
        },
    ];
    for v in &mut views {
        v.target[2] += j(0.05);
    }
    views
}

/// The organised view: from 1.40 m, diagonally across the room, looking down at the desk
/// and chair so the chair hides little of the desk top.
pub fn view_viewpoint(room: &Room) -> Viewpoint {
    let [dx, dy] = room.facts.desk_center;
    Viewpoint {
        eye: [dx + 1.3, dy - 2.2, 1.40],
        target: [dx - 0.1, dy, 0.5],
    }
}

fn inverse_point(t: &crate::math::Rigid, p: &Point3) -> Point3 {
    let q = t.inverse_transform_point(&nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64));
    Point3::new(q.x as Real, q.y as Real, q.z as Real)
}

/// Scans `room` from every viewpoint and fuses the views in the first camera's frame
/// (as KinectFusion-style tools write them), unorganised, then voxel down-samples.
pub fn fused_scan(
    room: &Room,
    sensor: &DepthSensor,
    views: &[Viewpoint],
    seed: u64,
    voxel: Real,
) -> PointCloud {
    let cam0 = views[0].world_from_camera();
    let mut points = Vec::new();
    let mut colors = Vec::new();
    for (k, view) in views.iter().enumerate() {
        let frame = scan(
            room,
            sensor,
            view,
            &mut crate::rng::stream(seed, "bench-scan", k as u64),
        );
        let pose = view.world_from_camera();
        for (_, p, c) in frame.points(sensor) {
            let w = pose * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64);
            points.push(inverse_point(
                &cam0,
                &Point3::new(w.x as Real, w.y as Real, w.z as Real),
            ));
            colors.push(c);
        }
    }
    let mut cloud = PointCloud::from_points(points);
    cloud.colors = Some(colors);
    if voxel > 0.0 {
        cloud = cloud::voxel_downsample(&cloud, voxel);
    }
    cloud
}

fn facts(
    scan_name: &str,
    seed: u64,
    room: &Room,
    sensor: &DepthSensor,
    views: Vec<Viewpoint>,
    voxel: Real,
    points: usize,
) -> SceneFacts {
    let world_from_cloud = views[0].world_from_camera();
    let up = world_from_cloud.inverse_transform_vector(&nalgebra::Vector3::z());
    SceneFacts {
        format: "place-cloud/generated-scene@1".into(),
        scan: scan_name.into(),
        seed,
        cloud_frame: "camera of viewpoint 0 (x right, y down, z forward)".into(),
        world_from_cloud: crate::math::row_major(&world_from_cloud.to_homogeneous()),
        sensor_height: views[0].eye[2],
        up_in_cloud: up.into(),
        room: room.facts.clone(),
        parts: room.parts.iter().map(PartRecord::from).collect(),
        sensor: *sensor,
        viewpoints: views,
        voxel,
        points,
    }
}

fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    crate::atomic_write::write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })
}

/// Writes a depth frame as a 16-bit grey PNG in units of `depth_scale` metres (0 = none).
pub fn write_depth_png(path: &Path, frame: &DepthFrame, depth_scale: f64) -> Result<()> {
    let mut bytes = Vec::with_capacity(frame.depth.len() * 2);
    for &z in &frame.depth {
        let d = (z as f64 / depth_scale).round().clamp(0.0, u16::MAX as f64) as u16;
        bytes.extend_from_slice(&d.to_be_bytes());
    }
    write_png(
        path,
        frame.width,
        frame.height,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &bytes,
    )
}

/// Writes a frame's colours as an 8-bit RGB PNG.
pub fn write_color_png(path: &Path, frame: &DepthFrame) -> Result<()> {
    let bytes: Vec<u8> = frame.color.iter().flatten().copied().collect();
    write_png(
        path,
        frame.width,
        frame.height,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &bytes,
    )
}

fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    bytes: &[u8],
) -> Result<()> {
    crate::atomic_write::write_atomic(path, |w| {
        let mut enc = png::Encoder::new(w, width, height);
        enc.set_color(color);
        enc.set_depth(depth);
        enc.set_compression(png::Compression::High);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(bytes)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}

/// Makes every committed cloud in `dir` (created if missing); returns the files written.
/// Deterministic: the same settings give the same bytes.
pub fn make_clouds(dir: &Path, settings: &CloudSettings) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let seed = settings.seed;
    let room = office_room(seed);
    let mut written = Vec::new();

    // The fused scan.
    let [w, h] = settings.fused_resolution;
    let mut sensor = DepthSensor::kinect(w, h);
    let averaging = (settings.fused_frames.max(1) as Real).sqrt();
    sensor.noise_a /= averaging;
    sensor.noise_b /= averaging;
    let views = fused_viewpoints(&room, seed);
    let cloud = fused_scan(&room, &sensor, &views, seed, settings.fused_voxel);
    let path = dir.join(FUSED_NAME);
    cloud::write_ply(&path, &cloud, PlyEncoding::BinaryLittleEndian)?;
    written.push(path);
    let f = facts(
        FUSED_NAME,
        seed,
        &room,
        &sensor,
        views,
        settings.fused_voxel,
        cloud.len(),
    );
    let path = dir.join("office_small.scene.json");
    write_json(&path, &f)?;
    written.push(path);

    // The organised view.
    let [w, h] = settings.view_resolution;
    let sensor = DepthSensor::kinect(w, h);
    let view = view_viewpoint(&room);
    let frame = scan(
        &room,
        &sensor,
        &view,
        &mut crate::rng::stream(seed, "bench-view", 0),
    );
    let depth_scale = 0.001;
    let path = dir.join(VIEW_DEPTH_NAME);
    write_depth_png(&path, &frame, depth_scale)?;
    written.push(path);
    let path = dir.join(VIEW_COLOR_NAME);
    write_color_png(&path, &frame)?;
    written.push(path);
    let intrinsics = Intrinsics {
        fx: sensor.fx,
        fy: sensor.fy,
        cx: sensor.cx,
        cy: sensor.cy,
        depth_scale,
    };
    let path = dir.join(VIEW_INTRINSICS_NAME);
    write_json(&path, &intrinsics)?;
    written.push(path);
    let valid = frame.depth.iter().filter(|&&z| z > 0.0).count();
    let f = facts(
        VIEW_DEPTH_NAME,
        seed,
        &room,
        &sensor,
        vec![view],
        0.0,
        valid,
    );
    let path = dir.join("office_view.scene.json");
    write_json(&path, &f)?;
    written.push(path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fused_scan_sits_in_the_first_camera_frame() {
        // Small and unthinned: the floor points, mapped back to the world, lie at z ~ 0.
        let seed = 5;
        let room = office_room(seed);
        let sensor = DepthSensor::kinect(80, 60);
        let views = fused_viewpoints(&room, seed);
        let cloud = fused_scan(&room, &sensor, &views, seed, 0.0);
        assert!(cloud.len() > 5 * 80 * 60 / 2, "{} points", cloud.len());
        let f = facts("x", seed, &room, &sensor, views.clone(), 0.0, cloud.len());
        assert!((f.sensor_height - views[0].eye[2]).abs() < 1e-6);
        let w = views[0].world_from_camera();
        let zs: Vec<f64> = cloud
            .points
            .iter()
            .map(|p| (w * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64)).z)
            .collect();
        let on_floor = zs.iter().filter(|z| z.abs() < 0.03).count();
        assert!(
            on_floor > cloud.len() / 10,
            "{on_floor} floor points of {}",
            cloud.len()
        );
        assert!(zs
            .iter()
            .all(|&z| z > -0.06 && z < room.wall_height as f64 + 0.06));
    }
}
