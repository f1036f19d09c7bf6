//! Checks a method's placements against the [`crate::placement::Placer`] contract:
//! every placed instance at one of the room's feasible candidates (SPEC 3.6), and
//! overlapping neither the given objects nor the task's other placements. The
//! evaluation counts violations per method; it does not change the errors.

use crate::objects::{boxes_overlap, Category};
use crate::placement::{Outcome, PlacedObject, Placement, RoomContext};
use crate::scene::OrientedBox;
use std::collections::{HashMap, HashSet};

/// Candidate positions are compared on a 1 mm grid (a placer copies them).
const QUANTUM: f32 = 1e-3;

/// The feasible candidate positions of each category of a room, for O(1) look-up.
#[derive(Debug, Default)]
pub struct CandidateIndex {
    cells: HashMap<Category, HashSet<[i32; 3]>>,
}

fn cell(p: &crate::math::Point3) -> [i32; 3] {
    [
        (p.x / QUANTUM).round() as i32,
        (p.y / QUANTUM).round() as i32,
        (p.z / QUANTUM).round() as i32,
    ]
}

impl CandidateIndex {
    /// Indexes every candidate set of `room`.
    pub fn new(room: &RoomContext) -> Self {
        let cells = room
            .candidate_sets
            .iter()
            .map(|s| {
                (
                    s.category,
                    s.candidates.iter().map(|c| cell(&c.position)).collect(),
                )
            })
            .collect();
        CandidateIndex { cells }
    }

    /// Whether `p` is within a millimetre (per axis) of a feasible candidate of `category`.
    pub fn contains(&self, category: Category, p: &crate::math::Point3) -> bool {
        let Some(set) = self.cells.get(&category) else {
            return false;
        };
        let [x, y, z] = cell(p);
        (-1..=1)
            .any(|dx| (-1..=1).any(|dy| (-1..=1).any(|dz| set.contains(&[x + dx, y + dy, z + dz]))))
    }
}

/// Placed instances of one task that break the contract: not at a feasible candidate,
/// or overlapping a given object or another placement of the task (each such
/// instance counted once). Box sizes are those the candidate sets were computed for.
pub fn invalid_placements(
    room: &RoomContext,
    index: &CandidateIndex,
    given: &[PlacedObject],
    placements: &[Placement],
) -> usize {
    let boxes: Vec<(Category, OrientedBox)> = placements
        .iter()
        .filter_map(|p| match p.outcome {
            Outcome::Placed { position, yaw, .. } => {
                let size = room.candidates(p.category)?.size;
                Some((p.category, OrientedBox::new(position, yaw, size)))
            }
            Outcome::Unplaced { .. } => None,
        })
        .collect();
    let given: Vec<OrientedBox> = given.iter().map(|g| g.oriented_box()).collect();
    let unsized_placed = placements
        .iter()
        .filter(|p| {
            matches!(p.outcome, Outcome::Placed { .. }) && room.candidates(p.category).is_none()
        })
        .count();
    let bad = boxes
        .iter()
        .enumerate()
        .filter(|(i, (c, b))| {
            !index.contains(*c, &b.bottom_center)
                || given.iter().any(|g| boxes_overlap(b, g))
                || boxes
                    .iter()
                    .enumerate()
                    .any(|(j, (_, o))| j != *i && boxes_overlap(b, o))
        })
        .count();
    bad + unsized_placed
}
