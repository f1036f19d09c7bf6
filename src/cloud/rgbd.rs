//! RGB-D frames: a 16-bit depth PNG, intrinsics (JSON or PCL grabber XML), optional
//! colour, back-projected to an organised cloud in the camera frame (SPEC 3.1).
//!
//! Convention (checked against the PCL grabber's own `.pcd` of the same frames, see
//! `tests/readers.rs`): pixel `(u, v)` (column, row, integer, top-left pixel is
//! `(0, 0)`) with depth value `d` gives `z = d * depth_scale`,
//! `x = (u - cx) z / fx`, `y = (v - cy) z / fy`: x right, y down, z forward. A zero
//! depth means "no reading" and is dropped and counted. On the three grabber frames
//! this reproduces the grabber's `.pcd` exactly: the same 271k valid pixels, largest
//! distance 1.8e-7 m (f32 rounding), identical colours; no half-pixel shift of the
//! principal point and no depth offset.

use super::{Layout, PointCloud, Provenance, SourceFormat};
use crate::math::Point3;
use crate::{Error, Result};
use std::path::Path;

/// Pinhole intrinsics and the depth scale (metres per depth unit).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Intrinsics {
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Metres per depth unit (0.001 for millimetre PNGs).
    pub depth_scale: f64,
}

/// Smallest and largest plausible focal length, pixels (any real camera is inside).
const FOCAL_RANGE_PX: (f64, f64) = (1.0, 1.0e6);
/// Largest plausible metres per depth unit (1 m per unit; Open3D's 1000 units per
/// metre written here would be 1000 m per unit).
const MAX_METRES_PER_UNIT: f64 = 1.0;

/// Open3D's default `depth_scale`: depth units per metre (millimetre PNGs).
pub const DEFAULT_UNITS_PER_METRE: f64 = 1000.0;
/// Open3D's default `depth_trunc` of `RGBDImage.create_from_color_and_depth`, metres:
/// depths at or beyond it are dropped.
pub const DEFAULT_DEPTH_TRUNC_M: f64 = 3.0;

/// How raw depth values become metres: Open3D's `depth_scale` and `depth_trunc`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthSettings {
    /// Depth units per metre (Open3D's meaning; 1000 for millimetre PNGs). `None`: the
    /// intrinsics file's own scale, else [`DEFAULT_UNITS_PER_METRE`].
    pub units_per_metre: Option<f64>,
    /// Depths at or beyond this many metres are dropped (default 3.0, as Open3D).
    pub trunc: f64,
}

impl Default for DepthSettings {
    fn default() -> Self {
        DepthSettings {
            units_per_metre: None,
            trunc: DEFAULT_DEPTH_TRUNC_M,
        }
    }
}

impl DepthSettings {
    /// Checks the values: a positive finite scale and a positive truncation.
    pub fn validate(&self) -> Result<()> {
        if let Some(s) = self.units_per_metre {
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::invalid(
                    "depth-scale",
                    format!("{s}: must be positive depth units per metre (1000 for millimetres)"),
                ));
            }
        }
        if self.trunc.is_nan() || self.trunc <= 0.0 {
            return Err(Error::invalid(
                "depth-trunc",
                format!("{}: must be a positive distance in metres", self.trunc),
            ));
        }
        Ok(())
    }
}

pub use super::intrinsics_files::CameraFile;

impl CameraFile {
    /// Reads an intrinsics file: Open3D's PinholeCameraIntrinsic JSON, the flat JSON
    /// `{"fx","fy","cx","cy"[,"depth_scale"]}`, a ROS/TUM `camera_info` YAML or a PCL
    /// grabber XML. Validated: see [`CameraFile::parse`].
    pub fn read(path: &Path) -> Result<CameraFile> {
        let bytes = crate::input_file::read_regular_file(path, crate::input_file::MAX_TEXT_BYTES)?;
        CameraFile::parse(&bytes, path)
    }

    /// Parses intrinsics text; `name` is used in errors. The focal lengths must be
    /// 1 to 1e6 pixels, the principal point finite (and inside the image when the
    /// file gives its size), a depth scale positive and at most 1 m per unit.
    pub fn parse(bytes: &[u8], name: &Path) -> Result<CameraFile> {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| Error::format(name, "intrinsics file is not text (invalid UTF-8)"))?;
        let trimmed = text.trim_start_matches('\u{feff}').trim_start();
        let cam = if trimmed.is_empty() {
            return Err(Error::format(name, "empty intrinsics file"));
        } else if trimmed.starts_with('{') {
            super::intrinsics_files::parse_json(trimmed, name)?
        } else if trimmed.starts_with('<') {
            parse_grabber_xml(trimmed, name)?
        } else if trimmed.contains(':') {
            super::intrinsics_files::parse_yaml(trimmed, name)?
        } else {
            return Err(Error::format(
                name,
                "intrinsics file is neither JSON ('{'), camera_info YAML ('key: value') nor grabber XML ('<')",
            ));
        };
        cam.validate(name)?;
        Ok(cam)
    }

    fn validate(&self, name: &Path) -> Result<()> {
        let (lo, hi) = FOCAL_RANGE_PX;
        let focal_ok = |v: f64| v.is_finite() && (lo..=hi).contains(&v);
        if !(focal_ok(self.fx) && focal_ok(self.fy)) {
            return Err(Error::content(
                name,
                format!(
                    "implausible focal lengths fx = {}, fy = {} (pixels; a camera has {lo} to {hi:e})",
                    self.fx, self.fy
                ),
            ));
        }
        if !(self.cx.is_finite() && self.cy.is_finite()) {
            return Err(Error::content(name, "principal point is not finite"));
        }
        if let Some([w, h]) = self.size {
            if w == 0 || h == 0 {
                return Err(Error::content(name, format!("image size {w}x{h} is empty")));
            }
            self.check_size(name, w, h)?;
        }
        if let Some(s) = self.metres_per_unit {
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::content(
                    name,
                    format!("depth_scale must be positive metres per depth unit (got {s})"),
                ));
            }
            if s > MAX_METRES_PER_UNIT {
                return Err(Error::content(
                    name,
                    format!(
                        "depth_scale {s} here means metres per depth unit, and {s} m per unit is no depth camera; \
                         if it is Open3D's depth units per metre, remove depth_scale from this file and pass \
                         --depth-scale {s} (or write depth_scale: {})",
                        1.0 / s
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The principal point lies inside a `w x h` image and the field of view is under
    /// ~175 degrees (fx >= w / 25).
    fn check_size(&self, name: &Path, w: u32, h: u32) -> Result<()> {
        let (wf, hf) = (w as f64, h as f64);
        if !((0.0..=wf).contains(&self.cx) && (0.0..=hf).contains(&self.cy)) {
            return Err(Error::content(
                name,
                format!(
                    "principal point ({}, {}) lies outside the {w}x{h} image",
                    self.cx, self.cy
                ),
            ));
        }
        if self.fx < wf / 25.0 || self.fy < hf / 25.0 {
            return Err(Error::content(
                name,
                format!(
                    "focal lengths fx = {}, fy = {} are implausibly short for a {w}x{h} image",
                    self.fx, self.fy
                ),
            ));
        }
        Ok(())
    }

    /// The intrinsics with the depth scale settled: `--depth-scale` (units per metre)
    /// if given, else the file's own (metres per unit), else 1000 units per metre.
    /// Both given and disagreeing (by more than 1e-6 relative) is an error naming
    /// `name`.
    pub fn resolve(&self, depth: &DepthSettings, name: &Path) -> Result<Intrinsics> {
        depth.validate()?;
        let metres_per_unit = match (depth.units_per_metre, self.metres_per_unit) {
            (Some(upm), Some(mpu)) => {
                if ((1.0 / upm) - mpu).abs() > 1e-6 * mpu {
                    return Err(Error::content(
                        name,
                        format!(
                            "depth_scale {mpu} (metres per unit) disagrees with --depth-scale {upm} \
                             (units per metre, i.e. {} m per unit); give one of them",
                            1.0 / upm
                        ),
                    ));
                }
                mpu
            }
            (Some(upm), None) => 1.0 / upm,
            (None, Some(mpu)) => mpu,
            (None, None) => 1.0 / DEFAULT_UNITS_PER_METRE,
        };
        Ok(Intrinsics {
            fx: self.fx,
            fy: self.fy,
            cx: self.cx,
            cy: self.cy,
            depth_scale: metres_per_unit,
        })
    }
}

impl Intrinsics {
    /// Reads intrinsics from any file [`CameraFile::read`] takes; the depth scale is
    /// the file's own, else 1000 units per metre.
    pub fn read(path: &Path) -> Result<Intrinsics> {
        CameraFile::read(path)?.resolve(&DepthSettings::default(), path)
    }

    /// Parses intrinsics text (see [`CameraFile::parse`]); `name` is used in errors.
    pub fn parse(bytes: &[u8], name: &Path) -> Result<Intrinsics> {
        CameraFile::parse(bytes, name)?.resolve(&DepthSettings::default(), name)
    }

    fn validate(&self, name: &Path) -> Result<()> {
        CameraFile {
            fx: self.fx,
            fy: self.fy,
            cx: self.cx,
            cy: self.cy,
            size: None,
            metres_per_unit: Some(self.depth_scale),
        }
        .validate(name)
    }
}

/// The text between `<tag>` and `</tag>`, if present.
fn xml_element<'a>(xml: &'a str, tag: &str) -> Option<&'a str> {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    let start = xml.find(&open)? + open.len();
    let end = xml[start..].find(&close)? + start;
    Some(&xml[start..end])
}

fn parse_grabber_xml(xml: &str, name: &Path) -> Result<CameraFile> {
    // PCL's ImageGrabber writes an <rgb> and a <depth> section; depth is what we need.
    let section = xml_element(xml, "depth").unwrap_or(xml);
    let num = |tag: &str| -> Result<f64> {
        let s = xml_element(section, tag).ok_or_else(|| {
            Error::format(
                name,
                format!("grabber XML has no <{tag}> in its <depth> section"),
            )
        })?;
        s.trim().parse::<f64>().map_err(|_| {
            Error::format(
                name,
                format!("grabber XML <{tag}> is not a number: '{}'", s.trim()),
            )
        })
    };
    Ok(CameraFile {
        fx: num("focal_length_x")?,
        fy: num("focal_length_y")?,
        cx: num("principal_point_x")?,
        cy: num("principal_point_y")?,
        size: None,
        metres_per_unit: Some(num("z_multiplication_factor")?),
    })
}

/// A decoded image: `width x height` pixels, row-major.
struct Image<T> {
    width: u32,
    height: u32,
    pixels: Vec<T>,
}

fn png_reader(
    bytes: &[u8],
    path: &Path,
    what: &str,
) -> Result<png::Reader<std::io::Cursor<Vec<u8>>>> {
    if bytes.is_empty() {
        return Err(Error::format(path, format!("empty {what} PNG (0 bytes)")));
    }
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes.to_vec()));
    if what == "colour" {
        dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    }
    dec.read_info()
        .map_err(|e| Error::format(path, format!("not a readable {what} PNG: {e}")))
}

fn decode_frame(
    reader: &mut png::Reader<std::io::Cursor<Vec<u8>>>,
    path: &Path,
    what: &str,
) -> Result<(Vec<u8>, png::OutputInfo)> {
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| Error::format(path, format!("{what} PNG is too large to decode")))?;
    let mut buf = vec![0u8; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| Error::format(path, format!("{what} PNG data is corrupt: {e}")))?;
    buf.truncate(info.buffer_size());
    Ok((buf, info))
}

/// Decodes a 16-bit single-channel depth PNG.
fn decode_depth(bytes: &[u8], path: &Path) -> Result<Image<u16>> {
    let mut reader = png_reader(bytes, path, "depth")?;
    let (ct, bd) = reader.output_color_type();
    if ct != png::ColorType::Grayscale || bd != png::BitDepth::Sixteen {
        return Err(Error::format(
            path,
            format!("depth PNG is {ct:?} {bd:?}-bit; expected 16-bit grayscale (one depth value per pixel)"),
        ));
    }
    let (buf, info) = decode_frame(&mut reader, path, "depth")?;
    let (w, h) = (info.width, info.height);
    let row = info.line_size;
    let mut pixels = Vec::with_capacity(w as usize * h as usize);
    for r in 0..h as usize {
        let line = &buf[r * row..r * row + 2 * w as usize];
        pixels.extend(
            line.chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]])),
        );
    }
    Ok(Image {
        width: w,
        height: h,
        pixels,
    })
}

/// Decodes a colour image: JPEG (by its first bytes) or PNG.
fn decode_color(bytes: &[u8], path: &Path) -> Result<Image<[u8; 3]>> {
    if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        decode_jpeg(bytes, path)
    } else {
        decode_color_png(bytes, path)
    }
}

/// Decodes a baseline or progressive JPEG to 8-bit RGB (zune-jpeg; grey and CMYK are
/// converted by the decoder).
fn decode_jpeg(bytes: &[u8], path: &Path) -> Result<Image<[u8; 3]>> {
    use zune_jpeg::zune_core::{
        bytestream::ZCursor, colorspace::ColorSpace, options::DecoderOptions,
    };
    let options = DecoderOptions::default().jpeg_set_out_colorspace(ColorSpace::RGB);
    let mut dec = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    let data = dec
        .decode()
        .map_err(|e| Error::format(path, format!("not a readable colour JPEG: {e:?}")))?;
    let (w, h) = dec
        .dimensions()
        .ok_or_else(|| Error::format(path, "colour JPEG has no image size"))?;
    if data.len() != w * h * 3 {
        return Err(Error::format(
            path,
            format!(
                "colour JPEG decoded to {} bytes, expected {w}x{h}x3",
                data.len()
            ),
        ));
    }
    Ok(Image {
        width: w as u32,
        height: h as u32,
        pixels: data.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
    })
}

/// Decodes an 8- or 16-bit colour PNG (gray, gray+alpha, RGB, RGBA, palette; 16-bit
/// is reduced to 8).
fn decode_color_png(bytes: &[u8], path: &Path) -> Result<Image<[u8; 3]>> {
    let mut reader = png_reader(bytes, path, "colour")?;
    let (buf, info) = decode_frame(&mut reader, path, "colour")?;
    let ch = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => {
            return Err(Error::format(path, "colour PNG palette was not expanded"))
        }
    };
    if info.bit_depth != png::BitDepth::Eight {
        return Err(Error::format(
            path,
            format!(
                "colour PNG has {:?}-bit samples; expected 8",
                info.bit_depth
            ),
        ));
    }
    let (w, h) = (info.width as usize, info.height as usize);
    let mut pixels = Vec::with_capacity(w * h);
    for r in 0..h {
        let line = &buf[r * info.line_size..r * info.line_size + ch * w];
        pixels.extend(line.chunks_exact(ch).map(|p| {
            if ch < 3 {
                [p[0]; 3]
            } else {
                [p[0], p[1], p[2]]
            }
        }));
    }
    Ok(Image {
        width: info.width,
        height: info.height,
        pixels,
    })
}

/// Largest PNG read, bytes (the decoder also caps an image at 64 MiB decoded).
const MAX_PNG_BYTES: u64 = 256 << 20;

fn read_file(path: &Path) -> Result<Vec<u8>> {
    // A regular file, checked before opening (FIFOs, devices and folders refused).
    crate::input_file::read_regular_file(path, MAX_PNG_BYTES)
}

/// Back-projects a depth PNG into an organised cloud in the camera frame (x right,
/// y down, z forward, metres), with colour from `color` when given (same size as the
/// depth image). Zero depths are dropped and counted; `sensor_origin` is the origin.
/// The depth scale is the intrinsics file's own (else 1000 units per metre), and depths
/// at or beyond 3 m are dropped, as Open3D's defaults: see [`read_rgbd_frame`].
pub fn read_rgbd(depth: &Path, intrinsics: &Path, color: Option<&Path>) -> Result<PointCloud> {
    read_rgbd_frame(depth, intrinsics, color, &DepthSettings::default())
}

/// [`read_rgbd`] with Open3D's `depth_scale` (units per metre) and `depth_trunc`
/// (metres) in `settings`. The intrinsics are checked against the depth image: the
/// file's image size (if it gives one) must match, and the principal point must lie
/// inside the image; errors name the intrinsics file.
pub fn read_rgbd_frame(
    depth: &Path,
    intrinsics: &Path,
    color: Option<&Path>,
    settings: &DepthSettings,
) -> Result<PointCloud> {
    let cam = CameraFile::read(intrinsics)?;
    let intr = cam.resolve(settings, intrinsics)?;
    let d = decode_depth(&read_file(depth)?, depth)?;
    match cam.size {
        Some([w, h]) if (w, h) != (d.width, d.height) => {
            return Err(Error::content(
                intrinsics,
                format!(
                    "intrinsics are for a {w}x{h} image but the depth image {} is {}x{}",
                    depth.display(),
                    d.width,
                    d.height
                ),
            ))
        }
        Some(_) => {}
        None => cam.check_size(intrinsics, d.width, d.height)?,
    }
    let c = read_matching_color(color, &d, depth)?;
    back_project(&d, &intr, settings.trunc, c.as_ref(), depth)
}

/// [`read_rgbd`] with intrinsics already in hand and no truncation.
pub fn read_rgbd_with(depth: &Path, intr: &Intrinsics, color: Option<&Path>) -> Result<PointCloud> {
    intr.validate(depth)?;
    let d = decode_depth(&read_file(depth)?, depth)?;
    let c = read_matching_color(color, &d, depth)?;
    back_project(&d, intr, f64::INFINITY, c.as_ref(), depth)
}

fn read_matching_color(
    color: Option<&Path>,
    d: &Image<u16>,
    depth: &Path,
) -> Result<Option<Image<[u8; 3]>>> {
    let Some(cp) = color else {
        return Ok(None);
    };
    let c = decode_color(&read_file(cp)?, cp)?;
    if (c.width, c.height) != (d.width, d.height) {
        return Err(Error::content(
            cp,
            format!(
                "colour image is {}x{} but the depth image {} is {}x{}; they must match pixel for pixel",
                c.width,
                c.height,
                depth.display(),
                d.width,
                d.height
            ),
        ));
    }
    Ok(Some(c))
}

/// Pinhole back-projection; a depth is dropped when zero, or when `raw / units per
/// metre` in f32 is at or beyond `trunc` metres (Open3D's `ConvertDepthToFloatImage`).
fn back_project(
    d: &Image<u16>,
    intr: &Intrinsics,
    trunc: f64,
    c: Option<&Image<[u8; 3]>>,
    path: &Path,
) -> Result<PointCloud> {
    let (w, h) = (d.width as usize, d.height as usize);
    let mut points = Vec::with_capacity(w * h);
    let mut pixels = Vec::with_capacity(w * h);
    let mut colors = c.map(|_| Vec::with_capacity(w * h));
    let (ifx, ify) = (1.0 / intr.fx, 1.0 / intr.fy);
    let units_per_metre = (1.0 / intr.depth_scale) as f32;
    let (mut truncated, mut deepest) = (0usize, 0u16);
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            let raw = d.pixels[i];
            if raw == 0 {
                continue;
            }
            if (raw as f32 / units_per_metre) as f64 >= trunc {
                truncated += 1;
                deepest = deepest.max(raw);
                continue;
            }
            let z = raw as f64 * intr.depth_scale;
            let x = (u as f64 - intr.cx) * z * ifx;
            let y = (v as f64 - intr.cy) * z * ify;
            points.push(Point3::new(x as f32, y as f32, z as f32));
            pixels.push(i as u32);
            if let (Some(out), Some(img)) = (colors.as_mut(), c) {
                out.push(img.pixels[i]);
            }
        }
    }
    if points.is_empty() && truncated > 0 {
        return Err(Error::content(
            path,
            format!(
                "every depth is at or beyond --depth-trunc {trunc} m ({truncated} pixels, the deepest \
                 raw value {deepest} = {:.1} m at {} depth units per metre): check --depth-scale \
                 (depth units per metre, 1000 for millimetre PNGs) or raise --depth-trunc",
                deepest as f64 * intr.depth_scale,
                1.0 / intr.depth_scale
            ),
        ));
    }
    let dropped = w * h - points.len();
    Ok(PointCloud {
        points,
        colors,
        normals: None,
        labels: None,
        layout: Layout::Organised {
            width: d.width,
            height: d.height,
            pixels,
        },
        sensor_origin: Some(Point3::origin()),
        provenance: Provenance {
            path: path.to_path_buf(),
            format: SourceFormat::Rgbd,
            declared: w * h,
            invalid_dropped: dropped,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_png(path: &Path, w: u32, h: u32, ct: png::ColorType, bd: png::BitDepth, data: &[u8]) {
        let f = std::fs::File::create(path).unwrap();
        let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w, h);
        enc.set_color(ct);
        enc.set_depth(bd);
        enc.write_header().unwrap().write_image_data(data).unwrap();
    }

    const INTR: Intrinsics = Intrinsics {
        fx: 2.0,
        fy: 4.0,
        cx: 1.0,
        cy: 0.5,
        depth_scale: 0.001,
    };

    #[test]
    fn back_projects_pinhole_and_drops_zero_depth() {
        let dir = tempfile::tempdir().unwrap();
        let dp = dir.path().join("d.png");
        // 3x2 depth image, millimetres, one zero.
        let depth: [u16; 6] = [1000, 0, 2000, 500, 1500, 3000];
        let bytes: Vec<u8> = depth.iter().flat_map(|v| v.to_be_bytes()).collect();
        write_png(
            &dp,
            3,
            2,
            png::ColorType::Grayscale,
            png::BitDepth::Sixteen,
            &bytes,
        );
        let cp = dir.path().join("c.png");
        let rgb: Vec<u8> = (0..18).collect();
        write_png(&cp, 3, 2, png::ColorType::Rgb, png::BitDepth::Eight, &rgb);
        let c = read_rgbd_with(&dp, &INTR, Some(&cp)).unwrap();
        assert_eq!(c.len(), 5);
        assert_eq!(c.provenance.invalid_dropped, 1);
        assert_eq!(c.sensor_origin, Some(Point3::origin()));
        let Layout::Organised {
            width,
            height,
            pixels,
        } = &c.layout
        else {
            panic!()
        };
        assert_eq!((*width, *height), (3, 2));
        assert_eq!(pixels, &vec![0, 2, 3, 4, 5]);
        // Pixel (u=2, v=0), depth 2 m: x = (2-1)*2/2 = 1, y = (0-0.5)*2/4 = -0.25.
        assert!((c.points[1] - Point3::new(1.0, -0.25, 2.0)).norm() < 1e-6);
        // Pixel (u=1, v=1), depth 1.5 m: x = 0, y = 0.5*1.5/4.
        assert!((c.points[3] - Point3::new(0.0, 0.1875, 1.5)).norm() < 1e-6);
        assert_eq!(c.colors.as_ref().unwrap()[1], [6, 7, 8]);
    }

    #[test]
    fn mismatched_colour_and_bad_depth_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let dp = dir.path().join("d.png");
        write_png(
            &dp,
            2,
            1,
            png::ColorType::Grayscale,
            png::BitDepth::Sixteen,
            &[0, 1, 0, 2],
        );
        let cp = dir.path().join("c.png");
        write_png(
            &cp,
            1,
            1,
            png::ColorType::Rgb,
            png::BitDepth::Eight,
            &[1, 2, 3],
        );
        let e = read_rgbd_with(&dp, &INTR, Some(&cp))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("c.png") && e.contains("1x1") && e.contains("2x1"),
            "{e}"
        );
        // An 8-bit image is not a depth image.
        let e = read_rgbd_with(&cp, &INTR, None).unwrap_err().to_string();
        assert!(e.contains("expected 16-bit grayscale"), "{e}");
        let empty = dir.path().join("empty.png");
        std::fs::write(&empty, b"").unwrap();
        let e = read_rgbd_with(&empty, &INTR, None).unwrap_err().to_string();
        assert!(e.contains("empty.png") && e.contains("0 bytes"), "{e}");
    }

    #[test]
    fn intrinsics_json_and_xml() {
        let j = br#"{"fx": 525, "fy": 526.5, "cx": 319.5, "cy": 239.5, "depth_scale": 0.0002}"#;
        let i = Intrinsics::parse(j, Path::new("i.json")).unwrap();
        assert_eq!(i.fy, 526.5);
        assert_eq!(i.depth_scale, 0.0002);
        // No depth scale in the file: Open3D's 1000 units per metre.
        let i = Intrinsics::parse(
            br#"{"fx": 1, "fy": 1, "cx": 0, "cy": 0}"#,
            Path::new("i.json"),
        )
        .unwrap();
        assert_eq!(i.depth_scale, 0.001);
        let x = b"<?xml version=\"1.0\"?>\n<rgb><focal_length_x>1</focal_length_x></rgb>\n<depth>\n<focal_length_x>525</focal_length_x>\n<focal_length_y>525</focal_length_y>\n<principal_point_x>320</principal_point_x>\n<principal_point_y>240</principal_point_y>\n<z_multiplication_factor>0.001</z_multiplication_factor>\n</depth>";
        let i = Intrinsics::parse(x, Path::new("g.xml")).unwrap();
        assert_eq!(
            i,
            Intrinsics {
                fx: 525.0,
                fy: 525.0,
                cx: 320.0,
                cy: 240.0,
                depth_scale: 0.001
            }
        );
        let e = Intrinsics::parse(b"<depth></depth>", Path::new("g.xml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("focal_length_x"), "{e}");
        let e = Intrinsics::parse(
            br#"{"fx": -1, "fy": 1, "cx": 0, "cy": 0, "depth_scale": 1}"#,
            Path::new("i.json"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("i.json") && e.contains("implausible focal"),
            "{e}"
        );
        let e = Intrinsics::parse(
            br#"{"fx": 1e-30, "fy": 525, "cx": 320, "cy": 240}"#,
            Path::new("i.json"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("i.json") && e.contains("fx = 0.000"), "{e}");
    }

    #[test]
    fn depth_scale_conventions_and_ambiguity() {
        let name = Path::new("cam.json");
        let open3d = CameraFile::parse(
            br#"{"width": 3, "height": 2, "intrinsic_matrix": [2, 0, 0, 0, 4, 0, 1, 0.5, 1]}"#,
            name,
        )
        .unwrap();
        let s = |upm| DepthSettings {
            units_per_metre: upm,
            trunc: 3.0,
        };
        assert_eq!(open3d.resolve(&s(None), name).unwrap().depth_scale, 0.001);
        assert_eq!(
            open3d.resolve(&s(Some(5000.0)), name).unwrap().depth_scale,
            0.0002
        );
        // The flat JSON's depth_scale is metres per unit; agreeing with the flag is fine.
        let flat = CameraFile::parse(
            br#"{"fx": 2, "fy": 4, "cx": 1, "cy": 0.5, "depth_scale": 0.001}"#,
            name,
        )
        .unwrap();
        assert_eq!(
            flat.resolve(&s(Some(1000.0)), name).unwrap().depth_scale,
            0.001
        );
        let e = flat
            .resolve(&s(Some(5000.0)), name)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cam.json") && e.contains("disagrees with --depth-scale 5000"),
            "{e}"
        );
        // Open3D's 1000 written into the flat JSON is refused, pointing at the flag.
        let e = CameraFile::parse(
            br#"{"fx": 2, "fy": 4, "cx": 1, "cy": 0.5, "depth_scale": 1000}"#,
            name,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("--depth-scale 1000") && e.contains("0.001"),
            "{e}"
        );
        let e = DepthSettings {
            units_per_metre: Some(0.0),
            trunc: 3.0,
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("depth-scale"), "{e}");
    }

    #[test]
    fn truncation_and_jpeg_colour() {
        let dir = tempfile::tempdir().unwrap();
        let dp = dir.path().join("d.png");
        // 3x2 depth, mm: 2999 kept, 3000 dropped (at the 3 m truncation), 0 no reading.
        let depth: [u16; 6] = [1000, 0, 2999, 3000, 4000, 500];
        let bytes: Vec<u8> = depth.iter().flat_map(|v| v.to_be_bytes()).collect();
        write_png(
            &dp,
            3,
            2,
            png::ColorType::Grayscale,
            png::BitDepth::Sixteen,
            &bytes,
        );
        let ip = dir.path().join("cam.json");
        std::fs::write(
            &ip,
            r#"{"width": 3, "height": 2, "intrinsic_matrix": [2, 0, 0, 0, 4, 0, 1, 0.5, 1]}"#,
        )
        .unwrap();
        let c = read_rgbd_frame(&dp, &ip, None, &DepthSettings::default()).unwrap();
        assert_eq!(c.len(), 3);
        assert_eq!(c.provenance.invalid_dropped, 3);
        let wide = DepthSettings {
            units_per_metre: None,
            trunc: 10.0,
        };
        assert_eq!(read_rgbd_frame(&dp, &ip, None, &wide).unwrap().len(), 5);
        // Depth units read as metres: every depth is beyond 3 m, and the flag is named.
        let metres = DepthSettings {
            units_per_metre: Some(1.0),
            trunc: 3.0,
        };
        let e = read_rgbd_frame(&dp, &ip, None, &metres)
            .unwrap_err()
            .to_string();
        assert!(e.contains("d.png") && e.contains("--depth-scale"), "{e}");
        // A 4x2 image does not match intrinsics for 3x2: the intrinsics file is named.
        let d4 = dir.path().join("d4.png");
        write_png(
            &d4,
            4,
            2,
            png::ColorType::Grayscale,
            png::BitDepth::Sixteen,
            &[0, 1].repeat(8),
        );
        let e = read_rgbd_frame(&d4, &ip, None, &DepthSettings::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cam.json") && e.contains("3x2") && e.contains("4x2"),
            "{e}"
        );
        // Without a size in the file, the principal point must lie in the image.
        let far = dir.path().join("far.json");
        std::fs::write(&far, r#"{"fx": 2, "fy": 4, "cx": 100, "cy": 0.5}"#).unwrap();
        let e = read_rgbd_frame(&dp, &far, None, &DepthSettings::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("far.json") && e.contains("outside the 3x2"),
            "{e}"
        );
        // A JPEG of the wrong size is refused by name; its decoder is reached.
        let e = decode_color(&[0xFF, 0xD8, 0xFF, 0xE0, 0, 0], Path::new("c.jpg"))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("c.jpg") && e.contains("JPEG"), "{e}");
    }
}
