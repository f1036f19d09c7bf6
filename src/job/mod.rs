//! The main job as a library (SPEC 6): one scan and a list of objects in; the
//! arrangement, its explanation and the files people look at out. The command line's
//! main job, `batch` and `rate export` all run it.
//!
//! 1. [`prepare_scan`]: read, perceive, find placement candidates (once per scan);
//!    [`prepare_cloud`] the same for a cloud already in memory (the Python module);
//! 2. [`FittedMethod::fit`]: a method fitted once, used for any number of scans;
//! 3. [`PreparedScan::arrange`]: place and explain, giving a [`JobResult`];
//! 4. [`write_outputs`]: the output folder, written whole beside it and swapped in;
//! 5. [`run_batch`]: many scans, sharded, resumable, a failed scan reported and skipped;
//! 6. [`rate_export`]: every method on every scan, drawn blind for raters.

mod batch_run;
mod batch_summary;
mod existing_objects;
mod fitted_method;
mod job_outputs;
mod prepare;
pub mod rate_export;
mod scan_job;
mod scan_manifest;
pub mod setting_flags;

pub use batch_run::{
    isolated, list_batch, list_scans, output_dir, run_batch, summary_csv, BatchScan, BatchSettings,
    ScanOutcome, Shard, SCAN_EXTENSIONS,
};
pub use batch_summary::{BatchSummary, BATCH_SUMMARY_FORMAT};
pub use existing_objects::read_existing;
pub use fitted_method::FittedMethod;
pub use job_outputs::{
    arrangement_pictures, folder_complete, outputs_complete, picture_objects, write_outputs,
    OutputSettings, ARRANGEMENT_FILE, JOB_FOLDER,
};
pub use prepare::{
    candidates, inspect_scan, ms, perceive, prepare_cloud, prepare_scan, read_source, PreparedScan,
    ScanSettings, CANDIDATES, PERCEIVING,
};
pub use rate_export::{
    blind_pictures, canonical_cloud, export_sheets, letter, placement_rows, request_objects,
    sheet_camera, sheet_names, sheet_objects, shuffled_methods, write_export, Export,
};
pub use scan_job::JobResult;
pub use scan_manifest::{
    find_intrinsics, is_frame_set, list_frame_set, read_manifest, ScanDefaults, MANIFEST_FLAGS,
};
