//! `place-cloud eval`: cross-validates placement methods on a benchmark (Table 1).

use super::args::RawEval;
use std::process::ExitCode;

/// Validates the flags, runs the evaluation and writes Table 1.
pub fn run(args: &RawEval) -> anyhow::Result<ExitCode> {
    let _ = args;
    Err(super::Usage("`eval` is being built (issue 3)".into()).into())
}
