//! Objects to place: the catalogue of the paper's 19 categories, and the feasible
//! placement candidates on a scene's support surfaces.

mod candidates;
mod catalogue;
mod clearance;

pub use candidates::{
    blocking_unknown, boxes_overlap, check_placement, find_all_candidates, find_candidates,
    find_sized_candidates, surface_orientation, surface_yaws, Candidate, CandidateSet,
    CandidateSettings, MIN_TESTED_HEIGHT, RESTING_BAND, SEEN_SURFACE_CLEAR,
};
pub use catalogue::{
    alias_name, edit_distance, instance_labels, merge_requests, numbered_labels, parse_object_file,
    parse_object_list, parse_object_text, typical_size, Catalogue, Category, CategoryInfo,
    ObjectRequest, ALIASES, MAX_COUNT, TYPICAL_SIZES,
};
pub use clearance::{ClearanceMap, HEIGHT_WINDOW, SURFACE_BAND};
