//! ScenePosterior against the direct potential.
