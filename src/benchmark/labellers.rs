//! Simulated labellers (SPEC 5, Appendix B): each draws personal traits, then places
//! the room's whole object list by the rulebook, with noise, keeping every placement
//! physically valid.

use super::room::BenchRoom;
use super::scene_file::{Labelling, ObjectEntry};
use crate::scene::OrientedBox;

/// Whether an object box (world frame) is acceptable beyond the labeller's own checks
/// against the room's boxes and its other placements; `synth` passes the perceived
/// scene's support and collision check here, so labels match what the pipeline sees.
pub type Validity<'a> = &'a (dyn Fn(&OrientedBox) -> bool + Sync);

/// The object list of a room: 10-30 objects whose kinds and counts fit its type.
pub fn object_list(room: &BenchRoom, rng: &mut crate::rng::Rng) -> Vec<ObjectEntry> {
    let _ = (room, rng);
    unimplemented!("labels helper")
}

/// 3-5 labellers, each placing every instance of `objects` in `room`.
pub fn label_room(
    room: &BenchRoom,
    objects: &[ObjectEntry],
    valid: Validity<'_>,
    rng: &mut crate::rng::Rng,
) -> crate::Result<Vec<Labelling>> {
    let _ = (room, objects, valid, rng);
    unimplemented!("labels helper")
}
