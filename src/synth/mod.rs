//! Generated data (SPEC 5): rooms built from furniture boxes, a virtual depth sensor
//! that scans them, simulated labellers who place each room's objects by a designer
//! rulebook, and the files that store it all. It makes the labelled benchmark
//! (`place-cloud synth`) and the small clouds committed in `clouds/`.
//!
//! A room has two levels: its furniture pieces ([`furniture`], [`FurnitureKind`],
//! with named support regions for the labellers) and the coloured boxes they are
//! built of ([`parts`], [`PartKind`]), which is all the scanner sees.
//!
//! - [`parts`]: a room as coloured boxes, and the one-office room of the committed clouds;
//! - [`furniture`]: furniture pieces as boxes with named support regions;
//! - [`room`]: room types and the benchmark's room model (structure + furniture);
//! - [`layout`]: the room generators, one per room type;
//! - [`depth_sensor`]: one ray-cast depth frame of a room from a viewpoint;
//! - [`scan_room`]: a room's viewpoints, frames and fused cloud;
//! - [`rulebook`]: the designer rulebook the labellers follow (Appendix B);
//! - [`object_lists`]: each room's list of objects;
//! - [`labellers`]: simulated labellers following the rulebook;
//! - [`scene_file`]: the labelled scene file (SPEC 6) and its validating loader;
//! - [`benchmark`]: the whole benchmark: rooms, scans, perception, labels, files;
//! - [`office_clouds`]: the committed clouds of `clouds/`;
//! - [`room_picture`]: a benchmark room from above, with every labeller's placements.

pub mod benchmark;
pub mod depth_sensor;
pub mod furniture;
mod label_spots;
pub mod labellers;
pub mod layout;
pub mod object_lists;
pub mod office_clouds;
pub mod parts;
pub mod room;
pub mod room_picture;
pub mod rulebook;
pub mod scan_room;
pub mod scene_file;

pub use depth_sensor::{scan, DepthFrame, DepthSensor, Viewpoint};
pub use furniture::{Furniture, FurnitureKind, SupportRegion};
pub use layout::generate_room;
pub use office_clouds::{make_clouds, CloudSettings, SceneFacts};
pub use parts::{OfficeSettings, Part, PartKind, Room, RoomFacts};
pub use room::{BenchRoom, RoomType};
pub use room_picture::{
    render_room_topdown, write_room_topdown, write_room_topdown_with, PointColoring,
    TopdownSettings,
};
pub use scene_file::{
    LabelledPlacement, LabellerTraits, Labelling, ObjectEntry, SceneFile, SCENE_FORMAT,
};
