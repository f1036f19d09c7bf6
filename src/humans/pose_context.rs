//! What a pose needs around it besides free space (SPEC 3.7): a seat under the
//! buttocks and floor under the feet for sitting types, and for the poses that use
//! furniture (reaching, leaning_forward, sitting_forward) the surface they use.

use super::{Body, Joint, PoseType, Skeleton};
use crate::math::{Point3, Vector3};
use crate::scene::{Surface, SurfaceKind, VoxelState};
use crate::Scene;

/// Why a seated pose does or does not fit its seat.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeatCheck {
    /// It fits.
    Ok,
    /// The seat does not carry the buttocks (pelvis and 8 cm to the sides and back).
    Unsupported,
    /// A LowTable-kind seat (a sofa) with no backrest behind the pelvis.
    NoBackrest,
    /// A foot does not reach the floor (more than 5 cm above ankle height).
    FeetHang,
    /// No floor under a foot (see `floor_seen_missing`).
    NoFloor,
}

/// True when (x, y) is within `radius` of `s`'s mask (tested on a 0.1 m pattern).
pub fn near_surface(s: &Surface, x: f32, y: f32, radius: f32) -> bool {
    if s.grid.contains(x, y) {
        return true;
    }
    let n = (radius / 0.1).round() as i32;
    for j in -n..=n {
        for i in -n..=n {
            let (dx, dy) = (i as f32 * 0.1, j as f32 * 0.1);
            if dx * dx + dy * dy <= radius * radius + 1e-6 && s.grid.contains(x + dx, y + dy) {
                return true;
            }
        }
    }
    false
}

fn facing(yaw: f32) -> (Vector3, Vector3) {
    let (s, c) = yaw.sin_cos();
    (Vector3::new(-s, c, 0.0), Vector3::new(c, s, 0.0))
}

/// Whether the seated `skeleton` (facing `yaw`) fits `seat`: the buttocks on the
/// mask (the pelvis on it, two of three points 8 cm to the sides and back within
/// 3 cm of it), a backrest for LowTable-kind seats (sofas; a coffee table has none),
/// both feet on the floor (assumed at z = 0) where the sensor did not see through it.
pub fn seat_context(
    scene: &Scene,
    seat: &Surface,
    skeleton: &Skeleton,
    yaw: f32,
    body: &Body,
) -> SeatCheck {
    let (fwd, right) = facing(yaw);
    let p = skeleton.pelvis();
    let support = [Vector3::zeros(), right * 0.08, -right * 0.08, -fwd * 0.08];
    let carried = support[1..]
        .iter()
        .filter(|d| near_surface(seat, p.x + d.x, p.y + d.y, 0.03))
        .count();
    if !seat.grid.contains(p.x, p.y) || carried < 2 {
        return SeatCheck::Unsupported;
    }
    if seat.kind == SurfaceKind::LowTable && !has_backrest(scene, seat.height, &p, &fwd) {
        return SeatCheck::NoBackrest;
    }
    for f in [Joint::LeftFoot, Joint::RightFoot] {
        let q = skeleton.joint(f);
        if q.z > body.ankle() + 0.05 {
            return SeatCheck::FeetHang;
        }
        if floor_seen_missing(scene, &q) {
            return SeatCheck::NoFloor;
        }
    }
    SeatCheck::Ok
}

/// True when there is evidently no floor under `q`. A single view: the sensor saw
/// through the floor there (a hole, a stairwell), i.e. the voxels at z = -1.5 and
/// +1.5 cm are free and in view; floor hidden by the seat or a desk (unknown), or
/// outside the view, counts as there. A fused scan (empty means unscanned as much as
/// free): no Floor surface within 0.5 m.
fn floor_seen_missing(scene: &Scene, q: &Point3) -> bool {
    let g = &scene.voxels;
    if g.sensor().is_none() {
        return !scene
            .surfaces
            .iter()
            .any(|s| s.kind == SurfaceKind::Floor && near_surface(s, q.x, q.y, 0.5));
    }
    [-0.015f32, 0.015]
        .iter()
        .all(|&z| match g.voxel_of(&Point3::new(q.x, q.y, z)) {
            Some([x, y, k]) => g.state(x, y, k) == VoxelState::Free && g.in_view(x, y, k),
            None => false,
        })
}

/// A backrest behind the pelvis: among the columns 0.12-0.45 m behind it, one
/// solidly occupied 0.15-0.40 m above the seat (4 of 9 samples) and empty 0.55-0.80 m
/// above it (a sofa's back ends there), and none occupied over most of that upper band
/// (a wall or a TV right behind: a TV stand or a sideboard, not a sofa).
fn has_backrest(scene: &Scene, seat_h: f32, pelvis: &Point3, fwd: &Vector3) -> bool {
    let occupied = |d: f32, z0: f32| {
        (0..9)
            .filter(|&k| {
                let z = seat_h + z0 + 0.03 * k as f32;
                let q = Point3::new(pelvis.x - fwd.x * d, pelvis.y - fwd.y * d, z);
                scene.voxels.state_at(&q) == VoxelState::Occupied
            })
            .count()
    };
    let columns: Vec<(usize, usize)> = (0..12)
        .map(|i| {
            let d = 0.12 + 0.03 * i as f32;
            (occupied(d, 0.15), occupied(d, 0.55))
        })
        .collect();
    columns.iter().any(|&(band, above)| band >= 4 && above == 0)
        && !columns.iter().any(|&(_, above)| above >= 6)
}

/// The furniture a pose of `kind` uses: `None` when it needs some and there is none,
/// `Some(None)` when it needs none, `Some(Some(i))` with the first fitting surface:
/// - reaching: a Shelf or HighShelf, or a Table-kind top at least 0.85 m high,
///   between 0.85 m and 0.4 m above the raised hand, within 0.3 m of it horizontally;
/// - sitting_upright (optional, for the contact rule): a Table-kind top from 0.10 m
///   below to 0.06 m above the hands, under a hand (within 0.1 m): a desk it types on;
/// - leaning_forward: a Table-kind top 0.02-0.30 m below the hands, under a hand
///   (within 0.1 m);
/// - sitting_forward: a Table-kind top up to 0.15 m below the elbows, under both
///   hands and forearm middles (within 0.05 m).
pub fn use_context(scene: &Scene, kind: PoseType, skeleton: &Skeleton) -> Option<Option<usize>> {
    let j = |k: Joint| skeleton.joint(k);
    let find = |ok: &dyn Fn(&Surface) -> bool| scene.surfaces.iter().position(ok);
    match kind {
        PoseType::Standing | PoseType::SittingReclined => Some(None),
        PoseType::SittingUpright => {
            // Optional: a desk at elbow height under the hands (typing) is touched.
            let hands = [j(Joint::LeftHand), j(Joint::RightHand)];
            Some(find(&|s: &Surface| {
                s.kind == SurfaceKind::Table
                    && hands
                        .iter()
                        .all(|h| s.height >= h.z - 0.10 && s.height <= h.z + 0.06)
                    && hands.iter().any(|h| near_surface(s, h.x, h.y, 0.1))
            }))
        }
        PoseType::Reaching => {
            let h = j(Joint::RightHand);
            find(&|s: &Surface| {
                let kind_ok = matches!(s.kind, SurfaceKind::Shelf | SurfaceKind::HighShelf)
                    || (s.kind == SurfaceKind::Table && s.height >= 0.85);
                kind_ok
                    && s.height >= 0.85
                    && s.height <= h.z + 0.4
                    && near_surface(s, h.x, h.y, 0.3)
            })
            .map(Some)
        }
        PoseType::LeaningForward => {
            let hands = [j(Joint::LeftHand), j(Joint::RightHand)];
            find(&|s: &Surface| {
                s.kind == SurfaceKind::Table
                    && hands
                        .iter()
                        .all(|h| s.height <= h.z - 0.02 && s.height >= h.z - 0.30)
                    && hands.iter().any(|h| near_surface(s, h.x, h.y, 0.1))
            })
            .map(Some)
        }
        PoseType::SittingForward => {
            let pts = [
                j(Joint::LeftHand),
                j(Joint::RightHand),
                nalgebra::center(&j(Joint::LeftHand), &j(Joint::LeftElbow)),
                nalgebra::center(&j(Joint::RightHand), &j(Joint::RightElbow)),
            ];
            let ez = j(Joint::LeftElbow).z.min(j(Joint::RightElbow).z);
            find(&|s: &Surface| {
                s.kind == SurfaceKind::Table
                    && s.height <= ez
                    && s.height >= ez - 0.15
                    && pts.iter().all(|p| near_surface(s, p.x, p.y, 0.05))
            })
            .map(Some)
        }
    }
}
