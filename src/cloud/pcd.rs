//! PCD v0.7 reader: ascii, binary, binary_compressed (LZF); organised with NaNs.

use super::PointCloud;
use std::path::Path;

/// Reads a PCD file.
pub fn read_pcd(path: &Path) -> crate::Result<PointCloud> {
    let _ = path;
    unimplemented!("cloud::pcd::read_pcd")
}
