//! `place-cloud rate export|summarize`: blind rating sheets (the paper's Table 2).

use clap::Subcommand;
use std::path::PathBuf;
use std::process::ExitCode;

/// Raw flags of `rate`.
#[derive(Debug, Subcommand)]
pub enum RawRate {
    /// Run each method on each scan and write one blind rating sheet per scan.
    Export {
        /// Output folder.
        #[arg(long, value_name = "SHEET")]
        out: PathBuf,
    },
    /// Un-blind rating CSVs and print Table 2.
    Summarize {
        /// The folder `rate export` wrote.
        #[arg(value_name = "SHEET")]
        sheet: PathBuf,
    },
}

/// Runs `rate`.
pub fn run(_raw: &RawRate) -> anyhow::Result<ExitCode> {
    anyhow::bail!("rate: not implemented yet")
}
