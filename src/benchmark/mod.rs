//! The labelled benchmark (SPEC 5): generated kitchens, living rooms and offices built
//! from furniture boxes, simulated labellers who place each room's objects by a
//! designer rulebook, a virtual depth scan of every room, and the `scene.json` file
//! that stores it all.
//!
//! - [`room`]: room types and the room model (structure + furniture);
//! - [`furniture`]: furniture pieces as boxes with named support regions;
//! - [`rulebook`]: the designer rulebook the labellers follow (Appendix B);
//! - [`object_lists`]: each room's list of objects;
//! - [`labellers`]: simulated labellers following the rulebook;
//! - [`layout`]: the room generators, one per room type;
//! - [`scan_room`]: the virtual depth scan of a room (fused cloud, organised frames);
//! - [`scene_file`]: the labelled scene file (SPEC 6) and its validating loader;
//! - [`synth`]: the whole benchmark: rooms, scans, perception, labels, files.

pub mod furniture;
mod label_spots;
pub mod labellers;
pub mod layout;
pub mod object_lists;
pub mod room;
pub mod rulebook;
pub mod scan_room;
pub mod scene_file;
pub mod synth;

pub use furniture::{Furniture, FurnitureKind, SupportRegion};
pub use layout::generate_room;
pub use room::{BenchRoom, RoomType};
pub use scene_file::{
    LabelledPlacement, LabellerTraits, Labelling, ObjectEntry, SceneFile, SCENE_FORMAT,
};
