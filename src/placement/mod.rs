//! Placers: every method that decides where objects go in a perceived scene, behind
//! one interface so the evaluation runs them side by side (SPEC 4).
//!
//! A [`Method`] holds a method's settings; [`Method::fit`] learns from labelled
//! arrangements of training rooms and returns a [`Placer`], which places a request in a
//! room it has not seen. Method names are the paper's Table 1 column labels: `open`,
//! `height`, `room`, `obj`, `class` (the baselines), then `fmm`, `dp`, `dp+obj`.
//!
//! Everything here is in the canonical frame of the room's perceived scene (z up,
//! floor z = 0); a placer sees the scan only through [`RoomContext`].

pub mod arrangement_choice;
pub mod classifier;
pub mod companions;
pub mod feasible;
pub mod height_preference;
pub mod human_context;
pub mod logistic;
pub mod object_context;
pub mod open_area;
pub mod open_space;
pub mod placement_features;
pub mod room_frame;
pub mod room_info;
pub mod room_relative;
pub mod yaw_model;

pub use classifier::Classifier;
pub use height_preference::HeightPreference;
pub use human_context::{HumanContext, HumanPlacer, HumanSettings, Variant};
pub use object_context::ObjectContext;
pub use open_area::OpenArea;
pub use room_relative::RoomRelative;

use crate::math::{Point3, Vector3};
use crate::objects::{CandidateSet, Category, ObjectRequest};
use crate::scene::OrientedBox;
use crate::Scene;

/// An object at rest: category, instance, bottom centre, yaw and box size
/// (canonical frame, metres, radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedObject {
    /// The category.
    pub category: Category,
    /// Instance index within its category.
    pub instance: usize,
    /// Bottom centre of the box.
    pub position: Point3,
    /// Yaw about +z; local +y is the front.
    pub yaw: f32,
    /// (w, d, h).
    pub size: Vector3,
}

impl PlacedObject {
    /// Its box.
    pub fn oriented_box(&self) -> OrientedBox {
        OrientedBox::new(self.position, self.yaw, self.size)
    }
}

/// A room as every method sees it: the perceived scene and, per category, the
/// feasible candidates for that category's box (SPEC 3.6), computed once per room.
#[derive(Debug)]
pub struct RoomContext {
    /// A name for messages (`office_03`, or the scan's file name).
    pub name: String,
    /// The perceived scene (canonical frame).
    pub scene: Scene,
    /// Feasible candidates of the categories this room may be asked for, each for one
    /// box size; look them up with [`RoomContext::candidates`].
    pub candidate_sets: Vec<CandidateSet>,
}

impl RoomContext {
    /// The candidate set of `category`, if it was computed.
    pub fn candidates(&self, category: Category) -> Option<&CandidateSet> {
        self.candidate_sets.iter().find(|c| c.category == category)
    }
}

/// What a placer is asked: place `request` in `room`, where `given` objects already
/// stand (they take part as context, and nothing may overlap them).
#[derive(Debug, Clone, Copy)]
pub struct PlacementTask<'a> {
    /// The room.
    pub room: &'a RoomContext,
    /// Objects already in the room (canonical frame).
    pub given: &'a [PlacedObject],
    /// What to place; `size: None` means the catalogue default the room's candidate
    /// set was computed for.
    pub request: &'a [ObjectRequest],
}

/// Where one requested instance went.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The category.
    pub category: Category,
    /// Instance index within the category (0..count).
    pub instance: usize,
    /// Placed, or why not.
    pub outcome: Outcome,
}

/// A placement's result.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Placed at a feasible candidate.
    Placed {
        /// Bottom centre, canonical frame, metres.
        position: Point3,
        /// Yaw, radians.
        yaw: f32,
        /// Index of the supporting surface in the scene.
        surface: usize,
        /// The method's confidence in this choice, 0-1.
        confidence: f32,
    },
    /// Not placed (no feasible candidate left, ...).
    Unplaced {
        /// Why, for a person.
        reason: String,
    },
}

/// One labelled training example: one labeller's whole arrangement of one room.
#[derive(Debug, Clone, Copy)]
pub struct Example<'a> {
    /// The room (perceived).
    pub room: &'a RoomContext,
    /// Every object the labeller placed, canonical frame of `room.scene`.
    pub arrangement: &'a [PlacedObject],
}

/// A placement method's settings; fitting it on training examples gives a placer.
pub trait Method: Send + Sync {
    /// The method's name in results and on the command line (`open`, `height`, ...).
    fn name(&self) -> &'static str;
    /// Learns from labelled rooms. Deterministic for a seed.
    fn fit(&self, examples: &[Example<'_>], seed: u64) -> crate::Result<Box<dyn Placer>>;
}

/// A fitted method: places objects in rooms.
pub trait Placer: Send + Sync {
    /// The method's name.
    fn name(&self) -> &'static str;
    /// Places every instance of `task.request`, one [`Placement`] per instance, in
    /// request order. Placed objects are feasible candidates that overlap neither
    /// `task.given` nor each other. Deterministic for a given `rng` state.
    fn place(
        &self,
        task: &PlacementTask<'_>,
        rng: &mut crate::rng::Rng,
    ) -> crate::Result<Vec<Placement>>;
}

/// The baselines' names (SPEC 4), in the paper's Table 1 order.
pub const BASELINES: [&str; 5] = ["open", "height", "room", "obj", "class"];

/// Every method's name, in the paper's Table 1 order: the baselines, then the
/// human-context methods, then `human` (the paper's `dp` with a support prior).
pub const METHODS: [&str; 9] = [
    "open", "height", "room", "obj", "class", "fmm", "dp", "dp+obj", "human",
];

/// The main job's method when none is named (the CLI's `--method`, `batch`, the
/// Python binding's `arrange`): `human`.
pub const DEFAULT_METHOD: &str = "human";

/// The method called `name` (one of [`METHODS`]) with its default settings; the
/// human-context methods learn their model in `fit`. Unknown names are an error
/// listing the known ones.
pub fn method(name: &str) -> crate::Result<Box<dyn Method>> {
    Ok(match name {
        "open" => Box::new(OpenArea::default()),
        "height" => Box::new(HeightPreference),
        "room" => Box::new(RoomRelative),
        "obj" => Box::new(ObjectContext),
        "class" => Box::new(Classifier::default()),
        "fmm" => Box::new(HumanContext::new(Variant::Fmm)),
        "dp" => Box::new(HumanContext::new(Variant::Dp)),
        "dp+obj" => Box::new(HumanContext::new(Variant::DpObj)),
        "human" => Box::new(HumanContext::new(Variant::Human)),
        _ => {
            return Err(crate::Error::invalid(
                "method",
                format!(
                    "unknown method '{name}'; known methods: {}",
                    METHODS.join(", ")
                ),
            ))
        }
    })
}
