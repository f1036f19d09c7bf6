//! Room types and the generated room model: structure (floor, walls, ceiling) plus
//! furniture, in a world frame with z up, the floor at z = 0 and the inside spanning
//! `[0, size[0]] x [0, size[1]]` (SPEC 5, Appendix A).

use super::furniture::Furniture;
use crate::synth::Part;

/// The three room types of the paper's benchmark.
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
pub enum RoomType {
    /// Counter with stove and sink, dining table and chairs, shelves.
    Kitchen,
    /// Sofa, armchair, coffee and side tables, TV stand, bookcase.
    LivingRoom,
    /// Desk and office chair, bookcase, maybe a side table or sofa.
    Office,
}

impl RoomType {
    /// Every room type, in file order.
    pub const ALL: [RoomType; 3] = [RoomType::Kitchen, RoomType::LivingRoom, RoomType::Office];

    /// The snake_case name used in files and folder names.
    pub fn name(self) -> &'static str {
        match self {
            RoomType::Kitchen => "kitchen",
            RoomType::LivingRoom => "living_room",
            RoomType::Office => "office",
        }
    }
}

/// A generated room: boxes and furniture, world frame (metres, radians).
#[derive(Debug, Clone)]
pub struct BenchRoom {
    /// Kitchen, living room or office.
    pub room_type: RoomType,
    /// Inside extent along x and y, metres.
    pub size: [f32; 2],
    /// Floor to ceiling, metres.
    pub wall_height: f32,
    /// Floor, walls and ceiling slabs.
    pub structure: Vec<Part>,
    /// Every furniture piece; `Furniture::id` is its index here.
    pub furniture: Vec<Furniture>,
}

impl BenchRoom {
    /// Every box of the room (structure, then each piece's parts), as the scanner and
    /// the collision checks see it.
    pub fn parts(&self) -> Vec<Part> {
        let mut out = self.structure.clone();
        for f in &self.furniture {
            out.extend(f.parts.iter().copied());
        }
        out
    }
}
