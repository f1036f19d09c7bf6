//! PLY reader (ascii, binary LE/BE) and binary writer.

use super::PointCloud;
use std::path::Path;

/// PLY body encoding for the writer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    /// binary_little_endian.
    BinaryLittleEndian,
    /// ascii.
    Ascii,
}

/// Reads a PLY file's vertex element.
pub fn read_ply(path: &Path) -> crate::Result<PointCloud> {
    let _ = path;
    unimplemented!("cloud::ply::read_ply")
}

/// Writes points (and colours and normals, when present), atomically.
pub fn write_ply(path: &Path, cloud: &PointCloud, encoding: PlyEncoding) -> crate::Result<()> {
    let _ = (path, cloud, encoding);
    unimplemented!("cloud::ply::write_ply")
}
