//! Placers: every method that decides where objects go in a perceived scene, behind
//! one interface so the evaluation runs them side by side (SPEC 4).
//!
//! A [`Method`] names a method (the registry: [`method`]); its [`MethodSettings`]
//! learn from labelled arrangements of training rooms ([`MethodSettings::fit`]) and
//! return a [`Placer`], which places a request in a room it has not seen and, for the
//! human-context methods, explains each placement ([`Placer::arrange`]).
//!
//! Everything here is in the canonical frame of the room's perceived scene (z up,
//! floor z = 0); a placer sees the scan only through [`RoomContext`].

pub mod arrangement;
pub mod arrangement_choice;
pub mod classifier;
pub mod companions;
pub mod feasible;
pub mod height_preference;
pub mod human;
pub mod logistic;
pub mod method;
pub mod object_context;
pub mod open_area;
pub mod open_space;
pub mod placement_features;
pub mod room_frame;
pub mod room_info;
pub mod room_relative;
pub mod yaw_model;

pub use arrangement::{Arrangement, Explanation, HeatPoint, UsedPose, POSES_REPORTED};
pub use classifier::Classifier;
pub use height_preference::HeightPreference;
pub use human::{HumanContext, HumanPlacer, HumanSettings, Variant};
pub use method::Method;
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
pub trait MethodSettings: Send + Sync {
    /// The method's name in results ([`Method::name`] for the registry's methods).
    fn name(&self) -> &'static str;
    /// Learns from labelled rooms. Deterministic for a seed.
    fn fit(&self, examples: &[Example<'_>], seed: u64) -> crate::Result<Box<dyn Placer>>;
}

/// A fitted method: places objects in rooms.
pub trait Placer: Send + Sync {
    /// The method's name in results ([`Method::name`] for the registry's methods).
    fn name(&self) -> &'static str;
    /// Places every instance of `task.request`, one [`Placement`] per instance, in
    /// request order. Placed objects are feasible candidates that overlap neither
    /// `task.given` nor each other. Deterministic for a run: a baseline draws from
    /// `run.rng()`, a sampler splits `run` into its chains.
    fn place(
        &self,
        task: &PlacementTask<'_>,
        run: crate::rng::Stream,
    ) -> crate::Result<Vec<Placement>>;

    /// Places `task` and explains it: the human-context methods give the pose behind
    /// each placement and the heat maps; the default (a baseline) gives placements only.
    fn arrange(
        &self,
        task: &PlacementTask<'_>,
        run: crate::rng::Stream,
    ) -> crate::Result<Arrangement> {
        let clock = std::time::Instant::now();
        let placements = self.place(task, run)?;
        Ok(Arrangement::placements_only(
            placements,
            clock.elapsed().as_secs_f64() * 1e3,
        ))
    }

    /// Refuses places whose plausibility is below `floor` (`--min-plausibility`);
    /// None keeps every candidate. A method without plausibility (a baseline) ignores it.
    fn set_min_plausibility(&mut self, _floor: Option<f64>) {}
}
