//! Reading any scan: dispatch by extension and content.

use super::PointCloud;
use std::path::PathBuf;

/// What to read.
#[derive(Debug, Clone, PartialEq)]
pub enum ScanSource {
    /// A PLY or PCD file.
    File(PathBuf),
    /// A depth PNG with intrinsics and optional colour.
    Rgbd {
        /// 16-bit depth PNG.
        depth: PathBuf,
        /// JSON or grabber XML.
        intrinsics: PathBuf,
        /// Colour PNG.
        color: Option<PathBuf>,
    },
}

/// Reads a scan and checks it is usable (non-empty, metres).
pub fn read_scan(source: &ScanSource) -> crate::Result<PointCloud> {
    let _ = source;
    unimplemented!("cloud::read::read_scan")
}
