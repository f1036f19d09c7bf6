//! `place-cloud batch DIR|LIST --objects LIST --out OUT`: the main job on many scans.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Raw flags of `batch`.
#[derive(Debug, Args)]
pub struct RawBatch {
    /// A folder of scans (searched recursively for .ply and .pcd), or a text file
    /// listing one scan per line.
    #[arg(value_name = "DIR|LIST")]
    pub scans: PathBuf,
}

/// Runs `batch`.
pub fn run(_raw: &RawBatch) -> anyhow::Result<ExitCode> {
    anyhow::bail!("batch: not implemented yet")
}
