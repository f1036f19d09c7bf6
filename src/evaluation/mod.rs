//! The evaluation harness (SPEC 5; paper section 6): 5-fold cross-validation by room
//! over a generated benchmark, the new-objects and empty-room scenarios, location and
//! height errors with Hungarian matching within a category, and Table 1.
//!
//! - [`dataset`]: a benchmark folder, perceived and converted to canonical frames;
//! - [`folds`]: the room split;
//! - [`matching`]: the Hungarian method and the per-category matching;
//! - [`metrics`]: means, standard errors and the AVG row;
//! - [`run`]: the cross-validated run of the methods on both scenarios;
//! - [`table1`]: `table1.csv`, `table1.md` and `eval.json`;
//! - [`validity`]: checks that placements keep the placer contract.

pub mod dataset;
pub mod folds;
pub mod matching;
pub mod metrics;
pub mod run;
pub mod table1;
pub mod validity;

pub use dataset::{load_benchmark, load_room, scene_paths, training_examples, Dataset, EvalRoom};
pub use folds::{assign_folds, check_folds};
pub use matching::{hungarian, match_category, InstanceError};
pub use metrics::Summary;
pub use run::{evaluate, CategoryResult, EvalResults, EvalSettings, MethodResult, Scenario};
pub use table1::{csv, markdown, text_summary, write_results, RunFacts, CSV_HEADER};
pub use validity::{invalid_placements, CandidateIndex};
