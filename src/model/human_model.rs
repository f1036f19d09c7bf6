//! The learned human-context model as a versioned JSON file (SPEC 6): Theta per
//! category, the pose-activity table, P0's type prior, alpha and training facts.

use super::{features, CategoryTheta, LogNormal, Normal, VonMises};
use crate::humans::{Activity, Joint, PoseCandidate, PoseType};
use crate::math::Point3;
use crate::objects::Category;
use std::f64::consts::PI;
use std::path::Path;
use std::sync::OnceLock;

/// One row of the hand-set prior: joint, distance median (m) and log-sigma, rel
/// (mu, kappa), ori (mu, kappa), height (mu, sigma, m), P(activity) in
/// [`Activity::ALL`] order (reading, working, talking, writing, resting).
type PriorRow = (
    Category,
    Joint,
    f64,
    f64,
    (f64, f64),
    (f64, f64),
    (f64, f64),
    [f64; 5],
);

/// The hand-set Theta (SPEC Appendix A ergonomics, H = 1.75 m, checked against
/// `Skeleton::build`): desk objects near the hands of a sitting pose at desk height
/// (sitting_upright's hands are at 0.63 m, a desk top at 0.74 m, so ~0.1 m above), screens
/// ahead of the head facing back (ori ~ pi), a tv ~2.5 m from the head, shoes at the
/// feet, lights and cushions beside the torso. Loose on purpose: it is learning's
/// starting point and the fallback for a category absent from training.
#[rustfmt::skip]
const PRIOR: [PriorRow; 19] = [
    (Category::Book,       Joint::RightHand, 0.40, 0.60, (0.0, 0.5),  (0.0, 0.0), (0.00, 0.30), [0.40, 0.15, 0.10, 0.20, 0.15]),
    (Category::CleanTool,  Joint::RightHand, 0.50, 0.60, (0.0, 0.5),  (0.0, 0.0), (0.10, 0.30), [0.10, 0.50, 0.15, 0.10, 0.15]),
    (Category::Laptop,     Joint::RightHand, 0.30, 0.50, (0.0, 2.0),  (PI, 2.0),  (0.10, 0.15), [0.20, 0.45, 0.10, 0.15, 0.10]),
    (Category::Monitor,    Joint::Head,      0.70, 0.40, (0.0, 2.0),  (PI, 2.0),  (-0.45, 0.20), [0.15, 0.50, 0.10, 0.10, 0.15]),
    (Category::Keyboard,   Joint::RightHand, 0.25, 0.50, (0.0, 2.0),  (PI, 2.0),  (0.10, 0.10), [0.10, 0.55, 0.10, 0.15, 0.10]),
    (Category::Mouse,      Joint::RightHand, 0.15, 0.60, (-0.5, 1.5), (PI, 1.5),  (0.10, 0.10), [0.10, 0.55, 0.10, 0.15, 0.10]),
    (Category::Pen,        Joint::RightHand, 0.30, 0.60, (0.0, 1.0),  (0.0, 0.0), (0.10, 0.15), [0.15, 0.20, 0.10, 0.45, 0.10]),
    (Category::Deco,       Joint::Head,      1.50, 0.60, (0.0, 0.5),  (0.0, 0.0), (-0.50, 0.50), [0.15, 0.10, 0.30, 0.10, 0.35]),
    (Category::Dishware,   Joint::RightHand, 0.30, 0.50, (0.0, 1.5),  (0.0, 0.0), (0.10, 0.15), [0.10, 0.15, 0.20, 0.40, 0.15]),
    (Category::Pan,        Joint::RightHand, 0.35, 0.50, (0.0, 1.5),  (PI, 1.0),  (0.05, 0.15), [0.05, 0.60, 0.10, 0.15, 0.10]),
    (Category::Cushion,    Joint::Torso,     0.50, 0.50, (0.0, 0.0),  (0.0, 0.0), (-0.20, 0.20), [0.20, 0.05, 0.20, 0.05, 0.50]),
    (Category::Tv,         Joint::Head,      2.50, 0.35, (0.0, 2.0),  (PI, 2.0),  (-0.55, 0.40), [0.10, 0.05, 0.20, 0.05, 0.60]),
    (Category::DeskLight,  Joint::Head,      0.80, 0.40, (0.0, 1.0),  (PI, 1.0),  (-0.45, 0.25), [0.35, 0.35, 0.05, 0.20, 0.05]),
    (Category::FloorLight, Joint::Torso,     0.90, 0.40, (0.0, 0.3),  (0.0, 0.0), (-0.70, 0.30), [0.40, 0.05, 0.15, 0.05, 0.35]),
    (Category::Utensil,    Joint::RightHand, 0.30, 0.50, (0.0, 1.5),  (0.0, 0.0), (0.10, 0.15), [0.05, 0.20, 0.15, 0.50, 0.10]),
    (Category::Food,       Joint::RightHand, 0.35, 0.50, (0.0, 1.5),  (0.0, 0.0), (0.10, 0.15), [0.05, 0.15, 0.20, 0.45, 0.15]),
    (Category::Shoe,       Joint::RightFoot, 0.40, 0.60, (0.0, 0.3),  (0.0, 0.5), (-0.07, 0.10), [0.10, 0.10, 0.35, 0.05, 0.40]),
    (Category::Remote,     Joint::RightHand, 0.50, 0.50, (0.0, 1.0),  (0.0, 0.0), (-0.10, 0.20), [0.10, 0.05, 0.15, 0.05, 0.65]),
    (Category::Phone,      Joint::RightHand, 0.40, 0.60, (0.0, 0.5),  (0.0, 0.0), (0.00, 0.25), [0.15, 0.20, 0.45, 0.05, 0.15]),
];

/// The hand-set P(activity | type), rows in [`PoseType::ALL`] order.
#[rustfmt::skip]
const PRIOR_POSE_ACTIVITY: [[f64; 5]; 6] = [
    [0.10, 0.50, 0.20, 0.10, 0.10], // reaching
    [0.15, 0.30, 0.35, 0.05, 0.15], // standing
    [0.15, 0.40, 0.15, 0.20, 0.10], // leaning_forward
    [0.20, 0.40, 0.10, 0.20, 0.10], // sitting_upright
    [0.25, 0.05, 0.20, 0.05, 0.45], // sitting_reclined
    [0.20, 0.20, 0.10, 0.40, 0.10], // sitting_forward
];

/// What a model was trained on.
#[derive(
    Debug, Clone, Default, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
pub struct TrainingFacts {
    /// Training rooms.
    pub rooms: usize,
    /// Labelled arrangements (one labeller's room each).
    pub examples: usize,
    /// Learning iterations run (Eq. 4 alternations).
    pub iterations: usize,
    /// Final mean log-likelihood per object.
    pub log_likelihood: f64,
    /// The seed.
    pub seed: u64,
    /// Free text: where the data came from.
    pub source: String,
}

/// The whole model.
#[derive(Debug, Clone, PartialEq)]
pub struct HumanModel {
    /// DP concentration alpha.
    pub alpha: f64,
    /// Theta per category, indexed by [`Category::index`].
    pub categories: Vec<CategoryTheta>,
    /// P(activity | pose type) (Psi_PA), rows by [`PoseType::index`].
    pub pose_activity: [[f64; 5]; 6],
    /// P0's prior over pose types, summing to 1.
    pub type_prior: [f64; 6],
    /// Training facts.
    pub training: TrainingFacts,
}

impl HumanModel {
    /// The `format` field of the JSON file.
    pub const FORMAT: &'static str = "place-cloud/model@1";

    /// A hand-set starting model (learning's initial Theta): designated joints and
    /// loose densities from Appendix A's ergonomics, uniform tables.
    ///
    /// Alpha 1, a uniform type prior, mildly informative activity rows.
    pub fn prior() -> HumanModel {
        let categories = PRIOR
            .iter()
            .enumerate()
            .map(
                |(k, &(c, joint, median, log_sigma, rel, ori, height, activity))| {
                    debug_assert_eq!(c.index(), k);
                    CategoryTheta {
                        joint,
                        dist: LogNormal::new(median.ln(), log_sigma).expect("prior distance"),
                        rel: VonMises::new(rel.0, rel.1).expect("prior rel"),
                        ori: VonMises::new(ori.0, ori.1).expect("prior ori"),
                        height: Normal::new(height.0, height.1).expect("prior height"),
                        activity,
                    }
                },
            )
            .collect();
        HumanModel {
            alpha: 1.0,
            categories,
            pose_activity: PRIOR_POSE_ACTIVITY,
            type_prior: [1.0 / 6.0; 6],
            training: TrainingFacts {
                source: "hand-set prior (SPEC Appendix A ergonomics), not trained".into(),
                ..TrainingFacts::default()
            },
        }
    }

    /// The default model, trained on the default benchmark, embedded in the binary
    /// (`src/model/default_model.json`), parsed once.
    pub fn embedded() -> HumanModel {
        static MODEL: OnceLock<HumanModel> = OnceLock::new();
        MODEL
            .get_or_init(|| {
                HumanModel::from_json(
                    include_str!("default_model.json"),
                    Path::new("<embedded default_model.json>"),
                )
                .expect("the embedded model is valid (checked by a unit test)")
            })
            .clone()
    }

    /// Theta of `c`.
    pub fn theta(&self, c: Category) -> &CategoryTheta {
        &self.categories[c.index()]
    }

    /// ln Psi(O, H) of Eq. 1, every term: an object of category `c` at `position`
    /// (bottom centre) with `yaw`, against `pose` doing `activity`.
    pub fn ln_psi(
        &self,
        c: Category,
        position: &Point3,
        yaw: f32,
        pose: &PoseCandidate,
        activity: Activity,
    ) -> f64 {
        let theta = self.theta(c);
        let f = features(position, yaw, theta.joint, pose);
        theta.ln_geometric(&f)
            + theta.ln_activity(activity)
            + self.ln_pose_activity(pose.kind, activity)
    }

    /// ln P(activity | type) (Psi_PA).
    pub fn ln_pose_activity(&self, kind: PoseType, a: Activity) -> f64 {
        self.pose_activity[kind.index()][a.index()].ln()
    }

    /// Reads and validates a model file; errors name the file and the problem.
    pub fn load(path: &Path) -> crate::Result<HumanModel> {
        let text = crate::input_file::read_text_file(path, crate::input_file::MAX_TEXT_BYTES)?;
        HumanModel::from_json(&text, path)
    }

    /// [`HumanModel::load`] on text already read.
    ///
    /// Strict: the format string, every field, every one of the 19 categories exactly
    /// once (no defaults are filled in: a trained model already falls back to the
    /// prior for a category it never saw), no unknown or duplicate keys, finite
    /// parameters, sigma > 0, kappa >= 0, alpha > 0, probabilities in [0, 1] summing
    /// to 1 within 1e-6 (see `model_file`).
    pub fn from_json(text: &str, path: &Path) -> crate::Result<HumanModel> {
        super::model_file::parse(text, path)
    }

    /// The JSON text, with `format` first: pretty, deterministic (categories, types
    /// and activities in index order; floats round-trip exactly).
    pub fn to_json(&self) -> String {
        super::model_file::write(self)
    }
}
