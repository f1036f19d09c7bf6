//! Furniture pieces of the benchmark rooms: each is a few boxes (a desk is a top and
//! legs, a chair a seat, back and legs, a bookcase its boards) plus the named flat
//! regions objects may rest on (SPEC 5; sizes from SPEC Appendix A).

use crate::bench_data::Part;
use crate::math::{Point3, Vector3};

/// What a furniture piece is; the rulebook's vocabulary.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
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

/// A flat rectangle an object may rest on, world frame: its centre (z = the top
/// height), yaw, extent (w along the piece's local x, d along local y) and the free
/// height above it, metres.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SupportRegion {
    /// Region name within its piece: `top`, `seat`, `arm_left`, `arm_right`,
    /// `board_0` (lowest) .., `stove`, `sink`, `counter` (a plain counter section).
    pub name: String,
    /// Centre of the rectangle; z is its height above the floor.
    pub center: Point3,
    /// Yaw about +z, radians (the piece's yaw).
    pub yaw: f32,
    /// (w, d) of the rectangle, metres.
    pub extent: [f32; 2],
    /// Free height above the rectangle, metres (`f32::INFINITY` if open to the ceiling).
    pub headroom: f32,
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
