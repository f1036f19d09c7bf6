//! Room generators of the benchmark (SPEC 5, Appendix A): a kitchen, living room or
//! office of varied size, with furniture against the walls or floating, walkways and
//! the door kept clear, and no two pieces overlapping.
//!
//! Each piece is built at the origin (see [`super::furniture`]) and tried at poses
//! drawn from the room's rng; a pose is kept when the piece's footprint lies inside the
//! room, meets no other footprint, and neither it nor its *keep-clear zones* (the
//! space in front of a desk, counter, bookcase, the door's swing, the room behind a
//! dining chair) meet the other pieces. A piece that serves another (a chair and its
//! desk) is checked against that one box by box instead, so a chair may slide under
//! its desk's top.

use super::furniture::{self, Furniture};
use super::room::{BenchRoom, RoomType};
use crate::math::{Point3, Vector3};
use crate::scene::OrientedBox;
use crate::synth::{Part, PartKind};
use rand::Rng;
use std::f32::consts::{FRAC_PI_2, PI};

/// The generator's version, written to the benchmark's index.
pub const GENERATOR_VERSION: &str = "place-cloud/rooms@1";

/// Room extent drawn per side, metres (SPEC Appendix A allows 3-8; modest rooms keep
/// the scans small).
pub const ROOM_SIDE: std::ops::Range<f32> = 3.5..6.0;
/// Floor-to-ceiling height drawn, metres (SPEC Appendix A).
pub const WALL_HEIGHT: std::ops::Range<f32> = 2.5..3.0;

/// Thickness of the floor, wall and ceiling slabs, metres.
const SLAB: f32 = 0.1;

/// Generates one room of `room_type` from `rng` (deterministic for a given stream).
pub fn generate_room(room_type: RoomType, rng: &mut crate::rng::Rng) -> BenchRoom {
    // A layout that cannot hold a required piece is redrawn whole, with a new size.
    for _ in 0..200 {
        let sx = rng.random_range(ROOM_SIDE);
        let sy = rng.random_range(ROOM_SIDE);
        let wh = rng.random_range(WALL_HEIGHT);
        let mut plan = Plan::new([sx, sy]);
        let ok = match room_type {
            RoomType::Kitchen => kitchen(&mut plan, rng),
            RoomType::LivingRoom => living_room(&mut plan, rng),
            RoomType::Office => office(&mut plan, rng),
        };
        if ok {
            separate_levels(&mut plan.pieces);
            limit_headroom(&mut plan.pieces);
            return BenchRoom {
                room_type,
                size: [sx, sy],
                wall_height: wh,
                structure: structure([sx, sy], wh),
                furniture: plan.pieces,
            };
        }
    }
    unreachable!("200 room layouts in a row failed: the generator's ranges are inconsistent")
}

/// Support levels closer than this (and not shared) are pulled apart, metres.
pub const LEVEL_GAP: f32 = 0.09;
/// Levels within this of each other are made one, metres.
pub const LEVEL_SHARED: f32 = 0.02;
/// The most a level moves, metres.
pub const LEVEL_SHIFT: f32 = 0.08;

/// Keeps the room's support levels (region heights below 1.5 m) either equal or at
/// least [`LEVEL_GAP`] apart: biggest pieces first, each level of a piece moves by at
/// most [`LEVEL_SHIFT`] to the nearest height that is an established level or clear
/// of all of them (it stays where it is when none is), and the piece is stretched
/// vertically, piecewise linearly between its levels, to match.
///
/// Why: the perception stage finds support heights as peaks of one height histogram
/// per scan (`scene::surfaces`), one peak per 5 cm, so a small surface 2-7 cm from a
/// bigger one elsewhere in the room (a TV stand at 0.47 m beside a sofa seat at
/// 0.44 m) is never found, and nothing could be placed on it. Real rooms do have such
/// heights; remove this step once the perception stage finds levels per region.
fn separate_levels(pieces: &mut [Furniture]) {
    let area = |f: &Furniture| {
        f.supports
            .iter()
            .filter(|r| r.center.z < 1.5)
            .map(|r| r.extent[0] * r.extent[1])
            .fold(0.0f32, f32::max)
    };
    let mut order: Vec<usize> = (0..pieces.len()).collect();
    order.sort_by(|&a, &b| {
        area(&pieces[b])
            .total_cmp(&area(&pieces[a]))
            .then(a.cmp(&b))
    });
    let mut established: Vec<f32> = vec![0.0];
    for i in order {
        let mut own: Vec<f32> = pieces[i]
            .supports
            .iter()
            .map(|r| r.center.z)
            .filter(|&z| z < 1.5)
            .collect();
        own.sort_by(f32::total_cmp);
        own.dedup_by(|a, b| (*a - *b).abs() < 1e-4);
        if own.is_empty() {
            continue;
        }
        let mut knots = vec![(0.0f32, 0.0f32)];
        for &z in &own {
            let to = new_level(z, &established);
            established.push(to);
            knots.push((z, to));
        }
        if knots.iter().any(|(a, b)| a != b) {
            remap_heights(&mut pieces[i], &knots);
        }
    }
}

/// Where a level at `z` goes given the `established` ones (see [`separate_levels`]).
fn new_level(z: f32, established: &[f32]) -> f32 {
    let clear = |h: f32| established.iter().all(|&l| (h - l).abs() >= LEVEL_GAP);
    // Share a level within LEVEL_SHARED, else stay, else the nearest clear height.
    if let Some(&l) = established
        .iter()
        .filter(|&&l| (l - z).abs() <= LEVEL_SHARED && l > 0.0)
        .min_by(|a, b| (*a - z).abs().total_cmp(&(*b - z).abs()))
    {
        return l;
    }
    if clear(z) {
        return z;
    }
    let mut options: Vec<f32> = established
        .iter()
        .filter(|&&l| l > 0.0)
        .copied()
        .chain(
            established
                .iter()
                .flat_map(|&l| [l - LEVEL_GAP, l + LEVEL_GAP]),
        )
        .filter(|&h| (h - z).abs() <= LEVEL_SHIFT && h > 0.05)
        .filter(|&h| clear(h) || established.iter().any(|&l| l > 0.0 && (l - h).abs() < 1e-6))
        .collect();
    options.sort_by(|a, b| (*a - z).abs().total_cmp(&(*b - z).abs()));
    options.first().copied().unwrap_or(z)
}

/// Lowers each region's headroom to the lowest box of the room above it (a chair
/// seat slid under its desk's top).
fn limit_headroom(pieces: &mut [Furniture]) {
    let boxes: Vec<OrientedBox> = pieces
        .iter()
        .flat_map(|f| f.parts.iter().map(|p| p.shape))
        .collect();
    for f in pieces.iter_mut() {
        for r in &mut f.supports {
            let rect = OrientedBox::new(
                Point3::new(r.center.x, r.center.y, r.center.z),
                r.yaw,
                Vector3::new(r.extent[0] - 0.02, r.extent[1] - 0.02, 1e-3),
            );
            for b in &boxes {
                let bottom = b.bottom_center.z;
                if bottom < r.center.z + 1e-3 {
                    continue;
                }
                let mut column = *b;
                column.bottom_center.z = rect.bottom_center.z;
                column.size.z = 1.0;
                if column.overlaps(&rect) {
                    r.headroom = r.headroom.min(bottom - r.center.z);
                }
            }
        }
    }
}

/// Maps every height of `f` through the piecewise-linear map through `knots`
/// (ascending `(from, to)`, starting at (0, 0)), shifted constantly above the last.
fn remap_heights(f: &mut Furniture, knots: &[(f32, f32)]) {
    let map = |z: f32| -> f32 {
        for w in knots.windows(2) {
            let ((a0, b0), (a1, b1)) = (w[0], w[1]);
            if z <= a1 {
                let t = if a1 > a0 { (z - a0) / (a1 - a0) } else { 0.0 };
                return b0 + t * (b1 - b0);
            }
        }
        let (a, b) = knots[knots.len() - 1];
        z + (b - a)
    };
    for p in &mut f.parts {
        let (z0, z1) = p.shape.z_range();
        let (m0, m1) = (map(z0), map(z1));
        p.shape.bottom_center.z = m0;
        p.shape.size.z = m1 - m0;
    }
    for r in &mut f.supports {
        let z = r.center.z;
        let top = z + r.headroom;
        r.center.z = map(z);
        if r.headroom.is_finite() {
            r.headroom = map(top) - r.center.z;
        }
    }
    let top = f.bottom_center.z + f.size.z;
    f.bottom_center.z = map(f.bottom_center.z);
    f.size.z = map(top) - f.bottom_center.z;
}

/// Floor, ceiling and four walls around `[0, sx] x [0, sy]`.
fn structure([sx, sy]: [f32; 2], wh: f32) -> Vec<Part> {
    let t = SLAB;
    let slab = |kind, (x, y, z), (w, d, h)| Part {
        kind,
        shape: OrientedBox::new(Point3::new(x, y, z), 0.0, Vector3::new(w, d, h)),
    };
    vec![
        slab(
            PartKind::Floor,
            (sx / 2.0, sy / 2.0, -t),
            (sx + 2.0 * t, sy + 2.0 * t, t),
        ),
        slab(
            PartKind::Ceiling,
            (sx / 2.0, sy / 2.0, wh),
            (sx + 2.0 * t, sy + 2.0 * t, t),
        ),
        slab(
            PartKind::Wall,
            (-t / 2.0, sy / 2.0, 0.0),
            (t, sy + 2.0 * t, wh),
        ),
        slab(
            PartKind::Wall,
            (sx + t / 2.0, sy / 2.0, 0.0),
            (t, sy + 2.0 * t, wh),
        ),
        slab(PartKind::Wall, (sx / 2.0, -t / 2.0, 0.0), (sx, t, wh)),
        slab(PartKind::Wall, (sx / 2.0, sy + t / 2.0, 0.0), (sx, t, wh)),
    ]
}

/// A piece being laid out, with its keep-clear zones.
struct Placed {
    zones: Vec<OrientedBox>,
}

/// The furniture laid out so far.
struct Plan {
    size: [f32; 2],
    pieces: Vec<Furniture>,
    placed: Vec<Placed>,
}

/// Height of keep-clear zones (they block the whole column), metres.
const ZONE_HEIGHT: f32 = 2.0;

impl Plan {
    fn new(size: [f32; 2]) -> Self {
        Plan {
            size,
            pieces: Vec::new(),
            placed: Vec::new(),
        }
    }

    fn inside(&self, b: &OrientedBox) -> bool {
        b.corners_2d().iter().all(|c| {
            c.x >= -1e-4 && c.y >= -1e-4 && c.x <= self.size[0] + 1e-4 && c.y <= self.size[1] + 1e-4
        })
    }

    /// Whether `f` with keep-clear `zones` fits; `friend` is the piece it serves.
    fn fits(&self, f: &Furniture, zones: &[OrientedBox], friend: Option<usize>) -> bool {
        let body = f.footprint();
        if !self.inside(&body) || !zones.iter().all(|z| self.inside(z)) {
            return false;
        }
        for (i, (other, placed)) in self.pieces.iter().zip(&self.placed).enumerate() {
            if Some(i) == friend {
                let clash = f
                    .parts
                    .iter()
                    .any(|p| other.parts.iter().any(|q| p.shape.overlaps(&q.shape)));
                if clash {
                    return false;
                }
                continue;
            }
            let ob = other.footprint();
            if body.overlaps(&ob)
                || placed.zones.iter().any(|z| z.overlaps(&body))
                || zones.iter().any(|z| z.overlaps(&ob))
            {
                return false;
            }
        }
        true
    }

    /// Places `f` at `(x, y, yaw)` if it fits; returns its id.
    fn try_add(
        &mut self,
        f: &Furniture,
        (x, y, yaw): (f32, f32, f32),
        zones: &dyn Fn(&Furniture) -> Vec<OrientedBox>,
        friend: Option<usize>,
    ) -> Option<usize> {
        let id = self.pieces.len();
        let mut g = f.clone().placed(id, x, y, yaw);
        g.serves = friend;
        let z = zones(&g);
        if !self.fits(&g, &z, friend) {
            return None;
        }
        self.pieces.push(g);
        self.placed.push(Placed { zones: z });
        Some(id)
    }

    /// Removes the last `n` pieces (a group that did not fit whole).
    fn undo(&mut self, n: usize) {
        for _ in 0..n {
            self.pieces.pop();
            self.placed.pop();
        }
    }

    fn wall_len(&self, wall: usize) -> f32 {
        if wall.is_multiple_of(2) {
            self.size[0]
        } else {
            self.size[1]
        }
    }

    /// The pose of a piece of depth `depth` with its back `gap` from `wall` (0: y = 0,
    /// 1: x = sx, 2: y = sy, 3: x = 0), its front facing into the room, its centre at
    /// `along` metres along the wall (counter-clockwise from the wall's start corner).
    fn wall_pose(&self, wall: usize, along: f32, depth: f32, gap: f32) -> (f32, f32, f32) {
        let [sx, sy] = self.size;
        let off = gap + depth / 2.0;
        match wall % 4 {
            0 => (along, off, 0.0),
            1 => (sx - off, along, FRAC_PI_2),
            2 => (sx - along, sy - off, PI),
            _ => (off, sy - along, -FRAC_PI_2),
        }
    }

    /// Tries `f` against a wall (random wall unless given, random position) up to
    /// `tries` times.
    fn against_wall(
        &mut self,
        f: &Furniture,
        wall: Option<usize>,
        gap: f32,
        zones: &dyn Fn(&Furniture) -> Vec<OrientedBox>,
        rng: &mut crate::rng::Rng,
        tries: usize,
    ) -> Option<usize> {
        for _ in 0..tries {
            let w = wall.unwrap_or_else(|| rng.random_range(0..4));
            let len = self.wall_len(w);
            let half = f.size.x / 2.0;
            if len < 2.0 * half + 0.02 {
                continue;
            }
            let along = rng.random_range(half + 0.01..len - half - 0.01);
            let pose = self.wall_pose(w, along, f.size.y, gap);
            if let Some(id) = self.try_add(f, pose, zones, None) {
                return Some(id);
            }
        }
        None
    }
}

/// A box in `f`'s local frame: centre `(lx, ly)`, size `(w, d)`, as a zone.
fn local_zone(f: &Furniture, (lx, ly): (f32, f32), (w, d): (f32, f32)) -> OrientedBox {
    let [x, y] = f.to_world([lx, ly]);
    OrientedBox::new(
        Point3::new(x, y, 0.0),
        f.yaw,
        Vector3::new(w, d, ZONE_HEIGHT),
    )
}

/// The zone `depth` deep in front of `f`, as wide as it plus `extra` on each side.
fn front_zone(f: &Furniture, depth: f32, extra: f32) -> OrientedBox {
    local_zone(
        f,
        (0.0, f.size.y / 2.0 + depth / 2.0),
        (f.size.x + 2.0 * extra, depth),
    )
}

fn no_zones(_: &Furniture) -> Vec<OrientedBox> {
    Vec::new()
}

/// The door, on a random wall, with a 1 m swing zone inside the room.
fn door(plan: &mut Plan, rng: &mut crate::rng::Rng) -> bool {
    let d = furniture::door();
    plan.against_wall(&d, None, 0.0, &|f| vec![front_zone(f, 1.0, 0.1)], rng, 50)
        .is_some()
}

/// A desk (against a wall or floating) with an office chair in front of it.
fn desk_with_chair(plan: &mut Plan, rng: &mut crate::rng::Rng, floating: bool) -> bool {
    let desk = furniture::desk(rng);
    let chair = furniture::office_chair(rng);
    let zones = |f: &Furniture| vec![front_zone(f, 1.0, 0.0)];
    for _ in 0..60 {
        let id = if floating {
            let [sx, sy] = plan.size;
            let yaw = (rng.random_range(0..4) as f32) * FRAC_PI_2;
            let pose = (
                rng.random_range(0.8..sx - 0.8),
                rng.random_range(0.8..sy - 0.8),
                yaw,
            );
            // A floating desk keeps a walkway behind it too.
            plan.try_add(
                &desk,
                pose,
                &|f: &Furniture| {
                    vec![
                        front_zone(f, 1.0, 0.0),
                        local_zone(f, (0.0, -f.size.y / 2.0 - 0.3), (f.size.x, 0.6)),
                    ]
                },
                None,
            )
        } else {
            plan.against_wall(&desk, None, 0.02, &zones, rng, 1)
        };
        let Some(id) = id else { continue };
        let d = plan.pieces[id].clone();
        let lx = rng.random_range(-0.15..0.15) * d.size.x / 1.5;
        let ly = d.size.y / 2.0 + rng.random_range(0.22..0.40);
        let [x, y] = d.to_world([lx, ly]);
        let yaw = d.yaw + PI + rng.random_range(-0.35..0.35);
        if plan
            .try_add(&chair, (x, y, yaw), &no_zones, Some(id))
            .is_some()
        {
            return true;
        }
        plan.undo(1);
    }
    false
}

/// A bookcase against a wall with 0.7 m clear in front.
fn bookcase(plan: &mut Plan, rng: &mut crate::rng::Rng, low: bool) -> Option<usize> {
    let b = furniture::bookcase(low, rng);
    plan.against_wall(&b, None, 0.01, &|f| vec![front_zone(f, 0.7, 0.0)], rng, 60)
}

/// A side table against a wall or free-standing.
fn side_table(plan: &mut Plan, rng: &mut crate::rng::Rng) -> Option<usize> {
    let t = furniture::side_table(rng);
    plan.against_wall(&t, None, 0.03, &|f| vec![front_zone(f, 0.4, 0.0)], rng, 60)
}

/// A kitchen: a counter along a wall with stove and sink sections (maybe a second,
/// plain run on another wall), a dining table with 2-6 chairs, maybe a shelf or
/// bookcase and a side table.
fn kitchen(plan: &mut Plan, rng: &mut crate::rng::Rng) -> bool {
    if !door(plan, rng) {
        return false;
    }
    let zones = |f: &Furniture| vec![front_zone(f, 1.0, 0.0)];
    let mut placed = false;
    for _ in 0..40 {
        let wall = rng.random_range(0..4);
        let len = plan.wall_len(wall);
        let want = rng.random_range(2.0..3.4f32).min(len - 0.05);
        if want < 1.8 {
            continue;
        }
        let c = furniture::counter(want, true, rng);
        // Often from a corner, else anywhere along the wall.
        let half = want / 2.0;
        let along = match rng.random_range(0..3) {
            0 => half + 0.01,
            1 => len - half - 0.01,
            _ => rng.random_range(half + 0.01..(len - half - 0.01).max(half + 0.02)),
        };
        let pose = plan.wall_pose(wall, along, c.size.y, 0.0);
        if plan.try_add(&c, pose, &zones, None).is_some() {
            placed = true;
            break;
        }
    }
    if !placed {
        return false;
    }
    if rng.random_bool(0.35) {
        let len = rng.random_range(1.0..1.8);
        let c = furniture::counter(len, false, rng);
        plan.against_wall(&c, None, 0.0, &zones, rng, 40);
    }
    let chairs = rng.random_range(2..=6);
    if !dining_group(plan, rng, chairs) && !dining_group(plan, rng, 2) {
        return false;
    }
    if rng.random_bool(0.6) {
        let low = rng.random_bool(0.5);
        bookcase(plan, rng, low);
    }
    if rng.random_bool(0.2) {
        side_table(plan, rng);
    }
    true
}

/// A dining table, floating, with `n` chairs around it (long sides first, then the
/// ends), each facing the table and pulled out a little.
fn dining_group(plan: &mut Plan, rng: &mut crate::rng::Rng, n: usize) -> bool {
    let table = furniture::dining_table(rng);
    let chairs: Vec<Furniture> = (0..n).map(|_| furniture::dining_chair(rng)).collect();
    let (w, d) = (table.size.x, table.size.y);
    // Seats per long side: 1 for n <= 2 (facing each other), else up to 2 each.
    let mut slots: Vec<(f32, f32, f32)> = Vec::new(); // local (x, y, yaw)
    let per_side = if n <= 2 { 1 } else { 2.min(n.div_ceil(2)) };
    for side in [1.0f32, -1.0] {
        for k in 0..per_side {
            let x = if per_side == 1 {
                0.0
            } else {
                (k as f32 - 0.5) * w / 2.0
            };
            let yaw = if side > 0.0 { PI } else { 0.0 };
            slots.push((x, side * d / 2.0, yaw));
        }
    }
    slots.push((w / 2.0, 0.0, FRAC_PI_2));
    slots.push((-w / 2.0, 0.0, -FRAC_PI_2));
    slots.truncate(n.max(2));
    let [sx, sy] = plan.size;
    for _ in 0..80 {
        let yaw =
            if rng.random_bool(0.5) { 0.0 } else { FRAC_PI_2 } + rng.random_range(-0.05..0.05);
        let (x, y) = (
            rng.random_range(0.9..sx - 0.9),
            rng.random_range(0.9..sy - 0.9),
        );
        let Some(tid) = plan.try_add(&table, (x, y, yaw), &no_zones, None) else {
            continue;
        };
        let t = plan.pieces[tid].clone();
        let mut ok = true;
        for (k, &(lx, ly, lyaw)) in slots.iter().enumerate() {
            let c = &chairs[k];
            let out = c.size.y / 2.0 + rng.random_range(0.0..0.12);
            let (dx, dy) = if lx.abs() > 0.0 && ly == 0.0 {
                (lx.signum() * out, 0.0)
            } else {
                (0.0, ly.signum() * out)
            };
            let [cx, cy] = t.to_world([lx + dx, ly + dy]);
            let cyaw = t.yaw + lyaw + rng.random_range(-0.12..0.12);
            // Room to pull the chair out behind it.
            let zones =
                |f: &Furniture| vec![local_zone(f, (0.0, -f.size.y / 2.0 - 0.2), (f.size.x, 0.4))];
            if plan.try_add(c, (cx, cy, cyaw), &zones, Some(tid)).is_none() {
                ok = false;
                break;
            }
        }
        if ok {
            return true;
        }
        let added = plan.pieces.len() - tid;
        plan.undo(added);
    }
    false
}

/// A living room: a sofa facing a TV stand, a coffee table in front of the sofa, an
/// armchair beside the coffee table, side tables by the sofa, maybe a bookcase.
fn living_room(plan: &mut Plan, rng: &mut crate::rng::Rng) -> bool {
    if !door(plan, rng) {
        return false;
    }
    let sofa = furniture::sofa(rng);
    let tv = furniture::tv_stand(rng);
    let table = furniture::coffee_table(rng);
    let mut done = false;
    for _ in 0..80 {
        let wall = rng.random_range(0..4);
        let len = plan.wall_len(wall);
        let half = sofa.size.x / 2.0;
        if len < 2.0 * half + 0.1 {
            continue;
        }
        let along = rng.random_range(half + 0.05..len - half - 0.05);
        // Against the wall, or floating with a walkway behind.
        let gap = if rng.random_bool(0.75) {
            0.03
        } else {
            rng.random_range(0.8..1.1)
        };
        let pose = plan.wall_pose(wall, along, sofa.size.y, gap);
        let Some(sid) = plan.try_add(&sofa, pose, &|f| vec![front_zone(f, 0.3, 0.0)], None) else {
            continue;
        };
        let s = plan.pieces[sid].clone();
        // TV stand on the opposite wall, roughly on the sofa's axis.
        let opposite = (wall + 2) % 4;
        let olen = plan.wall_len(opposite);
        let th = tv.size.x / 2.0;
        let a = (olen - along + rng.random_range(-0.2..0.2)).clamp(th + 0.01, olen - th - 0.01);
        let tpose = plan.wall_pose(opposite, a, tv.size.y, 0.03);
        let Some(tid) = plan.try_add(&tv, tpose, &|f| vec![front_zone(f, 0.5, 0.0)], None) else {
            plan.undo(1);
            continue;
        };
        plan.pieces[sid].serves = Some(tid);
        // Coffee table 0.35-0.5 m in front of the sofa.
        let ly = s.size.y / 2.0 + rng.random_range(0.35..0.5) + table.size.y / 2.0;
        let [cx, cy] = s.to_world([rng.random_range(-0.1..0.1), ly]);
        if plan
            .try_add(
                &table,
                (cx, cy, s.yaw + rng.random_range(-0.04..0.04)),
                &no_zones,
                None,
            )
            .is_none()
        {
            plan.undo(2);
            continue;
        }
        done = true;
        break;
    }
    if !done {
        return false;
    }
    let (sid, tid, cid) = (
        plan.pieces.len() - 3,
        plan.pieces.len() - 2,
        plan.pieces.len() - 1,
    );
    let _ = tid;
    // Armchairs beside the coffee table, facing it.
    let wanted = if rng.random_bool(0.8) { 1 } else { 0 } + usize::from(rng.random_bool(0.3));
    let mut placed = 0;
    for _ in 0..40 {
        if placed >= wanted {
            break;
        }
        let a = furniture::armchair(rng);
        let t = plan.pieces[cid].clone();
        let side: f32 = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let lx = side * (t.size.x / 2.0 + rng.random_range(0.35..0.6) + a.size.y / 2.0);
        let [x, y] = t.to_world([lx, rng.random_range(-0.2..0.3)]);
        // Facing the table: local +y toward -side along the table's x axis.
        let yaw = t.yaw + side * FRAC_PI_2 + rng.random_range(-0.35..0.35);
        if let Some(id) = plan.try_add(&a, (x, y, yaw), &no_zones, None) {
            plan.pieces[id].serves = Some(cid);
            placed += 1;
        }
    }
    // Side tables at the sofa's ends.
    let s = plan.pieces[sid].clone();
    for side in [-1.0f32, 1.0] {
        if !rng.random_bool(0.65) {
            continue;
        }
        let st = furniture::side_table(rng);
        let lx = side * (s.size.x / 2.0 + 0.05 + st.size.x / 2.0);
        let ly = -s.size.y / 2.0 + st.size.y / 2.0 + rng.random_range(0.02..0.2);
        let [x, y] = s.to_world([lx, ly]);
        plan.try_add(&st, (x, y, s.yaw), &no_zones, None);
    }
    if rng.random_bool(0.75) {
        let low = rng.random_bool(0.3);
        bookcase(plan, rng, low);
    }
    true
}

/// An office: a desk and its chair, maybe a second desk, a bookcase, maybe a side
/// table or a small sofa.
fn office(plan: &mut Plan, rng: &mut crate::rng::Rng) -> bool {
    if !door(plan, rng) {
        return false;
    }
    let floating = rng.random_bool(0.25);
    if !desk_with_chair(plan, rng, floating) {
        return false;
    }
    if rng.random_bool(0.4) {
        desk_with_chair(plan, rng, false);
    }
    if rng.random_bool(0.85) {
        let low = rng.random_bool(0.3);
        bookcase(plan, rng, low);
    }
    if rng.random_bool(0.3) {
        bookcase(plan, rng, true);
    }
    if rng.random_bool(0.35) {
        side_table(plan, rng);
    }
    if rng.random_bool(0.25) {
        let s = furniture::sofa(rng);
        plan.against_wall(&s, None, 0.03, &|f| vec![front_zone(f, 0.5, 0.0)], rng, 40);
    } else if rng.random_bool(0.3) {
        let a = furniture::armchair(rng);
        plan.against_wall(&a, None, 0.05, &|f| vec![front_zone(f, 0.4, 0.0)], rng, 40);
    }
    true
}
