//! PLY header: located by hand, parsed by ply-rs-bw, checked and turned into a plan the
//! fast body decoder can follow (SPEC 3.1).

use crate::{Error, Result};
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{DefaultElement, Encoding, PropertyType, ScalarType};
use std::path::Path;

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    /// Bytes per value in a binary body.
    pub(super) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// The PLY name of the type.
    pub(super) fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char (int8)",
            Scalar::U8 => "uchar (uint8)",
            Scalar::I16 => "short (int16)",
            Scalar::U16 => "ushort (uint16)",
            Scalar::I32 => "int (int32)",
            Scalar::U32 => "uint (uint32)",
            Scalar::F32 => "float (float32)",
            Scalar::F64 => "double (float64)",
        }
    }

    /// True for float and double.
    pub(super) fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    fn from_ply(t: &ScalarType) -> Scalar {
        match t {
            ScalarType::Char => Scalar::I8,
            ScalarType::UChar => Scalar::U8,
            ScalarType::Short => Scalar::I16,
            ScalarType::UShort => Scalar::U16,
            ScalarType::Int => Scalar::I32,
            ScalarType::UInt => Scalar::U32,
            ScalarType::Float => Scalar::F32,
            ScalarType::Double => Scalar::F64,
        }
    }
}

/// A property: a scalar, or a list with its count type and item type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

/// One property of an element.
#[derive(Debug, Clone)]
pub(super) struct PropSpec {
    pub(super) name: String,
    pub(super) kind: PropKind,
}

/// One element (vertex, face, ...), in file order.
#[derive(Debug, Clone)]
pub(super) struct ElementSpec {
    pub(super) name: String,
    pub(super) count: usize,
    pub(super) props: Vec<PropSpec>,
}

impl ElementSpec {
    /// Bytes per record when no property is a list.
    pub(super) fn fixed_stride(&self) -> Option<usize> {
        self.props.iter().try_fold(0usize, |acc, p| match p.kind {
            PropKind::Scalar(s) => Some(acc + s.size()),
            PropKind::List { .. } => None,
        })
    }
}

/// Body encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum BodyEncoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

/// What the header says.
#[derive(Debug, Clone)]
pub(super) struct PlyHeader {
    pub(super) encoding: BodyEncoding,
    pub(super) elements: Vec<ElementSpec>,
    /// Byte offset of the body (just after the `end_header` line).
    pub(super) body_offset: usize,
}

/// The type names PLY allows, for error messages.
const KNOWN_TYPES: &str =
    "char uchar short ushort int uint float double (or int8 uint8 int16 uint16 int32 uint32 float32 float64)";

fn is_known_type(t: &str) -> bool {
    matches!(
        t,
        "char"
            | "uchar"
            | "short"
            | "ushort"
            | "int"
            | "uint"
            | "float"
            | "double"
            | "int8"
            | "uint8"
            | "int16"
            | "uint16"
            | "int32"
            | "uint32"
            | "float32"
            | "float64"
    )
}

/// Explains why a header line did not parse, as precisely as we can.
fn diagnose_line(line: &str) -> String {
    let toks: Vec<&str> = line.split_ascii_whitespace().collect();
    match toks.first().copied() {
        Some("property") => {
            let types: &[&str] = if toks.get(1) == Some(&"list") {
                toks.get(2..4).unwrap_or(&[])
            } else {
                toks.get(1..2).unwrap_or(&[])
            };
            if let Some(bad) = types.iter().find(|t| !is_known_type(t)) {
                return format!("unknown PLY property type '{bad}' (known: {KNOWN_TYPES})");
            }
            "malformed property line (expected 'property TYPE NAME' or 'property list COUNT_TYPE ITEM_TYPE NAME')".into()
        }
        Some("element") => {
            "malformed element line (expected 'element NAME COUNT' with COUNT a non-negative integer that fits in memory addresses)".into()
        }
        Some("format") => {
            "unknown format (expected 'format ascii|binary_little_endian|binary_big_endian 1.0')"
                .into()
        }
        _ => "not a PLY header line".into(),
    }
}

/// Finds, parses and checks the header of a PLY file held in `bytes`.
pub(super) fn parse_header(bytes: &[u8], path: &Path) -> Result<PlyHeader> {
    if bytes.is_empty() {
        return Err(Error::format(path, "empty file (0 bytes)"));
    }
    if !(bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") || bytes.starts_with(b"ply "))
    {
        return Err(Error::format(
            path,
            "not a PLY file: the first line is not 'ply'",
        ));
    }
    // Locate `end_header` ourselves so we know exactly where the body starts.
    let mut start = 0usize;
    let mut lines: Vec<&[u8]> = Vec::new();
    let mut body_offset = None;
    while start < bytes.len() {
        let end = bytes[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| start + i);
        let line = &bytes[start..end];
        lines.push(line);
        start = (end + 1).min(bytes.len());
        if line.trim_ascii() == b"end_header" {
            body_offset = Some(start);
            break;
        }
        if end == bytes.len() {
            break;
        }
    }
    let Some(body_offset) = body_offset else {
        return Err(Error::format(
            path,
            format!(
                "PLY header has no 'end_header' line (truncated header?) after {} lines",
                lines.len()
            ),
        ));
    };
    let header_bytes = &bytes[..body_offset];
    let header_text = std::str::from_utf8(header_bytes).map_err(|e| {
        let line = header_bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        Error::format(
            path,
            format!("PLY header line {line} is not text (invalid UTF-8)"),
        )
    })?;

    let parser = Parser::<DefaultElement>::new();
    let mut reader = Reader::new(header_text.as_bytes());
    let header = parser.read_header(&mut reader).map_err(|e| {
        let problem = match e.line() {
            Some(n) if n >= 1 && n <= lines.len() => {
                let raw = String::from_utf8_lossy(lines[n - 1]);
                let text = crate::error::escape_text(raw.trim(), 200);
                format!(
                    "PLY header line {n} '{text}': {}",
                    diagnose_line(raw.trim())
                )
            }
            _ => format!(
                "PLY header: {}",
                e.to_string().lines().next().unwrap_or("unreadable")
            ),
        };
        Error::format(path, problem)
    })?;

    // ply-rs-bw keys elements and properties by name: a repeated name would silently
    // merge two declarations and shift every later byte, so count the lines ourselves.
    let mut declared: Vec<(String, usize)> = Vec::new();
    for line in header_text.lines() {
        let mut toks = line.split_ascii_whitespace();
        match toks.next() {
            Some("element") => declared.push((toks.next().unwrap_or("").to_string(), 0)),
            Some("property") => {
                if let Some(last) = declared.last_mut() {
                    last.1 += 1;
                }
            }
            _ => {}
        }
    }
    if declared.len() != header.elements.len() {
        return Err(Error::format(
            path,
            "PLY header declares the same element name twice",
        ));
    }

    let mut elements = Vec::with_capacity(header.elements.len());
    for ((name, def), (_, n_lines)) in header.elements.iter().zip(&declared) {
        if def.properties.len() != *n_lines {
            return Err(Error::format(
                path,
                format!("PLY element '{name}' declares the same property name twice"),
            ));
        }
        let props = def
            .properties
            .values()
            .map(|p| PropSpec {
                name: p.name.clone(),
                kind: match &p.data_type {
                    PropertyType::Scalar(s) => PropKind::Scalar(Scalar::from_ply(s)),
                    PropertyType::List(c, i) => PropKind::List {
                        count: Scalar::from_ply(c),
                        item: Scalar::from_ply(i),
                    },
                },
            })
            .collect();
        elements.push(ElementSpec {
            name: name.clone(),
            count: def.count,
            props,
        });
    }
    let encoding = match header.encoding {
        Encoding::Ascii => BodyEncoding::Ascii,
        Encoding::BinaryLittleEndian => BodyEncoding::LittleEndian,
        Encoding::BinaryBigEndian => BodyEncoding::BigEndian,
    };
    Ok(PlyHeader {
        encoding,
        elements,
        body_offset,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<PlyHeader> {
        parse_header(s.as_bytes(), Path::new("t.ply"))
    }

    #[test]
    fn parses_elements_in_order_with_body_offset() {
        let s = "ply\r\nformat binary_big_endian 1.0\r\ncomment hi\r\nelement vertex 3\r\nproperty double x\r\nproperty float32 y\r\nproperty list uchar int vertex_indices\r\nelement face 0\r\nend_header\r\nBODY";
        let h = parse(s).unwrap();
        assert_eq!(h.encoding, BodyEncoding::BigEndian);
        assert_eq!(h.elements.len(), 2);
        assert_eq!(h.elements[0].count, 3);
        assert_eq!(h.elements[0].props[0].kind, PropKind::Scalar(Scalar::F64));
        assert_eq!(h.elements[0].props[1].kind, PropKind::Scalar(Scalar::F32));
        assert_eq!(
            h.elements[0].props[2].kind,
            PropKind::List {
                count: Scalar::U8,
                item: Scalar::I32
            }
        );
        assert_eq!(h.elements[0].fixed_stride(), None);
        assert_eq!(&s[h.body_offset..], "BODY");
    }

    #[test]
    fn unknown_type_is_named() {
        let e = parse("ply\nformat ascii 1.0\nelement vertex 1\nproperty int64 x\nend_header\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("t.ply"), "{e}");
        assert!(e.contains("line 4"), "{e}");
        assert!(e.contains("unknown PLY property type 'int64'"), "{e}");
    }

    #[test]
    fn duplicate_property_is_rejected() {
        let e = parse("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float x\nend_header\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("same property name twice"), "{e}");
    }

    #[test]
    fn missing_end_header_and_empty_are_errors() {
        assert!(parse("ply\nformat ascii 1.0\nelement vertex 1\n")
            .unwrap_err()
            .to_string()
            .contains("end_header"));
        assert!(parse("").unwrap_err().to_string().contains("empty file"));
        assert!(parse("PLY\n")
            .unwrap_err()
            .to_string()
            .contains("not a PLY file"));
    }
}
