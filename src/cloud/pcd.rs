//! PCD v0.7 reader (SPEC 3.1): `ascii`, `binary` and `binary_compressed` (LZF) bodies;
//! organised clouds with NaN holes; packed float `rgb` and uint `rgba`; `label`; normals.

use super::{lzf, Layout, PointCloud, Provenance, SourceFormat};
use crate::math::{Point3, Vector3};
use crate::{Error, Result};
use rayon::prelude::*;
use std::borrow::Cow;
use std::path::Path;

/// Reads a PCD file (a regular file, checked before it is opened, of at most
/// [`super::read_limits::scan_byte_cap`] bytes for the default point limit).
pub fn read_pcd(path: &Path) -> Result<PointCloud> {
    let max = super::read_limits::DEFAULT_MAX_POINTS;
    let bytes = crate::input_file::read_regular_file(path, super::read_limits::scan_byte_cap(max))?;
    read_pcd_bytes_limited(&bytes, path, max)
}

/// Reads PCD data from memory; `path` is only used in messages and provenance.
pub fn read_pcd_bytes(bytes: &[u8], path: &Path) -> Result<PointCloud> {
    read_pcd_bytes_limited(bytes, path, super::read_limits::DEFAULT_MAX_POINTS)
}

/// [`read_pcd_bytes`] refusing a header that declares more than `max_points` points.
pub(super) fn read_pcd_bytes_limited(
    bytes: &[u8],
    path: &Path,
    max_points: usize,
) -> Result<PointCloud> {
    if bytes.is_empty() {
        return Err(Error::format(path, "empty file (0 bytes)"));
    }
    let header = Header::parse(bytes).map_err(|p| Error::format(path, p))?;
    if header.points > max_points {
        return Err(super::read_limits::too_many_points(
            path,
            header.points,
            max_points,
        ));
    }
    let body = &bytes[header.body_offset..];
    let columns = match header.data {
        DataKind::Ascii => Columns::ascii(&header, body),
        DataKind::Binary => Columns::binary(&header, body),
        DataKind::BinaryCompressed => Columns::compressed(&header, body),
    }
    .map_err(|p| Error::format(path, p))?;
    columns.into_cloud(&header, path)
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum DataKind {
    Ascii,
    Binary,
    BinaryCompressed,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    I16,
    I32,
    I64,
    U8,
    U16,
    U32,
    U64,
    F32,
    F64,
}

impl Scalar {
    fn from(ty: &str, size: usize) -> Option<Scalar> {
        Some(match (ty, size) {
            ("I", 1) => Scalar::I8,
            ("I", 2) => Scalar::I16,
            ("I", 4) => Scalar::I32,
            ("I", 8) => Scalar::I64,
            ("U", 1) => Scalar::U8,
            ("U", 2) => Scalar::U16,
            ("U", 4) => Scalar::U32,
            ("U", 8) => Scalar::U64,
            ("F", 4) => Scalar::F32,
            ("F", 8) => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    /// Decodes one little-endian value as f64.
    #[inline]
    fn decode(self, b: &[u8]) -> f64 {
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::I64 => i64::from_le_bytes(b[..8].try_into().unwrap()) as f64,
            Scalar::U64 => u64::from_le_bytes(b[..8].try_into().unwrap()) as f64,
            Scalar::F64 => f64::from_le_bytes(b[..8].try_into().unwrap()),
        }
    }

    /// True when an ascii value `v` is a value of this type: integers whole and in
    /// range, floats within their range (NaN and inf allowed).
    fn fits(self, v: f64) -> bool {
        let int = |lo: f64, hi: f64| v.fract() == 0.0 && (lo..=hi).contains(&v);
        match self {
            Scalar::I8 => int(i8::MIN as f64, i8::MAX as f64),
            Scalar::I16 => int(i16::MIN as f64, i16::MAX as f64),
            Scalar::I32 => int(i32::MIN as f64, i32::MAX as f64),
            Scalar::I64 => int(i64::MIN as f64, i64::MAX as f64),
            Scalar::U8 => int(0.0, u8::MAX as f64),
            Scalar::U16 => int(0.0, u16::MAX as f64),
            Scalar::U32 => int(0.0, u32::MAX as f64),
            Scalar::U64 => int(0.0, u64::MAX as f64),
            Scalar::F32 => !v.is_finite() || (v as f32).is_finite(),
            Scalar::F64 => true,
        }
    }

    /// The PCD TYPE and SIZE of this type, e.g. `U 1`.
    fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "I 1",
            Scalar::I16 => "I 2",
            Scalar::I32 => "I 4",
            Scalar::I64 => "I 8",
            Scalar::U8 => "U 1",
            Scalar::U16 => "U 2",
            Scalar::U32 => "U 4",
            Scalar::U64 => "U 8",
            Scalar::F32 => "F 4",
            Scalar::F64 => "F 8",
        }
    }

    /// The raw 32 bits of a 4-byte value (packed colours).
    #[inline]
    fn bits32(self, b: &[u8]) -> Option<u32> {
        (self.size() == 4).then(|| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}

#[derive(Debug, Clone)]
struct Field {
    name: String,
    scalar: Scalar,
    count: usize,
}

#[derive(Debug, Clone)]
struct Header {
    fields: Vec<Field>,
    width: usize,
    height: usize,
    points: usize,
    viewpoint: [f64; 7],
    data: DataKind,
    body_offset: usize,
}

impl Header {
    fn parse(bytes: &[u8]) -> std::result::Result<Header, String> {
        let mut pos = 0;
        let mut names: Option<Vec<String>> = None;
        let mut sizes: Option<Vec<usize>> = None;
        let mut types: Option<Vec<String>> = None;
        let mut counts: Option<Vec<usize>> = None;
        let (mut width, mut height, mut points) = (None, None, None);
        let mut viewpoint = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let mut line_no = 0;
        loop {
            if pos >= bytes.len() {
                return Err("the header ends before its DATA line (not a PCD file?)".into());
            }
            let end = bytes[pos..]
                .iter()
                .position(|&b| b == b'\n')
                .map(|e| pos + e)
                .unwrap_or(bytes.len());
            line_no += 1;
            if line_no > 64 {
                return Err("no DATA line in the first 64 header lines (not a PCD file?)".into());
            }
            let line = std::str::from_utf8(&bytes[pos..end])
                .map_err(|_| format!("header line {line_no} is not text (not a PCD file?)"))?
                .trim();
            pos = (end + 1).min(bytes.len());
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let mut words = line.split_whitespace();
            let key = words.next().unwrap_or_default().to_ascii_uppercase();
            let rest: Vec<&str> = words.collect();
            let numbers = |what: &str| -> std::result::Result<Vec<usize>, String> {
                rest.iter()
                    .map(|w| {
                        w.parse::<usize>().map_err(|_| {
                            format!("header line {line_no}: {what} '{w}' is not a whole number")
                        })
                    })
                    .collect()
            };
            let one = |what: &str| -> std::result::Result<usize, String> {
                match rest.as_slice() {
                    [w] => w.parse::<usize>().map_err(|_| {
                        format!("header line {line_no}: {what} '{w}' is not a whole number")
                    }),
                    _ => Err(format!("header line {line_no}: {what} takes one number")),
                }
            };
            match key.as_str() {
                "VERSION" => {}
                "FIELDS" | "COLUMNS" => names = Some(rest.iter().map(|s| s.to_string()).collect()),
                "SIZE" => sizes = Some(numbers("SIZE")?),
                "TYPE" => types = Some(rest.iter().map(|s| s.to_ascii_uppercase()).collect()),
                "COUNT" => counts = Some(numbers("COUNT")?),
                "WIDTH" => width = Some(one("WIDTH")?),
                "HEIGHT" => height = Some(one("HEIGHT")?),
                "POINTS" => points = Some(one("POINTS")?),
                "VIEWPOINT" => {
                    if rest.len() != 7 {
                        return Err(format!("header line {line_no}: VIEWPOINT takes 7 numbers"));
                    }
                    for (v, w) in viewpoint.iter_mut().zip(&rest) {
                        *v = w.parse::<f64>().map_err(|_| {
                            format!("header line {line_no}: VIEWPOINT value '{w}' is not a number")
                        })?;
                    }
                }
                "DATA" => {
                    let data = match rest.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                        Some("ascii") => DataKind::Ascii,
                        Some("binary") => DataKind::Binary,
                        Some("binary_compressed") => DataKind::BinaryCompressed,
                        other => {
                            return Err(format!(
                                "header line {line_no}: unknown DATA kind '{}' (expected ascii, binary or binary_compressed)",
                                other.unwrap_or("")
                            ))
                        }
                    };
                    let names = names.ok_or("the header has no FIELDS line")?;
                    let sizes = sizes.ok_or("the header has no SIZE line")?;
                    let types = types.ok_or("the header has no TYPE line")?;
                    let counts = counts.unwrap_or_else(|| vec![1; names.len()]);
                    if sizes.len() != names.len()
                        || types.len() != names.len()
                        || counts.len() != names.len()
                    {
                        return Err(format!(
                            "FIELDS has {} entries but SIZE has {}, TYPE {} and COUNT {}",
                            names.len(),
                            sizes.len(),
                            types.len(),
                            counts.len()
                        ));
                    }
                    let mut fields = Vec::with_capacity(names.len());
                    for i in 0..names.len() {
                        let scalar = Scalar::from(&types[i], sizes[i]).ok_or_else(|| {
                            format!(
                                "field '{}' has unknown type {} of size {} (expected I/U of 1, 2, 4, 8 bytes or F of 4, 8)",
                                names[i], types[i], sizes[i]
                            )
                        })?;
                        if counts[i] == 0 || counts[i] > 4096 {
                            return Err(format!("field '{}' has COUNT {}", names[i], counts[i]));
                        }
                        fields.push(Field {
                            name: names[i].clone(),
                            scalar,
                            count: counts[i],
                        });
                    }
                    let width = width.ok_or("the header has no WIDTH line")?;
                    let height = height.unwrap_or(1);
                    let points = points.unwrap_or(width.saturating_mul(height));
                    if width.checked_mul(height) != Some(points) {
                        return Err(format!(
                            "WIDTH {width} x HEIGHT {height} does not equal POINTS {points}"
                        ));
                    }
                    return Ok(Header {
                        fields,
                        width,
                        height,
                        points,
                        viewpoint,
                        data,
                        body_offset: pos,
                    });
                }
                _ => {
                    return Err(format!(
                        "header line {line_no}: unknown keyword '{key}' (not a PCD v0.7 file?)"
                    ))
                }
            }
        }
    }

    fn point_size(&self) -> usize {
        self.fields.iter().map(|f| f.scalar.size() * f.count).sum()
    }

    fn field(&self, name: &str) -> Option<usize> {
        self.fields.iter().position(|f| f.name == name)
    }
}

/// The decoded body as per-field byte columns, or ascii values.
enum Columns<'a> {
    /// Raw little-endian bytes; field `f`'s first value of point `i` is at
    /// `starts[f] + i * strides[f]`. Borrowed from the file for `binary`.
    Bytes {
        buf: Cow<'a, [u8]>,
        starts: Vec<usize>,
        strides: Vec<usize>,
    },
    /// Ascii values: `values[i * width + offsets[f]]`; `bits[i]` is point `i`'s packed
    /// colour (the first `rgb`/`rgba` field), when there is one.
    Text {
        values: Vec<f64>,
        bits: Vec<u32>,
        width: usize,
        offsets: Vec<usize>,
    },
}

impl<'a> Columns<'a> {
    fn binary(h: &Header, body: &'a [u8]) -> std::result::Result<Columns<'a>, String> {
        let ps = h.point_size();
        let need = ps.checked_mul(h.points).ok_or("POINTS is absurdly large")?;
        if body.len() < need {
            return Err(format!(
                "the header declares {} points ({need} bytes) but the body holds {} bytes ({} whole points): truncated file?",
                h.points,
                body.len(),
                body.len() / ps.max(1)
            ));
        }
        let mut starts = Vec::with_capacity(h.fields.len());
        let mut off = 0;
        for f in &h.fields {
            starts.push(off);
            off += f.scalar.size() * f.count;
        }
        Ok(Columns::Bytes {
            buf: Cow::Borrowed(&body[..need]),
            starts,
            strides: vec![ps; h.fields.len()],
        })
    }

    fn compressed(h: &Header, body: &[u8]) -> std::result::Result<Columns<'a>, String> {
        if body.len() < 8 {
            return Err(
                "binary_compressed body is shorter than its 8-byte size prefix: truncated file?"
                    .into(),
            );
        }
        let csize = u32::from_le_bytes(body[0..4].try_into().unwrap()) as usize;
        let usize_ = u32::from_le_bytes(body[4..8].try_into().unwrap()) as usize;
        let ps = h.point_size();
        let need = ps.checked_mul(h.points).ok_or("POINTS is absurdly large")?;
        if usize_ != need {
            return Err(format!(
                "binary_compressed body expands to {usize_} bytes but {} points of {ps} bytes need {need}",
                h.points
            ));
        }
        if body.len() - 8 < csize {
            return Err(format!(
                "binary_compressed body declares {csize} compressed bytes but only {} follow: truncated file?",
                body.len() - 8
            ));
        }
        let buf = lzf::decompress(&body[8..8 + csize], usize_)
            .map_err(|e| format!("binary_compressed body is corrupt: {e}"))?;
        // Decompressed data is field-major: all of field 0, then all of field 1, ...
        let mut starts = Vec::with_capacity(h.fields.len());
        let mut strides = Vec::with_capacity(h.fields.len());
        let mut off = 0;
        for f in &h.fields {
            let s = f.scalar.size() * f.count;
            starts.push(off);
            strides.push(s);
            off += s * h.points;
        }
        Ok(Columns::Bytes {
            buf: Cow::Owned(buf),
            starts,
            strides,
        })
    }

    fn ascii(h: &Header, body: &[u8]) -> std::result::Result<Columns<'a>, String> {
        let text = std::str::from_utf8(body).map_err(|_| "ascii body is not text")?;
        let width: usize = h.fields.iter().map(|f| f.count).sum();
        let mut offsets = Vec::with_capacity(h.fields.len());
        // The field of each value of a line, for the type check.
        let mut field_of = Vec::with_capacity(width);
        let mut off = 0;
        for (fi, f) in h.fields.iter().enumerate() {
            offsets.push(off);
            off += f.count;
            field_of.extend(std::iter::repeat_n(fi, f.count));
        }
        // The packed colour is the first value of the first rgb/rgba field.
        let colour_at = h
            .fields
            .iter()
            .position(is_packed_colour)
            .map(|f| offsets[f]);
        // Each value takes at least two bytes ("0 "): cap the reservation by the body so
        // a lying POINTS cannot allocate more than the file could hold.
        let mut values = Vec::with_capacity(h.points.saturating_mul(width).min(body.len() / 2 + 1));
        let mut bits = Vec::new();
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        for i in 0..h.points {
            let line = lines.next().ok_or_else(|| {
                format!(
                    "the header declares {} points but the ascii body ends after {i}: truncated file?",
                    h.points
                )
            })?;
            let mut n = 0;
            for (k, w) in line.split_whitespace().enumerate() {
                if k >= width {
                    return Err(format!("ascii point {i} has more than {width} values"));
                }
                let shown = || crate::error::escape_text(w, 40);
                let v = parse_ascii(w)
                    .ok_or_else(|| format!("ascii point {i}: '{}' is not a number", shown()))?;
                let f = &h.fields[field_of[k]];
                if Some(k) == colour_at {
                    // A packed colour may be its bits as an integer (see packed_bits).
                    bits.push(packed_bits(w, v));
                } else if !f.scalar.fits(v) {
                    return Err(format!(
                        "ascii point {i}: '{}' is not a value of field '{}' (TYPE {})",
                        shown(),
                        f.name,
                        f.scalar.name()
                    ));
                }
                values.push(v);
                n += 1;
            }
            if n != width {
                return Err(format!("ascii point {i} has {n} values, expected {width}"));
            }
        }
        Ok(Columns::Text {
            values,
            bits,
            width,
            offsets,
        })
    }

    /// Value `k` of field `f` for point `i`, as f64.
    #[inline]
    fn value(&self, h: &Header, f: usize, i: usize, k: usize) -> f64 {
        match self {
            Columns::Bytes {
                buf,
                starts,
                strides,
            } => {
                let s = h.fields[f].scalar;
                let at = starts[f] + i * strides[f] + k * s.size();
                s.decode(&buf[at..at + s.size()])
            }
            Columns::Text {
                values,
                width,
                offsets,
                ..
            } => values[i * width + offsets[f] + k],
        }
    }

    /// Raw bits of a packed colour field for point `i`.
    #[inline]
    fn colour_bits(&self, h: &Header, f: usize, i: usize) -> Option<u32> {
        match self {
            Columns::Bytes {
                buf,
                starts,
                strides,
            } => {
                let s = h.fields[f].scalar;
                let at = starts[f] + i * strides[f];
                s.bits32(&buf[at..at + s.size()])
            }
            Columns::Text { bits, .. } => bits.get(i).copied(),
        }
    }

    fn into_cloud(self, h: &Header, path: &Path) -> Result<PointCloud> {
        let (fx, fy, fz) = match (h.field("x"), h.field("y"), h.field("z")) {
            (Some(x), Some(y), Some(z)) => (x, y, z),
            _ => {
                return Err(Error::format(
                    path,
                    format!(
                        "no x, y, z fields (fields are: {})",
                        h.fields
                            .iter()
                            .map(|f| f.name.as_str())
                            .collect::<Vec<_>>()
                            .join(" ")
                    ),
                ))
            }
        };
        let colour = h.fields.iter().position(is_packed_colour);
        let label = h.field("label");
        let normal = match (
            h.field("normal_x"),
            h.field("normal_y"),
            h.field("normal_z"),
        ) {
            (Some(a), Some(b), Some(c)) => Some((a, b, c)),
            _ => None,
        };
        let organised = h.height > 1;
        let n = h.points;
        // One parallel pass per attribute, each written in place: element-wise, so
        // the result is the same for any thread count. Non-finite points are removed
        // afterwards (rare), with their attributes.
        let rows = || (0..n).into_par_iter().with_min_len(4096);
        // Check after the cast: a finite double beyond f32's range becomes inf.
        let mut points: Vec<Point3> = rows()
            .map(|i| {
                Point3::new(
                    self.value(h, fx, i, 0) as f32,
                    self.value(h, fy, i, 0) as f32,
                    self.value(h, fz, i, 0) as f32,
                )
            })
            .collect();
        let mut colors: Option<Vec<[u8; 3]>> = colour.map(|f| {
            rows()
                .map(|i| {
                    let b = self.colour_bits(h, f, i).unwrap_or(0);
                    [(b >> 16) as u8, (b >> 8) as u8, b as u8]
                })
                .collect()
        });
        let mut labels: Option<Vec<u32>> = label.map(|f| {
            rows()
                .map(|i| {
                    let v = self.value(h, f, i, 0);
                    if v.is_finite() && v >= 0.0 {
                        v as u32
                    } else {
                        0
                    }
                })
                .collect()
        });
        let mut normals: Option<Vec<Vector3>> = normal.map(|(a, b, c)| {
            rows()
                .map(|i| {
                    let v = Vector3::new(
                        self.value(h, a, i, 0) as f32,
                        self.value(h, b, i, 0) as f32,
                        self.value(h, c, i, 0) as f32,
                    );
                    // Unit length, as PointCloud promises; zero when unusable.
                    let len = v.norm();
                    if len.is_finite() && len > 0.0 {
                        v / len
                    } else {
                        Vector3::zeros()
                    }
                })
                .collect()
        });
        let mut pixels: Vec<u32> = if organised {
            (0..n as u32).collect()
        } else {
            Vec::new()
        };
        let finite = |p: &Point3| p.x.is_finite() && p.y.is_finite() && p.z.is_finite();
        if !points.par_iter().all(finite) {
            let keep: Vec<bool> = points.iter().map(finite).collect();
            fn retain_by<T>(v: &mut Vec<T>, keep: &[bool]) {
                let mut k = keep.iter();
                v.retain(|_| *k.next().unwrap_or(&true));
            }
            retain_by(&mut points, &keep);
            if let Some(v) = colors.as_mut() {
                retain_by(v, &keep);
            }
            if let Some(v) = labels.as_mut() {
                retain_by(v, &keep);
            }
            if let Some(v) = normals.as_mut() {
                retain_by(v, &keep);
            }
            if organised {
                retain_by(&mut pixels, &keep);
            }
        }
        let vp = h.viewpoint;
        let has_viewpoint = vp[..3].iter().any(|&v| v != 0.0);
        let sensor_origin = (organised || has_viewpoint)
            .then(|| Point3::new(vp[0] as f32, vp[1] as f32, vp[2] as f32));
        let kept = points.len();
        Ok(PointCloud {
            points,
            colors,
            normals,
            labels,
            layout: if organised {
                Layout::Organised {
                    width: h.width as u32,
                    height: h.height as u32,
                    pixels,
                }
            } else {
                Layout::Unorganised
            },
            sensor_origin,
            provenance: Provenance {
                path: path.to_path_buf(),
                format: SourceFormat::Pcd,
                declared: n,
                invalid_dropped: n - kept,
            },
        })
    }
}

fn is_packed_colour(f: &Field) -> bool {
    (f.name == "rgb" || f.name == "rgba") && f.scalar.size() == 4
}

/// The 32 bits of an ascii packed colour. PCL writes `rgb` as the integer of its
/// bits (PCL >= 1.8) or, in older files, as the float's value: an integer token is
/// the bits, anything else is a float whose bits are the colour.
fn packed_bits(token: &str, v: f64) -> u32 {
    match token.parse::<u64>() {
        Ok(n) => n as u32,
        Err(_) => (v as f32).to_bits(),
    }
}

fn parse_ascii(w: &str) -> Option<f64> {
    match w.to_ascii_lowercase().as_str() {
        "nan" | "-nan" => Some(f64::NAN),
        "inf" | "+inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        _ => w.parse::<f64>().ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(fields: &str, data: &str, w: usize, h: usize) -> String {
        let names: Vec<&str> = fields.split_whitespace().collect();
        let n = names.len();
        format!(
            "# .PCD v0.7\nVERSION 0.7\nFIELDS {fields}\nSIZE {}\nTYPE {}\nCOUNT {}\nWIDTH {w}\nHEIGHT {h}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA {data}\n",
            vec!["4"; n].join(" "),
            names.iter().map(|f| if *f == "rgba" || *f == "label" { "U" } else { "F" }).collect::<Vec<_>>().join(" "),
            vec!["1"; n].join(" "),
            w * h
        )
    }

    #[test]
    fn ascii_with_nan_and_colour() {
        let mut s = header("x y z rgba", "ascii", 2, 2);
        s += "1 2 3 16711680\nnan nan nan 0\n0.5 0.25 2 255\n1 1 1 65280\n";
        let c = read_pcd_bytes(s.as_bytes(), Path::new("t.pcd")).unwrap();
        assert_eq!(c.len(), 3);
        assert_eq!(c.provenance.invalid_dropped, 1);
        assert_eq!(c.colors.as_ref().unwrap()[0], [255, 0, 0]);
        assert_eq!(c.colors.as_ref().unwrap()[1], [0, 0, 255]);
        match &c.layout {
            Layout::Organised { pixels, .. } => assert_eq!(pixels, &vec![0, 2, 3]),
            _ => panic!("expected organised"),
        }
    }

    #[test]
    fn binary_matches_ascii() {
        let pts = [[1.0f32, 2.0, 3.0], [-1.5, 0.0, 9.25]];
        let mut bin = header("x y z", "binary", 2, 1).into_bytes();
        let mut asc = header("x y z", "ascii", 2, 1);
        for p in pts {
            for v in p {
                bin.extend_from_slice(&v.to_le_bytes());
            }
            asc += &format!("{} {} {}\n", p[0], p[1], p[2]);
        }
        let a = read_pcd_bytes(&bin, Path::new("b.pcd")).unwrap();
        let b = read_pcd_bytes(asc.as_bytes(), Path::new("a.pcd")).unwrap();
        assert_eq!(a.points, b.points);
        assert_eq!(a.points[1], Point3::new(-1.5, 0.0, 9.25));
    }

    #[test]
    fn truncated_binary_is_an_error() {
        let mut bin = header("x y z", "binary", 3, 1).into_bytes();
        bin.extend_from_slice(&[0u8; 20]);
        let e = read_pcd_bytes(&bin, Path::new("cut.pcd"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cut.pcd") && e.contains("truncated"), "{e}");
    }

    #[test]
    fn double_beyond_f32_range_is_dropped() {
        // Found by fuzzing: a finite f64 x of 1e300 became an infinite f32 point.
        let s = "VERSION 0.7\nFIELDS x y z\nSIZE 8 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1e300 0 0\n1 2 3\n";
        let c = read_pcd_bytes(s.as_bytes(), Path::new("t.pcd")).unwrap();
        assert_eq!(c.points, vec![Point3::new(1.0, 2.0, 3.0)]);
        assert_eq!(c.provenance.invalid_dropped, 1);
    }

    #[test]
    fn unknown_type_is_an_error() {
        let s = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n";
        let e = read_pcd_bytes(s.as_bytes(), Path::new("t.pcd"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown type"), "{e}");
    }
}
