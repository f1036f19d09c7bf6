//! How much of a scan is read: the point limit (`--max-points`) and the file size it
//! allows, and the errors for a scan over them.

use crate::Error;
use std::path::Path;

/// Default of `--max-points`: 200 million. The main job peaks at 42-49 bytes a
/// point on 10M-point binary PLYs (read + perception + placement; `/usr/bin/time -v`
/// and `cargo bench --bench peak_memory`), so 200M points (~10 GiB) with the file
/// held in memory (at most 32 bytes a point, 6 GiB) stay under 24 GiB.
pub const DEFAULT_MAX_POINTS: usize = 200_000_000;

/// File bytes allowed per allowed point (a binary x y z rgb record is 15-16 bytes,
/// an ascii line 30-40).
pub const BYTES_PER_ALLOWED_POINT: u64 = 32;

/// Largest scan file read for a `max_points` limit: 32 bytes per point, at least
/// 1 GiB.
pub fn scan_byte_cap(max_points: usize) -> u64 {
    (max_points as u64)
        .saturating_mul(BYTES_PER_ALLOWED_POINT)
        .max(1 << 30)
}

/// The error for a scan that declares more points than the limit.
pub(crate) fn too_many_points(path: &Path, declared: usize, max_points: usize) -> Error {
    Error::content(
        path,
        format!(
            "declares {declared} points, more than the limit of {max_points} (raise it with --max-points N)"
        ),
    )
}

/// The error for a scan file larger than [`scan_byte_cap`].
pub(crate) fn too_many_bytes(path: &Path, bytes: u64, max_points: usize) -> Error {
    Error::content(
        path,
        format!(
            "is {bytes} bytes ({}), more than the {} read for the limit of {max_points} points ({BYTES_PER_ALLOWED_POINT} bytes a point; raise it with --max-points N)",
            crate::input_file::human_bytes(bytes),
            crate::input_file::human_bytes(scan_byte_cap(max_points))
        ),
    )
}
