//! The classifier baseline's placement features (paper section 5: "the relative
//! distance/orientation to other objects, height, relative XY location and size of
//! its bounding boxes, etc."): [`FEATURES`] numbers per candidate.
//!
//! | index | feature |
//! |---|---|
//! | 0 | z, the resting height, metres |
//! | 1-6 | surface kind one-hot (floor, seat, low table, table, shelf, high shelf) |
//! | 7 | ln(surface area + 0.01 m²) |
//! | 8 | clearance on the surface ([`super::open_space`]), capped at 1 m |
//! | 9, 10 | folded relative room coordinates (u, v), 0 at a wall, 1 at the centre |
//! | 11, 12 | cos, sin of the yaw relative to the bearing toward the room centre |
//! | 13 + 4k .. | per category k of [`Category::ALL`], for its nearest standing object: |
//! | +0 | distance (3D, bottom centres), capped at 3 m (3 when none stands) |
//! | +1 | dz = z - its z, clamped to +-1.5 m (0 when none) |
//! | +2 | cos of the bearing of the candidate from it, relative to its front (0 when none or no front) |
//! | +3 | cos of the yaw difference, when both have a front (0 otherwise) |

use super::room_info::RoomInfo;
use super::yaw_model::relative_yaw;
use super::{PlacedObject, RoomContext};
use crate::objects::{Candidate, Category};
use crate::scene::SurfaceKind;

/// Features per candidate.
pub const FEATURES: usize = 13 + 4 * 19;
/// Cap of the distance features, metres.
pub const DISTANCE_CAP: f32 = 3.0;
/// Cap of the clearance feature, metres.
pub const CLEARANCE_CAP: f32 = 1.0;

const KINDS: [SurfaceKind; 6] = [
    SurfaceKind::Floor,
    SurfaceKind::Seat,
    SurfaceKind::LowTable,
    SurfaceKind::Table,
    SurfaceKind::Shelf,
    SurfaceKind::HighShelf,
];

/// Appends the [`FEATURES`] features of `category` at `c` (see the module doc) to
/// `out`, with `others` the objects standing (the same-category ones excluded by the
/// caller, as in training).
pub fn placement_features(
    room: &RoomContext,
    info: &RoomInfo,
    category: Category,
    c: &Candidate,
    others: &[PlacedObject],
    out: &mut Vec<f64>,
) {
    let p = c.position;
    let surface = room
        .scene
        .surfaces
        .get(c.surface)
        .filter(|s| s.id == c.surface)
        .or_else(|| room.scene.surfaces.iter().find(|s| s.id == c.surface));
    out.push(p.z as f64);
    for k in KINDS {
        out.push(if surface.is_some_and(|s| s.kind == k) {
            1.0
        } else {
            0.0
        });
    }
    out.push((surface.map(|s| s.area).unwrap_or(0.0) as f64 + 0.01).ln());
    let clear = info
        .field(c.surface)
        .map(|f| f.clearance(p.x, p.y, others))
        .unwrap_or(0.0)
        .min(CLEARANCE_CAP);
    out.push(clear as f64);
    let [fu, fv] = info.frame.relative(p.x, p.y);
    out.push(fu as f64);
    out.push(fv as f64);
    let rel = if category.info().has_front {
        relative_yaw(&info.frame, p.x, p.y, c.yaw)
    } else {
        0.0
    };
    out.push(rel.cos());
    out.push(rel.sin());
    let front = category.info().has_front;
    // Nearest standing object of each category, in one pass.
    let mut nearest: [Option<(f32, &PlacedObject)>; 19] = [None; 19];
    for o in others {
        let d = (o.position - p).norm();
        let slot = &mut nearest[o.category.index()];
        if slot.is_none_or(|(best, _)| d < best) {
            *slot = Some((d, o));
        }
    }
    for (k, nearest) in Category::ALL.into_iter().zip(nearest) {
        match nearest {
            None => out.extend([DISTANCE_CAP as f64, 0.0, 0.0, 0.0]),
            Some((d, o)) => {
                out.push(d.min(DISTANCE_CAP) as f64);
                out.push((p.z - o.position.z).clamp(-1.5, 1.5) as f64);
                let (dx, dy) = (p.x - o.position.x, p.y - o.position.y);
                let h = (dx * dx + dy * dy).sqrt();
                let kf = k.info().has_front;
                out.push(if kf && h > 1e-3 {
                    // Front of o is its local +y: (-sin yaw, cos yaw).
                    let (s, co) = o.yaw.sin_cos();
                    ((-s * dx + co * dy) / h) as f64
                } else {
                    0.0
                });
                out.push(if kf && front {
                    (c.yaw - o.yaw).cos() as f64
                } else {
                    0.0
                });
            }
        }
    }
}
