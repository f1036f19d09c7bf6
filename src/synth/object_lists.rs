//! The object list of a benchmark room (SPEC 5): 10-30 objects from the 19
//! categories, with kinds and counts that fit the room type and the furniture in it
//! (a monitor, keyboard and mouse per desk; a plate per dining chair; a TV per TV
//! stand; cushions per sofa).

use super::furniture::FurnitureKind as F;
use super::room::{BenchRoom, RoomType};
use super::scene_file::ObjectEntry;
use crate::objects::Category as C;
use rand::Rng as _;

/// Fewest objects in a list.
pub const MIN_OBJECTS: usize = 10;
/// Most objects in a list.
pub const MAX_OBJECTS: usize = 30;

/// Counts per category, filled by the room-type recipes below.
struct Counts([usize; 19]);

impl Counts {
    fn add(&mut self, c: C, n: usize) {
        self.0[c.index()] += n;
    }
    fn get(&self, c: C) -> usize {
        self.0[c.index()]
    }
    fn total(&self) -> usize {
        self.0.iter().sum()
    }
}

/// How many cushions (0.45 m wide) fit side by side on a piece's seat.
fn seat_capacity(f: &super::furniture::Furniture) -> usize {
    f.supports
        .iter()
        .filter(|s| s.name == "seat")
        .map(|s| (s.extent[0] / 0.5) as usize)
        .sum()
}

/// The object list of `room`: 10-30 objects whose kinds and counts fit its type and
/// furniture, in category order. Deterministic for `rng`.
pub fn object_list(room: &BenchRoom, rng: &mut crate::rng::Rng) -> Vec<ObjectEntry> {
    let n = |k: F| room.furniture.iter().filter(|f| f.kind == k).count();
    let mut c = Counts([0; 19]);
    // Draws are made in a fixed order so lists are reproducible.
    let desks = n(F::Desk);
    let side = n(F::SideTable);
    let coffee = n(F::CoffeeTable);
    let shelves = n(F::Bookcase);
    let counters = n(F::Counter);
    let dining_chairs = n(F::DiningChair);
    let tv_stands = n(F::TvStand);
    let doors = n(F::Door);
    // One cushion per armchair whose seat is wide enough for it.
    let armchair_cushions: usize = room
        .furniture
        .iter()
        .filter(|f| f.kind == F::Armchair)
        .map(|f| seat_capacity(f).min(1))
        .sum();
    match room.room_type {
        RoomType::Office => {
            for _ in 0..desks.max(1) {
                if desks == 0 {
                    break;
                }
                if rng.random_bool(0.85) {
                    c.add(C::Monitor, 1);
                    c.add(C::Keyboard, 1);
                    c.add(C::Mouse, 1);
                } else {
                    c.add(C::Laptop, 1);
                    c.add(C::Mouse, usize::from(rng.random_bool(0.5)));
                }
                c.add(C::DeskLight, usize::from(rng.random_bool(0.6)));
                c.add(C::Pen, 1 + usize::from(rng.random_bool(0.5)));
                c.add(C::Phone, usize::from(rng.random_bool(0.7)));
                c.add(C::Dishware, usize::from(rng.random_bool(0.4)));
            }
            if c.get(C::Monitor) > 0 && rng.random_bool(0.3) {
                c.add(C::Laptop, 1);
            }
            c.add(C::Book, rng.random_range(2..=4) + 2 * shelves.min(2));
            c.add(C::Deco, rng.random_range(1..=2));
            c.add(C::FloorLight, usize::from(rng.random_bool(0.4)));
            c.add(C::Shoe, usize::from(doors > 0 && rng.random_bool(0.4)));
            c.add(
                C::Cushion,
                n(F::Sofa) * rng.random_range(1..=2) + armchair_cushions,
            );
        }
        RoomType::LivingRoom => {
            c.add(C::Tv, tv_stands.min(1));
            if c.get(C::Tv) > 0 {
                c.add(C::Remote, 1 + usize::from(rng.random_bool(0.3)));
            }
            let per_sofa = rng.random_range(2..=3);
            let on_sofas: usize = room
                .furniture
                .iter()
                .filter(|f| f.kind == F::Sofa)
                .map(|f| per_sofa.min(seat_capacity(f)))
                .sum();
            c.add(C::Cushion, on_sofas + armchair_cushions);
            c.add(C::Book, rng.random_range(2..=4) + 2 * shelves.min(2));
            c.add(C::Deco, rng.random_range(1..=3));
            c.add(C::FloorLight, usize::from(rng.random_bool(0.6)));
            c.add(C::DeskLight, usize::from(side > 0 && rng.random_bool(0.6)));
            c.add(C::Laptop, usize::from(rng.random_bool(0.4)));
            c.add(C::Phone, usize::from(rng.random_bool(0.6)));
            c.add(C::Shoe, usize::from(doors > 0) * rng.random_range(0..=2));
            c.add(
                C::Dishware,
                usize::from(coffee > 0) * rng.random_range(0..=2),
            );
            c.add(C::Food, usize::from(coffee > 0 && rng.random_bool(0.3)));
            if desks > 0 {
                c.add(C::Pen, 1);
            }
        }
        RoomType::Kitchen => {
            let plates = dining_chairs.clamp(1, 6) + rng.random_range(0..=2);
            c.add(C::Dishware, plates);
            c.add(
                C::Utensil,
                (dining_chairs.min(6) + rng.random_range(0..=2)).max(1),
            );
            c.add(C::Pan, usize::from(counters > 0) * rng.random_range(1..=2));
            c.add(C::Food, rng.random_range(1..=3));
            c.add(C::CleanTool, rng.random_range(1..=2));
            c.add(C::Deco, rng.random_range(0..=2));
            c.add(C::Book, usize::from(shelves > 0) * rng.random_range(0..=2));
            c.add(C::Phone, usize::from(rng.random_bool(0.4)));
            c.add(C::Shoe, usize::from(doors > 0 && rng.random_bool(0.3)));
            c.add(
                C::Laptop,
                usize::from(n(F::DiningTable) > 0 && rng.random_bool(0.2)),
            );
        }
    }
    // Pad short lists with things that fit any room, trim long ones from the
    // least specific categories.
    let pad = match room.room_type {
        RoomType::Kitchen => [C::Food, C::Dishware, C::Deco],
        RoomType::LivingRoom => [C::Book, C::Deco, C::Dishware],
        RoomType::Office => [C::Book, C::Deco, C::Pen],
    };
    let mut k = 0;
    while c.total() < MIN_OBJECTS {
        c.add(pad[k % pad.len()], 1);
        k += 1;
    }
    for trim in [
        C::Book,
        C::Utensil,
        C::Dishware,
        C::Deco,
        C::Food,
        C::Cushion,
    ] {
        while c.total() > MAX_OBJECTS && c.get(trim) > 1 {
            c.0[trim.index()] -= 1;
        }
    }
    C::ALL
        .iter()
        .filter(|&&cat| c.get(cat) > 0)
        .map(|&category| ObjectEntry {
            category,
            count: c.get(category),
        })
        .collect()
}
