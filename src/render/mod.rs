//! Pictures for people, as PNG in pure Rust: top-down views of rooms, scans and
//! placements.

pub mod topdown;
