//! The body of a pose as capsules, and their collision check against the voxel grid
//! with the contacts a pose legitimately makes (SPEC 3.5 and 3.7).
//!
//! Contact rule (documented in [`crate::humans::find_pose_candidates`]):
//! - the floor: every capsule is clipped to stay [`FLOOR_CONTACT`] plus its radius
//!   above z = 0, so the feet (the lowest 5 cm: shoes, floor noise) never count;
//! - a contact surface (the seat of a sitting pose, for its trunk, pelvis and
//!   thighs; the table its forearms rest on, the counter or shelf it leans on or
//!   reaches to, for its arms): voxels in its top slab, from
//!   [`SLAB_BELOW`] under to [`SLAB_ABOVE`] over its height and over its mask (grown
//!   by [`SLAB_GROW`]), are ignored, occupied or unknown. Its edges and supports below the
//!   slab still block.
//!
//! Everything else blocks: occupied voxels, unknown voxels and space outside the grid,
//! except an isolated occupied voxel (no occupied voxel among its 26 neighbours): a
//! stray point or flying pixel in mid-air, not something a body bumps into.
//!
//! Chair shadow (single views only): a pose sitting on a seat may overlap the unknown
//! voxels its own chair hides from the sensor, those whose line of sight to the sensor
//! first meets an occupied voxel within [`CHAIR_REACH`] of the seat's mask, between
//! [`FLOOR_CONTACT`] and [`CHAIR_TOP`] above the seat (the chair). A chair seen from behind hides its seat,
//! the space over it and the legroom in front of it behind its own backrest: that is
//! where its user sits, and nothing else there was seen. Unknown space hidden by
//! anything else (a desk, a cupboard, another chair) still blocks, for every part.

use super::{Joint, PoseType, Skeleton};
use crate::math::{Point3, Vector3};
use crate::scene::{segment_box_distance, segment_point_distance, Surface, VoxelGrid, VoxelState};

/// Height above the floor below which nothing of a pose is checked, metres.
pub const FLOOR_CONTACT: f32 = 0.05;
/// A contact surface's slab reaches this far below its height, metres.
pub const SLAB_BELOW: f32 = 0.10;
/// A contact surface's slab reaches this far above its height, metres (depth noise).
pub const SLAB_ABOVE: f32 = 0.03;

/// Which part of the body a capsule is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Part {
    /// Neck to pelvis.
    Trunk,
    /// The head.
    Head,
    /// Shoulder to shoulder.
    Shoulders,
    /// Hip to hip.
    Pelvis,
    /// Shoulder to elbow.
    UpperArm,
    /// Elbow to wrist.
    Forearm,
    /// Hip to knee.
    Thigh,
    /// Knee to ankle.
    Shank,
}

impl Part {
    /// True for the parts resting on a seat: trunk (its bottom), pelvis, thighs.
    pub fn sits(self) -> bool {
        matches!(self, Part::Trunk | Part::Pelvis | Part::Thigh)
    }

    /// True for the parts that touch furniture in use: the arms.
    pub fn handles(self) -> bool {
        matches!(self, Part::UpperArm | Part::Forearm)
    }
}

/// One body part: a segment and a radius, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// One end.
    pub a: Point3,
    /// The other end.
    pub b: Point3,
    /// Radius.
    pub r: f32,
    /// What it is.
    pub part: Part,
}

/// The capsules of a pose of `kind`. Radii, metres: head 0.09, trunk 0.09 standing and
/// 0.06 seated (the back rests against a backrest), shoulder girdle 0.06 (0.04
/// seated), pelvis 0.08, upper arm 0.045, forearm 0.04, thigh 0.065, shank 0.05.
pub fn body_capsules(kind: PoseType, s: &Skeleton) -> Vec<Capsule> {
    use Joint::*;
    let j = |k: Joint| s.joint(k);
    let head_base = j(Neck) + (j(Head) - j(Neck)) * 0.4;
    let pelvis = s.pelvis();
    let (trunk, girdle) = if kind.is_sitting() {
        (0.06, 0.04)
    } else {
        (0.09, 0.06)
    };
    let raw = [
        (j(Neck), pelvis, trunk, Part::Trunk),
        (head_base, j(Head), 0.09, Part::Head),
        (j(LeftShoulder), j(RightShoulder), girdle, Part::Shoulders),
        (j(LeftHip), j(RightHip), 0.08, Part::Pelvis),
        (j(LeftShoulder), j(LeftElbow), 0.045, Part::UpperArm),
        (j(LeftElbow), j(LeftHand), 0.04, Part::Forearm),
        (j(RightShoulder), j(RightElbow), 0.045, Part::UpperArm),
        (j(RightElbow), j(RightHand), 0.04, Part::Forearm),
        (j(LeftHip), j(LeftKnee), 0.065, Part::Thigh),
        (j(LeftKnee), j(LeftFoot), 0.05, Part::Shank),
        (j(RightHip), j(RightKnee), 0.065, Part::Thigh),
        (j(RightKnee), j(RightFoot), 0.05, Part::Shank),
    ];
    raw.iter()
        .filter_map(|&(a, b, r, part)| clip_above_floor(Capsule { a, b, r, part }))
        .collect()
}

/// The part of `c` whose lowest point stays [`FLOOR_CONTACT`] above z = 0 (`None`
/// when nothing is left).
fn clip_above_floor(c: Capsule) -> Option<Capsule> {
    let zmin = FLOOR_CONTACT + c.r;
    let (mut a, mut b) = (c.a, c.b);
    if a.z < zmin && b.z < zmin {
        return None;
    }
    if b.z < zmin {
        std::mem::swap(&mut a, &mut b);
    }
    if a.z < zmin {
        let t = (zmin - a.z) / (b.z - a.z);
        a += (b - a) * t;
    }
    Some(Capsule { a, b, ..c })
}

/// How far beyond a contact surface's mask its slab reaches, metres: the mask is
/// eroded at the edges (a seat's rounded front edge is not in it).
pub const SLAB_GROW: f32 = 0.15;

/// True when (x, y) lies on `s`'s mask or within [`SLAB_GROW`] of it (tested on the
/// surface's cell pattern).
fn near_mask(s: &Surface, x: f32, y: f32) -> bool {
    within_mask(s, x, y, SLAB_GROW)
}

/// True when (x, y) lies on `s`'s mask or within `radius` of it (tested on the
/// surface's cell pattern).
fn within_mask(s: &Surface, x: f32, y: f32, radius: f32) -> bool {
    if s.grid.contains(x, y) {
        return true;
    }
    let c = s.grid.cell;
    let n = (radius / c).ceil() as i32;
    (-n..=n).any(|j| {
        (-n..=n).any(|i| {
            let (dx, dy) = (i as f32 * c, j as f32 * c);
            dx * dx + dy * dy <= radius * radius && s.grid.contains(x + dx, y + dy)
        })
    })
}

/// Voxel index range `[lo, hi)` along axis `k` covering `[v0, v1]`, clamped.
fn range(g: &VoxelGrid, k: usize, v0: f32, v1: f32) -> (usize, usize) {
    let o = g.origin[k];
    let n = g.dims[k] as f32;
    let i0 = ((v0 - o) / g.size).floor().clamp(0.0, n) as usize;
    let i1 = ((v1 - o) / g.size).floor().clamp(-1.0, n - 1.0) as isize + 1;
    (i0, i1.max(0) as usize)
}

/// True when occupied voxel (ix, iy, iz) has no occupied neighbour (26-neighbourhood).
pub fn isolated(g: &VoxelGrid, ix: usize, iy: usize, iz: usize) -> bool {
    for dz in -1i64..=1 {
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                if dx == 0 && dy == 0 && dz == 0 {
                    continue;
                }
                let (x, y, z) = (ix as i64 + dx, iy as i64 + dy, iz as i64 + dz);
                if x < 0 || y < 0 || z < 0 {
                    continue;
                }
                if g.state(x as usize, y as usize, z as usize) == VoxelState::Occupied {
                    return false;
                }
            }
        }
    }
    true
}

/// A chair's occluders reach this far above its seat, metres (a high backrest).
pub const CHAIR_TOP: f32 = 0.80;
/// A chair's occluders reach this far beyond its seat's mask, metres: the perceived
/// mask of a chair seen from behind is its visible strip plus the completed shadow
/// (up to 0.24 m, see [`crate::scene::extract_surfaces`]), and the chair's base, armrests
/// and backrest stand up to ~0.2 m beyond the seat itself.
pub const CHAIR_REACH: f32 = 0.50;

/// True when unknown voxel (ix, iy, iz) is hidden from the sensor by the chair of
/// `seat` (see the module doc): marching from its centre toward the sensor in half
/// voxel steps, the first occupied voxel lies within [`CHAIR_REACH`] of the seat's
/// mask, between [`FLOOR_CONTACT`] above the floor and [`CHAIR_TOP`] above the seat.
/// False for fused scans (no sensor) and when nothing occupied is met.
pub fn hidden_by_chair(g: &VoxelGrid, ix: usize, iy: usize, iz: usize, seat: &Surface) -> bool {
    let Some(sensor) = g.sensor() else {
        return false;
    };
    let start = g.voxel_min(ix, iy, iz) + Vector3::repeat(0.5 * g.size);
    let d = sensor - start;
    let len = d.norm();
    if len <= g.size {
        return false;
    }
    let step = 0.5 * g.size;
    let own = [ix, iy, iz];
    let mut t = step;
    while t < len {
        let q = start + d * (t / len);
        t += step;
        let Some(v) = g.voxel_of(&q) else {
            return false;
        };
        if v == own || g.state(v[0], v[1], v[2]) != VoxelState::Occupied {
            continue;
        }
        return q.z >= FLOOR_CONTACT
            && q.z <= seat.height + CHAIR_TOP
            && within_mask(seat, q.x, q.y, CHAIR_REACH);
    }
    false
}

/// True when capsule `c` touches no occupied or unknown voxel and stays inside the
/// grid, ignoring the top slabs of `contacts` (see the module doc). Same geometry as
/// [`VoxelGrid::capsule_is_free`] with `unknown_blocks = true`.
pub fn capsule_clear(g: &VoxelGrid, c: &Capsule, contacts: &[&Surface]) -> bool {
    capsule_clear_seated(g, c, contacts, None)
}

/// [`capsule_clear`] for a pose sitting on `chair`: unknown voxels that chair hides
/// from the sensor ([`hidden_by_chair`]) do not block either.
pub fn capsule_clear_seated(
    g: &VoxelGrid,
    c: &Capsule,
    contacts: &[&Surface],
    chair: Option<&Surface>,
) -> bool {
    let r = c.r.max(0.0);
    let lo = c.a.inf(&c.b) - Vector3::repeat(r);
    let hi = c.a.sup(&c.b) + Vector3::repeat(r);
    let (glo, ghi) = g.bounds();
    if (0..3).any(|k| lo[k] < glo[k] || hi[k] > ghi[k]) {
        return false;
    }
    let (x0, x1) = range(g, 0, lo.x, hi.x);
    let (y0, y1) = range(g, 1, lo.y, hi.y);
    let (k0, k1) = range(g, 2, lo.z, hi.z);
    let s = g.size;
    for iz in k0..k1 {
        for iy in y0..y1 {
            for ix in x0..x1 {
                let st = g.states[g.index(ix, iy, iz)];
                let m = g.voxel_min(ix, iy, iz);
                let (m0, m1) = match st {
                    VoxelState::Free => continue,
                    VoxelState::Occupied => {
                        let (za, zb) = g.occupied_z_range(ix, iy, iz).unwrap_or((m.z, m.z + s));
                        (Point3::new(m.x, m.y, za), Point3::new(m.x + s, m.y + s, zb))
                    }
                    VoxelState::Unknown => (m, m + Vector3::repeat(s)),
                };
                let centre = Point3::from((m0.coords + m1.coords) * 0.5);
                let dc = segment_point_distance(&c.a, &c.b, &centre);
                if dc >= r + 0.5 * (m1 - m0).norm() {
                    continue;
                }
                if dc >= r && segment_box_distance(&c.a, &c.b, &m0, &m1) >= r {
                    continue;
                }
                let in_contact = contacts.iter().any(|sf| {
                    m0.z >= sf.height - SLAB_BELOW
                        && m1.z <= sf.height + SLAB_ABOVE
                        && near_mask(sf, centre.x, centre.y)
                });
                let stray = st == VoxelState::Occupied && isolated(g, ix, iy, iz);
                let shadow = st == VoxelState::Unknown
                    && chair.is_some_and(|seat| hidden_by_chair(g, ix, iy, iz, seat));
                if !(in_contact || stray || shadow) {
                    return false;
                }
            }
        }
    }
    true
}
