//! The simulated labellers and their rulebook (SPEC 5, Appendix B), on rooms built by
//! hand here (a desk with its chair, a sofa, coffee and side tables, a TV stand, a
//! counter with stove and sink sections, dining table and chairs, bookcases, doors),
//! so these checks do not depend on the room generator. The checks take any
//! `BenchRoom`, so they can run on generated rooms too.

use place_cloud::math::{Point3, Vector3};
use place_cloud::objects::Category as C;
use place_cloud::rng::stream;
use place_cloud::scene::OrientedBox;
use place_cloud::synth::furniture::{Furniture, FurnitureKind as F, SupportRegion};
use place_cloud::synth::labellers::{label_room, object_list, MAX_LABELLERS, MIN_LABELLERS};
use place_cloud::synth::object_lists::{MAX_OBJECTS, MIN_OBJECTS};
use place_cloud::synth::{
    generate_room, BenchRoom, LabelledPlacement, Labelling, ObjectEntry, RoomType,
};
use place_cloud::synth::{Part, PartKind};
use rand::Rng as _;
use std::f32::consts::{FRAC_PI_2, PI};

// ---------------------------------------------------------------------------------
// A small hand-made room builder (test only).
// ---------------------------------------------------------------------------------

/// Builds one room: structure first, then furniture pieces in local frames.
struct Builder {
    room: BenchRoom,
}

/// A piece under construction: origin and yaw in the world, boxes and regions in its
/// local frame (x across, y toward its front, z up).
struct Piece {
    kind: F,
    part: PartKind,
    origin: [f32; 2],
    yaw: f32,
    size: [f32; 3],
    parts: Vec<Part>,
    supports: Vec<SupportRegion>,
    serves: Option<usize>,
}

impl Piece {
    fn new(kind: F, part: PartKind, origin: [f32; 2], yaw: f32, size: [f32; 3]) -> Piece {
        Piece {
            kind,
            part,
            origin,
            yaw,
            size,
            parts: Vec::new(),
            supports: Vec::new(),
            serves: None,
        }
    }

    fn world(&self, x: f32, y: f32) -> [f32; 2] {
        let (s, c) = self.yaw.sin_cos();
        [
            self.origin[0] + c * x - s * y,
            self.origin[1] + s * x + c * y,
        ]
    }

    /// A box with bottom centre (x, y, z) local and size (w, d, h).
    fn bx(mut self, x: f32, y: f32, z: f32, w: f32, d: f32, h: f32) -> Piece {
        let [wx, wy] = self.world(x, y);
        self.parts.push(Part {
            kind: self.part,
            shape: OrientedBox::new(Point3::new(wx, wy, z), self.yaw, Vector3::new(w, d, h)),
        });
        self
    }

    /// A support region centred at local (x, y), height z, extent (w, d).
    #[allow(clippy::too_many_arguments)]
    fn region(
        mut self,
        name: &str,
        x: f32,
        y: f32,
        z: f32,
        w: f32,
        d: f32,
        headroom: f32,
    ) -> Piece {
        let [wx, wy] = self.world(x, y);
        self.supports.push(SupportRegion {
            name: name.into(),
            center: Point3::new(wx, wy, z),
            yaw: self.yaw,
            extent: [w, d],
            headroom,
        });
        self
    }
}

impl Builder {
    fn new(room_type: RoomType, size: [f32; 2], wall_height: f32) -> Builder {
        let [sx, sy] = size;
        let t = 0.1;
        let slab = |x: f32, y: f32, z: f32, w: f32, d: f32, h: f32, kind: PartKind| Part {
            kind,
            shape: OrientedBox::new(Point3::new(x, y, z), 0.0, Vector3::new(w, d, h)),
        };
        let structure = vec![
            slab(
                sx / 2.0,
                sy / 2.0,
                -t,
                sx + 2.0 * t,
                sy + 2.0 * t,
                t,
                PartKind::Floor,
            ),
            slab(
                sx / 2.0,
                sy / 2.0,
                wall_height,
                sx + 2.0 * t,
                sy + 2.0 * t,
                t,
                PartKind::Ceiling,
            ),
            slab(
                -t / 2.0,
                sy / 2.0,
                0.0,
                t,
                sy + 2.0 * t,
                wall_height,
                PartKind::Wall,
            ),
            slab(
                sx + t / 2.0,
                sy / 2.0,
                0.0,
                t,
                sy + 2.0 * t,
                wall_height,
                PartKind::Wall,
            ),
            slab(sx / 2.0, -t / 2.0, 0.0, sx, t, wall_height, PartKind::Wall),
            slab(
                sx / 2.0,
                sy + t / 2.0,
                0.0,
                sx,
                t,
                wall_height,
                PartKind::Wall,
            ),
        ];
        Builder {
            room: BenchRoom {
                room_type,
                size,
                wall_height,
                structure,
                furniture: Vec::new(),
            },
        }
    }

    /// Adds a piece; returns its id.
    fn add(&mut self, p: Piece) -> usize {
        let id = self.room.furniture.len();
        let [x, y] = p.origin;
        self.room.furniture.push(Furniture {
            id,
            kind: p.kind,
            bottom_center: Point3::new(x, y, 0.0),
            yaw: p.yaw,
            size: Vector3::new(p.size[0], p.size[1], p.size[2]),
            parts: p.parts,
            supports: p.supports,
            serves: p.serves,
        });
        id
    }

    fn headroom(&self, z: f32) -> f32 {
        self.room.wall_height - z
    }

    fn desk(&mut self, o: [f32; 2], yaw: f32, w: f32, d: f32, h: f32) -> usize {
        let hr = self.headroom(h);
        let p = Piece::new(F::Desk, PartKind::Desk, o, yaw, [w, d, h])
            .bx(0.0, 0.0, h - 0.03, w, d, 0.03)
            .bx(-w / 2.0 + 0.015, 0.0, 0.0, 0.03, d, h - 0.03)
            .bx(w / 2.0 - 0.015, 0.0, 0.0, 0.03, d, h - 0.03)
            .region("top", 0.0, 0.0, h, w, d, hr);
        self.add(p)
    }

    fn chair(&mut self, kind: F, o: [f32; 2], yaw: f32, seat: f32, serves: usize) -> usize {
        let mut p = Piece::new(kind, PartKind::Chair, o, yaw, [0.5, 0.5, 1.0])
            .bx(0.0, 0.0, seat - 0.07, 0.5, 0.5, 0.07)
            .bx(0.0, -0.24, seat, 0.44, 0.06, 1.0 - seat)
            .bx(0.0, 0.0, 0.0, 0.06, 0.06, seat - 0.07)
            .region("seat", 0.0, 0.03, seat, 0.5, 0.44, 0.5);
        p.serves = Some(serves);
        self.add(p)
    }

    fn bookcase(&mut self, o: [f32; 2], yaw: f32, w: f32, d: f32, h: f32, pitch: f32) -> usize {
        let mut p = Piece::new(F::Bookcase, PartKind::Bookcase, o, yaw, [w, d, h])
            .bx(-w / 2.0 + 0.01, 0.0, 0.0, 0.02, d, h)
            .bx(w / 2.0 - 0.01, 0.0, 0.0, 0.02, d, h)
            .bx(0.0, -d / 2.0 + 0.01, 0.0, w - 0.04, 0.02, h)
            .bx(0.0, 0.01, h - 0.02, w - 0.04, d - 0.02, 0.02);
        let mut z = 0.06;
        let mut k = 0;
        while z + 0.02 + pitch < h - 0.02 {
            p = p.bx(0.0, 0.01, z, w - 0.04, d - 0.02, 0.02).region(
                &format!("board_{k}"),
                0.0,
                0.01,
                z + 0.02,
                w - 0.04,
                d - 0.02,
                pitch - 0.02,
            );
            z += pitch;
            k += 1;
        }
        let hr = self.headroom(h);
        p = p.region("top", 0.0, 0.0, h, w, d, hr);
        self.add(p)
    }

    fn door(&mut self, o: [f32; 2], yaw: f32) -> usize {
        let p = Piece::new(F::Door, PartKind::Door, o, yaw, [0.9, 0.04, 2.05])
            .bx(0.0, 0.0, 0.0, 0.9, 0.04, 2.05);
        self.add(p)
    }

    fn table(&mut self, kind: F, o: [f32; 2], yaw: f32, w: f32, d: f32, h: f32) -> usize {
        let hr = self.headroom(h);
        let mut p =
            Piece::new(kind, PartKind::Desk, o, yaw, [w, d, h]).bx(0.0, 0.0, h - 0.03, w, d, 0.03);
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            p = p.bx(
                sx * (w / 2.0 - 0.03),
                sy * (d / 2.0 - 0.03),
                0.0,
                0.04,
                0.04,
                h - 0.03,
            );
        }
        p = p.region("top", 0.0, 0.0, h, w, d, hr);
        self.add(p)
    }

    fn tv_stand(&mut self, o: [f32; 2], yaw: f32, w: f32, d: f32, h: f32) -> usize {
        let hr = self.headroom(h);
        let p = Piece::new(F::TvStand, PartKind::Desk, o, yaw, [w, d, h])
            .bx(0.0, 0.0, 0.0, w, d, h)
            .region("top", 0.0, 0.0, h, w, d, hr);
        self.add(p)
    }

    fn sofa(&mut self, kind: F, o: [f32; 2], yaw: f32, w: f32, serves: usize) -> usize {
        let (d, seat, back, arm) = (0.9, 0.43, 0.85, 0.6);
        let mut p = Piece::new(kind, PartKind::Chair, o, yaw, [w, d, back])
            .bx(0.0, 0.1, 0.0, w - 0.3, d - 0.2, seat)
            .bx(0.0, -d / 2.0 + 0.1, 0.0, w - 0.3, 0.2, back)
            .bx(-w / 2.0 + 0.075, 0.0, 0.0, 0.15, d, arm)
            .bx(w / 2.0 - 0.075, 0.0, 0.0, 0.15, d, arm)
            .region("seat", 0.0, 0.1, seat, w - 0.3, d - 0.2, 1.2)
            .region("arm_left", -w / 2.0 + 0.075, 0.0, arm, 0.15, d, 1.5)
            .region("arm_right", w / 2.0 - 0.075, 0.0, arm, 0.15, d, 1.5);
        p.serves = Some(serves);
        self.add(p)
    }

    /// A counter of length `len` with sections counter | stove | counter | sink | counter.
    fn counter(&mut self, o: [f32; 2], yaw: f32, len: f32) -> usize {
        let (d, h) = (0.6, 0.9);
        let hr = 0.65;
        let mut p = Piece::new(F::Counter, PartKind::Desk, o, yaw, [len, d, h])
            .bx(0.0, 0.0, 0.0, len, d, h);
        let plain = (len - 0.6 - 0.6) / 3.0;
        let mut x = -len / 2.0;
        for (name, w) in [
            ("counter_0", plain),
            ("stove", 0.6),
            ("counter_1", plain),
            ("sink", 0.6),
            ("counter_2", plain),
        ] {
            p = p.region(name, x + w / 2.0, 0.0, h, w, d, hr);
            x += w;
        }
        self.add(p)
    }
}

/// An office: a desk against the back wall with its chair, a bookcase on the right
/// wall, a door in the front wall, sometimes a side table and a sofa.
fn office(seed: u64) -> BenchRoom {
    let mut r = stream(seed, "test-office", 0);
    let size = [r.random_range(3.5..5.0), r.random_range(3.2..4.5)];
    let mut b = Builder::new(RoomType::Office, size, 2.6);
    let (dw, dd, dh) = (
        r.random_range(1.2..1.8),
        r.random_range(0.6..0.8),
        r.random_range(0.72..0.76),
    );
    let dx = r.random_range(0.3 + dw / 2.0..size[0] - 0.6 - dw / 2.0);
    let desk = b.desk([dx, size[1] - dd / 2.0 - 0.02], PI, dw, dd, dh);
    let cx = dx + r.random_range(-0.15..0.15);
    b.chair(
        F::OfficeChair,
        [cx, size[1] - dd - 0.4],
        r.random_range(-0.3..0.3),
        0.47,
        desk,
    );
    b.bookcase(
        [size[0] - 0.2, r.random_range(0.8..1.4)],
        FRAC_PI_2,
        r.random_range(0.8..1.2),
        0.34,
        1.9,
        0.38,
    );
    b.door([0.9, 0.02], 0.0);
    if r.random_bool(0.5) {
        b.table(
            F::SideTable,
            [0.35, size[1] / 2.0],
            -FRAC_PI_2,
            0.5,
            0.5,
            0.55,
        );
    }
    b.room
}

/// A living room: a sofa on the back wall serving a TV stand on the front wall, a
/// coffee table between, a side table by the sofa, an armchair, a bookcase, a door.
fn living_room(seed: u64) -> BenchRoom {
    let mut r = stream(seed, "test-living", 0);
    let size = [r.random_range(4.5..6.0), r.random_range(4.0..5.5)];
    let mut b = Builder::new(RoomType::LivingRoom, size, 2.7);
    let sw = r.random_range(1.8..2.4);
    let sx = size[0] / 2.0 + r.random_range(-0.3..0.3);
    let tv = b.tv_stand(
        [sx + r.random_range(-0.2..0.2), 0.25],
        0.0,
        r.random_range(1.2..1.8),
        0.45,
        0.5,
    );
    b.sofa(F::Sofa, [sx, size[1] - 0.47], PI, sw, tv);
    let coffee = b.table(
        F::CoffeeTable,
        [sx, size[1] - 1.5],
        PI,
        r.random_range(0.9..1.2),
        0.55,
        0.42,
    );
    b.table(
        F::SideTable,
        [sx + sw / 2.0 + 0.35, size[1] - 0.35],
        PI,
        0.5,
        0.5,
        0.55,
    );
    b.sofa(F::Armchair, [0.6, size[1] - 1.7], -FRAC_PI_2, 0.8, coffee);
    b.bookcase(
        [0.2, 1.0],
        -FRAC_PI_2,
        r.random_range(0.8..1.2),
        0.34,
        1.9,
        0.38,
    );
    b.door([size[0] - 0.02, 1.0], FRAC_PI_2);
    b.room
}

/// A kitchen: a counter along the back wall, a dining table with four chairs, a
/// shelf on the left wall, a door in the front wall.
fn kitchen(seed: u64) -> BenchRoom {
    let mut r = stream(seed, "test-kitchen", 0);
    let size = [r.random_range(4.0..5.5), r.random_range(3.5..5.0)];
    let mut b = Builder::new(RoomType::Kitchen, size, 2.6);
    let len = r.random_range(3.0..size[0] - 0.4);
    b.counter([size[0] / 2.0, size[1] - 0.3], PI, len);
    let (tw, td) = (r.random_range(1.4..1.8), r.random_range(0.8..0.9));
    let t = [
        size[0] / 2.0 + r.random_range(-0.2..0.2),
        size[1] / 2.0 - 0.3,
    ];
    let table = b.table(F::DiningTable, t, 0.0, tw, td, 0.75);
    for (x, y, yaw) in [
        (-tw / 4.0, -td / 2.0 - 0.3, 0.0),
        (tw / 4.0, -td / 2.0 - 0.3, 0.0),
        (-tw / 4.0, td / 2.0 + 0.3, PI),
        (tw / 4.0, td / 2.0 + 0.3, PI),
    ] {
        b.chair(F::DiningChair, [t[0] + x, t[1] + y], yaw, 0.45, table);
    }
    b.bookcase([0.2, size[1] / 2.0], -FRAC_PI_2, 0.9, 0.32, 1.6, 0.36);
    b.door([1.0, 0.02], 0.0);
    b.room
}

/// Where a test room comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// Built by hand above.
    Hand,
    /// The benchmark's room generator.
    Generated,
}

const SOURCES: [Source; 2] = [Source::Hand, Source::Generated];

/// A room of `kind` from `source`, varied by `seed`.
fn room_from(source: Source, kind: RoomType, seed: u64) -> BenchRoom {
    match source {
        Source::Hand => room(kind, seed),
        Source::Generated => generate_room(kind, &mut stream(seed, "test-generated", 0)),
    }
}

/// A hand-built room of `kind`, varied by `seed`.
fn room(kind: RoomType, seed: u64) -> BenchRoom {
    match kind {
        RoomType::Office => office(seed),
        RoomType::LivingRoom => living_room(seed),
        RoomType::Kitchen => kitchen(seed),
    }
}

// ---------------------------------------------------------------------------------
// Checks that take any room.
// ---------------------------------------------------------------------------------

fn always(_: &OrientedBox) -> bool {
    true
}

/// The room labelled with seed `seed`: its list and labellings.
fn labelled(room: &BenchRoom, seed: u64) -> (Vec<ObjectEntry>, Vec<Labelling>) {
    let objects = object_list(room, &mut stream(seed, "test-objects", 0));
    let labels = label_room(room, &objects, &always, &mut stream(seed, "test-labels", 0))
        .unwrap_or_else(|e| panic!("{:?} seed {seed}: {e}", room.room_type));
    (objects, labels)
}

fn object_box(p: &LabelledPlacement) -> OrientedBox {
    let s = place_cloud::objects::Catalogue::default().size(p.category);
    OrientedBox::new(Point3::from(p.position), p.yaw, s)
}

fn region_of<'a>(room: &'a BenchRoom, p: &LabelledPlacement) -> Option<&'a SupportRegion> {
    room.furniture[p.furniture?]
        .supports
        .iter()
        .find(|s| s.name == p.support)
}

/// Local (u, v) of world (x, y) in a frame at `c` turned by `yaw`.
fn local(c: [f32; 2], yaw: f32, p: [f32; 2]) -> [f32; 2] {
    let (s, co) = yaw.sin_cos();
    let d = [p[0] - c[0], p[1] - c[1]];
    [d[0] * co + d[1] * s, -d[0] * s + d[1] * co]
}

/// Every placement supported by its region (footprint inside, bottom at its height,
/// inside its headroom) or the floor, meeting no room box nor another placement.
fn check_physical(room: &BenchRoom, objects: &[ObjectEntry], labels: &[Labelling]) {
    let parts = room.parts();
    let want: usize = objects.iter().map(|e| e.count).sum();
    assert!((MIN_LABELLERS..=MAX_LABELLERS).contains(&labels.len()));
    for l in labels {
        assert_eq!(
            l.placements.len(),
            want,
            "labeller {} placed all",
            l.labeller
        );
        let boxes: Vec<OrientedBox> = l.placements.iter().map(object_box).collect();
        for (p, b) in l.placements.iter().zip(&boxes) {
            let what = format!(
                "{:?} {} by {} ({})",
                p.category, p.instance, l.labeller, p.rule
            );
            let (c, yaw, ext, z, head) = match region_of(room, p) {
                Some(r) => (
                    [r.center.x, r.center.y],
                    r.yaw,
                    r.extent,
                    r.center.z,
                    r.headroom,
                ),
                None => {
                    assert_eq!(p.support, "floor", "{what}");
                    assert!(p.furniture.is_none(), "{what}");
                    (
                        [room.size[0] / 2.0, room.size[1] / 2.0],
                        0.0,
                        room.size,
                        0.0,
                        room.wall_height,
                    )
                }
            };
            for corner in b.corners_2d() {
                let [u, v] = local(c, yaw, [corner.x, corner.y]);
                assert!(
                    u.abs() <= ext[0] / 2.0 + 1e-3 && v.abs() <= ext[1] / 2.0 + 1e-3,
                    "{what}: corner ({u:.3}, {v:.3}) outside {ext:?}"
                );
            }
            assert!(
                (p.position[2] - z).abs() < 1e-4,
                "{what}: bottom {} vs {z}",
                p.position[2]
            );
            assert!(b.size.z <= head + 1e-4, "{what}: taller than the headroom");
            let lifted = OrientedBox::new(
                b.bottom_center + Vector3::new(0.0, 0.0, 2e-3),
                b.yaw,
                b.size - Vector3::new(0.0, 0.0, 2e-3),
            );
            for part in &parts {
                assert!(
                    !part.shape.overlaps(&lifted),
                    "{what} meets a {:?} box",
                    part.kind
                );
            }
        }
        for i in 0..boxes.len() {
            for j in i + 1..boxes.len() {
                assert!(
                    !boxes[i].overlaps(&boxes[j]),
                    "labeller {}: {:?} {} meets {:?} {}",
                    l.labeller,
                    l.placements[i].category,
                    l.placements[i].instance,
                    l.placements[j].category,
                    l.placements[j].instance
                );
            }
        }
    }
}

const SEEDS: u64 = 12;

fn all_rooms(source: Source) -> Vec<(BenchRoom, Vec<ObjectEntry>, Vec<Labelling>)> {
    let mut out = Vec::new();
    for kind in RoomType::ALL {
        for s in 0..SEEDS {
            let r = room_from(source, kind, s);
            let (o, l) = labelled(&r, 100 + s);
            out.push((r, o, l));
        }
    }
    out
}

/// Angle between the object's front (+y) and the direction to `target`, degrees.
fn facing_error(p: &LabelledPlacement, target: [f32; 2]) -> f32 {
    let front = [-p.yaw.sin(), p.yaw.cos()];
    let d = [target[0] - p.position[0], target[1] - p.position[1]];
    let cos = (front[0] * d[0] + front[1] * d[1]) / d[0].hypot(d[1]);
    cos.clamp(-1.0, 1.0).acos().to_degrees()
}

fn xy(p: &Point3) -> [f32; 2] {
    [p.x, p.y]
}

fn find(l: &Labelling, c: C) -> Vec<&LabelledPlacement> {
    l.placements.iter().filter(|p| p.category == c).collect()
}

// ---------------------------------------------------------------------------------
// Tests.
// ---------------------------------------------------------------------------------

#[test]
fn labelling_is_deterministic_for_a_seed() {
    for (source, kind) in SOURCES.iter().flat_map(|&s| RoomType::ALL.map(|k| (s, k))) {
        let r = room_from(source, kind, 3);
        let (o1, l1) = labelled(&r, 7);
        let (o2, l2) = labelled(&r, 7);
        assert_eq!(o1, o2);
        assert_eq!(l1, l2);
        let (_, l3) = labelled(&r, 8);
        assert_ne!(l1, l3, "another seed gives other labels");
    }
}

#[test]
fn object_lists_fit_the_room_type() {
    for (source, kind) in SOURCES.iter().flat_map(|&s| RoomType::ALL.map(|k| (s, k))) {
        let mut seen = [0usize; 19];
        for s in 0..30 {
            let r = room_from(source, kind, s % SEEDS);
            let list = object_list(&r, &mut stream(s, "test-objects", 0));
            let total: usize = list.iter().map(|e| e.count).sum();
            assert!(
                (MIN_OBJECTS..=MAX_OBJECTS).contains(&total),
                "{source:?} {kind:?}: {total}"
            );
            for e in &list {
                assert!(e.count >= 1);
                seen[e.category.index()] += 1;
            }
        }
        let often = |c: C| seen[c.index()] >= 20;
        let never = |c: C| seen[c.index()] == 0;
        match kind {
            RoomType::Office => {
                assert!(often(C::Monitor) && often(C::Keyboard) && often(C::Book) && often(C::Pen));
                assert!(never(C::Tv) && never(C::Pan) && never(C::Utensil));
            }
            RoomType::LivingRoom => {
                assert!(often(C::Tv) && often(C::Remote) && often(C::Cushion) && often(C::Book));
                assert!(never(C::Monitor) && never(C::Pan) && never(C::Keyboard));
            }
            RoomType::Kitchen => {
                assert!(often(C::Dishware) && often(C::Utensil) && often(C::Pan) && often(C::Food));
                assert!(never(C::Tv) && never(C::Monitor) && never(C::Cushion));
            }
        }
    }
}

#[test]
fn every_placement_is_supported_and_collision_free() {
    for source in SOURCES {
        for (r, o, l) in all_rooms(source) {
            check_physical(&r, &o, &l);
        }
    }
}

#[test]
fn the_validity_check_is_obeyed() {
    // Forbid a disc of 0.5 m round the desk's centre: labellers must go elsewhere.
    let r = office(4);
    let desk = r.furniture.iter().find(|f| f.kind == F::Desk).unwrap();
    let c = xy(&desk.bottom_center);
    let banned =
        move |b: &OrientedBox| (b.bottom_center.x - c[0]).hypot(b.bottom_center.y - c[1]) > 0.5;
    let objects = object_list(&r, &mut stream(1, "test-objects", 0));
    let labels = label_room(&r, &objects, &banned, &mut stream(1, "test-labels", 0)).unwrap();
    check_physical(&r, &objects, &labels);
    for l in &labels {
        for p in &l.placements {
            assert!(
                (p.position[0] - c[0]).hypot(p.position[1] - c[1]) > 0.5,
                "{}",
                p.rule
            );
        }
    }
    // Rejecting everything is impossible: an error, not a panic.
    let nothing = |_: &OrientedBox| false;
    assert!(label_room(&r, &objects, &nothing, &mut stream(1, "test-labels", 0)).is_err());
}

#[test]
fn rulebook_relations_hold_on_average() {
    for source in SOURCES {
        eprintln!("{source:?} rooms:");
        rulebook_relations_hold_on_average_in(source);
    }
}

fn rulebook_relations_hold_on_average_in(source: Source) {
    let rooms = all_rooms(source);
    let (mut monitor_err, mut tv_err) = (Vec::new(), Vec::new());
    let (mut kb_front, mut kb_total, mut kb_offset) = (0, 0, Vec::new());
    let (mut mouse_ok, mut mouse_total) = (0, 0);
    let (mut remote_ok, mut remote_total) = (0, 0);
    let (mut pan_stove, mut pan_counter, mut pan_total) = (0, 0, 0);
    let (mut shoe_near, mut shoe_total) = (0, 0);
    let (mut cushion_ok, mut cushion_total) = (0, 0);
    let (mut plate_table, mut plate_total) = (0, 0);
    for (r, _, labels) in &rooms {
        let kind_of = |p: &LabelledPlacement| p.furniture.map(|i| r.furniture[i].kind);
        for l in labels {
            let sign = if l.traits.right_handed { -1.0 } else { 1.0 };
            for m in find(l, C::Monitor) {
                let desk = &r.furniture[m.furniture.unwrap()];
                let chair = r
                    .furniture
                    .iter()
                    .find(|f| f.serves == Some(desk.id))
                    .unwrap();
                monitor_err.push(facing_error(m, xy(&chair.bottom_center)));
                let region = region_of(r, m).unwrap();
                for k in find(l, C::Keyboard) {
                    if k.furniture != m.furniture {
                        continue;
                    }
                    let c = xy(&region.center);
                    let [um, vm] = local(c, region.yaw, [m.position[0], m.position[1]]);
                    let [uk, vk] = local(c, region.yaw, [k.position[0], k.position[1]]);
                    kb_total += 1;
                    kb_front += usize::from(vk > vm + 0.1);
                    kb_offset.push((uk - um).abs());
                }
            }
            for k in find(l, C::Keyboard) {
                for mo in find(l, C::Mouse) {
                    if mo.furniture != k.furniture {
                        continue;
                    }
                    let [u, _] = local(
                        [k.position[0], k.position[1]],
                        k.yaw,
                        [mo.position[0], mo.position[1]],
                    );
                    mouse_total += 1;
                    mouse_ok += usize::from(u * sign > 0.0);
                }
            }
            for t in find(l, C::Tv) {
                let sofa = r.furniture.iter().find(|f| f.kind == F::Sofa).unwrap();
                tv_err.push(facing_error(t, xy(&sofa.bottom_center)));
            }
            for p in find(l, C::Remote) {
                remote_total += 1;
                remote_ok += usize::from(matches!(
                    kind_of(p),
                    Some(F::CoffeeTable | F::SideTable | F::Sofa | F::Armchair)
                ));
            }
            for p in find(l, C::Pan) {
                pan_total += 1;
                pan_counter += usize::from(kind_of(p) == Some(F::Counter));
                pan_stove += usize::from(p.support == "stove");
            }
            let door = r.furniture.iter().find(|f| f.kind == F::Door).unwrap();
            for p in find(l, C::Shoe) {
                shoe_total += 1;
                let d = (p.position[0] - door.bottom_center.x)
                    .hypot(p.position[1] - door.bottom_center.y);
                shoe_near += usize::from(p.support == "floor" && d < 1.6);
            }
            for p in find(l, C::Cushion) {
                cushion_total += 1;
                cushion_ok += usize::from(
                    p.support == "seat" && matches!(kind_of(p), Some(F::Sofa | F::Armchair)),
                );
            }
            if r.room_type == RoomType::Kitchen {
                let plates = find(l, C::Dishware);
                plate_total += plates.len().min(4);
                plate_table += plates
                    .iter()
                    .filter(|p| kind_of(p) == Some(F::DiningTable))
                    .count()
                    .min(4);
            }
        }
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let share = |a: usize, n: usize| a as f32 / n.max(1) as f32;
    eprintln!(
        "monitor facing error {:.1} deg (n {}), tv {:.1} deg (n {}); keyboard in front {:.2} (n {kb_total}), |du| {:.3} m; \
         mouse on handed side {:.2} (n {mouse_total}); remote {:.2} (n {remote_total}); pan on counter {:.2}, on stove {:.2} (n {pan_total}); \
         shoes by the door {:.2} (n {shoe_total}); cushions on seats {:.2} (n {cushion_total}); kitchen plates on the dining table {:.2} (n {plate_total})",
        mean(&monitor_err), monitor_err.len(), mean(&tv_err), tv_err.len(), share(kb_front, kb_total), mean(&kb_offset),
        share(mouse_ok, mouse_total), share(remote_ok, remote_total), share(pan_counter, pan_total), share(pan_stove, pan_total),
        share(shoe_near, shoe_total), share(cushion_ok, cushion_total), share(plate_table, plate_total)
    );
    // Yaw noise is 5-15 deg per labeller: a mean error under 15 deg means the rule holds.
    assert!(monitor_err.len() > 20 && mean(&monitor_err) < 15.0);
    assert!(tv_err.len() > 20 && mean(&tv_err) < 15.0);
    assert!(kb_total > 20 && share(kb_front, kb_total) > 0.95 && mean(&kb_offset) < 0.08);
    assert!(mouse_total > 20 && share(mouse_ok, mouse_total) > 0.9);
    assert!(remote_total > 10 && share(remote_ok, remote_total) > 0.95);
    assert!(
        pan_total > 10 && share(pan_counter, pan_total) > 0.95 && share(pan_stove, pan_total) > 0.5
    );
    assert!(shoe_total > 5 && share(shoe_near, shoe_total) > 0.8);
    assert!(cushion_total > 20 && share(cushion_ok, cushion_total) > 0.95);
    assert!(plate_total > 20 && share(plate_table, plate_total) > 0.6);
}

/// Position of a placement in the frame of the room's main piece (the desk, the TV
/// stand, the counter): x across it, y toward its front, z up.
fn in_anchor_frame(r: &BenchRoom, p: &LabelledPlacement) -> [f32; 3] {
    let main = match r.room_type {
        RoomType::Office => F::Desk,
        RoomType::LivingRoom => F::TvStand,
        RoomType::Kitchen => F::Counter,
    };
    let f = r.furniture.iter().find(|f| f.kind == main).unwrap();
    let [u, v] = local(xy(&f.bottom_center), f.yaw, [p.position[0], p.position[1]]);
    [u, v, p.position[2]]
}

fn dist3(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn labellers_disagree_but_agree_more_within_a_room_than_across_rooms() {
    for source in SOURCES {
        eprintln!("{source:?} rooms:");
        labellers_disagree_but_agree_more_within_a_room_than_across_rooms_in(source);
    }
}

fn labellers_disagree_but_agree_more_within_a_room_than_across_rooms_in(source: Source) {
    // Statistic: for each category with one instance in both rooms, the distance
    // between two labellers' placements in the frame of the room's main piece,
    // averaged over labeller pairs of one room (within) and over pairs of labellers
    // of two different rooms of the same type (across); heights too.
    let rooms = all_rooms(source);
    let mut within = Vec::new();
    let mut across = Vec::new();
    let mut within_same_support = (0usize, 0usize);
    let mut across_same_support = (0usize, 0usize);
    let mut per_cat_within = [0.0f32; 19];
    let mut per_cat_n = [0usize; 19];
    let single = |o: &[ObjectEntry], c: C| o.iter().any(|e| e.category == c && e.count == 1);
    let support_key = |r: &BenchRoom, p: &LabelledPlacement| {
        (p.furniture.map(|i| r.furniture[i].kind), p.support.clone())
    };
    for (i, (ra, oa, la)) in rooms.iter().enumerate() {
        for c in C::ALL {
            if !single(oa, c) {
                continue;
            }
            let pa: Vec<&LabelledPlacement> = la.iter().map(|l| find(l, c)[0]).collect();
            for x in 0..pa.len() {
                for y in x + 1..pa.len() {
                    let d = dist3(in_anchor_frame(ra, pa[x]), in_anchor_frame(ra, pa[y]));
                    within.push(d);
                    per_cat_within[c.index()] += d;
                    per_cat_n[c.index()] += 1;
                    within_same_support.0 +=
                        usize::from(support_key(ra, pa[x]) == support_key(ra, pa[y]));
                    within_same_support.1 += 1;
                }
            }
            for (rb, ob, lb) in rooms.iter().skip(i + 1) {
                if rb.room_type != ra.room_type || !single(ob, c) {
                    continue;
                }
                for a in &pa {
                    for l in lb {
                        let b = find(l, c)[0];
                        across.push(dist3(in_anchor_frame(ra, a), in_anchor_frame(rb, b)));
                        across_same_support.0 +=
                            usize::from(support_key(ra, a) == support_key(rb, b));
                        across_same_support.1 += 1;
                    }
                }
            }
        }
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let (w, a) = (mean(&within), mean(&across));
    let ws = within_same_support.0 as f32 / within_same_support.1 as f32;
    let as_ = across_same_support.0 as f32 / across_same_support.1 as f32;
    eprintln!(
        "within-room pair distance {w:.3} m (n {}), across rooms {a:.3} m (n {}); same support within {ws:.2}, across {as_:.2}",
        within.len(),
        across.len()
    );
    for c in C::ALL {
        if per_cat_n[c.index()] > 0 {
            eprintln!(
                "  {c}: within {:.3} m (n {})",
                per_cat_within[c.index()] / per_cat_n[c.index()] as f32,
                per_cat_n[c.index()]
            );
        }
    }
    // Labellers disagree: a nonzero spread in every category seen (noise is >= 2 cm).
    for c in C::ALL {
        if per_cat_n[c.index()] >= 5 {
            assert!(
                per_cat_within[c.index()] / per_cat_n[c.index()] as f32 > 0.01,
                "{c}: no spread"
            );
        }
    }
    // ... but agree more within a room than across rooms.
    assert!(w > 0.02, "within {w}");
    assert!(w < 0.75 * a, "within {w} vs across {a}");
    assert!(ws > as_ + 0.05, "same support within {ws} vs across {as_}");
}

#[test]
#[ignore]
fn print_rule_histogram() {
    let mut h = std::collections::BTreeMap::new();
    for (r, _, l) in all_rooms(Source::Generated) {
        for l in &l {
            for p in &l.placements {
                *h.entry((r.room_type.name(), p.rule.clone())).or_insert(0) += 1;
            }
        }
    }
    for (k, v) in h {
        eprintln!("{k:?} {v}");
    }
}

#[test]
fn labels_of_synthesised_rooms_pass_the_perceived_check() {
    // The whole synth path: generated room, virtual scan, perception, and the
    // labellers with the perceived support and collision check as `valid`. Every
    // placement must also pass the box checks, and the perceived check again.
    use place_cloud::synth::benchmark::{
        self as synth, PerceivedValidity, RoomSlot, SynthSettings,
    };
    let settings = SynthSettings {
        rooms: 3,
        pictures: false,
        ..SynthSettings::default()
    };
    for (k, room_type) in RoomType::ALL.into_iter().enumerate() {
        let slot = RoomSlot {
            room_type,
            index: k,
            name: format!("{}_{k:02}", room_type.name()),
        };
        let r = synth::synth_room(&slot, &settings, &synth::rulebook_labeller)
            .unwrap_or_else(|e| panic!("{}: {e}", slot.name));
        check_physical(&r.room, &r.scene.objects, &r.scene.labellings);
        let wfs = r.scene.viewpoints[0].world_from_camera();
        let v = PerceivedValidity::new(&r.perceived, &wfs, &Default::default(), 0.03);
        let n: usize = r.scene.labellings.iter().map(|l| l.placements.len()).sum();
        for l in &r.scene.labellings {
            for p in &l.placements {
                assert!(
                    v.check(&object_box(p)),
                    "{}: {} fails the perceived check",
                    slot.name,
                    p.rule
                );
            }
        }
        let last_resort = r
            .scene
            .labellings
            .iter()
            .flat_map(|l| &l.placements)
            .filter(|p| p.rule.ends_with("/any_top") || p.rule.ends_with("/floor_by_wall"))
            .count();
        eprintln!(
            "{}: {n} placements by {} labellers pass ({last_resort} by the last-resort fallbacks)",
            slot.name,
            r.scene.labellings.len()
        );
    }
}
