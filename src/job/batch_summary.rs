//! `summary.json` of `place-cloud batch` (`place-cloud/batch-summary@1`): the batch's
//! settings and one outcome per scan, in scan order.

use super::ScanOutcome;

/// The `format` field of a batch summary.
pub const BATCH_SUMMARY_FORMAT: &str = "place-cloud/batch-summary@1";

/// The whole file (`summary.json`, or `summary-I-of-N.json` for a shard).
#[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
pub struct BatchSummary<'a> {
    /// [`BATCH_SUMMARY_FORMAT`].
    pub format: &'static str,
    /// The method (`dp`, `dp+obj`, `fmm`, or a baseline).
    pub method: &'a str,
    /// The seed of every scan.
    pub seed: u64,
    /// The requested objects, `category:count`.
    pub objects: Vec<String>,
    /// This shard's index and the shard count (`[0, 1]` without `--shard`).
    pub shard: [usize; 2],
    /// Scans in this shard.
    pub scans: usize,
    /// Scans run to completion in this run.
    pub done: usize,
    /// Scans skipped: their complete output was already there.
    pub skipped: usize,
    /// Scans that failed (their folders get no files).
    pub failed: usize,
    /// One outcome per scan, in sorted scan order.
    pub outcomes: &'a [ScanOutcome],
}
