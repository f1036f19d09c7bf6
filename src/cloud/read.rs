//! Reading any scan: dispatch by content (magic bytes) then extension, and the checks
//! that make a cloud usable downstream: some valid points, and metres (SPEC 2, 3.1).

use super::{PointCloud, SourceFormat};
use crate::math::Point3;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// What to read.
#[derive(Debug, Clone, PartialEq)]
pub enum ScanSource {
    /// A PLY or PCD file.
    File(PathBuf),
    /// A depth PNG with intrinsics and optional colour.
    Rgbd {
        /// 16-bit depth PNG.
        depth: PathBuf,
        /// Open3D or flat JSON, camera_info YAML, or grabber XML.
        intrinsics: PathBuf,
        /// Colour PNG or JPEG.
        color: Option<PathBuf>,
        /// Depth units per metre and truncation (Open3D's defaults 1000 and 3 m).
        depth_settings: super::DepthSettings,
    },
}

impl ScanSource {
    /// The file that names this scan in messages (the depth PNG for RGB-D).
    pub fn path(&self) -> &Path {
        match self {
            ScanSource::File(p) => p,
            ScanSource::Rgbd { depth, .. } => depth,
        }
    }
}

/// The length unit of a scan's coordinates.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Units {
    /// Metres (the default); a cloud that looks like millimetres is rejected.
    #[default]
    Metres,
    /// Millimetres: coordinates (and the sensor origin) are multiplied by 0.001.
    Millimetres,
}

impl std::str::FromStr for Units {
    type Err = Error;

    fn from_str(s: &str) -> Result<Units> {
        match s.to_ascii_lowercase().as_str() {
            "m" | "metre" | "metres" | "meter" | "meters" => Ok(Units::Metres),
            "mm" | "millimetre" | "millimetres" | "millimeter" | "millimeters" => {
                Ok(Units::Millimetres)
            }
            _ => Err(Error::invalid("units", format!("'{s}' is not m or mm"))),
        }
    }
}

/// How to read a scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ReadOptions {
    /// Units of the file's coordinates (default metres).
    pub units: Units,
    /// Most points a scan may declare (default [`DEFAULT_MAX_POINTS`]); a scan file
    /// may also hold at most [`scan_byte_cap`] bytes.
    #[serde(default = "default_max_points")]
    pub max_points: usize,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            units: Units::Metres,
            max_points: DEFAULT_MAX_POINTS,
        }
    }
}

fn default_max_points() -> usize {
    DEFAULT_MAX_POINTS
}

pub use super::read_limits::{scan_byte_cap, DEFAULT_MAX_POINTS};
use super::read_limits::{too_many_bytes, too_many_points};

/// A file format recognised by content or name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Detected {
    Ply,
    Pcd,
    Png,
}

/// Content first (a `.pcd` that starts with `ply` is PLY), then the extension.
fn detect(bytes: &[u8], path: &Path) -> Option<Detected> {
    let head = &bytes[..bytes.len().min(4096)];
    if head.starts_with(b"ply") {
        return Some(Detected::Ply);
    }
    if head.starts_with(b"\x89PNG") {
        return Some(Detected::Png);
    }
    // A PCD header: comments, then VERSION/FIELDS lines.
    let first = head
        .split(|&b| b == b'\n')
        .map(|l| l.trim_ascii())
        .find(|l| !l.is_empty() && !l.starts_with(b"#"));
    if head.starts_with(b"# .PCD")
        || first.is_some_and(|l| l.starts_with(b"VERSION") || l.starts_with(b"FIELDS"))
    {
        return Some(Detected::Pcd);
    }
    match path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
    {
        Some("ply") => Some(Detected::Ply),
        Some("pcd") => Some(Detected::Pcd),
        Some("png") => Some(Detected::Png),
        _ => None,
    }
}

/// Reads a scan file that must be a regular file (checked before it is opened), not
/// empty and at most [`scan_byte_cap`] bytes.
fn read_nonempty(path: &Path, max_points: usize) -> Result<Vec<u8>> {
    let len = crate::input_file::regular_file_len(path)?;
    let cap = scan_byte_cap(max_points);
    if len > cap {
        return Err(too_many_bytes(path, len, max_points));
    }
    let bytes = crate::input_file::read_regular_file(path, cap)?;
    if bytes.is_empty() {
        return Err(Error::format(path, "empty file (0 bytes)"));
    }
    Ok(bytes)
}

/// Reads a scan and checks it is usable (non-empty, metres). See [`read_scan_with`].
pub fn read_scan(source: &ScanSource) -> Result<PointCloud> {
    read_scan_with(source, &ReadOptions::default())
}

/// Reads a scan: a PLY or PCD file (recognised by its first bytes, else its
/// extension) or an RGB-D frame; converts millimetres when asked; then rejects a
/// cloud with no valid point, or one whose coordinates look like millimetres while
/// metres were expected.
pub fn read_scan_with(source: &ScanSource, options: &ReadOptions) -> Result<PointCloud> {
    let mut cloud = match source {
        ScanSource::File(path) => {
            let max = options.max_points;
            let bytes = read_nonempty(path, max)?;
            match detect(&bytes, path) {
                Some(Detected::Ply) => super::ply::read_ply_bytes_limited(&bytes, path, max)?,
                Some(Detected::Pcd) => super::pcd::read_pcd_bytes_limited(&bytes, path, max)?,
                Some(Detected::Png) => {
                    return Err(Error::format(
                        path,
                        "a PNG image is a depth frame: give its intrinsics (--intrinsics FILE) to read it",
                    ))
                }
                None => {
                    return Err(Error::format(
                        path,
                        "unknown scan format: not PLY or PCD by content, and the extension is not .ply or .pcd",
                    ))
                }
            }
        }
        ScanSource::Rgbd {
            depth,
            intrinsics,
            color,
            depth_settings,
        } => {
            // Each must be a regular file, checked before anything is opened.
            for p in [Some(depth), Some(intrinsics), color.as_ref()]
                .into_iter()
                .flatten()
            {
                crate::input_file::regular_file_len(p)?;
            }
            let cloud =
                super::rgbd::read_rgbd_frame(depth, intrinsics, color.as_deref(), depth_settings)?;
            if cloud.provenance.declared > options.max_points {
                return Err(too_many_points(
                    depth,
                    cloud.provenance.declared,
                    options.max_points,
                ));
            }
            cloud
        }
    };
    if options.units == Units::Millimetres {
        if matches!(source, ScanSource::Rgbd { .. }) {
            return Err(Error::invalid(
                "units",
                format!(
                    "{}: --units does not apply to a depth PNG; give its depth units per metre with \
                     --depth-scale N (Open3D's meaning: 1000 for millimetres, the default)",
                    source.path().display()
                ),
            ));
        }
        scale(&mut cloud, 0.001);
    }
    check_usable(&cloud, source.path(), options.units)?;
    Ok(cloud)
}

fn scale(cloud: &mut PointCloud, s: f32) {
    for p in &mut cloud.points {
        *p = Point3::from(p.coords * s);
    }
    if let Some(o) = &mut cloud.sensor_origin {
        *o = Point3::from(o.coords * s);
    }
}

/// Largest median distance from the origin, metres, that still reads as metres.
pub const MAX_MEDIAN_RANGE_M: f32 = 50.0;
/// Largest robust (1st-99th percentile) extent along an axis, metres.
pub const MAX_EXTENT_M: f32 = 200.0;

/// Robust size statistics: median |p| and the 1-99 % extent per axis, over at most
/// ~100k evenly strided points.
fn size_stats(points: &[Point3]) -> (f32, [f32; 3]) {
    let step = points.len().div_ceil(100_000).max(1);
    let sample: Vec<Point3> = points.iter().step_by(step).copied().collect();
    let n = sample.len();
    let mut r: Vec<f32> = sample.iter().map(|p| p.coords.norm()).collect();
    let mid = n / 2;
    let median = *r.select_nth_unstable_by(mid, f32::total_cmp).1;
    let lo_i = n / 100;
    let hi_i = (n - 1) - n / 100;
    let mut extent = [0.0f32; 3];
    for (k, e) in extent.iter_mut().enumerate() {
        r.clear();
        r.extend(sample.iter().map(|p| p[k]));
        let lo = *r.select_nth_unstable_by(lo_i, f32::total_cmp).1;
        let hi = *r.select_nth_unstable_by(hi_i, f32::total_cmp).1;
        *e = hi - lo;
    }
    (median, extent)
}

/// Farthest a coordinate may be from the origin, metres (after units): beyond it
/// the file is corrupt (10 flipped bytes in a binary body give 1e20 m), and the
/// voxel grid and the floor search downstream would fail with a misleading message.
pub const MAX_COORDINATE_M: f32 = 1e5;

/// The cloud's extent if some coordinate is beyond [`MAX_COORDINATE_M`].
fn absurd_extent(points: &[Point3]) -> Option<(Point3, Point3, usize)> {
    use rayon::prelude::*;
    let far = |p: &Point3| p.iter().any(|c| c.abs() > MAX_COORDINATE_M);
    let n_far = points.par_iter().filter(|p| far(p)).count();
    if n_far == 0 {
        return None;
    }
    let first = points[0];
    let (lo, hi) = points
        .iter()
        .fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    Some((lo, hi, n_far))
}

/// A coordinate for messages: `1.25`, or `1.0e20` when large.
fn metres(v: f32) -> String {
    if v.abs() < 1e5 {
        format!("{v:.2}")
    } else {
        format!("{v:.1e}")
    }
}

fn check_usable(cloud: &PointCloud, path: &Path, units: Units) -> Result<()> {
    if cloud.points.is_empty() {
        let p = &cloud.provenance;
        let why = if p.declared == 0 {
            "the file declares no points".to_string()
        } else if cloud.provenance.format == SourceFormat::Rgbd {
            format!("all {} pixels have zero depth", p.declared)
        } else {
            format!(
                "all {} declared points have NaN/inf coordinates",
                p.declared
            )
        };
        return Err(Error::content(path, format!("no valid points: {why}")));
    }
    if let Some((lo, hi, n_far)) = absurd_extent(&cloud.points) {
        return Err(Error::content(
            path,
            format!(
                "{n_far} of {} points lie beyond {MAX_COORDINATE_M:e} m from the origin: the cloud spans x {} to {}, y {} to {}, z {} to {} m, not a room (corrupt data?)",
                cloud.points.len(),
                metres(lo.x), metres(hi.x), metres(lo.y), metres(hi.y), metres(lo.z), metres(hi.z)
            ),
        ));
    }
    let (median, extent) = size_stats(&cloud.points);
    let big_extent = extent.iter().any(|&e| e > MAX_EXTENT_M);
    if units == Units::Metres
        && (median > MAX_MEDIAN_RANGE_M || big_extent)
        && cloud.provenance.format == SourceFormat::Rgbd
    {
        return Err(Error::content(
            path,
            format!(
                "depths look like millimetres read as metres (median distance {median:.1} m): give the \
                 depth units per metre with --depth-scale N (Open3D's meaning; 1000 for millimetres)"
            ),
        ));
    }
    if units == Units::Metres && (median > MAX_MEDIAN_RANGE_M || big_extent) {
        return Err(Error::content(
            path,
            format!(
                "coordinates look like millimetres (median distance from the origin {median:.1}, extent {:.1} x {:.1} x {:.1}; a room in metres is under {MAX_MEDIAN_RANGE_M} and {MAX_EXTENT_M}); rescale by 0.001 (--units mm)",
                extent[0], extent[1], extent[2]
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_by_content_before_extension() {
        assert_eq!(
            detect(b"ply\nformat", Path::new("a.pcd")),
            Some(Detected::Ply)
        );
        assert_eq!(
            detect(b"# .PCD v0.7\nVERSION 0.7", Path::new("a.ply")),
            Some(Detected::Pcd)
        );
        assert_eq!(
            detect(b"VERSION .7\nFIELDS x", Path::new("a")),
            Some(Detected::Pcd)
        );
        assert_eq!(
            detect(b"\x89PNG\r\n", Path::new("a.pcd")),
            Some(Detected::Png)
        );
        assert_eq!(detect(b"junk", Path::new("a.PLY")), Some(Detected::Ply));
        assert_eq!(detect(b"junk", Path::new("a.xyz")), None);
    }

    #[test]
    fn size_stats_are_robust() {
        let mut pts: Vec<Point3> = (0..1000)
            .map(|i| Point3::new((i % 10) as f32, (i / 100) as f32, 1.0))
            .collect();
        pts.push(Point3::new(1e6, 0.0, 0.0)); // one far outlier
        let (median, extent) = size_stats(&pts);
        assert!(median < 12.0, "{median}");
        assert!(extent[0] <= 9.0 && extent[1] <= 9.0, "{extent:?}");
    }

    #[test]
    fn units_parse() {
        assert_eq!("mm".parse::<Units>().unwrap(), Units::Millimetres);
        assert_eq!("Metres".parse::<Units>().unwrap(), Units::Metres);
        assert!("cm".parse::<Units>().is_err());
    }
}
