//! PLY body decoding: the vertex element of an ascii or binary (LE/BE) body straight
//! into a [`PointCloud`], skipping other elements and unknown properties (SPEC 3.1).
//!
//! ply-rs-bw builds a `HashMap` per vertex, far too slow for a million points, so only
//! its header parser is used and the body is read here: fixed-stride records are read
//! by byte offset, records with list properties are walked.

use super::ply_header::{BodyEncoding, ElementSpec, PlyHeader, PropKind, Scalar};
use super::{Layout, PointCloud, Provenance, SourceFormat};
use crate::math::{Point3, Vector3};
use crate::{Error, Result};
use rayon::prelude::*;
use std::io::Read;
use std::path::Path;

/// Where a wanted vertex attribute lives in a record.
#[derive(Debug, Clone, Copy)]
struct Field {
    /// Property index within the element.
    index: usize,
    /// Byte offset in a fixed-stride binary record (0 otherwise).
    offset: usize,
    ty: Scalar,
}

/// Which vertex properties we read.
#[derive(Debug, Clone)]
struct VertexPlan {
    xyz: [Field; 3],
    color: Option<[Field; 3]>,
    normal: Option<[Field; 3]>,
    label: Option<Field>,
}

fn find_scalar(el: &ElementSpec, names: &[&str], path: &Path) -> Result<Option<Field>> {
    let mut offset = 0usize;
    for (index, p) in el.props.iter().enumerate() {
        let here = offset;
        if let PropKind::Scalar(s) = p.kind {
            offset += s.size();
        }
        if names.contains(&p.name.as_str()) {
            return match p.kind {
                PropKind::Scalar(ty) => Ok(Some(Field {
                    index,
                    offset: here,
                    ty,
                })),
                PropKind::List { .. } => Err(Error::format(
                    path,
                    format!(
                        "PLY vertex property '{}' is a list; expected a scalar",
                        p.name
                    ),
                )),
            };
        }
    }
    Ok(None)
}

fn find_triple(el: &ElementSpec, names: [&[&str]; 3], path: &Path) -> Result<Option<[Field; 3]>> {
    let a = find_scalar(el, names[0], path)?;
    let b = find_scalar(el, names[1], path)?;
    let c = find_scalar(el, names[2], path)?;
    Ok(match (a, b, c) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    })
}

impl VertexPlan {
    fn new(el: &ElementSpec, path: &Path) -> Result<VertexPlan> {
        let Some(xyz) = find_triple(el, [&["x"], &["y"], &["z"]], path)? else {
            let names: Vec<&str> = el.props.iter().map(|p| p.name.as_str()).collect();
            return Err(Error::format(
                path,
                format!(
                    "PLY vertex element has no x, y and z properties (it has: {})",
                    names.join(" ")
                ),
            ));
        };
        let color = find_triple(
            el,
            [
                &["red", "r", "diffuse_red"],
                &["green", "g", "diffuse_green"],
                &["blue", "b", "diffuse_blue"],
            ],
            path,
        )?;
        let normal = find_triple(
            el,
            [
                &["nx", "normal_x"],
                &["ny", "normal_y"],
                &["nz", "normal_z"],
            ],
            path,
        )?;
        let label = find_scalar(el, &["label"], path)?;
        Ok(VertexPlan {
            xyz,
            color,
            normal,
            label,
        })
    }
}

/// Integer colour channel value to 8 bits: ushort is 16-bit colour (/ 257), other
/// integers are taken as 0-255 and saturated.
#[inline(always)]
fn int_colour(v: f64, ty: Scalar) -> u8 {
    let v = if ty == Scalar::U16 { v / 257.0 } else { v };
    // `as u8` saturates and maps NaN to 0.
    (v + 0.5) as u8
}

/// `v` scaled to unit length; zero when that is impossible. Already-unit normals
/// (the usual case) skip the square root.
#[inline(always)]
fn unit_or_zero(v: Vector3) -> Vector3 {
    let n2 = v.norm_squared();
    if (n2 - 1.0).abs() < 1e-6 {
        v
    } else if n2.is_finite() && n2 > 0.0 {
        v / n2.sqrt()
    } else {
        Vector3::zeros()
    }
}

/// Reads the value of a field in the current record.
trait Source {
    fn get(&self, f: Field) -> f64;
}

/// Collects the decoded vertices, dropping non-finite ones.
struct Accum<'a> {
    plan: &'a VertexPlan,
    /// True when no colour channel is a float: colours are converted as read.
    direct_colour: bool,
    points: Vec<Point3>,
    colors: Vec<[u8; 3]>,
    /// Raw float-channel colours, scaled in `finish` once their range is known.
    raw_colors: Vec<[f32; 3]>,
    normals: Vec<Vector3>,
    labels: Vec<u32>,
    dropped: usize,
    /// True when `points` may hold non-finite points (bulk decode): `finish`
    /// removes them, with their attributes.
    unfiltered: bool,
}

#[inline(always)]
fn point_of<S: Source>(plan: &VertexPlan, src: &S) -> Point3 {
    let [fx, fy, fz] = plan.xyz;
    Point3::new(src.get(fx) as f32, src.get(fy) as f32, src.get(fz) as f32)
}

#[inline(always)]
fn colour_of<S: Source>(c: [Field; 3], src: &S) -> [u8; 3] {
    // Written out: `[_; 3]::map` does not always inline here.
    [
        int_colour(src.get(c[0]), c[0].ty),
        int_colour(src.get(c[1]), c[1].ty),
        int_colour(src.get(c[2]), c[2].ty),
    ]
}

#[inline(always)]
fn raw_colour_of<S: Source>(c: [Field; 3], src: &S) -> [f32; 3] {
    let raw = |f: Field| {
        let v = src.get(f);
        if f.ty.is_float() {
            v as f32
        } else {
            int_colour(v, f.ty) as f32
        }
    };
    [raw(c[0]), raw(c[1]), raw(c[2])]
}

#[inline(always)]
fn normal_of<S: Source>(n: [Field; 3], src: &S) -> Vector3 {
    unit_or_zero(Vector3::new(
        src.get(n[0]) as f32,
        src.get(n[1]) as f32,
        src.get(n[2]) as f32,
    ))
}

#[inline(always)]
fn label_of<S: Source>(l: Field, src: &S) -> u32 {
    let v = src.get(l);
    // Negative labels (e.g. -1, "none") become 0, as in the PCD reader.
    if v.is_finite() && v >= 0.0 {
        v as u32
    } else {
        0
    }
}

fn is_finite_point(p: &Point3) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

/// Keeps the entries of `v` whose `keep` flag is set.
fn retain_by<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
    if v.is_empty() {
        return;
    }
    let mut k = keep.iter();
    v.retain(|_| *k.next().unwrap_or(&true));
}

impl<'a> Accum<'a> {
    fn new(plan: &'a VertexPlan, capacity: usize) -> Self {
        let cap = |on: bool| if on { capacity } else { 0 };
        let direct_colour = plan
            .color
            .is_none_or(|c| c.iter().all(|f| !f.ty.is_float()));
        Accum {
            plan,
            direct_colour,
            points: Vec::with_capacity(capacity),
            colors: Vec::with_capacity(cap(plan.color.is_some() && direct_colour)),
            raw_colors: Vec::with_capacity(cap(plan.color.is_some() && !direct_colour)),
            normals: Vec::with_capacity(cap(plan.normal.is_some())),
            labels: Vec::with_capacity(cap(plan.label.is_some())),
            dropped: 0,
            unfiltered: false,
        }
    }

    #[inline(always)]
    fn push<S: Source>(&mut self, src: &S) {
        let p = point_of(self.plan, src);
        if !is_finite_point(&p) {
            self.dropped += 1;
            return;
        }
        self.points.push(p);
        if let Some(c) = self.plan.color {
            if self.direct_colour {
                self.colors.push(colour_of(c, src));
            } else {
                self.raw_colors.push(raw_colour_of(c, src));
            }
        }
        if let Some(n) = self.plan.normal {
            self.normals.push(normal_of(n, src));
        }
        if let Some(l) = self.plan.label {
            self.labels.push(label_of(l, src));
        }
    }

    /// Decodes fixed-stride records `recs` (a whole number of `stride`-byte records)
    /// in parallel, one attribute at a time, each written in place at the end of its
    /// vector. Element-wise, so the result is the same for any thread count.
    /// Non-finite points are kept for `finish` to remove.
    fn extend_fixed<const BE: bool>(&mut self, recs: &[u8], stride: usize) {
        let plan = self.plan;
        let rows = || recs.par_chunks_exact(stride).with_min_len(4096);
        self.points
            .par_extend(rows().map(|r| point_of(plan, &Fixed::<BE>(r))));
        if let Some(c) = plan.color {
            if self.direct_colour {
                self.colors
                    .par_extend(rows().map(|r| colour_of(c, &Fixed::<BE>(r))));
            } else {
                self.raw_colors
                    .par_extend(rows().map(|r| raw_colour_of(c, &Fixed::<BE>(r))));
            }
        }
        if let Some(n) = plan.normal {
            self.normals
                .par_extend(rows().map(|r| normal_of(n, &Fixed::<BE>(r))));
        }
        if let Some(l) = plan.label {
            self.labels
                .par_extend(rows().map(|r| label_of(l, &Fixed::<BE>(r))));
        }
        self.unfiltered = true;
    }

    /// Removes non-finite points left by `extend_fixed`, with their attributes.
    fn drop_invalid(&mut self) {
        if !self.unfiltered || self.points.par_iter().all(is_finite_point) {
            return;
        }
        let keep: Vec<bool> = self.points.iter().map(is_finite_point).collect();
        let before = self.points.len();
        retain_by(&mut self.points, &keep);
        retain_by(&mut self.colors, &keep);
        retain_by(&mut self.raw_colors, &keep);
        retain_by(&mut self.normals, &keep);
        retain_by(&mut self.labels, &keep);
        self.dropped += before - self.points.len();
    }

    fn finish(mut self, path: &Path, declared: usize) -> PointCloud {
        self.drop_invalid();
        if let (Some(chan), false) = (self.plan.color, self.direct_colour) {
            // Float colours are 0-1 by convention; a few writers use 0-255. Decide
            // from the data: any float channel above 1 means the 0-255 scale.
            let float_max = self
                .raw_colors
                .iter()
                .flat_map(|c| (0..3).filter(|&k| chan[k].ty.is_float()).map(move |k| c[k]))
                .fold(0.0f32, |m, v| if v > m { v } else { m });
            let factor = chan.map(|f| {
                if f.ty.is_float() && float_max <= 1.0 {
                    255.0
                } else {
                    1.0
                }
            });
            // `as u8` saturates and maps NaN to 0.
            self.colors = self
                .raw_colors
                .iter()
                .map(|c| [0, 1, 2].map(|k| (c[k] * factor[k] + 0.5) as u8))
                .collect();
        }
        PointCloud {
            points: self.points,
            colors: self.plan.color.map(|_| self.colors),
            normals: self.plan.normal.map(|_| self.normals),
            labels: self.plan.label.map(|_| self.labels),
            layout: Layout::Unorganised,
            sensor_origin: None,
            provenance: Provenance {
                path: path.to_path_buf(),
                format: SourceFormat::Ply,
                declared,
                invalid_dropped: self.dropped,
            },
        }
    }
}

/// A fixed-stride binary record.
struct Fixed<'a, const BE: bool>(&'a [u8]);

impl<const BE: bool> Source for Fixed<'_, BE> {
    #[inline(always)]
    fn get(&self, f: Field) -> f64 {
        read_scalar::<BE>(self.0, f.offset, f.ty)
    }
}

/// A binary record with lists: property start offsets found by walking it.
struct Walked<'a, const BE: bool> {
    rec: &'a [u8],
    starts: &'a [usize],
}

impl<const BE: bool> Source for Walked<'_, BE> {
    #[inline(always)]
    fn get(&self, f: Field) -> f64 {
        read_scalar::<BE>(self.rec, self.starts[f.index], f.ty)
    }
}

/// An ascii record's values, one per property (lists hold their count).
struct Values<'a>(&'a [f64]);

impl Source for Values<'_> {
    #[inline(always)]
    fn get(&self, f: Field) -> f64 {
        self.0[f.index]
    }
}

#[inline(always)]
fn read_scalar<const BE: bool>(b: &[u8], off: usize, ty: Scalar) -> f64 {
    macro_rules! get {
        ($t:ty, $n:expr) => {{
            let mut a = [0u8; $n];
            a.copy_from_slice(&b[off..off + $n]);
            (if BE {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            }) as f64
        }};
    }
    match ty {
        Scalar::I8 => b[off] as i8 as f64,
        Scalar::U8 => b[off] as f64,
        Scalar::I16 => get!(i16, 2),
        Scalar::U16 => get!(u16, 2),
        Scalar::I32 => get!(i32, 4),
        Scalar::U32 => get!(u32, 4),
        Scalar::F32 => get!(f32, 4),
        Scalar::F64 => get!(f64, 8),
    }
}

/// Reads a list count as an element count.
#[inline]
fn list_len<const BE: bool>(b: &[u8], off: usize, ty: Scalar) -> Option<usize> {
    let v = read_scalar::<BE>(b, off, ty);
    (v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64).then_some(v as usize)
}

fn truncated(path: &Path, what: &str, declared: usize, got: usize) -> Error {
    Error::format(
        path,
        format!(
            "header declares {declared} {what} but the body ends after {got} (truncated file?)"
        ),
    )
}

fn plural(el: &ElementSpec) -> String {
    match el.name.as_str() {
        "vertex" => "vertices".into(),
        "face" => "faces".into(),
        n => format!("'{n}' elements"),
    }
}

/// Walks one binary record with list properties from `pos`; fills `starts` with the
/// byte offset of each property and returns the offset after the record.
#[inline]
fn walk_record<const BE: bool>(
    body: &[u8],
    mut pos: usize,
    el: &ElementSpec,
    starts: &mut Vec<usize>,
) -> Option<usize> {
    starts.clear();
    for p in &el.props {
        starts.push(pos);
        match p.kind {
            PropKind::Scalar(s) => pos = pos.checked_add(s.size())?,
            PropKind::List { count, item } => {
                if pos + count.size() > body.len() {
                    return None;
                }
                let n = list_len::<BE>(body, pos, count)?;
                pos = pos
                    .checked_add(count.size())?
                    .checked_add(n.checked_mul(item.size())?)?;
            }
        }
        if pos > body.len() {
            return None;
        }
    }
    Some(pos)
}

fn decode_binary<const BE: bool>(
    header: &PlyHeader,
    body: &[u8],
    vi: usize,
    plan: &VertexPlan,
    path: &Path,
) -> Result<PointCloud> {
    let mut pos = 0usize;
    let mut starts = Vec::new();
    // Skip the elements before the vertices.
    for el in &header.elements[..vi] {
        if let Some(stride) = el.fixed_stride() {
            let need = el
                .count
                .checked_mul(stride)
                .and_then(|n| n.checked_add(pos))
                .filter(|&end| end <= body.len());
            match need {
                Some(end) => pos = end,
                None => {
                    let got = (body.len() - pos) / stride.max(1);
                    return Err(truncated(path, &plural(el), el.count, got));
                }
            }
        } else {
            for i in 0..el.count {
                pos = walk_record::<BE>(body, pos, el, &mut starts)
                    .ok_or_else(|| truncated(path, &plural(el), el.count, i))?;
            }
        }
    }
    let el = &header.elements[vi];
    let n = el.count;
    let rest = &body[pos..];
    if let Some(stride) = el.fixed_stride() {
        let need = n.checked_mul(stride);
        if need.is_none_or(|need| need > rest.len()) {
            let got = rest.len().checked_div(stride).unwrap_or(0);
            return Err(truncated(path, "vertices", n, got));
        }
        // Everything the header declares after the vertices must be there too.
        check_rest::<BE>(header, body, vi + 1, pos + n * stride, path)?;
        let mut acc = Accum::new(plan, n);
        if stride == 0 {
            // Unreachable in practice: x, y and z take bytes.
            return Ok(acc.finish(path, n));
        }
        acc.extend_fixed::<BE>(&rest[..n * stride], stride);
        Ok(acc.finish(path, n))
    } else {
        // Records with lists: walk each one. Cap the reservation by what the bytes
        // could hold so a lying header cannot make us allocate gigabytes.
        let min_stride = el
            .props
            .iter()
            .map(|p| match p.kind {
                PropKind::Scalar(s) => s.size(),
                PropKind::List { count, .. } => count.size(),
            })
            .sum::<usize>()
            .max(1);
        let mut acc = Accum::new(plan, n.min(rest.len() / min_stride));
        let mut at = 0usize;
        for i in 0..n {
            let next = walk_record::<BE>(rest, at, el, &mut starts)
                .ok_or_else(|| truncated(path, "vertices", n, i))?;
            let rec = &rest[..next];
            acc.push(&Walked::<BE> {
                rec,
                starts: &starts,
            });
            at = next;
        }
        check_rest::<BE>(header, body, vi + 1, pos + at, path)?;
        Ok(acc.finish(path, n))
    }
}

/// Checks that the elements from `first` on (those after the vertices) are all in
/// `body` from byte `pos`: a header declaring 4 billion faces the file does not hold
/// is an error, not silently accepted. Records with lists are walked (each takes at
/// least one byte, so the walk is bounded by the file).
fn check_rest<const BE: bool>(
    header: &PlyHeader,
    body: &[u8],
    first: usize,
    mut pos: usize,
    path: &Path,
) -> Result<()> {
    let mut starts = Vec::new();
    for el in &header.elements[first..] {
        let left = body.len().saturating_sub(pos);
        if let Some(stride) = el.fixed_stride() {
            match el.count.checked_mul(stride).filter(|&b| b <= left) {
                Some(b) => pos += b,
                None => {
                    let got = left.checked_div(stride).unwrap_or(0);
                    return Err(truncated(path, &plural(el), el.count, got));
                }
            }
        } else {
            for i in 0..el.count {
                pos = walk_record::<BE>(body, pos, el, &mut starts)
                    .ok_or_else(|| truncated(path, &plural(el), el.count, i))?;
            }
        }
    }
    Ok(())
}

/// Whitespace-separated tokens of an ascii body, one element per line.
struct Tokens<'a> {
    body: &'a [u8],
    pos: usize,
}

/// Why a token was not there.
enum Missing {
    /// The body ended.
    End,
    /// The line ended (the element has fewer values than the header declares).
    Line,
}

impl<'a> Tokens<'a> {
    /// The next token; with `same_line`, only if it is on the current line.
    #[inline]
    fn next(&mut self, same_line: bool) -> std::result::Result<&'a [u8], Missing> {
        let b = self.body;
        let mut i = self.pos;
        while i < b.len() && b[i].is_ascii_whitespace() {
            if same_line && b[i] == b'\n' {
                self.pos = i;
                return Err(Missing::Line);
            }
            i += 1;
        }
        if i == b.len() {
            self.pos = i;
            return Err(Missing::End);
        }
        let start = i;
        while i < b.len() && !b[i].is_ascii_whitespace() {
            i += 1;
        }
        self.pos = i;
        Ok(&b[start..i])
    }

    /// True when only blanks remain on the current line.
    fn line_done(&mut self) -> bool {
        let b = self.body;
        while self.pos < b.len() && b[self.pos].is_ascii_whitespace() && b[self.pos] != b'\n' {
            self.pos += 1;
        }
        self.pos == b.len() || b[self.pos] == b'\n'
    }
}

fn parse_number(tok: &[u8]) -> Option<f64> {
    std::str::from_utf8(tok).ok()?.parse::<f64>().ok()
}

/// True when an ascii value `v` is a value of type `ty`: integers whole and in
/// range (an `int8` of 1.52 or a `uchar` of 300 is not), floats within their range
/// (NaN and inf allowed: such points are dropped as invalid).
pub(super) fn fits(v: f64, ty: Scalar) -> bool {
    let int = |lo: f64, hi: f64| v.fract() == 0.0 && (lo..=hi).contains(&v);
    match ty {
        Scalar::I8 => int(i8::MIN as f64, i8::MAX as f64),
        Scalar::U8 => int(0.0, u8::MAX as f64),
        Scalar::I16 => int(i16::MIN as f64, i16::MAX as f64),
        Scalar::U16 => int(0.0, u16::MAX as f64),
        Scalar::I32 => int(i32::MIN as f64, i32::MAX as f64),
        Scalar::U32 => int(0.0, u32::MAX as f64),
        Scalar::F32 => !v.is_finite() || (v as f32).is_finite(),
        Scalar::F64 => true,
    }
}

fn decode_ascii(
    header: &PlyHeader,
    body: &[u8],
    vi: usize,
    plan: &VertexPlan,
    path: &Path,
) -> Result<PointCloud> {
    let mut toks = Tokens { body, pos: 0 };
    let bad = |el: &ElementSpec, i: usize, prop: &str, tok: &[u8]| {
        Error::format(
            path,
            format!(
                "{} {i}: cannot read '{}' as a number (property '{prop}')",
                el.name,
                crate::error::escape_bytes(tok, 40)
            ),
        )
    };
    let misfit = |el: &ElementSpec, i: usize, prop: &str, tok: &[u8], ty: Scalar| {
        Error::format(
            path,
            format!(
                "{} {i}: '{}' is not a value of type {} (property '{prop}')",
                el.name,
                crate::error::escape_bytes(tok, 40),
                ty.name()
            ),
        )
    };
    let missing = |el: &ElementSpec, i: usize, m: Missing| match m {
        Missing::End => truncated(path, &plural(el), el.count, i),
        Missing::Line => Error::format(
            path,
            format!(
                "{} {i}: the line has fewer values than the header's {} properties",
                el.name,
                el.props.len()
            ),
        ),
    };
    let mut values: Vec<f64> = Vec::new();
    let mut cloud = None;
    // Every element, the ones after the vertices too: what the header declares must
    // be in the file.
    for (ei, el) in header.elements.iter().enumerate() {
        let is_vertex = ei == vi;
        if el.props.is_empty() {
            // An element with no properties takes no tokens, whatever its count.
            continue;
        }
        let mut acc = is_vertex.then(|| Accum::new(plan, el.count.min(body.len() / 6)));
        for i in 0..el.count {
            values.clear();
            let mut first = true;
            for p in &el.props {
                let tok = toks.next(!first).map_err(|m| missing(el, i, m))?;
                first = false;
                let v = parse_number(tok).ok_or_else(|| bad(el, i, &p.name, tok))?;
                let ty = match p.kind {
                    PropKind::Scalar(t) => t,
                    PropKind::List { count, .. } => count,
                };
                if !fits(v, ty) {
                    return Err(misfit(el, i, &p.name, tok, ty));
                }
                values.push(v);
                if let PropKind::List { item, .. } = p.kind {
                    for _ in 0..v as u64 {
                        let t = toks.next(true).map_err(|m| missing(el, i, m))?;
                        let x = parse_number(t).ok_or_else(|| bad(el, i, &p.name, t))?;
                        if !fits(x, item) {
                            return Err(misfit(el, i, &p.name, t, item));
                        }
                    }
                }
            }
            if !toks.line_done() {
                return Err(Error::format(
                    path,
                    format!(
                        "{} {i}: the line has more values than the header's {} properties",
                        el.name,
                        el.props.len()
                    ),
                ));
            }
            if let Some(acc) = acc.as_mut() {
                acc.push(&Values(&values));
            }
        }
        if let Some(acc) = acc {
            cloud = Some(acc.finish(path, el.count));
        }
    }
    cloud.ok_or_else(|| Error::format(path, "PLY vertex element has no properties"))
}

/// Bytes read per step when streaming a binary body (rounded down to whole records).
const STREAM_CHUNK: usize = 4 << 20;

/// Streams the vertex element of a binary body whose records up to the vertices are
/// all fixed-size, reading `src` (positioned at the body, `body_len` bytes long) in
/// ~4 MiB steps into two reused buffers instead of holding the whole file: while one
/// chunk is decoded in parallel the next is read, and no file-sized buffer has to be
/// paged in. Returns `None`, having read nothing, when the file is not of that kind
/// or is short of bytes (the caller then reads it whole, which reports the exact
/// problem).
pub(super) fn decode_stream(
    header: &PlyHeader,
    src: &mut (dyn Read + Send),
    body_len: u64,
    path: &Path,
) -> Result<Option<PointCloud>> {
    if header.encoding == BodyEncoding::Ascii {
        return Ok(None);
    }
    let Some(vi) = header.elements.iter().position(|e| e.name == "vertex") else {
        return Ok(None);
    };
    let mut skip = 0usize;
    for el in &header.elements[..vi] {
        match el.fixed_stride().and_then(|s| s.checked_mul(el.count)) {
            Some(b) => match skip.checked_add(b) {
                Some(t) => skip = t,
                None => return Ok(None),
            },
            None => return Ok(None),
        }
    }
    let el = &header.elements[vi];
    let n = el.count;
    let Some(stride) = el.fixed_stride().filter(|&s| s > 0) else {
        return Ok(None);
    };
    // What follows the vertices must be fixed-size records too, all in the file
    // (else the whole-file path walks them and reports what is missing).
    let mut after = 0usize;
    for el in &header.elements[vi + 1..] {
        match el
            .fixed_stride()
            .and_then(|s| s.checked_mul(el.count))
            .and_then(|b| after.checked_add(b))
        {
            Some(t) => after = t,
            None => return Ok(None),
        }
    }
    let fits = n
        .checked_mul(stride)
        .and_then(|b| b.checked_add(skip))
        .and_then(|b| b.checked_add(after))
        .is_some_and(|need| need as u64 <= body_len);
    if !fits {
        return Ok(None);
    }
    let plan = VertexPlan::new(el, path)?;
    match header.encoding {
        BodyEncoding::BigEndian => stream_fixed::<true>(src, skip, n, stride, &plan, path),
        _ => stream_fixed::<false>(src, skip, n, stride, &plan, path),
    }
    .map(Some)
}

fn stream_fixed<const BE: bool>(
    src: &mut (dyn Read + Send),
    skip: usize,
    n: usize,
    stride: usize,
    plan: &VertexPlan,
    path: &Path,
) -> Result<PointCloud> {
    let io = |e: std::io::Error| Error::io(path, e);
    std::io::copy(&mut src.take(skip as u64), &mut std::io::sink()).map_err(io)?;
    let per_chunk = (STREAM_CHUNK / stride).max(1);
    let chunk_bytes = per_chunk.min(n) * stride;
    let mut read_chunk = |buf: &mut Vec<u8>, done: usize| -> Result<usize> {
        let k = per_chunk.min(n - done);
        buf.resize(k * stride, 0);
        src.read_exact(buf).map_err(|e| {
            if e.kind() == std::io::ErrorKind::UnexpectedEof {
                // The file shrank while we read it.
                truncated(path, "vertices", n, done)
            } else {
                io(e)
            }
        })?;
        Ok(k)
    };
    let mut acc = Accum::new(plan, n);
    let mut cur = Vec::with_capacity(chunk_bytes);
    let mut next = Vec::with_capacity(chunk_bytes);
    let mut done = 0usize;
    let mut k = if n > 0 { read_chunk(&mut cur, 0)? } else { 0 };
    while k > 0 {
        let after = done + k;
        // Decode this chunk (in parallel) while the next one is read.
        let (_, got) = rayon::join(
            || acc.extend_fixed::<BE>(&cur, stride),
            || {
                if after < n {
                    read_chunk(&mut next, after)
                } else {
                    Ok(0)
                }
            },
        );
        done = after;
        k = got?;
        std::mem::swap(&mut cur, &mut next);
    }
    Ok(acc.finish(path, n))
}

/// Decodes the vertex element of a PLY body.
pub(super) fn decode_vertices(header: &PlyHeader, bytes: &[u8], path: &Path) -> Result<PointCloud> {
    let Some(vi) = header.elements.iter().position(|e| e.name == "vertex") else {
        let names: Vec<&str> = header.elements.iter().map(|e| e.name.as_str()).collect();
        return Err(Error::format(
            path,
            format!(
                "PLY file has no 'vertex' element (elements: {})",
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ),
        ));
    };
    let plan = VertexPlan::new(&header.elements[vi], path)?;
    let body = &bytes[header.body_offset..];
    match header.encoding {
        BodyEncoding::Ascii => decode_ascii(header, body, vi, &plan, path),
        BodyEncoding::LittleEndian => decode_binary::<false>(header, body, vi, &plan, path),
        BodyEncoding::BigEndian => decode_binary::<true>(header, body, vi, &plan, path),
    }
}
