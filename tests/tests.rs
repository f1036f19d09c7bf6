//! The one integration-test binary. Topic modules; tests that read real clouds from
//! `../shared/clouds` skip with a message when that folder is absent.

mod cli;
mod labels;
mod objects;
mod preprocess;
mod readers;
mod scene;
mod util;
