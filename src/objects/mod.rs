//! Objects to place: the catalogue of the paper's 19 categories, and the feasible
//! placement candidates on a scene's support surfaces.

mod candidates;
mod catalogue;

pub use candidates::{find_candidates, Candidate, CandidateSettings};
pub use catalogue::{Catalogue, Category, CategoryInfo, ObjectRequest};
