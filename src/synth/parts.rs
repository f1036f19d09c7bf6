//! A room as the scanner sees it: floor, walls, ceiling and furniture as coloured boxes
//! in a world frame with z up and the floor at z = 0 (SPEC 5; sizes from SPEC
//! Appendix A). [`super::room::BenchRoom`] builds one from its furniture; [`Room::office`]
//! builds the one office (desk, office chair, bookcase, door) of the committed clouds.

use crate::math::{Point3, Real, Vector3};
use crate::scene::OrientedBox;
use rand::Rng;

/// What a box belongs to; decides its colour and, later, the labellers' rules.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    schemars::JsonSchema,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum PartKind {
    /// The floor slab (top face at z = 0).
    Floor,
    /// A wall slab.
    Wall,
    /// The ceiling slab.
    Ceiling,
    /// A door leaf on a wall.
    Door,
    /// A desk (top, side panels, modesty panel).
    Desk,
    /// An office chair (seat, back, column, base).
    Chair,
    /// A bookcase (sides, boards, back).
    Bookcase,
    /// A sofa (base, seat cushions, back, arms).
    Sofa,
    /// An armchair (base, seat, back, arms).
    Armchair,
    /// A coffee table (top, legs).
    CoffeeTable,
    /// A side table (top, legs).
    SideTable,
    /// A dining table (top, legs).
    DiningTable,
    /// A dining chair (seat, back, legs).
    DiningChair,
    /// A TV stand (cabinet and top).
    TvStand,
    /// A kitchen counter's cabinets and plain worktop.
    Counter,
    /// The stove section of a counter's worktop.
    Stove,
    /// The sink section of a counter's worktop.
    Sink,
}

impl PartKind {
    /// The base colour of this kind, 8-bit RGB.
    pub fn color(self) -> [u8; 3] {
        match self {
            PartKind::Floor => [150, 135, 110],
            PartKind::Wall => [215, 210, 198],
            PartKind::Ceiling => [238, 238, 235],
            PartKind::Door => [120, 78, 46],
            PartKind::Desk => [168, 118, 66],
            PartKind::Chair => [48, 52, 70],
            PartKind::Bookcase => [196, 170, 128],
            PartKind::Sofa => [92, 120, 150],
            PartKind::Armchair => [150, 80, 70],
            PartKind::CoffeeTable => [110, 76, 50],
            PartKind::SideTable => [140, 100, 150],
            PartKind::DiningTable => [186, 150, 96],
            PartKind::DiningChair => [90, 130, 80],
            PartKind::TvStand => [60, 60, 62],
            PartKind::Counter => [222, 222, 214],
            PartKind::Stove => [32, 32, 34],
            PartKind::Sink => [170, 178, 186],
        }
    }
}

/// One box of the room.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part {
    /// What it belongs to.
    pub kind: PartKind,
    /// Its box: bottom-face centre, yaw about z, size (w, d, h), metres.
    pub shape: OrientedBox,
}

/// A generated room: boxes in a world frame with z up, floor at z = 0, and the room's
/// inside spanning `[0, size[0]] x [0, size[1]]`.
#[derive(Debug, Clone)]
pub struct Room {
    /// Inside extent along x and y, metres.
    pub size: [Real; 2],
    /// Floor to ceiling, metres.
    pub wall_height: Real,
    /// Every box (structure and furniture).
    pub parts: Vec<Part>,
    /// Facts a test may check a perceived scene against.
    pub facts: RoomFacts,
}

/// Ground truth of the generator, in the world frame (never read by the pipeline).
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct RoomFacts {
    /// Room type ("office").
    pub room_type: String,
    /// Desk top height, metres.
    pub desk_height: Real,
    /// Desk top (w, d), metres.
    pub desk_size: [Real; 2],
    /// Desk top centre (x, y), world frame.
    pub desk_center: [Real; 2],
    /// Chair seat height, metres.
    pub seat_height: Real,
    /// Heights of the bookcase boards' tops, metres, bottom up.
    pub shelf_heights: Vec<Real>,
}

/// Settings of the office generator (SPEC Appendix A ranges are drawn from the seed).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OfficeSettings {
    /// Inside extent (x, y), metres (default 4.0 x 3.5).
    pub size: [Real; 2],
    /// Floor to ceiling, metres (default 2.6).
    pub wall_height: Real,
}

impl Default for OfficeSettings {
    fn default() -> Self {
        OfficeSettings {
            size: [4.0, 3.5],
            wall_height: 2.6,
        }
    }
}

fn part(
    kind: PartKind,
    (x, y, z): (Real, Real, Real),
    yaw: Real,
    (w, d, h): (Real, Real, Real),
) -> Part {
    Part {
        kind,
        shape: OrientedBox {
            bottom_center: Point3::new(x, y, z),
            yaw,
            size: Vector3::new(w, d, h),
        },
    }
}

/// A box in a furniture piece's local frame, placed in the world by the piece's
/// position and yaw.
fn local_part(
    kind: PartKind,
    origin: (Real, Real),
    yaw: Real,
    local: (Real, Real, Real),
    size: (Real, Real, Real),
) -> Part {
    let (s, c) = yaw.sin_cos();
    let x = origin.0 + c * local.0 - s * local.1;
    let y = origin.1 + s * local.0 + c * local.1;
    part(kind, (x, y, local.2), yaw, size)
}

impl Room {
    /// A room of the given boxes with no generator facts (the scanner needs only the
    /// boxes): how the benchmark's rooms are scanned.
    pub fn from_parts(
        room_type: &str,
        size: [Real; 2],
        wall_height: Real,
        parts: Vec<Part>,
    ) -> Room {
        Room {
            size,
            wall_height,
            parts,
            facts: RoomFacts {
                room_type: room_type.into(),
                desk_height: 0.0,
                desk_size: [0.0, 0.0],
                desk_center: [0.0, 0.0],
                seat_height: 0.0,
                shelf_heights: Vec::new(),
            },
        }
    }

    /// An office: floor, four walls, ceiling, a door, a desk against the back wall
    /// (y = `size[1]`) with an office chair in front of it, and a bookcase against the
    /// right wall (x = `size[0]`). Sizes are drawn from SPEC Appendix A with `rng`.
    pub fn office<R: Rng>(settings: &OfficeSettings, rng: &mut R) -> Room {
        let [sx, sy] = settings.size;
        let wh = settings.wall_height;
        let t = 0.1; // slab thickness
        let mut parts = vec![
            part(
                PartKind::Floor,
                (sx / 2.0, sy / 2.0, -t),
                0.0,
                (sx + 2.0 * t, sy + 2.0 * t, t),
            ),
            part(
                PartKind::Ceiling,
                (sx / 2.0, sy / 2.0, wh),
                0.0,
                (sx + 2.0 * t, sy + 2.0 * t, t),
            ),
            part(
                PartKind::Wall,
                (-t / 2.0, sy / 2.0, 0.0),
                0.0,
                (t, sy + 2.0 * t, wh),
            ),
            part(
                PartKind::Wall,
                (sx + t / 2.0, sy / 2.0, 0.0),
                0.0,
                (t, sy + 2.0 * t, wh),
            ),
            part(PartKind::Wall, (sx / 2.0, -t / 2.0, 0.0), 0.0, (sx, t, wh)),
            part(
                PartKind::Wall,
                (sx / 2.0, sy + t / 2.0, 0.0),
                0.0,
                (sx, t, wh),
            ),
        ];
        // Door on the front wall (y = 0), near the left corner: 0.9 x 2.05, 4 cm proud.
        parts.push(part(
            PartKind::Door,
            (0.9, 0.02, 0.0),
            0.0,
            (0.9, 0.04, 2.05),
        ));

        // Desk: 1.2-1.8 x 0.6-0.8, top 0.72-0.76 (Appendix A), against the back wall.
        let dw = rng.random_range(1.3..1.6);
        let dd = rng.random_range(0.65..0.8);
        let dh = rng.random_range(0.72..0.76);
        let dx = rng.random_range(1.1..1.5);
        let dy = sy - dd / 2.0 - 0.02;
        let top = 0.03;
        let desk = (dx, dy);
        parts.push(local_part(
            PartKind::Desk,
            desk,
            0.0,
            (0.0, 0.0, dh - top),
            (dw, dd, top),
        ));
        for side in [-1.0, 1.0] {
            let x = side * (dw / 2.0 - 0.015);
            parts.push(local_part(
                PartKind::Desk,
                desk,
                0.0,
                (x, 0.0, 0.0),
                (0.03, dd, dh - top),
            ));
        }
        parts.push(local_part(
            PartKind::Desk,
            desk,
            0.0,
            (0.0, dd / 2.0 - 0.05, 0.3),
            (dw - 0.06, 0.02, dh - top - 0.3),
        ));

        // Office chair: seat 0.45-0.50 high, 0.5 x 0.5; back to 0.9-1.1; facing the desk
        // (its front, local +y, toward the back wall), pulled out a little.
        let seat_h = rng.random_range(0.45..0.50);
        let back_top = rng.random_range(0.9..1.1);
        let chair = (dx + rng.random_range(-0.15..0.15), dy - dd / 2.0 - 0.35);
        let cyaw = rng.random_range(-0.35..0.35);
        let seat_t = 0.07;
        parts.push(local_part(
            PartKind::Chair,
            chair,
            cyaw,
            (0.0, 0.0, seat_h - seat_t),
            (0.5, 0.5, seat_t),
        ));
        parts.push(local_part(
            PartKind::Chair,
            chair,
            cyaw,
            (0.0, -0.24, seat_h + 0.08),
            (0.44, 0.06, back_top - seat_h - 0.08),
        ));
        parts.push(local_part(
            PartKind::Chair,
            chair,
            cyaw,
            (0.0, 0.0, 0.08),
            (0.06, 0.06, seat_h - seat_t - 0.08),
        ));
        parts.push(local_part(
            PartKind::Chair,
            chair,
            cyaw,
            (0.0, 0.0, 0.02),
            (0.62, 0.06, 0.06),
        ));
        parts.push(local_part(
            PartKind::Chair,
            chair,
            cyaw,
            (0.0, 0.0, 0.02),
            (0.06, 0.62, 0.06),
        ));

        // Bookcase: 0.8-1.2 x 0.3-0.4, boards every 0.35-0.40 up to 1.8-2.0, against the
        // right wall (x = sx), its front facing -x (yaw +90°: local +y -> world -x).
        let bw = rng.random_range(0.8..1.1);
        let bd = rng.random_range(0.3..0.38);
        let bh = rng.random_range(1.8..1.95);
        let pitch = rng.random_range(0.35..0.40);
        let bc = (sx - bd / 2.0 - 0.01, rng.random_range(0.9..1.4));
        let byaw = std::f32::consts::FRAC_PI_2;
        let side = 0.02;
        for s in [-1.0, 1.0] {
            parts.push(local_part(
                PartKind::Bookcase,
                bc,
                byaw,
                (s * (bw / 2.0 - side / 2.0), 0.0, 0.0),
                (side, bd, bh),
            ));
        }
        parts.push(local_part(
            PartKind::Bookcase,
            bc,
            byaw,
            (0.0, -bd / 2.0 + 0.01, 0.0),
            (bw, 0.02, bh),
        ));
        let board = 0.02;
        let mut shelf_heights = Vec::new();
        let mut z = 0.06;
        while z + board < bh - 0.05 {
            parts.push(local_part(
                PartKind::Bookcase,
                bc,
                byaw,
                (0.0, 0.01, z),
                (bw - 2.0 * side, bd - 0.02, board),
            ));
            shelf_heights.push(z + board);
            z += pitch;
        }
        parts.push(local_part(
            PartKind::Bookcase,
            bc,
            byaw,
            (0.0, 0.0, bh - board),
            (bw, bd, board),
        ));
        shelf_heights.push(bh);

        Room {
            size: settings.size,
            wall_height: wh,
            parts,
            facts: RoomFacts {
                room_type: "office".into(),
                desk_height: dh,
                desk_size: [dw, dd],
                desk_center: [dx, dy],
                seat_height: seat_h,
                shelf_heights,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn office_is_deterministic_and_within_appendix_a() {
        let a = Room::office(
            &OfficeSettings::default(),
            &mut crate::rng::stream(3, "room", 0),
        );
        let b = Room::office(
            &OfficeSettings::default(),
            &mut crate::rng::stream(3, "room", 0),
        );
        assert_eq!(a.facts, b.facts);
        assert_eq!(a.parts, b.parts);
        assert!((0.72..=0.76).contains(&a.facts.desk_height));
        assert!((0.45..=0.50).contains(&a.facts.seat_height));
        assert!(a.facts.shelf_heights.len() >= 4);
    }

    #[test]
    fn furniture_stays_inside_the_room() {
        let room = Room::office(
            &OfficeSettings::default(),
            &mut crate::rng::stream(9, "room", 0),
        );
        for p in room
            .parts
            .iter()
            .filter(|p| !matches!(p.kind, PartKind::Floor | PartKind::Wall | PartKind::Ceiling))
        {
            let (s, c) = p.shape.yaw.sin_cos();
            let (hw, hd) = (p.shape.size.x / 2.0, p.shape.size.y / 2.0);
            for (lx, ly) in [(-hw, -hd), (hw, -hd), (-hw, hd), (hw, hd)] {
                let x = p.shape.bottom_center.x + c * lx - s * ly;
                let y = p.shape.bottom_center.y + s * lx + c * ly;
                assert!(x > -1e-3 && x < room.size[0] + 1e-3, "{:?} x {x}", p.kind);
                assert!(y > -1e-3 && y < room.size[1] + 1e-3, "{:?} y {y}", p.kind);
            }
        }
    }
}
