//! The benchmark's virtual depth scan of a room (SPEC 5): viewpoints at eye height from
//! the door, the corners and in front of each piece that holds objects; a ray-cast
//! frame per viewpoint with range-dependent noise and quantisation
//! ([`super::depth_sensor::scan`]); the frames fused in viewpoint 0's camera frame and
//! voxel down-sampled.

use super::furniture::{Furniture, FurnitureKind};
use super::room::BenchRoom;
use crate::cloud::{self, PointCloud};
use crate::math::Point3;
use crate::synth::{scan, DepthFrame, DepthSensor, Room, Viewpoint};
use rand::Rng;

/// How a room is scanned.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoomScanSettings {
    /// Pixels per view (default 320 x 240, a Kinect's 57° x 43° field of view).
    pub resolution: [u32; 2],
    /// Voxel size of the fused cloud's down-sampling, metres (default 0.02; 0: none).
    pub voxel: f32,
    /// Frames integrated per viewpoint, as a fusion system averages them; the fused
    /// scan's depth noise shrinks by its square root (default 16).
    pub fused_frames: u32,
    /// Eye height range of the viewpoints, metres (default 1.5-1.7).
    pub eye_height: [f32; 2],
    /// Most viewpoints in front of individual pieces (default 12).
    pub max_piece_views: usize,
}

impl Default for RoomScanSettings {
    fn default() -> Self {
        RoomScanSettings {
            resolution: [320, 240],
            voxel: 0.02,
            fused_frames: 16,
            eye_height: [1.5, 1.7],
            max_piece_views: 12,
        }
    }
}

impl RoomScanSettings {
    /// The sensor of a single frame (Kinect noise).
    pub fn frame_sensor(&self) -> DepthSensor {
        DepthSensor::kinect(self.resolution[0], self.resolution[1])
    }

    /// The sensor of the fused scan: a frame's noise over `sqrt(fused_frames)`.
    pub fn fused_sensor(&self) -> DepthSensor {
        let mut s = self.frame_sensor();
        let k = (self.fused_frames.max(1) as f32).sqrt();
        s.noise_a /= k;
        s.noise_b /= k;
        s
    }
}

/// The room as the scanner sees it: every box.
pub fn scanner_room(room: &BenchRoom) -> Room {
    Room::from_parts(
        room.room_type.name(),
        room.size,
        room.wall_height,
        room.parts(),
    )
}

/// Whether an eye at `(x, y)` stands 0.3 m inside the walls and 0.15 m clear of
/// every piece's footprint (a person holding the sensor stands beside furniture).
fn eye_is_free(room: &BenchRoom, x: f32, y: f32) -> bool {
    eye_is_free_over(room, x, y, false)
}

/// [`eye_is_free`], ignoring pieces lower than 1 m when `over_low` (the sensor held
/// over a coffee table or a sofa).
fn eye_is_free_over(room: &BenchRoom, x: f32, y: f32, over_low: bool) -> bool {
    let m = 0.3;
    if x < m || y < m || x > room.size[0] - m || y > room.size[1] - m {
        return false;
    }
    let p = Point3::new(x, y, 0.5);
    room.furniture
        .iter()
        .filter(|f| f.kind != FurnitureKind::Door && !(over_low && f.size.z < 1.0))
        .all(|f| {
            let mut b = f.footprint().inflated(0.15);
            b.bottom_center.z = 0.0;
            b.size.z = 1.0;
            !b.contains(&p)
        })
}

/// Height the views of a piece aim at: the middle of its regions below eye height.
fn aim_height(f: &Furniture) -> f32 {
    let zs: Vec<f32> = f
        .supports
        .iter()
        .map(|s| s.center.z)
        .filter(|&z| z < 1.3)
        .collect();
    if zs.is_empty() {
        0.5
    } else {
        let lo = zs.iter().cloned().fold(f32::MAX, f32::min);
        let hi = zs.iter().cloned().fold(f32::MIN, f32::max);
        0.5 * (lo + hi)
    }
}

/// The viewpoints of `room`: the first from just inside the door (it defines the
/// fused cloud's frame), one looking back at the door and the floor beside it, then
/// one from each corner looking at the room's centre, then
/// one in front of each piece that holds objects (desks, tables, counters, sofas,
/// armchairs, bookcases, TV stands, side tables; at most `settings.max_piece_views`),
/// 1.0-2.4 m from its front, looking at its regions below eye height, then two raised
/// views (2.3 m, or 0.25 m under the ceiling) over each dining table. Eye heights are
/// drawn from `settings.eye_height`; every eye stands clear of the furniture.
pub fn room_viewpoints(
    room: &BenchRoom,
    settings: &RoomScanSettings,
    rng: &mut crate::rng::Rng,
) -> Vec<Viewpoint> {
    let [sx, sy] = room.size;
    let [h0, h1] = settings.eye_height;
    let centre = [sx / 2.0, sy / 2.0];
    let eye_h = |rng: &mut crate::rng::Rng| rng.random_range(h0..h1.max(h0 + 1e-3));
    let mut views = Vec::new();
    // From the door (or the first free point walking in from it).
    if let Some(d) = room
        .furniture
        .iter()
        .find(|f| f.kind == FurnitureKind::Door)
    {
        for step in [0.5f32, 0.8, 1.1, 1.4, 1.8] {
            let [x, y] = d.to_world([rng.random_range(-0.2..0.2), step]);
            if eye_is_free(room, x, y) {
                views.push(Viewpoint {
                    eye: [x, y, eye_h(rng)],
                    target: [centre[0], centre[1], 0.5],
                });
                break;
            }
        }
    }
    // Back toward the door, so the floor by it (where shoes go) is seen, and along
    // the door's wall.
    if let Some(d) = room
        .furniture
        .iter()
        .find(|f| f.kind == FurnitureKind::Door)
    {
        'door: for dist in [2.4f32, 2.0, 1.7, 1.4, 1.1] {
            for lat in [0.0f32, 0.5, -0.5, 1.0, -1.0] {
                let [x, y] = d.to_world([lat, dist]);
                if eye_is_free(room, x, y) {
                    let [tx, ty] = d.to_world([0.0, 0.3]);
                    views.push(Viewpoint {
                        eye: [x, y, eye_h(rng)],
                        target: [tx, ty, 0.2],
                    });
                    break 'door;
                }
            }
        }
    }
    // Corners, walking toward the centre until free.
    for (cx, cy) in [(0.0, 0.0), (sx, 0.0), (sx, sy), (0.0, sy)] {
        for t in [0.1f32, 0.18, 0.26, 0.34] {
            let x = cx + (centre[0] - cx) * t + rng.random_range(-0.05..0.05);
            let y = cy + (centre[1] - cy) * t + rng.random_range(-0.05..0.05);
            if eye_is_free(room, x, y) {
                views.push(Viewpoint {
                    eye: [x, y, eye_h(rng)],
                    target: [centre[0], centre[1], rng.random_range(0.3..0.7)],
                });
                break;
            }
        }
    }
    // In front of each piece with regions: the first free eye of a few distances and
    // sideways offsets, tried in an order drawn from the rng.
    let mut piece_views = 0;
    for f in &room.furniture {
        if piece_views >= settings.max_piece_views {
            break;
        }
        let wanted = matches!(
            f.kind,
            FurnitureKind::Desk
                | FurnitureKind::Sofa
                | FurnitureKind::Armchair
                | FurnitureKind::DiningTable
                | FurnitureKind::TvStand
                | FurnitureKind::Counter
                | FurnitureKind::Bookcase
                | FurnitureKind::SideTable
        );
        if !wanted {
            continue;
        }
        let aim = aim_height(f);
        let mut tries: Vec<(f32, f32)> = Vec::new();
        for dist in [1.7f32, 1.4, 2.0, 1.2, 2.4, 1.0] {
            let mut lat = [0.0f32, 0.3, -0.3, 0.6, -0.6, 0.9, -0.9];
            // Shuffle the sideways offsets (Fisher-Yates on the rng).
            for k in (1..lat.len()).rev() {
                lat.swap(k, rng.random_range(0..=k));
            }
            tries.extend(lat.iter().map(|l| (dist, l * f.size.x.max(1.0) * 0.5)));
        }
        // Strictly clear first; else held over low furniture (under 1 m).
        let passes = [false, true];
        'piece: for over_low in passes {
            for &(dist, lateral) in &tries {
                let [x, y] = f.to_world([lateral, f.size.y / 2.0 + dist]);
                if eye_is_free_over(room, x, y, over_low) {
                    let [tx, ty] = f.to_world([0.0, 0.0]);
                    views.push(Viewpoint {
                        eye: [x, y, eye_h(rng)],
                        target: [tx, ty, aim],
                    });
                    piece_views += 1;
                    break 'piece;
                }
            }
        }
    }
    // Over each dining table, raised (the sensor held up): two views looking down at
    // the table and the seats of the chairs around it, which no eye-height view sees
    // (the top hides the far chairs, the backs the near ones).
    let raised = (room.wall_height - 0.25).min(2.3);
    for f in room
        .furniture
        .iter()
        .filter(|f| f.kind == FurnitureKind::DiningTable)
    {
        for side in [-1.0f32, 1.0] {
            let [x, y] = f.to_world([side * f.size.x / 4.0, 0.0]);
            let [tx, ty] = f.to_world([side * f.size.x / 4.0, side * 0.35]);
            views.push(Viewpoint {
                eye: [x, y, raised],
                target: [tx, ty, 0.45],
            });
        }
    }
    if views.is_empty() {
        views.push(Viewpoint {
            eye: [centre[0], centre[1], eye_h(rng)],
            target: [0.0, 0.0, 0.5],
        });
    }
    views
}

/// One ray-cast frame per viewpoint; frame `k` draws its noise from
/// `stream(seed, "synth-scan", k)`.
pub fn scan_frames(
    room: &Room,
    sensor: &DepthSensor,
    views: &[Viewpoint],
    seed: u64,
) -> Vec<DepthFrame> {
    views
        .iter()
        .enumerate()
        .map(|(k, v)| {
            scan(
                room,
                sensor,
                v,
                &mut crate::rng::stream(seed, "synth-scan", k as u64),
            )
        })
        .collect()
}

/// The frames fused in viewpoint 0's camera frame (x right, y down, z forward),
/// unorganised, coloured, voxel down-sampled by `voxel` metres (0: not).
pub fn fuse_frames(
    frames: &[DepthFrame],
    sensor: &DepthSensor,
    views: &[Viewpoint],
    voxel: f32,
) -> PointCloud {
    let cam0 = views[0].world_from_camera();
    let mut points = Vec::new();
    let mut colors = Vec::new();
    for (frame, view) in frames.iter().zip(views) {
        // scan0_from_camera = inverse(world_from_cam0) * world_from_camera
        let t = cam0.inverse() * view.world_from_camera();
        for (_, p, c) in frame.points(sensor) {
            let q = t * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64);
            points.push(Point3::new(q.x as f32, q.y as f32, q.z as f32));
            colors.push(c);
        }
    }
    let mut out = PointCloud::from_points(points);
    out.colors = Some(colors);
    if voxel > 0.0 {
        out = cloud::voxel_downsample(&out, voxel);
    }
    out
}

/// The fused scan of `room` from `views` with `settings`, noise from `seed`.
pub fn fused_room_scan(
    room: &BenchRoom,
    views: &[Viewpoint],
    settings: &RoomScanSettings,
    seed: u64,
) -> PointCloud {
    let sensor = settings.fused_sensor();
    let frames = scan_frames(&scanner_room(room), &sensor, views, seed);
    fuse_frames(&frames, &sensor, views, settings.voxel)
}
