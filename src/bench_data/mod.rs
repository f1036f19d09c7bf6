//! Generated data: rooms built from boxes and a virtual depth sensor that scans them
//! (SPEC 5). Today it makes the small clouds committed in `clouds/`; later issues grow
//! it into the labelled benchmark.

pub mod office_clouds;
pub mod room;
pub mod scanner;

pub use office_clouds::{make_clouds, CloudSettings, SceneFacts};
pub use room::{OfficeSettings, Part, PartKind, Room, RoomFacts};
pub use scanner::{scan, DepthFrame, DepthSensor, Viewpoint};
