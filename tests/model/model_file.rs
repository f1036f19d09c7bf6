//! The model file: round trip, and malformed files rejected naming the field.
