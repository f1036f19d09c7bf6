//! Realising one rulebook option as a candidate object box for a labeller: picking
//! the support region and anchors, turning the object the way the rule says, finding
//! the spot the rule names, adding the labeller's noise, and keeping the footprint
//! inside the region (SPEC Appendix B). The physical checks are in `labellers`.

use super::furniture::FurnitureKind as F;
use super::labellers::{normal, Labeller, Placed, Proposal, Region, EDGE_MARGIN};
use super::rulebook::{name_matches, Across, Depth, Facing, Rest, RuleOption, Side, Spot, When};
use crate::math::{Point3, Vector3};
use crate::objects::Category;
use crate::scene::OrientedBox;
use rand::Rng as _;
use std::f32::consts::{FRAC_PI_2, PI, TAU};

/// Furniture an object may face as its piece's *seat*.
const SEAT_KINDS: [F; 4] = [F::OfficeChair, F::DiningChair, F::Sofa, F::Armchair];
/// Farthest a seat may stand from a piece it does not serve and still count, metres.
const SEAT_REACH: f32 = 5.0;
/// Share of the labeller's noise used where a rule places an object relative to
/// another object or on the floor along a wall (people are more careful there).
const RELATIVE_NOISE: f32 = 0.5;

/// Uniform in lo..hi (the middle when the range is empty).
fn uni(rng: &mut crate::rng::Rng, lo: f32, hi: f32) -> f32 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        0.5 * (lo + hi)
    }
}

/// +1 or -1 at random.
fn coin(rng: &mut crate::rng::Rng) -> f32 {
    if rng.random_bool(0.5) {
        1.0
    } else {
        -1.0
    }
}

/// The yaw that turns local +y toward direction `d` (x, y).
pub(super) fn yaw_toward(d: [f32; 2]) -> f32 {
    (-d[0]).atan2(d[1])
}

/// Yaw wrapped to (-pi, pi].
fn wrap(yaw: f32) -> f32 {
    let mut y = yaw % TAU;
    if y > PI {
        y -= TAU;
    } else if y <= -PI {
        y += TAU;
    }
    y
}

/// Half the extent along unit direction `dir` of a `size` footprint turned by `yaw`.
fn half_along(size: Vector3, yaw: f32, dir: [f32; 2]) -> f32 {
    let (s, c) = yaw.sin_cos();
    let (ax, ay) = ([c, s], [-s, c]);
    0.5 * (size.x * (ax[0] * dir[0] + ax[1] * dir[1]).abs()
        + size.y * (ay[0] * dir[0] + ay[1] * dir[1]).abs())
}

/// A wall of the room: a point on it, its inward normal, its direction, its length.
struct Wall {
    origin: [f32; 2],
    normal: [f32; 2],
    along: [f32; 2],
    length: f32,
}

fn walls(size: [f32; 2]) -> [Wall; 4] {
    let [sx, sy] = size;
    [
        Wall {
            origin: [0.0, 0.0],
            normal: [0.0, 1.0],
            along: [1.0, 0.0],
            length: sx,
        },
        Wall {
            origin: [sx, 0.0],
            normal: [-1.0, 0.0],
            along: [0.0, 1.0],
            length: sy,
        },
        Wall {
            origin: [sx, sy],
            normal: [0.0, -1.0],
            along: [-1.0, 0.0],
            length: sx,
        },
        Wall {
            origin: [0.0, sy],
            normal: [1.0, 0.0],
            along: [0.0, -1.0],
            length: sy,
        },
    ]
}

/// Distance from `p` to the wall's line.
fn wall_distance(w: &Wall, p: [f32; 2]) -> f32 {
    (p[0] - w.origin[0]) * w.normal[0] + (p[1] - w.origin[1]) * w.normal[1]
}

impl Labeller<'_> {
    /// One attempt at `opt` for instance `instance` of `cat` (box `size`).
    pub(super) fn propose(
        &self,
        cat: Category,
        instance: usize,
        size: Vector3,
        opt: &RuleOption,
        attempt: usize,
        rng: &mut crate::rng::Rng,
    ) -> Proposal {
        let anchor_cat = match opt.spot {
            Spot::Between(a, ..) | Spot::Beside(a, ..) => Some(a),
            _ => None,
        };
        let anchors: Vec<&Placed> = anchor_cat
            .map(|a| self.placed.iter().filter(|p| p.category == a).collect())
            .unwrap_or_default();
        if anchor_cat.is_some() && anchors.is_empty() {
            return Proposal::NotHere;
        }
        let floor = self.regions.len() - 1;
        let mut cands: Vec<usize> = match opt.rest {
            Rest::On(kinds, names) => (0..floor)
                .filter(|&i| {
                    let r = &self.regions[i];
                    r.piece
                        .is_some_and(|p| kinds.contains(&self.room.furniture[p].kind))
                        && names.iter().any(|n| name_matches(n, &r.name))
                })
                .collect(),
            Rest::Anchor => {
                let mut v: Vec<usize> = anchors.iter().map(|a| a.region).collect();
                v.sort_unstable();
                v.dedup();
                v
            }
            Rest::Floor => vec![floor],
        };
        cands.retain(|&i| fits(&self.regions[i], size) && self.when_holds(opt.when, i));
        if cands.is_empty() {
            return Proposal::NotHere;
        }

        // The region (and anchor) of this attempt.
        let mut anchor: Option<&Placed> = None;
        let ri = if anchor_cat.is_some() {
            let usable: Vec<&Placed> = anchors
                .iter()
                .copied()
                .filter(|a| cands.contains(&a.region))
                .collect();
            if usable.is_empty() {
                return Proposal::NotHere;
            }
            let a = if attempt < 3 {
                usable[instance % usable.len()]
            } else {
                usable[rng.random_range(0..usable.len())]
            };
            anchor = Some(a);
            a.region
        } else if matches!(opt.spot, Spot::Row(..)) && attempt < TRIES_SAME_ROW {
            // Rows already started, most recent first, two attempts each.
            let mut started: Vec<usize> = Vec::new();
            for p in self.placed.iter().rev() {
                if p.category == cat && cands.contains(&p.region) && !started.contains(&p.region) {
                    started.push(p.region);
                }
            }
            if started.is_empty() {
                cands[self.pick(cat, 1, cands.len(), rng)]
            } else {
                started[(attempt / 2) % started.len()]
            }
        } else {
            cands[self.pick(cat, 1, cands.len(), rng)]
        };
        let r = &self.regions[ri];
        let (hw, hd) = (0.5 * r.extent[0], 0.5 * r.extent[1]);

        // The seat this object relates to.
        let seat = match (opt.spot, r.piece) {
            (Spot::EachSeat(..), Some(p)) => {
                let served = self.seats_served(p);
                if served.is_empty() {
                    self.seat_of(p)
                } else if attempt < 3 {
                    Some(served[instance % served.len()])
                } else {
                    Some(served[rng.random_range(0..served.len())])
                }
            }
            (_, Some(p)) => self.seat_of(p),
            (_, None) => None,
        };
        let seat_xy = seat.map(|s| {
            let c = self.room.furniture[s].bottom_center;
            [c.x, c.y]
        });
        let seat_local = seat_xy.map(|s| r.to_local(s));

        // Which way it faces, before the spot is known.
        let yaw_noise = self.traits.yaw_noise * normal(rng);
        let base_yaw = match opt.facing {
            Facing::Front | Facing::Room => r.yaw,
            Facing::Seat => match seat_xy {
                Some(s) => yaw_toward([s[0] - r.center.x, s[1] - r.center.y]),
                None => r.yaw,
            },
            Facing::Anchor(deg) => anchor.map_or(r.yaw, |a| a.bx.yaw) + deg.to_radians(),
            Facing::Square => r.yaw + FRAC_PI_2 * rng.random_range(0..4) as f32,
            Facing::Any => rng.random_range(-PI..PI),
        };
        let mut yaw = base_yaw + yaw_noise;
        let ext = |yaw: f32| {
            let (s, c) = (yaw - r.yaw).sin_cos();
            [
                0.5 * (c.abs() * size.x + s.abs() * size.y),
                0.5 * (s.abs() * size.x + c.abs() * size.y),
            ]
        };
        let [ex, ey] = ext(yaw);

        // The spot, in region coordinates.
        let mut noise_share = 1.0;
        let (u, v) = match opt.spot {
            Spot::Anywhere => (uni(rng, -hw + ex, hw - ex), uni(rng, -hd + ey, hd - ey)),
            Spot::At(a, d) => (
                self.across(cat, a, seat_local, hw, ex, rng),
                self.depth(cat, d, hd, ey, rng),
            ),
            Spot::Between(_, lo, hi) => {
                let a = anchor.expect("anchor checked above");
                noise_share = RELATIVE_NOISE;
                let [ua, _] = r.to_local([a.bx.bottom_center.x, a.bx.bottom_center.y]);
                (ua, hd - ey - self.in_range(cat, lo, hi, rng))
            }
            Spot::Beside(_, side, lo, hi) => {
                let a = anchor.expect("anchor checked above");
                noise_share = RELATIVE_NOISE;
                let (ax, _) = a.bx.axes();
                let sign = match side {
                    Side::Handed => self.handed_sign(),
                    Side::Either => self.side(cat, 2, rng),
                };
                let dist =
                    0.5 * a.bx.size.x + self.in_range(cat, lo, hi, rng) + half_along(size, yaw, ax);
                let p = [
                    a.bx.bottom_center.x + sign * dist * ax[0],
                    a.bx.bottom_center.y + sign * dist * ax[1],
                ];
                let [u, v] = r.to_local(p);
                (u, v)
            }
            Spot::Row(lo, hi) => {
                noise_share = RELATIVE_NOISE;
                let row: Vec<&Placed> = self
                    .placed
                    .iter()
                    .filter(|p| p.category == cat && p.region == ri)
                    .collect();
                let local = |p: &Placed| r.to_local([p.bx.bottom_center.x, p.bx.bottom_center.y]);
                match row.first() {
                    None => {
                        let gap = self.in_range(cat, lo, hi, rng);
                        (
                            self.side(cat, 3, rng) * (hw - ex - gap),
                            -hd + ey + uni(rng, 0.0, 0.02),
                        )
                    }
                    Some(first) => {
                        // Continue the row from its far end; later attempts try
                        // either side of any member (the row may have a gap).
                        let dir = if local(first)[0] < 0.0 { 1.0 } else { -1.0 };
                        let (member, dir) = if attempt < 2 {
                            let last = row
                                .iter()
                                .max_by(|a, b| (dir * local(a)[0]).total_cmp(&(dir * local(b)[0])))
                                .expect("row is not empty");
                            (*last, dir)
                        } else {
                            (row[rng.random_range(0..row.len())], coin(rng))
                        };
                        let [um, vm] = local(member);
                        let [exm, _] = ext(member.bx.yaw);
                        (um + dir * (exm + self.in_range(cat, lo, hi, rng) + ex), vm)
                    }
                }
            }
            Spot::NearSeat(lo, hi) | Spot::EachSeat(lo, hi) => {
                let gap = self.in_range(cat, lo, hi, rng);
                match seat_local {
                    Some([us, vs]) => {
                        if vs.abs() - hd >= us.abs() - hw {
                            (
                                us.clamp(-hw + ex, (hw - ex).max(-hw + ex)),
                                vs.signum() * (hd - ey - gap),
                            )
                        } else {
                            (
                                us.signum() * (hw - ex - gap),
                                vs.clamp(-hd + ey, (hd - ey).max(-hd + ey)),
                            )
                        }
                    }
                    None => (uni(rng, -hw + ex, hw - ex), hd - ey - gap),
                }
            }
            Spot::Toward(name, lo, hi) => {
                let Some(sib) = self.sibling(ri, name) else {
                    return Proposal::NotHere;
                };
                let [us, _] = r.to_local([sib.center.x, sib.center.y]);
                let s = if us.abs() > 1e-3 {
                    us.signum()
                } else {
                    coin(rng)
                };
                let gap = self.in_range(cat, lo, hi, rng);
                (s * (hw - ex - gap), -hd + ey + uni(rng, 0.02, 0.15))
            }
            Spot::ByDoor(lo, hi) => {
                noise_share = RELATIVE_NOISE;
                let doors: Vec<usize> = (0..self.room.furniture.len())
                    .filter(|&i| self.room.furniture[i].kind == F::Door)
                    .collect();
                if doors.is_empty() {
                    return Proposal::NotHere;
                }
                let door = &self.room.furniture[doors[self.pick(cat, 4, doors.len(), rng)]];
                let dc = [door.bottom_center.x, door.bottom_center.y];
                let ws = walls(self.room.size);
                let w = ws
                    .iter()
                    .min_by(|a, b| wall_distance(a, dc).total_cmp(&wall_distance(b, dc)))
                    .expect("four walls");
                if opt.facing == Facing::Room {
                    yaw = yaw_toward(w.normal) + yaw_noise;
                }
                let door_half = half_along(door.size, door.yaw, w.along);
                let t_door =
                    (dc[0] - w.origin[0]) * w.along[0] + (dc[1] - w.origin[1]) * w.along[1];
                let t = t_door
                    + self.side(cat, 5, rng)
                        * (door_half
                            + self.in_range(cat, lo, hi, rng)
                            + half_along(size, yaw, w.along));
                let n = uni(rng, 0.01, 0.05) + half_along(size, yaw, w.normal);
                self.floor_local(r, w, t, n)
            }
            Spot::Corner(lo, hi) => {
                noise_share = RELATIVE_NOISE;
                let ws = walls(self.room.size);
                let k = self.pick(cat, 6, 4, rng);
                let (w, w2) = (&ws[k], &ws[(k + 3) % 4]);
                if opt.facing == Facing::Room {
                    let d = [w.normal[0] + w2.normal[0], w.normal[1] + w2.normal[1]];
                    yaw = yaw_toward(d) + yaw_noise;
                }
                // Corner k is wall k's origin; wall k-1 runs into it.
                let t = self.in_range(cat, lo, hi, rng) + half_along(size, yaw, w.along);
                let n = self.in_range(cat, lo, hi, rng) + half_along(size, yaw, w.normal);
                self.floor_local(r, w, t, n)
            }
            Spot::BesidePiece(kinds, lo, hi) => {
                let pieces: Vec<usize> = (0..self.room.furniture.len())
                    .filter(|&i| kinds.contains(&self.room.furniture[i].kind))
                    .collect();
                if pieces.is_empty() {
                    return Proposal::NotHere;
                }
                let f = &self.room.furniture[pieces[self.pick(cat, 7, pieces.len(), rng)]];
                let (s, c) = f.yaw.sin_cos();
                let (ax, ay) = ([c, s], [-s, c]);
                if opt.facing == Facing::Room {
                    yaw = f.yaw + yaw_noise;
                }
                let x = self.side(cat, 8, rng)
                    * (0.5 * f.size.x
                        + self.in_range(cat, lo, hi, rng)
                        + half_along(size, yaw, ax));
                let y = -0.5 * f.size.y + half_along(size, yaw, ay) + uni(rng, 0.0, 0.1);
                let p = [
                    f.bottom_center.x + x * ax[0] + y * ay[0],
                    f.bottom_center.y + x * ax[1] + y * ay[1],
                ];
                let [u, v] = r.to_local(p);
                (u, v)
            }
            Spot::AgainstWall(lo, hi) => {
                noise_share = RELATIVE_NOISE;
                let ws = walls(self.room.size);
                let k = self.pick(cat, 10, 4, rng);
                let w = &ws[k];
                if opt.facing == Facing::Room {
                    yaw = yaw_toward(w.normal) + yaw_noise;
                }
                let e = half_along(size, yaw, w.along);
                let t = uni(rng, e, w.length - e);
                let n = self.in_range(cat, lo, hi, rng) + half_along(size, yaw, w.normal);
                self.floor_local(r, w, t, n)
            }
        };

        // The labeller's untidiness, then the final turn toward the seat.
        let sigma = noise_share * self.traits.position_noise;
        let mut u = u + sigma * normal(rng);
        let mut v = v + sigma * normal(rng);
        if opt.facing == Facing::Seat {
            if let Some(s) = seat_xy {
                let p = r.to_world(u, v);
                let d = [s[0] - p[0], s[1] - p[1]];
                if d[0].hypot(d[1]) > 1e-3 {
                    yaw = yaw_toward(d) + yaw_noise;
                }
            }
        }

        // Keep the footprint on the region.
        let [ex, ey] = ext(yaw);
        let (lu, lv) = (hw - ex - EDGE_MARGIN, hd - ey - EDGE_MARGIN);
        if lu < 0.0 || lv < 0.0 || !u.is_finite() || !v.is_finite() {
            return Proposal::Miss;
        }
        u = u.clamp(-lu, lu);
        v = v.clamp(-lv, lv);
        let [x, y] = r.to_world(u, v);
        Proposal::Box(
            ri,
            OrientedBox::new(Point3::new(x, y, r.center.z), wrap(yaw), size),
        )
    }

    /// Whether the room has what `opt` needs: its furniture and named regions, its
    /// anchor category among the objects placed so far or to come.
    pub(super) fn present(&self, opt: &RuleOption) -> bool {
        let has_kind = |kinds: &[F]| self.room.furniture.iter().any(|f| kinds.contains(&f.kind));
        let rest = match opt.rest {
            Rest::On(kinds, names) => self.regions.iter().any(|r| {
                r.piece
                    .is_some_and(|p| kinds.contains(&self.room.furniture[p].kind))
                    && names.iter().any(|n| name_matches(n, &r.name))
            }),
            Rest::Anchor | Rest::Floor => true,
        };
        let spot = match opt.spot {
            Spot::Between(a, ..) | Spot::Beside(a, ..) => {
                self.placed.iter().any(|p| p.category == a)
            }
            Spot::ByDoor(..) => has_kind(&[F::Door]),
            Spot::BesidePiece(kinds, ..) => has_kind(kinds),
            Spot::Toward(name, ..) => self.regions.iter().any(|r| r.name == name),
            _ => true,
        };
        rest && spot
    }

    /// A floor point `t` along wall `w` and `n` into the room, as floor coordinates.
    fn floor_local(&self, floor: &Region, w: &Wall, t: f32, n: f32) -> (f32, f32) {
        let p = [
            w.origin[0] + t * w.along[0] + n * w.normal[0],
            w.origin[1] + t * w.along[1] + n * w.normal[1],
        ];
        let [u, v] = floor.to_local(p);
        (u, v)
    }

    fn across(
        &self,
        cat: Category,
        a: Across,
        seat_local: Option<[f32; 2]>,
        hw: f32,
        ex: f32,
        rng: &mut crate::rng::Rng,
    ) -> f32 {
        match a {
            Across::Centre => 0.0,
            Across::Seat => seat_local.map_or(0.0, |s| s[0]),
            Across::Random => uni(rng, -hw + ex, hw - ex),
            Across::End(lo, hi) => {
                self.side(cat, 9, rng) * (hw - ex - self.in_range(cat, lo, hi, rng))
            }
            Across::HandedEnd(lo, hi) => {
                self.handed_sign() * (hw - ex - self.in_range(cat, lo, hi, rng))
            }
            Across::AwayEnd(lo, hi) => {
                -self.handed_sign() * (hw - ex - self.in_range(cat, lo, hi, rng))
            }
        }
    }

    fn depth(&self, cat: Category, d: Depth, hd: f32, ey: f32, rng: &mut crate::rng::Rng) -> f32 {
        match d {
            Depth::CentreFromFront(lo, hi) => hd - self.in_range(cat, lo, hi, rng),
            Depth::Front(lo, hi) => hd - ey - self.in_range(cat, lo, hi, rng),
            Depth::Back(lo, hi) => -hd + ey + self.in_range(cat, lo, hi, rng),
            Depth::Middle => 0.0,
            Depth::Random => uni(rng, -hd + ey, hd - ey),
        }
    }

    /// Whether the option's extra condition holds on region `ri`.
    fn when_holds(&self, when: When, ri: usize) -> bool {
        match when {
            When::Always => true,
            When::FreeOf(c) => !self
                .placed
                .iter()
                .any(|p| p.region == ri && p.category == c),
            When::PieceIs(kinds) => self.regions[ri]
                .piece
                .is_some_and(|i| kinds.contains(&self.room.furniture[i].kind)),
            When::Near(kinds, dist) => self.regions[ri].piece.is_some_and(|i| {
                let c = self.room.furniture[i].bottom_center;
                self.room.furniture.iter().any(|g| {
                    kinds.contains(&g.kind)
                        && (g.bottom_center.x - c.x).hypot(g.bottom_center.y - c.y) <= dist
                })
            }),
        }
    }

    /// Seat furniture serving piece `p`, by id.
    pub(super) fn seats_served(&self, p: usize) -> Vec<usize> {
        let id = self.room.furniture[p].id;
        (0..self.room.furniture.len())
            .filter(|&i| {
                let g = &self.room.furniture[i];
                SEAT_KINDS.contains(&g.kind) && g.serves == Some(id)
            })
            .collect()
    }

    /// The seat of piece `p`: the nearest seat serving it, else the nearest seat
    /// furniture within [`SEAT_REACH`].
    pub(super) fn seat_of(&self, p: usize) -> Option<usize> {
        let f = &self.room.furniture[p];
        let dist = |i: usize| {
            let g = &self.room.furniture[i];
            (g.bottom_center.x - f.bottom_center.x).hypot(g.bottom_center.y - f.bottom_center.y)
        };
        let nearest = |v: Vec<usize>| v.into_iter().min_by(|&a, &b| dist(a).total_cmp(&dist(b)));
        let served = self.seats_served(p);
        if !served.is_empty() {
            return nearest(served);
        }
        nearest(
            (0..self.room.furniture.len())
                .filter(|&i| {
                    i != p
                        && SEAT_KINDS.contains(&self.room.furniture[i].kind)
                        && dist(i) <= SEAT_REACH
                })
                .collect(),
        )
    }

    /// The region named `name` on the same piece as region `ri`, else the nearest
    /// region of that name in the room.
    fn sibling(&self, ri: usize, name: &str) -> Option<&Region> {
        let r = &self.regions[ri];
        let named = self.regions.iter().filter(|s| s.name == name);
        named
            .clone()
            .find(|s| s.piece == r.piece && r.piece.is_some())
            .or_else(|| {
                named.min_by(|a, b| {
                    let d = |s: &Region| (s.center.x - r.center.x).hypot(s.center.y - r.center.y);
                    d(a).total_cmp(&d(b))
                })
            })
    }
}

/// Attempts at a row that continue rows the labeller has started (on regions holding
/// its objects of the same category) before any region is tried.
const TRIES_SAME_ROW: usize = 6;

/// Whether an object of `size` can rest on the region at all (some turn fits, and
/// it is not too tall).
fn fits(r: &Region, size: Vector3) -> bool {
    let [w, d] = r.extent;
    size.z <= r.headroom && ((size.x <= w && size.y <= d) || (size.y <= w && size.x <= d))
}
