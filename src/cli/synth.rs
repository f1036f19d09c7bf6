//! `place-cloud synth`: generates the labelled benchmark (SPEC 5).

use super::args::RawSynth;
use std::process::ExitCode;

/// Validates the flags and writes the benchmark.
pub fn run(args: &RawSynth) -> anyhow::Result<ExitCode> {
    let _ = args;
    Err(super::Usage("`synth` is being built (issue 3)".into()).into())
}
