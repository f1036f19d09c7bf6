//! The one integration-test binary. Topic modules; tests that read real clouds from
//! `../shared/clouds` skip with a message when that folder is absent.

mod arrange;
mod batch;
mod cli;
mod evaluation;
mod humans;
mod inference;
mod labels;
mod model;
mod objects;
mod placement;
mod preprocess;
mod rate;
mod readers;
mod render;
mod render_arrangement;
mod rgbd_sets;
mod scene;
mod synth;
mod util;
