//! PLY reader (ascii, binary LE/BE; float or double xyz; colours, normals, labels) and
//! writer (binary LE or ascii), SPEC 3.1.

use super::ply_body::{decode_stream, decode_vertices};
use super::ply_header::parse_header;
use super::PointCloud;
use crate::{Error, Result};
use std::io::{Read, Write};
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
///
/// x/y/z may be any scalar type (Open3D writes double); colours come from
/// `red/green/blue`, `r/g/b` or `diffuse_*` (uchar as is, ushort / 257, float 0-1
/// times 255, or 0-255 floats when any value exceeds 1); normals from `nx/ny/nz` or
/// `normal_x/y/z` (normalised; zero when not finite); `label` (any type; negative
/// becomes 0) into `labels`.
/// Other properties and elements are skipped. Points with a non-finite coordinate
/// are dropped and counted in `provenance.invalid_dropped`. The cloud may be empty:
/// [`super::read_scan`] rejects that.
pub fn read_ply(path: &Path) -> Result<PointCloud> {
    let io = |e: std::io::Error| Error::io(path, e);
    // Refuse FIFOs and devices before opening (a FIFO with no writer blocks).
    crate::input_file::regular_file_len(path)?;
    let mut file = std::fs::File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(Error::format(path, "is not a regular file"));
    }
    let max_points = super::read_limits::DEFAULT_MAX_POINTS;
    // Read the first 64 KiB: the header is almost always within it. A binary body
    // of fixed-size records is then streamed; anything else is read whole.
    let mut head = Vec::with_capacity(HEAD_BYTES);
    (&mut file)
        .take(HEAD_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(io)?;
    if let Ok(header) = parse_header(&head, path) {
        check_vertex_count(&header, path, max_points)?;
        let body_len = meta.len().saturating_sub(header.body_offset as u64);
        let mut src = (&head[header.body_offset..]).chain(&mut file);
        if let Some(cloud) = decode_stream(&header, &mut src, body_len, path)? {
            return Ok(cloud);
        }
    }
    // decode_stream read nothing when it declined: the file is at head.len().
    let cap = super::read_limits::scan_byte_cap(max_points);
    (&mut file)
        .take(cap.saturating_sub(head.len() as u64).saturating_add(1))
        .read_to_end(&mut head)
        .map_err(io)?;
    if head.len() as u64 > cap {
        return Err(super::read_limits::too_many_bytes(
            path,
            head.len() as u64,
            max_points,
        ));
    }
    read_ply_bytes_limited(&head, path, max_points)
}

/// How much `read_ply` reads to find the header before deciding how to read the body.
const HEAD_BYTES: usize = 64 << 10;

/// Reads a PLY file held in memory; `name` is the file named in errors and provenance.
pub fn read_ply_bytes(bytes: &[u8], name: &Path) -> Result<PointCloud> {
    read_ply_bytes_limited(bytes, name, super::read_limits::DEFAULT_MAX_POINTS)
}

/// [`read_ply_bytes`] refusing a file that declares more than `max_points` vertices.
pub(super) fn read_ply_bytes_limited(
    bytes: &[u8],
    name: &Path,
    max_points: usize,
) -> Result<PointCloud> {
    let header = parse_header(bytes, name)?;
    check_vertex_count(&header, name, max_points)?;
    decode_vertices(&header, bytes, name)
}

fn check_vertex_count(
    header: &super::ply_header::PlyHeader,
    path: &Path,
    max: usize,
) -> Result<()> {
    match header.elements.iter().find(|e| e.name == "vertex") {
        Some(el) if el.count > max => Err(super::read_limits::too_many_points(path, el.count, max)),
        _ => Ok(()),
    }
}

fn check_len<T>(attr: &Option<Vec<T>>, n: usize, what: &str) -> Result<()> {
    match attr {
        Some(v) if v.len() != n => Err(Error::invalid(
            "cloud",
            format!("{what} has {} entries for {n} points", v.len()),
        )),
        _ => Ok(()),
    }
}

/// The header `write_ply` writes.
fn header_text(cloud: &PointCloud, encoding: PlyEncoding) -> String {
    let mut h = String::from("ply\n");
    h += match encoding {
        PlyEncoding::BinaryLittleEndian => "format binary_little_endian 1.0\n",
        PlyEncoding::Ascii => "format ascii 1.0\n",
    };
    h += "comment written by place-cloud\n";
    h += &format!("element vertex {}\n", cloud.points.len());
    h += "property float x\nproperty float y\nproperty float z\n";
    if cloud.normals.is_some() {
        h += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    if cloud.colors.is_some() {
        h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    }
    if cloud.labels.is_some() {
        h += "property uint label\n";
    }
    h += "end_header\n";
    h
}

fn write_body(w: &mut dyn Write, cloud: &PointCloud, encoding: PlyEncoding) -> std::io::Result<()> {
    let mut buf: Vec<u8> = Vec::with_capacity(1 << 16);
    for (i, p) in cloud.points.iter().enumerate() {
        let n = cloud.normals.as_ref().map(|v| v[i]);
        let c = cloud.colors.as_ref().map(|v| v[i]);
        let l = cloud.labels.as_ref().map(|v| v[i]);
        match encoding {
            PlyEncoding::BinaryLittleEndian => {
                for v in [p.x, p.y, p.z] {
                    buf.extend_from_slice(&v.to_le_bytes());
                }
                if let Some(n) = n {
                    for v in [n.x, n.y, n.z] {
                        buf.extend_from_slice(&v.to_le_bytes());
                    }
                }
                if let Some(c) = c {
                    buf.extend_from_slice(&c);
                }
                if let Some(l) = l {
                    buf.extend_from_slice(&l.to_le_bytes());
                }
            }
            PlyEncoding::Ascii => {
                // `{}` on f32 prints the shortest text that reads back bit-exactly.
                write!(buf, "{} {} {}", p.x, p.y, p.z)?;
                if let Some(n) = n {
                    write!(buf, " {} {} {}", n.x, n.y, n.z)?;
                }
                if let Some(c) = c {
                    write!(buf, " {} {} {}", c[0], c[1], c[2])?;
                }
                if let Some(l) = l {
                    write!(buf, " {l}")?;
                }
                buf.push(b'\n');
            }
        }
        if buf.len() >= (1 << 16) - 128 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

/// Writes points as float xyz, with normals (float nx/ny/nz), colours (uchar
/// red/green/blue) and labels (uint label) when present, atomically (a failed write
/// leaves no file).
pub fn write_ply(path: &Path, cloud: &PointCloud, encoding: PlyEncoding) -> Result<()> {
    let n = cloud.points.len();
    check_len(&cloud.colors, n, "colours")?;
    check_len(&cloud.normals, n, "normals")?;
    check_len(&cloud.labels, n, "labels")?;
    let header = header_text(cloud, encoding);
    crate::atomic_write::write_atomic(path, |w| {
        w.write_all(header.as_bytes())?;
        write_body(w, cloud, encoding)
    })
}

/// [`write_ply`] to a staged temporary file, renamed into place by
/// [`crate::atomic_write::commit`] with the other files of an output set.
pub fn stage_ply(
    path: &Path,
    cloud: &PointCloud,
    encoding: PlyEncoding,
) -> Result<crate::atomic_write::Staged> {
    let n = cloud.points.len();
    check_len(&cloud.colors, n, "colours")?;
    check_len(&cloud.normals, n, "normals")?;
    check_len(&cloud.labels, n, "labels")?;
    let header = header_text(cloud, encoding);
    crate::atomic_write::stage(path, |w| {
        w.write_all(header.as_bytes())?;
        write_body(w, cloud, encoding)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Point3, Vector3};

    fn read_str(s: &[u8]) -> Result<PointCloud> {
        read_ply_bytes(s, Path::new("mem.ply"))
    }

    #[test]
    fn ascii_with_faces_and_lists() {
        let s = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty list uchar int idx\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n1 2 3 2 7 8 255 0 10\n4 5 6 0 1 2 3\nnan 0 0 1 9 0 0 0\n3 0 1 2\n";
        let c = read_str(s).unwrap();
        assert_eq!(
            c.points,
            vec![Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]
        );
        assert_eq!(c.colors.unwrap(), vec![[255, 0, 10], [1, 2, 3]]);
        assert_eq!(c.provenance.declared, 3);
        assert_eq!(c.provenance.invalid_dropped, 1);
    }

    #[test]
    fn double_xyz_is_not_zero() {
        // The ply-rs trap: double coordinates read as zeros by a float-only accessor.
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n".to_vec();
        for v in [1.25f64, -2.5, 3.75, 1e-3, 2e3, -7.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let c = read_str(&b).unwrap();
        assert_eq!(
            c.points,
            vec![Point3::new(1.25, -2.5, 3.75), Point3::new(1e-3, 2e3, -7.0)]
        );
    }

    #[test]
    fn element_before_vertex_is_skipped() {
        let mut b = b"ply\nformat binary_big_endian 1.0\nelement camera 2\nproperty list uchar float k\nproperty short s\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty ushort red\nproperty ushort green\nproperty ushort blue\nend_header\n".to_vec();
        b.extend_from_slice(&[2]);
        b.extend_from_slice(&1.0f32.to_be_bytes());
        b.extend_from_slice(&2.0f32.to_be_bytes());
        b.extend_from_slice(&5i16.to_be_bytes());
        b.extend_from_slice(&[0]);
        b.extend_from_slice(&6i16.to_be_bytes());
        for v in [0.5f32, 1.5, 2.5] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        for v in [65535u16, 0, 257 * 100] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        let c = read_str(&b).unwrap();
        assert_eq!(c.points, vec![Point3::new(0.5, 1.5, 2.5)]);
        assert_eq!(c.colors.unwrap(), vec![[255, 0, 100]]);
    }

    #[test]
    fn truncated_binary_names_counts() {
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
        b.extend(std::iter::repeat_n(0u8, 12 * 81 + 5));
        let e = read_str(&b).unwrap_err().to_string();
        assert_eq!(
            e,
            "mem.ply: header declares 1000 vertices but the body ends after 81 (truncated file?)"
        );
    }

    #[test]
    fn float_colours_both_scales() {
        let s = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty float r\nproperty float g\nproperty float b\nend_header\n0 0 0 1 0.5 0\n1 1 1 0.2 0 1\n";
        assert_eq!(
            read_str(s).unwrap().colors.unwrap(),
            vec![[255, 128, 0], [51, 0, 255]]
        );
        let s = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty float r\nproperty float g\nproperty float b\nend_header\n0 0 0 200 0.5 17\n";
        assert_eq!(read_str(s).unwrap().colors.unwrap(), vec![[200, 1, 17]]);
    }

    #[test]
    fn normals_and_labels() {
        let s = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty short label\nend_header\n0 0 0 0 0 2 7\n1 1 1 nan 0 0 -1\n";
        let c = read_str(s).unwrap();
        assert_eq!(c.normals.unwrap(), vec![Vector3::z(), Vector3::zeros()]);
        assert_eq!(c.labels.unwrap(), vec![7, 0]);
    }

    #[test]
    fn bad_ascii_token_names_vertex_and_property() {
        let s = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 abc 1\n";
        let e = read_str(s).unwrap_err().to_string();
        assert!(
            e.contains("vertex 1: cannot read 'abc'") && e.contains("'y'"),
            "{e}"
        );
    }

    #[test]
    fn ascii_lines_must_match_the_header() {
        let head = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
        let e = read_str(format!("{head}0 0 0 9\n1 1 1\n").as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains("vertex 0: the line has more values"), "{e}");
        let e = read_str(format!("{head}0 0\n1 1 1\n").as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains("vertex 0: the line has fewer values"), "{e}");
        let e = read_str(format!("{head}0 0 0\n1 1").as_bytes())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("declares 2 vertices but the body ends after 1"),
            "{e}"
        );
        // CRLF line ends and blank lines are fine.
        let c = read_str(format!("{head}0 0 0\r\n\r\n1 1 1\r\n").as_bytes()).unwrap();
        assert_eq!(c.len(), 2);
    }

    #[test]
    fn missing_xyz_and_vertex() {
        let s = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n";
        assert!(read_str(s)
            .unwrap_err()
            .to_string()
            .contains("no x, y and z"));
        let s = b"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n";
        assert!(read_str(s)
            .unwrap_err()
            .to_string()
            .contains("no 'vertex' element"));
    }

    #[test]
    fn writer_rejects_mismatched_attributes() {
        let dir = tempfile::tempdir().unwrap();
        let mut c = PointCloud::from_points(vec![Point3::origin(); 3]);
        c.colors = Some(vec![[0; 3]; 2]);
        let p = dir.path().join("x.ply");
        assert!(write_ply(&p, &c, PlyEncoding::Ascii).is_err());
        assert!(!p.exists());
    }
}
