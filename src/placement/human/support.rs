//! Where `human` lets a person put things: raised categories off the floor, within
//! reach of an imagined person, clear of walkways, and the support prior's weight.

use super::Slot;
use crate::objects::{Candidate, Category};
use crate::placement::room_info::RoomInfo;
use crate::scene::SurfaceKind;

/// Categories that people put on a table, desk, shelf or seat, never on the floor (a
/// mug is `dishware`): the desk objects of issue 12, and the other things used or kept
/// at hand height (remote, phone, food, cushion...). The `human` method drops their
/// floor candidates and leaves them unplaced, with the reason, where no other surface
/// has room. Floor objects (shoe, floor light, cleaning tool) and decorations (a plant
/// may stand on the floor) are not among them.
pub(super) const RAISED_CATEGORIES: [Category; 15] = [
    Category::Monitor,
    Category::Keyboard,
    Category::Mouse,
    Category::Laptop,
    Category::Pen,
    Category::Phone,
    Category::Dishware,
    Category::Book,
    Category::Remote,
    Category::Utensil,
    Category::Food,
    Category::Pan,
    Category::Tv,
    Category::DeskLight,
    Category::Cushion,
];

/// Highest surface a standing person puts things on by hand, metres: an adult's
/// overhead reach is about 2.0-2.1 m, and a surface above 2.0 m needs a step.
pub(super) const REACH_TOP: f32 = 2.0;

/// Categories that stand on the floor and keep walkways clear.
pub(super) const FLOOR_CATEGORIES: [Category; 3] =
    [Category::Shoe, Category::FloorLight, Category::CleanTool];

/// Distance from a wall or furniture over which a floor object's weight falls by e,
/// metres (beyond its own half footprint).
pub(super) const WALKWAY_FALLOFF: f32 = 0.25;

/// `human`: floor objects keep walkways clear, against walls and furniture. A floor
/// candidate of a floor category weighs exp(-gap / [`WALKWAY_FALLOFF`]), gap being
/// the distance from its centre to the nearest solid obstacle (a wall or furniture,
/// [`crate::placement::open_space::OpenField::solid_distance`]; not the edge of the floor the
/// sensor saw) less half its footprint's smaller side; every other candidate, and
/// every candidate of a floor with no solid obstacle, weighs 1.
pub(super) fn walkway_factor(
    info: &RoomInfo,
    slot: &Slot<'_>,
    c: &Candidate,
    kind: Option<SurfaceKind>,
) -> f64 {
    if kind != Some(SurfaceKind::Floor) || !FLOOR_CATEGORIES.contains(&slot.category) {
        return 1.0;
    }
    let Some(field) = info.field(c.surface) else {
        return 1.0;
    };
    let half = 0.5 * slot.size.x.min(slot.size.y);
    let gap = (field.solid_distance(c.position.x, c.position.y) - half).max(0.0);
    if !gap.is_finite() {
        return 1.0;
    }
    f64::from((-gap / WALKWAY_FALLOFF).exp())
}
