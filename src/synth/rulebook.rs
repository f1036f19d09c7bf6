//! The designer rulebook of the simulated labellers (SPEC 5, Appendix B), as data a
//! person can review in one sitting: for each object category, a weighted list of
//! options, each naming where the object rests (furniture kinds and support regions,
//! or the floor), where on that support (relative to the furniture's edges, the seat
//! furniture that serves it, or objects already placed) and which way its front faces.
//!
//! The rulebook speaks of furniture and objects only. Words used below:
//! - a region's *front* edge is the edge on the piece's front (its local +y: a desk's
//!   chair side, a counter's working side, a bookcase's open side);
//! - a piece's *seat* is the chair, sofa or armchair that serves it
//!   (`Furniture::serves`), else the nearest seat furniture within 3 m;
//! - the *handed side* of a region or object is its local -x for a right-handed
//!   labeller, +x for a left-handed one (the right side as seen from the front,
//!   looking toward the back); the *away* side is the other one.
//!
//! Objects never rest on one another: the scan cannot hold an object that is not in
//! it, so a book on a book would have no support. Where Appendix B says "stacked",
//! the rulebook puts the objects side by side in a row on the same board or top.
//!
//! A labeller draws an option by weight among those valid in the room (their
//! furniture exists, their anchor objects are placed, their condition holds), with
//! its personal preference multiplying the weight of its favourite book and laptop
//! options. Options of weight 0 are fallbacks, tried in order only when every
//! weighted option has failed; [`FALLBACKS`] follow last.

use super::furniture::FurnitureKind as F;
use crate::objects::Category as C;

/// Where an object rests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rest {
    /// On a support region of a piece of one of these kinds whose name is one of
    /// these (a trailing `*` matches any suffix: `board_*`).
    On(&'static [F], &'static [&'static str]),
    /// On the region holding the spot's anchor object.
    Anchor,
    /// On the floor.
    Floor,
}

/// Across a region (along its local x, its width).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Across {
    /// At the middle.
    Centre,
    /// In line with the piece's seat (a monitor centred on its desk's chair).
    Seat,
    /// Anywhere across.
    Random,
    /// At either end, the object's edge this far (lo..hi, m) from the region's end.
    End(f32, f32),
    /// At the end on the handed side, edge gap lo..hi m.
    HandedEnd(f32, f32),
    /// At the end away from the handed side, edge gap lo..hi m.
    AwayEnd(f32, f32),
}

/// Into a region (along its local y, its depth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Depth {
    /// The object's centre lo..hi m behind the front edge.
    CentreFromFront(f32, f32),
    /// The object's front edge lo..hi m behind the front edge.
    Front(f32, f32),
    /// The object's back edge lo..hi m before the back edge.
    Back(f32, f32),
    /// At the middle.
    Middle,
    /// Anywhere in depth.
    Random,
}

/// Which side of an anchor object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Side {
    /// The anchor's handed side.
    Handed,
    /// Either side.
    Either,
}

/// Where on the support.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spot {
    /// Anywhere it fits.
    Anywhere,
    /// By the region's own edges.
    At(Across, Depth),
    /// Between the anchor object and the region's front edge, in line with the
    /// anchor, the object's front edge lo..hi m behind the front edge.
    Between(C, f32, f32),
    /// Beside the anchor object along the anchor's width, edge to edge lo..hi m,
    /// in line with it.
    Beside(C, Side, f32, f32),
    /// In a row: beside this labeller's last object of the same category on a
    /// region of this rule, edge gap lo..hi m; the first one at an end, at the back.
    Row(f32, f32),
    /// The part of the region nearest the piece's seat, the object's edge lo..hi m
    /// from that edge.
    NearSeat(f32, f32),
    /// One per seat of the piece (instance k at the k-th chair round a dining
    /// table), the object's edge lo..hi m from the edge nearest that seat.
    EachSeat(f32, f32),
    /// At the end of the region nearest the named region of the same piece (the
    /// counter beside the sink), edge gap lo..hi m from that end, at the back.
    Toward(&'static str, f32, f32),
    /// Floor: against the wall beside the door, lo..hi m from the door's edge.
    ByDoor(f32, f32),
    /// Floor: in a room corner, lo..hi m from both walls.
    Corner(f32, f32),
    /// Floor: beside an end of a piece of these kinds, toward its back, edge gap
    /// lo..hi m.
    BesidePiece(&'static [F], f32, f32),
    /// Floor: against a wall, lo..hi m from it.
    AgainstWall(f32, f32),
}

/// Which way the object's front (local +y) faces; objects without a front are
/// still turned by this.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Facing {
    /// Out of the piece's front (the pan's handle toward the counter's front).
    Front,
    /// Toward the piece's seat (a monitor toward its desk's chair).
    Seat,
    /// As the anchor object, turned by this many degrees.
    Anchor(f32),
    /// Square to the region, any of the four ways.
    Square,
    /// Any way.
    Any,
    /// Floor: away from the nearest wall, into the room.
    Room,
}

/// An extra condition for an option to be valid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum When {
    /// No condition.
    Always,
    /// The region holds no object of this category (a laptop on a desk without a
    /// monitor).
    FreeOf(C),
    /// The piece stands within this many metres (centre to centre) of a piece of
    /// these kinds (a side table by the sofa).
    Near(&'static [F], f32),
    /// The region belongs to a piece of one of these kinds (a pen beside a book on
    /// a table, not on a shelf).
    PieceIs(&'static [F]),
}

/// One way of placing an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RuleOption {
    /// Name within its category (`desk_facing_chair`); `LabelledPlacement::rule`
    /// is `category/name`.
    pub name: &'static str,
    /// Relative weight; 0 marks a fallback.
    pub weight: f32,
    /// What it rests on.
    pub rest: Rest,
    /// Where on it.
    pub spot: Spot,
    /// Which way it faces.
    pub facing: Facing,
    /// When the option is valid.
    pub when: When,
}

const fn opt(
    name: &'static str,
    weight: f32,
    rest: Rest,
    spot: Spot,
    facing: Facing,
) -> RuleOption {
    RuleOption {
        name,
        weight,
        rest,
        spot,
        facing,
        when: When::Always,
    }
}

const fn when(o: RuleOption, when: When) -> RuleOption {
    RuleOption { when, ..o }
}

/// Table tops a small object may rest on.
const TOPS: &[F] = &[
    F::Desk,
    F::CoffeeTable,
    F::SideTable,
    F::DiningTable,
    F::TvStand,
    F::Counter,
    F::Bookcase,
];
const SEATS: &[F] = &[F::Sofa, F::Armchair];
const TABLES: &[F] = &[F::Desk, F::CoffeeTable, F::SideTable, F::DiningTable];
const TOP: &[&str] = &["top"];
const BOARDS: &[&str] = &["board_*", "top"];
const COUNTER: &[&str] = &["counter*"];

use Across as A;
use Depth as D;
use Facing as Fc;
use Rest::{Anchor, Floor, On};
use Spot as S;

/// The order a labeller places categories in: anchors before what is placed
/// relative to them (monitor, keyboard, laptop, mouse; tv, remote; plates, utensils; books,
/// pens), big things before small ones (pans before the utensils that share their
/// counter).
pub const ORDER: [C; 19] = [
    C::Tv,
    C::Monitor,
    C::Keyboard,
    C::Laptop,
    C::Mouse,
    C::Cushion,
    C::Pan,
    C::Dishware,
    C::Utensil,
    C::Food,
    C::DeskLight,
    C::FloorLight,
    C::Remote,
    C::Book,
    C::Pen,
    C::Phone,
    C::Deco,
    C::CleanTool,
    C::Shoe,
];

/// The rulebook (SPEC Appendix B): each category with its options, best first.
#[rustfmt::skip]
pub const RULEBOOK: &[(C, &[RuleOption])] = &[
    (C::Monitor, &[
        opt("desk_facing_chair", 1.0, On(&[F::Desk], TOP),
            S::At(A::Seat, D::CentreFromFront(0.45, 0.65)), Fc::Seat),
        opt("desk_back", 0.0, On(&[F::Desk], TOP), S::At(A::Random, D::Back(0.0, 0.05)), Fc::Seat),
    ]),
    (C::Keyboard, &[
        opt("before_monitor", 1.0, Anchor, S::Between(C::Monitor, 0.05, 0.20), Fc::Seat),
        opt("desk_front", 0.0, On(&[F::Desk], TOP), S::At(A::Seat, D::Front(0.05, 0.20)), Fc::Seat),
        opt("desk_any", 0.0, On(&[F::Desk], TOP), S::At(A::Random, D::Front(0.02, 0.3)), Fc::Seat),
    ]),
    (C::Mouse, &[
        opt("beside_keyboard", 1.0, Anchor, S::Beside(C::Keyboard, Side::Handed, 0.05, 0.15), Fc::Anchor(0.0)),
        opt("beside_laptop", 0.0, Anchor, S::Beside(C::Laptop, Side::Handed, 0.05, 0.15), Fc::Anchor(0.0)),
        opt("desk_handed", 0.0, On(&[F::Desk], TOP), S::At(A::HandedEnd(0.1, 0.3), D::Front(0.05, 0.25)), Fc::Seat),
    ]),
    (C::Laptop, &[
        when(opt("desk", 1.0, On(&[F::Desk], TOP), S::At(A::Seat, D::CentreFromFront(0.2, 0.35)), Fc::Seat),
            When::FreeOf(C::Monitor)),
        opt("coffee_table", 1.0, On(&[F::CoffeeTable], TOP), S::NearSeat(0.05, 0.2), Fc::Seat),
        opt("dining_table", 0.5, On(&[F::DiningTable], TOP), S::NearSeat(0.05, 0.2), Fc::Seat),
        opt("desk_side", 0.0, On(&[F::Desk], TOP), S::At(A::End(0.02, 0.2), D::Back(0.02, 0.15)), Fc::Seat),
    ]),
    (C::DeskLight, &[
        opt("desk_back_corner", 1.0, On(&[F::Desk], TOP), S::At(A::AwayEnd(0.02, 0.10), D::Back(0.02, 0.08)), Fc::Seat),
        when(opt("side_table_by_sofa", 0.6, On(&[F::SideTable], TOP), S::At(A::Centre, D::Middle), Fc::Seat),
            When::Near(SEATS, 1.6)),
        opt("side_table", 0.0, On(&[F::SideTable], TOP), S::Anywhere, Fc::Seat),
        opt("desk_any", 0.0, On(&[F::Desk], TOP), S::At(A::Random, D::Back(0.02, 0.2)), Fc::Seat),
    ]),
    (C::Pen, &[
        opt("beside_keyboard", 1.0, Anchor, S::Beside(C::Keyboard, Side::Handed, 0.15, 0.30), Fc::Anchor(90.0)),
        when(opt("beside_book", 0.6, Anchor, S::Beside(C::Book, Side::Either, 0.02, 0.10), Fc::Anchor(0.0)),
            When::PieceIs(TABLES)),
        opt("desk", 0.3, On(&[F::Desk], TOP), S::At(A::HandedEnd(0.05, 0.3), D::Random), Fc::Square),
    ]),
    (C::Phone, &[
        opt("desk_handed", 1.0, On(&[F::Desk], TOP), S::At(A::HandedEnd(0.05, 0.30), D::Front(0.05, 0.25)), Fc::Seat),
        opt("side_table", 0.7, On(&[F::SideTable], TOP), S::Anywhere, Fc::Any),
        opt("coffee_table", 0.7, On(&[F::CoffeeTable], TOP), S::Anywhere, Fc::Any),
        opt("counter", 0.3, On(&[F::Counter], COUNTER), S::At(A::Random, D::Front(0.05, 0.2)), Fc::Any),
        opt("desk_any", 0.0, On(&[F::Desk], TOP), S::Anywhere, Fc::Any),
    ]),
    // Books lie flat side by side (never stacked, see the module comment).
    (C::Book, &[
        opt("bookcase", 1.0, On(&[F::Bookcase], BOARDS), S::Row(0.0, 0.03), Fc::Front),
        opt("desk", 0.6, On(&[F::Desk], TOP), S::At(A::End(0.02, 0.15), D::Random), Fc::Square),
        opt("coffee_table", 0.6, On(&[F::CoffeeTable], TOP), S::Anywhere, Fc::Square),
        opt("side_table", 0.4, On(&[F::SideTable], TOP), S::Anywhere, Fc::Square),
        opt("bookcase_any", 0.0, On(&[F::Bookcase], BOARDS), S::Anywhere, Fc::Front),
        opt("table_any", 0.0, On(TOPS, TOP), S::Anywhere, Fc::Square),
    ]),
    (C::Tv, &[
        opt("stand_facing_sofa", 1.0, On(&[F::TvStand], TOP), S::At(A::Centre, D::Middle), Fc::Seat),
        opt("stand", 0.0, On(&[F::TvStand], TOP), S::Anywhere, Fc::Front),
        opt("low_table", 0.0, On(&[F::SideTable, F::Bookcase], BOARDS), S::Anywhere, Fc::Front),
    ]),
    (C::Remote, &[
        opt("coffee_table", 1.0, On(&[F::CoffeeTable], TOP), S::NearSeat(0.05, 0.2), Fc::Seat),
        opt("side_table", 0.5, On(&[F::SideTable], TOP), S::Anywhere, Fc::Any),
        opt("sofa_arm", 0.3, On(SEATS, &["arm_*"]), S::Anywhere, Fc::Square),
        opt("tv_stand", 0.0, On(&[F::TvStand], TOP), S::At(A::End(0.02, 0.2), D::Front(0.02, 0.1)), Fc::Square),
    ]),
    (C::Cushion, &[
        opt("sofa_ends", 1.0, On(&[F::Sofa], &["seat"]), S::At(A::End(0.0, 0.05), D::Back(0.0, 0.03)), Fc::Front),
        opt("armchair", 0.5, On(&[F::Armchair], &["seat"]), S::At(A::Centre, D::Back(0.0, 0.03)), Fc::Front),
        opt("sofa_row", 0.0, On(&[F::Sofa], &["seat"]), S::Row(0.0, 0.05), Fc::Front),
        opt("floor_by_seat", 0.0, Floor, S::BesidePiece(SEATS, 0.02, 0.15), Fc::Room),
    ]),
    (C::FloorLight, &[
        opt("sofa_end", 1.0, Floor, S::BesidePiece(SEATS, 0.05, 0.25), Fc::Room),
        opt("desk_corner", 0.6, Floor, S::BesidePiece(&[F::Desk], 0.05, 0.25), Fc::Room),
        opt("corner", 0.0, Floor, S::Corner(0.05, 0.2), Fc::Room),
    ]),
    (C::Deco, &[
        opt("bookcase", 1.0, On(&[F::Bookcase], BOARDS), S::Anywhere, Fc::Front),
        opt("tv_stand_end", 0.8, On(&[F::TvStand], TOP), S::At(A::End(0.02, 0.12), D::Middle), Fc::Front),
        opt("side_table", 0.6, On(&[F::SideTable], TOP), S::Anywhere, Fc::Front),
        opt("counter_corner", 0.6, On(&[F::Counter], COUNTER), S::At(A::End(0.02, 0.1), D::Back(0.02, 0.08)), Fc::Front),
        opt("desk_corner", 0.0, On(&[F::Desk], TOP), S::At(A::End(0.02, 0.1), D::Back(0.02, 0.08)), Fc::Front),
    ]),
    (C::Shoe, &[
        opt("by_door", 1.0, Floor, S::ByDoor(0.05, 0.8), Fc::Room),
        opt("against_wall", 0.0, Floor, S::AgainstWall(0.01, 0.05), Fc::Room),
    ]),
    (C::Dishware, &[
        opt("dining_each_chair", 2.5, On(&[F::DiningTable], TOP), S::EachSeat(0.05, 0.15), Fc::Seat),
        opt("counter_by_sink", 0.6, On(&[F::Counter], COUNTER), S::Toward("sink", 0.02, 0.3), Fc::Front),
        opt("shelf_row", 0.4, On(&[F::Bookcase], BOARDS), S::Row(0.0, 0.03), Fc::Front),
        opt("desk_handed", 0.5, On(&[F::Desk], TOP), S::At(A::HandedEnd(0.05, 0.3), D::Front(0.1, 0.3)), Fc::Seat),
        opt("coffee_table", 0.5, On(&[F::CoffeeTable], TOP), S::NearSeat(0.05, 0.2), Fc::Seat),
    ]),
    (C::Utensil, &[
        opt("beside_plate", 1.0, Anchor, S::Beside(C::Dishware, Side::Handed, 0.01, 0.05), Fc::Anchor(90.0)),
        opt("counter_by_stove", 0.5, On(&[F::Counter], COUNTER), S::Toward("stove", 0.02, 0.25), Fc::Front),
    ]),
    (C::Pan, &[
        opt("stove", 2.5, On(&[F::Counter], &["stove"]), S::At(A::Random, D::Random), Fc::Front),
        opt("counter_by_stove", 0.4, On(&[F::Counter], COUNTER), S::Toward("stove", 0.02, 0.15), Fc::Front),
        opt("counter", 0.0, On(&[F::Counter], COUNTER), S::Anywhere, Fc::Front),
        opt("dining_table", 0.0, On(&[F::DiningTable], TOP), S::Anywhere, Fc::Any),
    ]),
    (C::Food, &[
        opt("counter", 1.0, On(&[F::Counter], COUNTER), S::At(A::Random, D::Back(0.02, 0.15)), Fc::Any),
        opt("dining_centre", 0.7, On(&[F::DiningTable], TOP), S::At(A::Centre, D::Middle), Fc::Any),
        opt("shelf", 0.4, On(&[F::Bookcase], BOARDS), S::Anywhere, Fc::Front),
        opt("coffee_table", 0.2, On(&[F::CoffeeTable], TOP), S::At(A::Centre, D::Middle), Fc::Any),
    ]),
    (C::CleanTool, &[
        opt("counter_by_sink", 1.0, On(&[F::Counter], COUNTER), S::Toward("sink", 0.0, 0.1), Fc::Front),
        opt("floor_corner", 0.3, Floor, S::Corner(0.02, 0.1), Fc::Room),
    ]),
];

/// The options of `category` in [`RULEBOOK`].
pub fn rules(category: C) -> &'static [RuleOption] {
    RULEBOOK
        .iter()
        .find(|(c, _)| *c == category)
        .map_or(&[], |(_, o)| *o)
}

/// Last resorts after a category's own options: any free table top, counter or
/// board, then the floor against a wall.
#[rustfmt::skip]
pub const FALLBACKS: [RuleOption; 2] = [
    opt("any_top", 0.0, On(TOPS, &["top", "counter*", "board_*"]), S::Anywhere, Fc::Square),
    opt("floor_by_wall", 0.0, Floor, S::AgainstWall(0.01, 0.05), Fc::Room),
];

/// Whether the general fallback `fallback` may hold `category`: only objects that
/// belong on the floor (shoes, floor lights) skip "any free top", and only they and
/// the things people also stand on the floor (cleaning tools, decorations) may end
/// up against a wall. An instance no option holds is dropped from the room's list.
pub fn fallback_allows(fallback: &RuleOption, category: C) -> bool {
    let floor_only = matches!(category, C::Shoe | C::FloorLight);
    match fallback.rest {
        Rest::Floor => floor_only || matches!(category, C::CleanTool | C::Deco),
        _ => !floor_only,
    }
}

/// The book options a labeller may prefer (`LabellerTraits::books`).
pub const BOOK_PREFERENCES: [&str; 4] = ["bookcase", "desk", "coffee_table", "side_table"];

/// The laptop preferences (`LabellerTraits::laptop`): `desk`, or `sofa_table` (the
/// coffee or dining table options).
pub const LAPTOP_PREFERENCES: [&str; 2] = ["desk", "sofa_table"];

/// How much a labeller's preference multiplies its favourite option's weight.
pub const PREFERENCE_BOOST: f32 = 6.0;

/// Whether rule option `name` of `category` is the one preferred by `books` /
/// `laptop` traits.
pub fn preferred(category: C, name: &str, books: &str, laptop: &str) -> bool {
    match category {
        C::Book => name == books,
        C::Laptop => match laptop {
            "desk" => name == "desk",
            _ => name == "coffee_table" || name == "dining_table",
        },
        _ => false,
    }
}

/// Whether a region name matches a rulebook pattern (`board_*` matches `board_2`).
pub fn name_matches(pattern: &str, name: &str) -> bool {
    match pattern.strip_suffix('*') {
        Some(prefix) => name.starts_with(prefix),
        None => pattern == name,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_category_has_a_weighted_option_and_order_is_complete() {
        for c in C::ALL {
            assert!(rules(c).iter().any(|o| o.weight > 0.0), "{c}");
            assert!(ORDER.contains(&c), "{c} missing from ORDER");
        }
    }

    #[test]
    fn anchors_come_before_what_depends_on_them() {
        let pos = |c: C| ORDER.iter().position(|&o| o == c).unwrap();
        for c in C::ALL {
            for o in rules(c) {
                let anchor = match o.spot {
                    S::Between(a, ..) | S::Beside(a, ..) => a,
                    _ => continue,
                };
                assert!(pos(anchor) < pos(c), "{c}/{} needs {anchor} first", o.name);
            }
        }
    }

    #[test]
    fn patterns() {
        assert!(name_matches("board_*", "board_3"));
        assert!(!name_matches("board_*", "top"));
        assert!(name_matches("top", "top"));
    }
}
