//! The inspect report of a cloud in memory: the library's
//! [`place_cloud::job::inspect_scan`], as `place-cloud inspect --json` gives it for a
//! file.

use place_cloud::cloud::PointCloud;
use place_cloud::job::ScanSettings;
use place_cloud::objects::ObjectRequest;
use place_cloud::report::InspectReport;

/// Perceives `raw` and counts candidates; `name` names it in errors, `read_ms` is
/// the time its conversion took.
pub fn inspect(
    raw: &PointCloud,
    name: &str,
    read_ms: f64,
    objects: &[ObjectRequest],
    settings: &ScanSettings,
) -> place_cloud::Result<InspectReport> {
    Ok(place_cloud::job::inspect_scan(raw, name, read_ms, objects, settings, &place_cloud::Silent)?.1)
}
