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

impl Intrinsics {
    /// Reads intrinsics from JSON `{"fx","fy","cx","cy","depth_scale"}` (all required)
    /// or from a PCL grabber XML (its `<depth>` section: `focal_length_x/y`,
    /// `principal_point_x/y`, `z_multiplication_factor`).
    pub fn read(path: &Path) -> Result<Intrinsics> {
        let bytes = crate::input_file::read_regular_file(path, crate::input_file::MAX_TEXT_BYTES)?;
        Intrinsics::parse(&bytes, path)
    }

    /// Parses intrinsics text (JSON or grabber XML); `name` is used in errors.
    pub fn parse(bytes: &[u8], name: &Path) -> Result<Intrinsics> {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| Error::format(name, "intrinsics file is not text (invalid UTF-8)"))?;
        let trimmed = text.trim_start_matches('\u{feff}').trim_start();
        let intr = if trimmed.is_empty() {
            return Err(Error::format(name, "empty intrinsics file"));
        } else if trimmed.starts_with('{') {
            serde_json::from_str::<Intrinsics>(trimmed).map_err(|e| {
                Error::format(
                    name,
                    format!(
                        "intrinsics JSON: {e} (expected {{\"fx\", \"fy\", \"cx\", \"cy\", \"depth_scale\"}})"
                    ),
                )
            })?
        } else if trimmed.starts_with('<') {
            parse_grabber_xml(trimmed, name)?
        } else {
            return Err(Error::format(
                name,
                "intrinsics file is neither JSON (starting with '{') nor XML (starting with '<')",
            ));
        };
        intr.validate(name)?;
        Ok(intr)
    }

    fn validate(&self, name: &Path) -> Result<()> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !(pos(self.fx) && pos(self.fy)) {
            return Err(Error::content(
                name,
                format!(
                    "focal lengths must be positive (fx = {}, fy = {})",
                    self.fx, self.fy
                ),
            ));
        }
        if !(self.cx.is_finite() && self.cy.is_finite()) {
            return Err(Error::content(name, "principal point is not finite"));
        }
        if !pos(self.depth_scale) {
            return Err(Error::content(
                name,
                format!(
                    "depth_scale must be positive metres per unit (got {})",
                    self.depth_scale
                ),
            ));
        }
        Ok(())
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

fn parse_grabber_xml(xml: &str, name: &Path) -> Result<Intrinsics> {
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
    Ok(Intrinsics {
        fx: num("focal_length_x")?,
        fy: num("focal_length_y")?,
        cx: num("principal_point_x")?,
        cy: num("principal_point_y")?,
        depth_scale: num("z_multiplication_factor")?,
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

/// Decodes an 8-bit colour PNG (gray, gray+alpha, RGB, RGBA, palette; 16-bit is
/// reduced to 8).
fn decode_color(bytes: &[u8], path: &Path) -> Result<Image<[u8; 3]>> {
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
pub fn read_rgbd(depth: &Path, intrinsics: &Path, color: Option<&Path>) -> Result<PointCloud> {
    let intr = Intrinsics::read(intrinsics)?;
    read_rgbd_with(depth, &intr, color)
}

/// [`read_rgbd`] with intrinsics already in hand.
pub fn read_rgbd_with(depth: &Path, intr: &Intrinsics, color: Option<&Path>) -> Result<PointCloud> {
    intr.validate(depth)?;
    let d = decode_depth(&read_file(depth)?, depth)?;
    let c = match color {
        Some(cp) => {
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
            Some(c)
        }
        None => None,
    };
    Ok(back_project(&d, intr, c.as_ref(), depth))
}

fn back_project(
    d: &Image<u16>,
    intr: &Intrinsics,
    c: Option<&Image<[u8; 3]>>,
    path: &Path,
) -> PointCloud {
    let (w, h) = (d.width as usize, d.height as usize);
    let mut points = Vec::with_capacity(w * h);
    let mut pixels = Vec::with_capacity(w * h);
    let mut colors = c.map(|_| Vec::with_capacity(w * h));
    let (ifx, ify) = (1.0 / intr.fx, 1.0 / intr.fy);
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            let raw = d.pixels[i];
            if raw == 0 {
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
    let dropped = w * h - points.len();
    PointCloud {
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
    }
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
        let e = Intrinsics::parse(
            br#"{"fx": 1, "fy": 1, "cx": 0, "cy": 0}"#,
            Path::new("i.json"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("depth_scale"), "{e}");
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
        assert!(e.contains("positive"), "{e}");
    }
}
