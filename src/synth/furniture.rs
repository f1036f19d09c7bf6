//! Furniture pieces of the benchmark rooms: each is a few boxes (a desk is a top and
//! legs, a chair a seat, back and legs, a bookcase its boards) plus the named flat
//! regions objects may rest on (SPEC 5; sizes from SPEC Appendix A).

use crate::math::{Point3, Vector3};
use crate::scene::OrientedBox;
use crate::synth::{Part, PartKind};
use rand::Rng;

/// What a furniture piece is; the rulebook's vocabulary.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum FurnitureKind {
    Desk,
    OfficeChair,
    Sofa,
    Armchair,
    CoffeeTable,
    SideTable,
    DiningTable,
    DiningChair,
    TvStand,
    Counter,
    Bookcase,
    Door,
}

impl FurnitureKind {
    /// The snake_case name used in files.
    pub fn name(self) -> &'static str {
        match self {
            FurnitureKind::Desk => "desk",
            FurnitureKind::OfficeChair => "office_chair",
            FurnitureKind::Sofa => "sofa",
            FurnitureKind::Armchair => "armchair",
            FurnitureKind::CoffeeTable => "coffee_table",
            FurnitureKind::SideTable => "side_table",
            FurnitureKind::DiningTable => "dining_table",
            FurnitureKind::DiningChair => "dining_chair",
            FurnitureKind::TvStand => "tv_stand",
            FurnitureKind::Counter => "counter",
            FurnitureKind::Bookcase => "bookcase",
            FurnitureKind::Door => "door",
        }
    }
}

/// A flat rectangle an object may rest on, world frame: its centre (z = the top
/// height), yaw, extent (w along the piece's local x, d along local y) and the free
/// height above it, metres.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct SupportRegion {
    /// Region name within its piece: `top`, `seat`, `arm_left`, `arm_right`,
    /// `board_0` (lowest) .., `stove`, `sink`, `counter` (a plain counter section; a
    /// counter has several, in order along its local x).
    pub name: String,
    /// Centre of the rectangle; z is its height above the floor.
    #[schemars(with = "[f32; 3]")]
    pub center: Point3,
    /// Yaw about +z, radians (the piece's yaw).
    pub yaw: f32,
    /// (w, d) of the rectangle, metres.
    pub extent: [f32; 2],
    /// Free height above the rectangle, metres (`f32::INFINITY` if open to the ceiling;
    /// `null` in JSON).
    #[serde(with = "headroom_json")]
    #[schemars(with = "Option<f32>")]
    pub headroom: f32,
}

/// Headroom in JSON: a number, or `null` for open to the ceiling (JSON has no
/// infinity).
mod headroom_json {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(h: &f32, s: S) -> Result<S::Ok, S::Error> {
        if h.is_finite() {
            s.serialize_f32(*h)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
        Ok(Option::<f32>::deserialize(d)?.unwrap_or(f32::INFINITY))
    }
}

/// One furniture piece, world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Furniture {
    /// Index in the room's furniture list.
    pub id: usize,
    /// What it is.
    pub kind: FurnitureKind,
    /// Centre of the bottom of its overall bounding box.
    pub bottom_center: Point3,
    /// Yaw about +z, radians. Local +y is the piece's *front*: the side it is used
    /// from (a desk's chair side, a sofa's seat side, a TV stand's screen side, a
    /// counter's working side, a bookcase's open side, a chair's knee side).
    pub yaw: f32,
    /// Overall (w, d, h), metres.
    pub size: Vector3,
    /// Its boxes, for scanning and collision.
    pub parts: Vec<Part>,
    /// Where objects may rest on it.
    pub supports: Vec<SupportRegion>,
    /// The piece this one belongs to or faces: a chair's desk or dining table, a
    /// sofa's or armchair's TV stand or coffee table, a door's wall (none).
    pub serves: Option<usize>,
}

impl Furniture {
    /// The overall box (bottom centre, yaw, size), world frame.
    pub fn footprint(&self) -> OrientedBox {
        OrientedBox::new(self.bottom_center, self.yaw, self.size)
    }

    /// The support region called `name`, if any.
    pub fn support(&self, name: &str) -> Option<&SupportRegion> {
        self.supports.iter().find(|s| s.name == name)
    }

    /// This piece (built at the origin with yaw 0) moved to `(x, y)` on the floor and
    /// turned by `yaw`, with index `id`: every part and support region moves with it.
    pub fn placed(mut self, id: usize, x: f32, y: f32, yaw: f32) -> Furniture {
        let (s, c) = yaw.sin_cos();
        let o = self.bottom_center;
        let map = |p: Point3| {
            let (lx, ly) = (p.x - o.x, p.y - o.y);
            Point3::new(x + c * lx - s * ly, y + s * lx + c * ly, p.z)
        };
        for p in &mut self.parts {
            p.shape.bottom_center = map(p.shape.bottom_center);
            p.shape.yaw = wrap(p.shape.yaw + yaw);
        }
        for r in &mut self.supports {
            r.center = map(r.center);
            r.yaw = wrap(r.yaw + yaw);
        }
        self.id = id;
        self.bottom_center = Point3::new(x, y, o.z);
        self.yaw = wrap(self.yaw + yaw);
        self
    }

    /// A point given in this piece's local frame (x right, y front, origin at the
    /// bottom centre), in the world.
    pub fn to_world(&self, local: [f32; 2]) -> [f32; 2] {
        let (s, c) = self.yaw.sin_cos();
        [
            self.bottom_center.x + c * local[0] - s * local[1],
            self.bottom_center.y + s * local[0] + c * local[1],
        ]
    }
}

/// An angle wrapped into (-pi, pi].
pub(crate) fn wrap(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    let mut a = a % t;
    if a <= -std::f32::consts::PI {
        a += t;
    } else if a > std::f32::consts::PI {
        a -= t;
    }
    a
}

/// Boxes and regions of a piece being built in its local frame.
struct Builder {
    kind: FurnitureKind,
    parts: Vec<Part>,
    supports: Vec<SupportRegion>,
}

impl Builder {
    fn new(kind: FurnitureKind) -> Self {
        Builder {
            kind,
            parts: Vec::new(),
            supports: Vec::new(),
        }
    }

    /// A box: bottom centre `(x, y, z)`, size `(w, d, h)`, local frame.
    fn part(&mut self, kind: PartKind, (x, y, z): (f32, f32, f32), (w, d, h): (f32, f32, f32)) {
        self.parts.push(Part {
            kind,
            shape: OrientedBox::new(Point3::new(x, y, z), 0.0, Vector3::new(w, d, h)),
        });
    }

    /// Four legs of side `t` under a top of `(w, d)` whose underside is at `z`, inset
    /// by `inset` from the edges.
    fn legs(&mut self, kind: PartKind, (w, d): (f32, f32), z: f32, t: f32, inset: f32) {
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                let x = sx * (w / 2.0 - inset - t / 2.0);
                let y = sy * (d / 2.0 - inset - t / 2.0);
                self.part(kind, (x, y, 0.0), (t, t, z));
            }
        }
    }

    fn support(&mut self, name: &str, (x, y): (f32, f32), z: f32, extent: [f32; 2], headroom: f32) {
        self.supports.push(SupportRegion {
            name: name.into(),
            center: Point3::new(x, y, z),
            yaw: 0.0,
            extent,
            headroom,
        });
    }

    /// The piece, its parts shifted so the overall bounding box is centred on the
    /// origin (yaw 0, id 0, serving nothing).
    fn finish(mut self) -> Furniture {
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in &self.parts {
            let (a, b) = p.shape.aabb();
            for k in 0..3 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
        for p in &mut self.parts {
            p.shape.bottom_center.x -= cx;
            p.shape.bottom_center.y -= cy;
        }
        for r in &mut self.supports {
            r.center.x -= cx;
            r.center.y -= cy;
        }
        Furniture {
            id: 0,
            kind: self.kind,
            bottom_center: Point3::new(0.0, 0.0, lo[2].max(0.0)),
            yaw: 0.0,
            size: Vector3::new(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2].max(0.0)),
            parts: self.parts,
            supports: self.supports,
            serves: None,
        }
    }
}

/// Thickness of table tops and desk tops, metres.
const TOP: f32 = 0.03;

/// A desk: 1.2-1.8 x 0.6-0.8, top 0.72-0.76 (SPEC Appendix A); side panels and a
/// modesty panel at the back, or four legs. Region `top`.
pub fn desk<R: Rng>(rng: &mut R) -> Furniture {
    let w = rng.random_range(1.2..1.8);
    let d = rng.random_range(0.6..0.8);
    let h = rng.random_range(0.72..0.76);
    let mut b = Builder::new(FurnitureKind::Desk);
    b.part(PartKind::Desk, (0.0, 0.0, h - TOP), (w, d, TOP));
    if rng.random_bool(0.6) {
        for s in [-1.0, 1.0] {
            b.part(
                PartKind::Desk,
                (s * (w / 2.0 - 0.015), 0.0, 0.0),
                (0.03, d, h - TOP),
            );
        }
        b.part(
            PartKind::Desk,
            (0.0, -d / 2.0 + 0.05, 0.3),
            (w - 0.06, 0.02, h - TOP - 0.3),
        );
    } else {
        b.legs(PartKind::Desk, (w, d), h - TOP, 0.05, 0.03);
    }
    b.support("top", (0.0, 0.0), h, [w, d], f32::INFINITY);
    b.finish()
}

/// An office chair: seat 0.45-0.50 high, 0.5 x 0.5, back to 0.9-1.1 (SPEC Appendix A)
/// at local -y, a column and a cross base. Region `seat` (the part before the back).
pub fn office_chair<R: Rng>(rng: &mut R) -> Furniture {
    let seat_h = rng.random_range(0.45..0.50);
    let back_top = rng.random_range(0.9..1.1);
    let st = 0.07;
    let mut b = Builder::new(FurnitureKind::OfficeChair);
    b.part(PartKind::Chair, (0.0, 0.0, seat_h - st), (0.5, 0.5, st));
    b.part(
        PartKind::Chair,
        (0.0, -0.24, seat_h + 0.08),
        (0.44, 0.06, back_top - seat_h - 0.08),
    );
    b.part(PartKind::Chair, (0.0, -0.24, seat_h), (0.04, 0.04, 0.08));
    b.part(
        PartKind::Chair,
        (0.0, 0.0, 0.08),
        (0.06, 0.06, seat_h - st - 0.08),
    );
    b.part(PartKind::Chair, (0.0, 0.0, 0.02), (0.62, 0.06, 0.06));
    b.part(PartKind::Chair, (0.0, 0.0, 0.02), (0.06, 0.62, 0.06));
    b.support("seat", (0.0, 0.03), seat_h, [0.5, 0.44], f32::INFINITY);
    b.finish()
}

/// A sofa: 1.8-2.4 x 0.85-0.95, seat 0.42-0.45, back 0.80-0.90, arms 0.60 (SPEC
/// Appendix A); back at local -y. Regions `seat`, `arm_left` (local -x), `arm_right`.
pub fn sofa<R: Rng>(rng: &mut R) -> Furniture {
    let w = rng.random_range(1.8..2.4);
    let d = rng.random_range(0.85..0.95);
    seating(
        FurnitureKind::Sofa,
        PartKind::Sofa,
        w,
        d,
        rng.random_range(0.42..0.45),
        rng,
    )
}

/// An armchair: about 0.8 x 0.8, seat 0.42 (SPEC Appendix A), arms 0.60, back 0.80-0.90.
/// Regions as a sofa's.
pub fn armchair<R: Rng>(rng: &mut R) -> Furniture {
    let w = rng.random_range(0.78..0.9);
    let d = rng.random_range(0.78..0.88);
    seating(FurnitureKind::Armchair, PartKind::Armchair, w, d, 0.42, rng)
}

fn seating<R: Rng>(
    kind: FurnitureKind,
    part: PartKind,
    w: f32,
    d: f32,
    seat_h: f32,
    rng: &mut R,
) -> Furniture {
    let back_h = rng.random_range(0.80..0.90);
    let arm_h = 0.60;
    let arm = rng.random_range(0.14..0.2);
    let back = rng.random_range(0.16..0.22);
    let cushion = 0.14;
    let mut b = Builder::new(kind);
    b.part(part, (0.0, 0.0, 0.03), (w, d, seat_h - cushion - 0.03));
    b.part(
        part,
        (0.0, back / 2.0, seat_h - cushion),
        (w - 2.0 * arm, d - back, cushion),
    );
    b.part(
        part,
        (0.0, -d / 2.0 + back / 2.0, seat_h - cushion),
        (w - 2.0 * arm, back, back_h - seat_h + cushion),
    );
    for s in [-1.0, 1.0] {
        b.part(part, (s * (w / 2.0 - arm / 2.0), 0.0, 0.0), (arm, d, arm_h));
    }
    let feet = 0.05;
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            b.part(
                part,
                (sx * (w / 2.0 - 0.06), sy * (d / 2.0 - 0.06), 0.0),
                (feet, feet, 0.03),
            );
        }
    }
    b.support(
        "seat",
        (0.0, back / 2.0),
        seat_h,
        [w - 2.0 * arm, d - back],
        f32::INFINITY,
    );
    b.support(
        "arm_left",
        (-(w / 2.0 - arm / 2.0), 0.0),
        arm_h,
        [arm, d],
        f32::INFINITY,
    );
    b.support(
        "arm_right",
        (w / 2.0 - arm / 2.0, 0.0),
        arm_h,
        [arm, d],
        f32::INFINITY,
    );
    b.finish()
}

/// A table top with four legs; region `top`.
fn table(kind: FurnitureKind, part: PartKind, w: f32, d: f32, h: f32, leg: f32) -> Furniture {
    let mut b = Builder::new(kind);
    b.part(part, (0.0, 0.0, h - TOP), (w, d, TOP));
    b.legs(part, (w, d), h - TOP, leg, 0.03);
    b.support("top", (0.0, 0.0), h, [w, d], f32::INFINITY);
    b.finish()
}

/// A coffee table: 0.9-1.2 x 0.5-0.6, top 0.40-0.45 (SPEC Appendix A). Region `top`.
pub fn coffee_table<R: Rng>(rng: &mut R) -> Furniture {
    let w = rng.random_range(0.9..1.2);
    let d = rng.random_range(0.5..0.6);
    let h = rng.random_range(0.40..0.45);
    table(
        FurnitureKind::CoffeeTable,
        PartKind::CoffeeTable,
        w,
        d,
        h,
        0.05,
    )
}

/// A side table: 0.45-0.55 square, top 0.55 (SPEC Appendix A; 0.53-0.57 here).
/// Region `top`.
pub fn side_table<R: Rng>(rng: &mut R) -> Furniture {
    let w = rng.random_range(0.45..0.55);
    let h = rng.random_range(0.53..0.57);
    table(FurnitureKind::SideTable, PartKind::SideTable, w, w, h, 0.04)
}

/// A dining table: 1.4-1.8 x 0.8-0.9, top 0.75 (SPEC Appendix A; 0.74-0.76 here).
/// Region `top`.
pub fn dining_table<R: Rng>(rng: &mut R) -> Furniture {
    let w = rng.random_range(1.4..1.8);
    let d = rng.random_range(0.8..0.9);
    let h = rng.random_range(0.74..0.76);
    table(
        FurnitureKind::DiningTable,
        PartKind::DiningTable,
        w,
        d,
        h,
        0.06,
    )
}

/// A dining chair: seat 0.45 high (0.44-0.46), 0.42-0.46 square, four legs, a back to
/// 0.85-0.95 at local -y. Region `seat`.
pub fn dining_chair<R: Rng>(rng: &mut R) -> Furniture {
    let w = rng.random_range(0.42..0.46);
    let seat_h = rng.random_range(0.44..0.46);
    let back_top = rng.random_range(0.85..0.95);
    let st = 0.04;
    let leg = 0.035;
    let mut b = Builder::new(FurnitureKind::DiningChair);
    b.part(PartKind::DiningChair, (0.0, 0.0, seat_h - st), (w, w, st));
    b.legs(PartKind::DiningChair, (w, w), seat_h - st, leg, 0.0);
    for s in [-1.0, 1.0] {
        b.part(
            PartKind::DiningChair,
            (s * (w / 2.0 - leg / 2.0), -w / 2.0 + leg / 2.0, seat_h),
            (leg, leg, back_top - seat_h),
        );
    }
    b.part(
        PartKind::DiningChair,
        (0.0, -w / 2.0 + 0.01, seat_h + 0.18),
        (w, 0.02, back_top - seat_h - 0.18),
    );
    b.support(
        "seat",
        (0.0, leg / 2.0),
        seat_h,
        [w, w - leg],
        f32::INFINITY,
    );
    b.finish()
}

/// A TV stand: 1.2-1.8 x 0.4-0.5, top 0.45-0.55 (SPEC Appendix A); a closed cabinet.
/// Region `top`.
pub fn tv_stand<R: Rng>(rng: &mut R) -> Furniture {
    let w = rng.random_range(1.2..1.8);
    let d = rng.random_range(0.4..0.5);
    let h = rng.random_range(0.45..0.55);
    let mut b = Builder::new(FurnitureKind::TvStand);
    b.part(
        PartKind::TvStand,
        (0.0, 0.0, 0.06),
        (w - 0.04, d - 0.02, h - TOP - 0.06),
    );
    b.part(PartKind::TvStand, (0.0, 0.0, h - TOP), (w, d, TOP));
    for s in [-1.0, 1.0] {
        b.part(
            PartKind::TvStand,
            (s * (w / 2.0 - 0.05), 0.0, 0.0),
            (0.04, d - 0.06, 0.06),
        );
    }
    b.support("top", (0.0, 0.0), h, [w, d], f32::INFINITY);
    b.finish()
}

/// Depth of a counter, metres (SPEC Appendix A).
pub const COUNTER_DEPTH: f32 = 0.6;
/// Top height of a counter, metres (SPEC Appendix A).
pub const COUNTER_HEIGHT: f32 = 0.90;
/// Width of a stove section, metres (SPEC Appendix A).
pub const STOVE_WIDTH: f32 = 0.6;

/// A kitchen counter `length` long (at least 0.6; 1.8 or more to hold a stove and a
/// sink), depth 0.6, top 0.90 (SPEC Appendix A): cabinets with a toe kick and a
/// worktop split into sections along local x, each its own region: `stove` (0.6 m,
/// dark), `sink` (0.5-0.8 m, steel) and plain sections, each called `counter`, in
/// order along local x. `with_appliances` = false gives plain sections only.
pub fn counter<R: Rng>(length: f32, with_appliances: bool, rng: &mut R) -> Furniture {
    let d = COUNTER_DEPTH;
    let h = COUNTER_HEIGHT;
    let wt = 0.04;
    let mut b = Builder::new(FurnitureKind::Counter);
    b.part(
        PartKind::Counter,
        (0.0, -0.04, 0.0),
        (length, d - 0.08, 0.10),
    );
    b.part(
        PartKind::Counter,
        (0.0, -0.01, 0.10),
        (length, d - 0.02, h - wt - 0.10),
    );
    // Sections along x: [plain][stove][plain][sink][plain], the order drawn.
    let mut sections: Vec<(&str, f32)> = Vec::new();
    if with_appliances && length >= 1.8 {
        let sink = rng
            .random_range(0.5..0.8f32)
            .min(length - STOVE_WIDTH - 0.6);
        let plain = length - STOVE_WIDTH - sink;
        // Split the plain length in three, each at least 0.2 m.
        let a = rng.random_range(0.2..(plain - 0.4).max(0.21));
        let rest = plain - a;
        let bb = rng
            .random_range(0.2..(rest - 0.2).max(0.21))
            .min(rest - 0.2);
        let c = rest - bb;
        let (first, second) = if rng.random_bool(0.5) {
            (("stove", STOVE_WIDTH), ("sink", sink))
        } else {
            (("sink", sink), ("stove", STOVE_WIDTH))
        };
        sections = vec![
            ("counter", a),
            first,
            ("counter", bb),
            second,
            ("counter", c),
        ];
    } else {
        sections.push(("counter", length));
    }
    let mut x = -length / 2.0;
    let mut plain_sections = 0;
    for (name, w) in sections {
        // Region names are unique within a piece: counter_0, counter_1, ...
        let name = if name == "counter" {
            plain_sections += 1;
            format!("counter_{}", plain_sections - 1)
        } else {
            name.to_string()
        };
        let name = name.as_str();
        let kind = match name {
            "stove" => PartKind::Stove,
            "sink" => PartKind::Sink,
            _ => PartKind::Counter,
        };
        let cx = x + w / 2.0;
        b.part(kind, (cx, 0.0, h - wt), (w, d, wt));
        b.support(name, (cx, 0.0), h, [w, d], f32::INFINITY);
        x += w;
    }
    b.finish()
}

/// A bookcase: 0.8-1.2 x 0.3-0.4, boards every 0.35-0.40 up to 1.8-2.0 (SPEC Appendix
/// A), or, with `low`, a low shelf of 0.8-1.2 m; sides, a back at local -y, a plinth.
/// Regions `board_0` (lowest) .. `board_K` between the sides, each with headroom to the
/// next board, and `top`.
pub fn bookcase<R: Rng>(low: bool, rng: &mut R) -> Furniture {
    let w = rng.random_range(0.8..1.2);
    let d = rng.random_range(0.3..0.4);
    let h = if low {
        rng.random_range(0.8..1.2)
    } else {
        rng.random_range(1.8..2.0)
    };
    let pitch = rng.random_range(0.35..0.40);
    let side = 0.02;
    let board = 0.02;
    let back = 0.015;
    let mut b = Builder::new(FurnitureKind::Bookcase);
    for s in [-1.0, 1.0] {
        b.part(
            PartKind::Bookcase,
            (s * (w / 2.0 - side / 2.0), 0.0, 0.0),
            (side, d, h),
        );
    }
    b.part(
        PartKind::Bookcase,
        (0.0, -d / 2.0 + back / 2.0, 0.0),
        (w - 2.0 * side, back, h),
    );
    let inner = (w - 2.0 * side, d - back);
    let iy = back / 2.0;
    // Plinth, then boards every `pitch` while a full gap fits under the top.
    b.part(
        PartKind::Bookcase,
        (0.0, iy, 0.0),
        (inner.0, inner.1, PLINTH),
    );
    let mut tops = Vec::new();
    let mut z = PLINTH;
    while z + board + 0.25 < h - board {
        b.part(PartKind::Bookcase, (0.0, iy, z), (inner.0, inner.1, board));
        tops.push(z + board);
        z += pitch;
    }
    b.part(PartKind::Bookcase, (0.0, 0.0, h - board), (w, d, board));
    for (k, &t) in tops.iter().enumerate() {
        let next = tops.get(k + 1).map_or(h - board, |&n| n - board);
        b.support(
            &format!("board_{k}"),
            (0.0, iy),
            t,
            [inner.0, inner.1],
            next - t,
        );
    }
    b.support("top", (0.0, 0.0), h, [w, d], f32::INFINITY);
    b.finish()
}

/// Height of a bookcase's plinth under its lowest board, metres: the board's top at
/// 0.11 m stands clear of the floor for the perception stage.
const PLINTH: f32 = 0.09;

/// A door leaf, 0.9 x 2.05 (SPEC Appendix A), 4 cm proud of its wall; its front (local
/// +y) faces into the room. No regions.
pub fn door() -> Furniture {
    let mut b = Builder::new(FurnitureKind::Door);
    b.part(PartKind::Door, (0.0, 0.0, 0.0), (0.9, 0.04, 2.05));
    b.finish()
}
