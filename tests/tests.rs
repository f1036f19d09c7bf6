//! The one integration-test binary. Topic modules; tests that read real clouds from
//! `../shared/clouds` skip with a message when a file is absent, or fail with
//! `PLACE_CLOUD_REQUIRE_SHARED=1` (as `.ci/run` sets; see `util.rs`).

mod arrange;
mod batch;
mod cli;
mod density;
mod evaluation;
mod furniture;
mod fuzz_mutants;
mod hostile;
mod humans;
mod inference;
mod labels;
mod model;
mod never_crash;
mod objects;
mod outputs;
mod placement;
mod preprocess;
mod rate;
mod readers;
mod render;
mod render_arrangement;
mod rgbd_sets;
mod scene;
mod schemas;
mod settings;
mod synth;
mod util;
