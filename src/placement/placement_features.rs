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

/// Indices of the features a candidate may change from the others at its (x, y)
/// on its surface: its yaw (11, 12 and each category's +3) and its resting height
/// (0 and each category's +1 dz; the yaws of one position may rest a few mm apart).
pub fn candidate_dependent(index: usize) -> bool {
    index == 0 || index == 11 || index == 12 || (index >= 13 && matches!((index - 13) % 4, 1 | 3))
}

/// The standing objects' facts the candidate features need: per category, the z
/// of its nearest standing object and, when that has a front, its yaw.
pub type NearestYaws = [Option<(f32, Option<f32>)>; 19];

/// Writes the position features (every index but the [`candidate_dependent`] ones)
/// at `c`'s surface and (x, y) into `row`, and the nearest objects' z and yaws into
/// `near`. `others`: the objects standing (the same-category ones
/// excluded by the caller, as in training).
pub fn position_features(
    room: &RoomContext,
    info: &RoomInfo,
    c: &Candidate,
    others: &[PlacedObject],
    row: &mut [f64; FEATURES],
    near: &mut NearestYaws,
) {
    let p = c.position;
    let surface = room
        .scene
        .surfaces
        .get(c.surface)
        .filter(|s| s.id == c.surface)
        .or_else(|| room.scene.surfaces.iter().find(|s| s.id == c.surface));
    row[0] = p.z as f64;
    for (i, k) in KINDS.iter().enumerate() {
        row[1 + i] = if surface.is_some_and(|s| s.kind == *k) {
            1.0
        } else {
            0.0
        };
    }
    row[7] = (surface.map(|s| s.area).unwrap_or(0.0) as f64 + 0.01).ln();
    let clear = info
        .field(c.surface)
        .map(|f| f.clearance(p.x, p.y, others))
        .unwrap_or(0.0)
        .min(CLEARANCE_CAP);
    row[8] = clear as f64;
    let [fu, fv] = info.frame.relative(p.x, p.y);
    row[9] = fu as f64;
    row[10] = fv as f64;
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
        let base = 13 + 4 * k.index();
        near[k.index()] = None;
        match nearest {
            None => {
                row[base] = DISTANCE_CAP as f64;
                row[base + 2] = 0.0;
            }
            Some((d, o)) => {
                row[base] = d.min(DISTANCE_CAP) as f64;
                let (dx, dy) = (p.x - o.position.x, p.y - o.position.y);
                let h = (dx * dx + dy * dy).sqrt();
                let kf = k.info().has_front;
                row[base + 2] = if kf && h > 1e-3 {
                    // Front of o is its local +y: (-sin yaw, cos yaw).
                    let (s, co) = o.yaw.sin_cos();
                    ((-s * dx + co * dy) / h) as f64
                } else {
                    0.0
                };
                near[k.index()] = Some((o.position.z, kf.then_some(o.yaw)));
            }
        }
    }
}

/// Writes the [`candidate_dependent`] features of `category` at `c` into `row`, with
/// `near` from [`position_features`] at the same (x, y).
pub fn candidate_features(
    info: &RoomInfo,
    category: Category,
    c: &Candidate,
    near: &NearestYaws,
    row: &mut [f64; FEATURES],
) {
    let front = category.info().has_front;
    let rel = if front {
        relative_yaw(&info.frame, c.position.x, c.position.y, c.yaw)
    } else {
        0.0
    };
    row[0] = c.position.z as f64;
    let (s, co) = rel.sin_cos();
    row[11] = co;
    row[12] = s;
    for (k, n) in near.iter().enumerate() {
        let base = 13 + 4 * k;
        (row[base + 1], row[base + 3]) = match *n {
            None => (0.0, 0.0),
            Some((z, yaw)) => (
                (c.position.z - z).clamp(-1.5, 1.5) as f64,
                match yaw {
                    Some(yaw) if front => (c.yaw - yaw).cos() as f64,
                    _ => 0.0,
                },
            ),
        };
    }
}

/// All [`FEATURES`] features of `category` at `c` (see the module doc).
pub fn placement_features(
    room: &RoomContext,
    info: &RoomInfo,
    category: Category,
    c: &Candidate,
    others: &[PlacedObject],
) -> [f64; FEATURES] {
    let mut row = [0.0; FEATURES];
    let mut near = [None; 19];
    position_features(room, info, c, others, &mut row, &mut near);
    candidate_features(info, category, c, &near, &mut row);
    row
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidate_dependent_indices() {
        let idx: Vec<usize> = (0..FEATURES).filter(|&i| candidate_dependent(i)).collect();
        assert_eq!(idx.len(), 3 + 2 * 19);
        assert_eq!(&idx[..6], &[0, 11, 12, 14, 16, 18]);
        assert_eq!(*idx.last().unwrap(), FEATURES - 1);
    }
}
