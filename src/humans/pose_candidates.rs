//! Candidate human poses of a scene, the support of the DP's base distribution P0
//! (SPEC 3.7): standing types on observed floor, sitting types on seat-height
//! surfaces with room for the legs, every limb capsule free of the voxel grid and
//! never in unknown space, except the space a sitter's own chair hides.
//!
//! Roots: a world-aligned lattice (`floor_spacing` on Floor surfaces, `seat_spacing`
//! on seats), × `yaws` facing yaws, × the types. Each type keeps a root and yaw only
//! where its context is there ([`super::pose_context`]) and where every body capsule
//! is clear of the voxel grid ([`super::body_capsules`], contacts excepted).

use super::body_capsules::{body_capsules, capsule_clear_seated};
use super::pose_context::{seat_context, use_context, SeatCheck};
use super::{Body, PoseType, Skeleton};
use crate::math::Point3;
use crate::scene::{Surface, SurfaceKind};
use crate::Scene;
use rayon::prelude::*;
use std::collections::HashMap;

/// Settings of the candidate pose grid, with defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseSettings {
    /// The body.
    pub body: Body,
    /// Root grid spacing on the floor, metres (default 0.25).
    pub floor_spacing: f32,
    /// Root grid spacing on seats, metres (default 0.10).
    pub seat_spacing: f32,
    /// Facing yaws per root (default 8).
    pub yaws: usize,
}

impl Default for PoseSettings {
    fn default() -> Self {
        PoseSettings {
            body: Body::default(),
            floor_spacing: 0.25,
            seat_spacing: 0.10,
            yaws: 8,
        }
    }
}

/// One candidate pose (its activity is chosen by the model, not here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseCandidate {
    /// The skeleton type.
    pub kind: PoseType,
    /// Pelvis (hip centre), canonical frame, metres.
    pub root: Point3,
    /// Facing yaw, radians.
    pub yaw: f32,
    /// The surface it stands or sits on (index into `scene.surfaces`).
    pub surface: usize,
    /// Its joints.
    pub skeleton: Skeleton,
}

/// Every candidate pose of a scene.
#[derive(Debug, Clone, Default)]
pub struct PoseSet {
    /// The candidates, in a deterministic order.
    pub candidates: Vec<PoseCandidate>,
}

impl PoseSet {
    /// How many candidates of each type, indexed by [`PoseType::index`].
    pub fn type_counts(&self) -> [usize; 6] {
        let mut n = [0; 6];
        for c in &self.candidates {
            n[c.kind.index()] += 1;
        }
        n
    }
}

/// The candidate poses of `scene` (deterministic; parallel inside, order kept).
///
/// - Standing types (reaching, standing, leaning_forward): pelvis at
///   [`Skeleton::standing_pelvis_height`] over lattice points (`floor_spacing`) on
///   Floor surfaces (observed floor).
/// - Sitting types: pelvis [`super::skeleton::SEAT_TO_PELVIS`] over lattice points
///   (`seat_spacing`) on Seat surfaces, and on LowTable surfaces 0.35-0.55 m high
///   that have a backrest behind the pelvis (a sofa's seat is too large to be a
///   Seat); the buttocks supported by the mask, the feet reaching the floor (within
///   5 cm of ankle height) where the scan does not show a hole (single view) or
///   within 0.5 m of a Floor surface (fused scan). Every yaw is tried: the collision
///   check removes poses facing into a backrest or with the legs through furniture.
/// - Context ([`super::pose_context`]): reaching needs a shelf (or a counter-high
///   top) within reach of the raised hand, leaning_forward a table under the hands,
///   sitting_forward a table under the forearms; standing and sitting_reclined need
///   none; sitting_upright may touch a desk under its hands (typing) but needs none.
/// - Collision: every body capsule clear of occupied and unknown voxels and inside
///   the grid, except the contacts of [`super::body_capsules`] and, for sitting
///   types, the unknown space their own chair hides from the sensor (the chair
///   shadow rule of [`super::body_capsules`]).
///
/// Order: surfaces in scene order, lattice points row by row, then types in
/// [`PoseType::ALL`] order, then yaws `2 pi k / yaws`.
pub fn find_pose_candidates(scene: &Scene, settings: &PoseSettings) -> PoseSet {
    let body = settings.body;
    let yaws: Vec<f32> = (0..settings.yaws.max(1))
        .map(|k| {
            crate::math::wrap_angle(std::f64::consts::TAU * k as f64 / settings.yaws.max(1) as f64)
                as f32
        })
        .collect();
    let mut roots: Vec<(usize, Point3, bool)> = Vec::new();
    for (i, s) in scene.surfaces.iter().enumerate() {
        match s.kind {
            SurfaceKind::Floor => {
                let z = s.height + Skeleton::standing_pelvis_height(&body);
                for p in lattice(s, settings.floor_spacing) {
                    roots.push((i, Point3::new(p.0, p.1, z), false));
                }
            }
            SurfaceKind::Seat | SurfaceKind::LowTable if is_seat_height(s) => {
                let z = Skeleton::sitting_pelvis_height(s.height);
                for p in lattice(s, settings.seat_spacing) {
                    roots.push((i, Point3::new(p.0, p.1, z), true));
                }
            }
            _ => {}
        }
    }
    let per_root: Vec<Vec<PoseCandidate>> = roots
        .par_iter()
        .map(|&(si, root, sitting)| poses_at(scene, si, root, sitting, &yaws, &body))
        .collect();
    PoseSet {
        candidates: per_root.into_iter().flatten().collect(),
    }
}

/// Seat heights sitting types accept, metres.
const SEAT_RANGE: (f32, f32) = (0.30, 0.62);

fn is_seat_height(s: &Surface) -> bool {
    match s.kind {
        SurfaceKind::Seat => s.height >= SEAT_RANGE.0 && s.height <= SEAT_RANGE.1,
        SurfaceKind::LowTable => s.height >= 0.35 && s.height <= 0.55,
        _ => false,
    }
}

/// Lattice points `k * spacing` (world-aligned, so the same on every run) that fall
/// on `s`'s mask.
fn lattice(s: &Surface, spacing: f32) -> Vec<(f32, f32)> {
    let spacing = if spacing.is_finite() && spacing > 0.01 {
        spacing
    } else {
        0.25
    };
    let g = &s.grid;
    let (x0, y0) = (g.origin.x, g.origin.y);
    let (x1, y1) = (x0 + g.nx as f32 * g.cell, y0 + g.ny as f32 * g.cell);
    let (i0, i1) = ((x0 / spacing).ceil() as i64, (x1 / spacing).floor() as i64);
    let (j0, j1) = ((y0 / spacing).ceil() as i64, (y1 / spacing).floor() as i64);
    let mut out = Vec::new();
    for j in j0..=j1 {
        for i in i0..=i1 {
            let (x, y) = (i as f32 * spacing, j as f32 * spacing);
            if g.contains(x, y) {
                out.push((x, y));
            }
        }
    }
    out
}

/// Every type and yaw that fits at one root.
fn poses_at(
    scene: &Scene,
    si: usize,
    root: Point3,
    sitting: bool,
    yaws: &[f32],
    body: &Body,
) -> Vec<PoseCandidate> {
    let surface = &scene.surfaces[si];
    let mut memo: HashMap<([u32; 7], usize), bool> = HashMap::new();
    let mut out = Vec::new();
    for kind in PoseType::ALL
        .into_iter()
        .filter(|k| k.is_sitting() == sitting)
    {
        for &yaw in yaws {
            let skeleton = Skeleton::build(kind, root, yaw, body);
            if sitting && seat_context(scene, surface, &skeleton, yaw, body) != SeatCheck::Ok {
                continue;
            }
            let furniture = match use_context(scene, kind, &skeleton) {
                Some(ctx) => ctx.map(|i| &scene.surfaces[i]),
                None => continue,
            };
            let clear = body_capsules(kind, &skeleton).iter().all(|c| {
                let mut contacts: Vec<&Surface> = Vec::with_capacity(2);
                if sitting && c.part.sits() {
                    contacts.push(surface);
                }
                if let Some(f) = furniture.filter(|_| c.part.handles()) {
                    contacts.push(f);
                }
                let f = |v: f32| v.to_bits();
                let chair = sitting.then_some(surface);
                let ids = contacts.iter().fold(0usize, |h, s| h * 131 + s.id + 1) * 2
                    + usize::from(sitting);
                let key = (
                    [
                        f(c.a.x),
                        f(c.a.y),
                        f(c.a.z),
                        f(c.b.x),
                        f(c.b.y),
                        f(c.b.z),
                        f(c.r),
                    ],
                    ids,
                );
                *memo
                    .entry(key)
                    .or_insert_with(|| capsule_clear_seated(&scene.voxels, c, &contacts, chair))
            });
            if clear {
                out.push(PoseCandidate {
                    kind,
                    root,
                    yaw,
                    surface: si,
                    skeleton,
                });
            }
        }
    }
    out
}
