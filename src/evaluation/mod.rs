//! The evaluation harness (SPEC 5; paper section 6): 5-fold cross-validation by room
//! over a generated benchmark, the new-objects and empty-room scenarios, location and
//! height errors with Hungarian matching within a category, and Table 1.
