//! Simulated labellers (SPEC 5, Appendix B): each draws personal traits, then places
//! the room's whole object list by the rulebook, with noise, keeping every placement
//! physically valid.
//!
//! A labeller places categories in [`rulebook::ORDER`] (anchors first). For each
//! instance it draws a rule option by weight among those valid in the room, realises
//! it with its noise (`label_spots`), and keeps the first box that is fully supported
//! by its region (footprint inside the rectangle, bottom at its height, inside its
//! headroom), meets no box of the room nor its own earlier placements, and passes
//! the caller's [`Validity`] check. A failed option is retried with new noise
//! ([`TRIES_PER_OPTION`] times), then dropped for another; fallbacks come last.
//!
//! Labellers of one room share a *room style* (drawn once per room: a weight factor
//! per option and a preferred point in every lo..hi range of the rulebook), so they
//! agree more within a room than across rooms, as people given one room do.

use super::furniture::FurnitureKind;
use super::room::BenchRoom;
use super::rulebook::{self, RuleOption};
use super::scene_file::{LabelledPlacement, LabellerTraits, Labelling, ObjectEntry};
use crate::math::{Point3, Vector3};
use crate::objects::{Catalogue, Category};
use crate::scene::OrientedBox;
use rand::{Rng as _, SeedableRng as _};

/// Whether an object box (world frame) is acceptable beyond the labeller's own checks
/// against the room's boxes and its other placements; `synth` passes the perceived
/// scene's support and collision check here, so labels match what the pipeline sees.
pub type Validity<'a> = &'a (dyn Fn(&OrientedBox) -> bool + Sync);

/// Fewest labellers per room.
pub const MIN_LABELLERS: usize = 3;
/// Most labellers per room.
pub const MAX_LABELLERS: usize = 5;
/// Attempts (fresh noise, anchors, regions) per rule option before the next one.
pub const TRIES_PER_OPTION: usize = 12;
/// Nudges tried when a proposed box is rejected, metres.
pub const SETTLE_STEPS: [f32; 3] = [0.02, 0.04, 0.06];
/// Attempts per fallback option.
pub const FALLBACK_TRIES: usize = 40;
/// Share of right-handed labellers (Appendix B).
pub const RIGHT_HANDED: f64 = 0.85;
/// Labeller position noise range, metres (Appendix B).
pub const POSITION_NOISE: (f32, f32) = (0.02, 0.10);
/// Labeller yaw noise range, degrees (Appendix B).
pub const YAW_NOISE_DEG: (f32, f32) = (5.0, 15.0);
/// Clearance kept between an object's footprint and its region's edges, metres.
pub const EDGE_MARGIN: f32 = 0.005;
/// Spread of the per-room option weight factors (log scale).
const STYLE_WEIGHT_SPREAD: f32 = 1.0;
/// Chance that a labeller makes a discrete choice (which region, which end, which
/// corner) the room's way rather than at random.
const ROOM_CONSENSUS: f64 = 0.75;
/// Spread of a labeller's draw about the room's preferred point in a lo..hi range,
/// as a share of the range.
const STYLE_RANGE_SPREAD: f32 = 0.2;

/// The object list of a room: 10-30 objects whose kinds and counts fit its type.
pub fn object_list(room: &BenchRoom, rng: &mut crate::rng::Rng) -> Vec<ObjectEntry> {
    super::object_lists::object_list(room, rng)
}

/// An instance no rule option could place.
#[derive(Debug, Clone, PartialEq)]
pub struct Unfit {
    /// Its category.
    pub category: Category,
    /// Its instance index.
    pub instance: usize,
    /// What failed, for a person.
    pub message: String,
}

/// What [`label_room_fitting`] labelled: the list, the labellings, and the dropped
/// (category, instances removed).
pub type Fitted = (Vec<ObjectEntry>, Vec<Labelling>, Vec<(Category, usize)>);

/// Like [`label_room`], but an instance that fits nowhere (for any labeller) is
/// dropped from the list, with every later instance of its category, and the room is
/// labelled again from the same random state. Returns the list actually labelled,
/// the labellings, and what was dropped (category, instances removed).
pub fn label_room_fitting(
    room: &BenchRoom,
    objects: &[ObjectEntry],
    valid: Validity<'_>,
    rng: &mut crate::rng::Rng,
) -> crate::Result<Fitted> {
    let mut list = objects.to_vec();
    let mut dropped = Vec::new();
    let start = rng.clone();
    loop {
        *rng = start.clone();
        check_list(&list)?;
        match try_label(room, &list, valid, rng) {
            Ok(labels) => return Ok((list, labels, dropped)),
            Err(u) => {
                let Some(entry) = list.iter_mut().find(|o| o.category == u.category) else {
                    return Err(crate::Error::invalid("object list", u.message));
                };
                dropped.push((u.category, entry.count - u.instance));
                entry.count = u.instance;
                list.retain(|o| o.count > 0);
                if list.is_empty() {
                    return Err(crate::Error::invalid("object list", u.message));
                }
            }
        }
    }
}

/// 3-5 labellers, each placing every instance of `objects` in `room`.
///
/// Errors when the list is empty or has a zero count, or when an instance fits
/// nowhere in the room (no rule option nor fallback yields a valid box).
pub fn label_room(
    room: &BenchRoom,
    objects: &[ObjectEntry],
    valid: Validity<'_>,
    rng: &mut crate::rng::Rng,
) -> crate::Result<Vec<Labelling>> {
    check_list(objects)?;
    try_label(room, objects, valid, rng)
        .map_err(|u| crate::Error::invalid("object list", u.message))
}

/// An empty list or a zero count is an error.
fn check_list(objects: &[ObjectEntry]) -> crate::Result<()> {
    if objects.is_empty() {
        return Err(crate::Error::invalid("object list", "no objects to label"));
    }
    if let Some(e) = objects.iter().find(|e| e.count == 0) {
        return Err(crate::Error::invalid(
            "object list",
            format!("{} has count 0", e.category),
        ));
    }
    Ok(())
}

/// Labels the room; the first instance that fits nowhere stops it.
fn try_label(
    room: &BenchRoom,
    objects: &[ObjectEntry],
    valid: Validity<'_>,
    rng: &mut crate::rng::Rng,
) -> std::result::Result<Vec<Labelling>, Unfit> {
    let n = rng.random_range(MIN_LABELLERS..=MAX_LABELLERS);
    let style = RoomStyle::draw(rng);
    let regions = Region::all(room);
    let parts: Vec<OrientedBox> = room.parts().iter().map(|p| p.shape).collect();
    let mut out = Vec::with_capacity(n);
    for l in 0..n {
        let mut lrng = crate::rng::Rng::seed_from_u64(rng.random());
        let traits = draw_traits(room, &mut lrng);
        let mut labeller = Labeller {
            room,
            regions: &regions,
            parts: &parts,
            valid,
            traits: &traits,
            style: &style,
            catalogue: Catalogue::default(),
            placed: Vec::new(),
            consensus: std::cell::Cell::new(true),
        };
        let placements = labeller.place_all(objects, &mut lrng)?;
        out.push(Labelling {
            labeller: l,
            traits,
            placements,
        });
    }
    Ok(out)
}

/// Draws one labeller's traits for `room` (Appendix B): handedness, tidiness, and
/// favourite book and laptop places among those the room offers.
pub fn draw_traits(room: &BenchRoom, rng: &mut crate::rng::Rng) -> LabellerTraits {
    let right_handed = rng.random_bool(RIGHT_HANDED);
    let position_noise = rng.random_range(POSITION_NOISE.0..=POSITION_NOISE.1);
    let yaw_noise = rng
        .random_range(YAW_NOISE_DEG.0..=YAW_NOISE_DEG.1)
        .to_radians();
    let has = |k: FurnitureKind| room.furniture.iter().any(|f| f.kind == k);
    let book_piece = |name: &str| match name {
        "bookcase" => FurnitureKind::Bookcase,
        "desk" => FurnitureKind::Desk,
        "coffee_table" => FurnitureKind::CoffeeTable,
        _ => FurnitureKind::SideTable,
    };
    let books_here: Vec<&str> = rulebook::BOOK_PREFERENCES
        .iter()
        .copied()
        .filter(|b| has(book_piece(b)))
        .collect();
    let books = if books_here.is_empty() {
        rulebook::BOOK_PREFERENCES[0]
    } else {
        books_here[rng.random_range(0..books_here.len())]
    };
    let desk = has(FurnitureKind::Desk);
    let table = has(FurnitureKind::CoffeeTable) || has(FurnitureKind::DiningTable);
    let laptop = match (desk, table) {
        (true, true) => rulebook::LAPTOP_PREFERENCES[rng.random_range(0..2)],
        (false, true) => rulebook::LAPTOP_PREFERENCES[1],
        _ => rulebook::LAPTOP_PREFERENCES[0],
    };
    LabellerTraits {
        right_handed,
        position_noise,
        yaw_noise,
        books: books.to_string(),
        laptop: laptop.to_string(),
    }
}

/// What the labellers of one room share: a weight factor per rule option and a
/// preferred point (0..1) in each category's lo..hi ranges.
pub(super) struct RoomStyle {
    weight: [[f32; 8]; 19],
    point: [f32; 19],
    choice: [u64; 19],
    favourite: [f32; 19],
}

impl RoomStyle {
    fn draw(rng: &mut crate::rng::Rng) -> RoomStyle {
        let mut weight = [[1.0; 8]; 19];
        for row in weight.iter_mut() {
            for w in row.iter_mut() {
                *w = (STYLE_WEIGHT_SPREAD * normal(rng)).exp();
            }
        }
        let point = std::array::from_fn(|_| rng.random::<f32>());
        let choice = std::array::from_fn(|_| rng.random::<u64>());
        let favourite = std::array::from_fn(|_| rng.random::<f32>());
        RoomStyle {
            weight,
            point,
            choice,
            favourite,
        }
    }
}

/// A support region of the room, or the floor, world frame.
#[derive(Debug, Clone)]
pub(super) struct Region {
    /// Index of its piece in `BenchRoom::furniture` (`None` for the floor).
    pub piece: Option<usize>,
    pub name: String,
    pub center: Point3,
    pub yaw: f32,
    pub extent: [f32; 2],
    pub headroom: f32,
}

impl Region {
    fn all(room: &BenchRoom) -> Vec<Region> {
        let mut out: Vec<Region> = room
            .furniture
            .iter()
            .enumerate()
            .flat_map(|(i, f)| {
                f.supports.iter().map(move |s| Region {
                    piece: Some(i),
                    name: s.name.clone(),
                    center: s.center,
                    yaw: s.yaw,
                    extent: s.extent,
                    headroom: s.headroom,
                })
            })
            .collect();
        out.push(Region {
            piece: None,
            name: "floor".into(),
            center: Point3::new(0.5 * room.size[0], 0.5 * room.size[1], 0.0),
            yaw: 0.0,
            extent: room.size,
            headroom: room.wall_height,
        });
        out
    }

    /// Local x (width) and y (depth, toward the front) axes.
    pub fn axes(&self) -> ([f32; 2], [f32; 2]) {
        let (s, c) = self.yaw.sin_cos();
        ([c, s], [-s, c])
    }

    /// World (x, y) of local (u, v).
    pub fn to_world(&self, u: f32, v: f32) -> [f32; 2] {
        let (ax, ay) = self.axes();
        [
            self.center.x + u * ax[0] + v * ay[0],
            self.center.y + u * ax[1] + v * ay[1],
        ]
    }

    /// Local (u, v) of world (x, y).
    pub fn to_local(&self, p: [f32; 2]) -> [f32; 2] {
        let (ax, ay) = self.axes();
        let d = [p[0] - self.center.x, p[1] - self.center.y];
        [d[0] * ax[0] + d[1] * ax[1], d[0] * ay[0] + d[1] * ay[1]]
    }

    /// Whether `b`'s footprint lies inside the rectangle, within `tol` metres.
    pub fn holds_footprint(&self, b: &OrientedBox, tol: f32) -> bool {
        let [hw, hd] = [0.5 * self.extent[0], 0.5 * self.extent[1]];
        b.corners_2d().iter().all(|c| {
            let [u, v] = self.to_local([c.x, c.y]);
            u.abs() <= hw + tol && v.abs() <= hd + tol
        })
    }
}

/// The outcome of one attempt at an option.
pub(super) enum Proposal {
    /// The option cannot apply in this room (no such furniture, no anchor object).
    NotHere,
    /// This attempt missed (no room at the spot); try again.
    Miss,
    /// A candidate box resting on region `.0`.
    Box(usize, OrientedBox),
}

/// One object a labeller has placed.
#[derive(Debug, Clone)]
pub(super) struct Placed {
    pub category: Category,
    pub instance: usize,
    pub bx: OrientedBox,
    pub region: usize,
    pub rule: String,
}

/// One labeller at work in one room.
pub(super) struct Labeller<'a> {
    pub room: &'a BenchRoom,
    pub regions: &'a [Region],
    pub parts: &'a [OrientedBox],
    pub valid: Validity<'a>,
    pub traits: &'a LabellerTraits,
    pub style: &'a RoomStyle,
    pub catalogue: Catalogue,
    pub placed: Vec<Placed>,
    /// Whether discrete choices follow the room's way now (weighted options, first
    /// half of the attempts); fallbacks and late attempts choose at random.
    pub consensus: std::cell::Cell<bool>,
}

impl Labeller<'_> {
    /// Places every instance of `objects`, anchors first; placements come back in
    /// list order.
    fn place_all(
        &mut self,
        objects: &[ObjectEntry],
        rng: &mut crate::rng::Rng,
    ) -> std::result::Result<Vec<LabelledPlacement>, Unfit> {
        let mut counts = [0usize; 19];
        for e in objects {
            counts[e.category.index()] += e.count;
        }
        for cat in rulebook::ORDER {
            for instance in 0..counts[cat.index()] {
                let p = self.place_one(cat, instance, rng)?;
                self.placed.push(p);
            }
        }
        let mut list_order: Vec<Category> = Vec::new();
        for e in objects {
            if !list_order.contains(&e.category) {
                list_order.push(e.category);
            }
        }
        let rank = |c: Category| list_order.iter().position(|&o| o == c).unwrap_or(19);
        let mut placed = self.placed.clone();
        placed.sort_by_key(|p| (rank(p.category), p.instance));
        Ok(placed
            .into_iter()
            .map(|p| {
                let r = &self.regions[p.region];
                LabelledPlacement {
                    category: p.category,
                    instance: p.instance,
                    position: p.bx.bottom_center.coords.into(),
                    yaw: p.bx.yaw,
                    furniture: r.piece.map(|i| self.room.furniture[i].id),
                    support: r.name.clone(),
                    rule: p.rule,
                }
            })
            .collect())
    }

    /// Places one instance: weighted options first, then the category's fallbacks,
    /// then the rulebook's general fallbacks.
    fn place_one(
        &self,
        cat: Category,
        instance: usize,
        rng: &mut crate::rng::Rng,
    ) -> std::result::Result<Placed, Unfit> {
        let size = self.catalogue.size(cat);
        let opts = rulebook::rules(cat);
        let mut weighted: Vec<(usize, f32)> = opts
            .iter()
            .enumerate()
            .filter(|(_, o)| o.weight > 0.0 && self.present(o))
            .map(|(i, o)| {
                let pref =
                    if rulebook::preferred(cat, o.name, &self.traits.books, &self.traits.laptop) {
                        rulebook::PREFERENCE_BOOST
                    } else {
                        1.0
                    };
                (
                    i,
                    o.weight * pref * self.style.weight[cat.index()][i.min(7)],
                )
            })
            .collect();
        let mut first = true;
        while !weighted.is_empty() {
            let total: f32 = weighted.iter().map(|w| w.1).sum();
            // The first choice is the room's favourite (a draw by the same weights
            // shared by the room's labellers) with probability ROOM_CONSENSUS.
            let u = if first && rng.random_bool(ROOM_CONSENSUS) {
                self.style.favourite[cat.index()]
            } else {
                rng.random::<f32>()
            };
            first = false;
            let mut pick = u * total;
            let mut k = weighted.len() - 1;
            for (j, w) in weighted.iter().enumerate() {
                if pick < w.1 {
                    k = j;
                    break;
                }
                pick -= w.1;
            }
            let opt = &opts[weighted[k].0];
            if let Some(p) = self.try_option(cat, instance, size, opt, rng) {
                return Ok(p);
            }
            weighted.remove(k);
        }
        let fallbacks = opts.iter().filter(|o| o.weight <= 0.0).chain(
            rulebook::FALLBACKS
                .iter()
                .filter(|f| rulebook::fallback_allows(f, cat)),
        );
        for opt in fallbacks {
            if let Some(p) = self.try_option(cat, instance, size, opt, rng) {
                return Ok(p);
            }
        }
        Err(Unfit {
            category: cat,
            instance,
            message: format!(
                "{cat} {instance} fits nowhere in this {} ({} by {} m): no rule option gives a supported, collision-free box",
                self.room.room_type.name(),
                self.room.size[0],
                self.room.size[1]
            ),
        })
    }

    /// Up to [`TRIES_PER_OPTION`] attempts at one option ([`FALLBACK_TRIES`] at a
    /// fallback).
    fn try_option(
        &self,
        cat: Category,
        instance: usize,
        size: Vector3,
        opt: &RuleOption,
        rng: &mut crate::rng::Rng,
    ) -> Option<Placed> {
        // Fallbacks search wider: they sample anywhere on many regions.
        let tries = if opt.weight > 0.0 {
            TRIES_PER_OPTION
        } else {
            FALLBACK_TRIES
        };
        for attempt in 0..tries {
            self.consensus
                .set(opt.weight > 0.0 && attempt < TRIES_PER_OPTION / 2);
            let (region, bx) = match self.propose(cat, instance, size, opt, attempt, rng) {
                Proposal::NotHere => return None,
                Proposal::Miss => continue,
                Proposal::Box(region, bx) => (region, bx),
            };
            if let Some(bx) = self.settle(region, &bx) {
                return Some(Placed {
                    category: cat,
                    instance,
                    bx,
                    region,
                    rule: format!("{cat}/{}", opt.name),
                });
            }
        }
        None
    }

    /// `bx` if it is acceptable, else the first acceptable copy nudged by up to
    /// [`SETTLE_STEPS`] in one of 8 directions, as a person shifts an object that
    /// touches a wall or a backrest until it rests freely.
    fn settle(&self, region: usize, bx: &OrientedBox) -> Option<OrientedBox> {
        if self.accepts(region, bx) {
            return Some(*bx);
        }
        for step in SETTLE_STEPS {
            for k in 0..8 {
                let a = k as f32 * std::f32::consts::FRAC_PI_4;
                let mut b = *bx;
                b.bottom_center.x += step * a.cos();
                b.bottom_center.y += step * a.sin();
                if self.accepts(region, &b) {
                    return Some(b);
                }
            }
        }
        None
    }

    /// The physical checks: supported by its region, inside its headroom, meeting
    /// no room box nor earlier placement, and accepted by the caller.
    pub fn accepts(&self, region: usize, bx: &OrientedBox) -> bool {
        let r = &self.regions[region];
        if !bx.bottom_center.iter().all(|v| v.is_finite()) || !bx.yaw.is_finite() {
            return false;
        }
        if (bx.bottom_center.z - r.center.z).abs() > 1e-5
            || bx.size.z > r.headroom
            || !r.holds_footprint(bx, 1e-4)
        {
            return false;
        }
        let lifted = lifted(bx);
        if self.parts.iter().any(|p| p.overlaps(&lifted)) {
            return false;
        }
        if self.placed.iter().any(|p| p.bx.overlaps(bx)) {
            return false;
        }
        (self.valid)(bx)
    }

    /// The labeller's draw in a lo..hi range of `cat`'s rules, about the room's
    /// preferred point.
    pub fn in_range(&self, cat: Category, lo: f32, hi: f32, rng: &mut crate::rng::Rng) -> f32 {
        let t = (self.style.point[cat.index()] + STYLE_RANGE_SPREAD * normal(rng)).clamp(0.0, 1.0);
        lo + t * (hi - lo)
    }

    /// One of `n` choices for decision `what` about `cat`: the room's choice with
    /// probability [`ROOM_CONSENSUS`] (while `consensus` holds), else uniform.
    pub fn pick(&self, cat: Category, what: u64, n: usize, rng: &mut crate::rng::Rng) -> usize {
        if n <= 1 {
            return 0;
        }
        if self.consensus.get() && rng.random_bool(ROOM_CONSENSUS) {
            (splitmix(self.style.choice[cat.index()] ^ what.wrapping_mul(0x9e37_79b9_7f4a_7c15))
                % n as u64) as usize
        } else {
            rng.random_range(0..n)
        }
    }

    /// +1 or -1 for decision `what` about `cat`, the room's way or at random.
    pub fn side(&self, cat: Category, what: u64, rng: &mut crate::rng::Rng) -> f32 {
        if self.pick(cat, what, 2, rng) == 0 {
            -1.0
        } else {
            1.0
        }
    }

    /// +1 or -1: the local x sign of the labeller's handed side.
    pub fn handed_sign(&self) -> f32 {
        if self.traits.right_handed {
            -1.0
        } else {
            1.0
        }
    }
}

/// `b` raised by a millimetre (and as much shorter), for overlap tests against the
/// box it rests on, which it only touches.
pub(super) fn lifted(b: &OrientedBox) -> OrientedBox {
    let lift = 1e-3;
    OrientedBox::new(
        b.bottom_center + Vector3::new(0.0, 0.0, lift),
        b.yaw,
        Vector3::new(b.size.x, b.size.y, (b.size.z - lift).max(lift)),
    )
}

/// The splitmix64 finaliser, to turn a room's choice seed into independent choices.
fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// A standard normal draw (Box-Muller).
pub(super) fn normal(rng: &mut crate::rng::Rng) -> f32 {
    let u1: f32 = rng.random::<f32>().max(1e-7);
    let u2: f32 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}
