//! Intrinsics files in the conventions people have: Open3D's PinholeCameraIntrinsic
//! JSON, the flat JSON place-cloud writes, and the ROS/TUM `camera_info` YAML (a
//! small hand parser of its flat subset). The PCL grabber XML is read in `rgbd.rs`.

use crate::{Error, Result};
use serde_json::Value;
use std::path::Path;

/// What an intrinsics file says, before the depth scale is settled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFile {
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Image width and height, pixels, when the file gives them.
    pub size: Option<[u32; 2]>,
    /// Metres per depth unit, when the file gives one (the flat JSON's `depth_scale`,
    /// the grabber XML's `z_multiplication_factor`).
    pub metres_per_unit: Option<f64>,
}

/// A JSON intrinsics file: Open3D's `{"width", "height", "intrinsic_matrix": [9,
/// column-major]}`, or `{"fx", "fy", "cx", "cy"[, "depth_scale"][, "width",
/// "height"]}` with `depth_scale` in metres per depth unit.
pub(super) fn parse_json(text: &str, name: &Path) -> Result<CameraFile> {
    let v: Value = serde_json::from_str(text)
        .map_err(|e| Error::format(name, format!("intrinsics JSON: {e}")))?;
    let Some(obj) = v.as_object() else {
        return Err(Error::format(name, "intrinsics JSON is not an object"));
    };
    let num = |key: &str| -> Result<Option<f64>> {
        match obj.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(x) => x.as_f64().map(Some).ok_or_else(|| {
                Error::format(name, format!("intrinsics JSON: '{key}' is not a number"))
            }),
        }
    };
    let size = match (num("width")?, num("height")?) {
        (Some(w), Some(h)) => Some([pixels(w, "width", name)?, pixels(h, "height", name)?]),
        (None, None) => None,
        _ => {
            return Err(Error::format(
                name,
                "intrinsics JSON gives only one of 'width' and 'height'",
            ))
        }
    };
    let metres_per_unit = num("depth_scale")?;
    if let Some(m) = obj.get("intrinsic_matrix") {
        // Open3D: Eigen's column-major 3x3, so [fx, 0, 0, s, fy, 0, cx, cy, 1].
        let k = nine_numbers(m, name, "intrinsic_matrix")?;
        return Ok(CameraFile {
            size,
            metres_per_unit,
            ..from_k(&column_to_row(&k), name, "intrinsic_matrix")?
        });
    }
    let need = |key: &str| -> Result<f64> {
        num(key)?.ok_or_else(|| {
            Error::format(
                name,
                format!(
                    "intrinsics JSON: missing field '{key}' (expected Open3D's {{\"width\", \"height\", \
                     \"intrinsic_matrix\"}} or {{\"fx\", \"fy\", \"cx\", \"cy\", \"depth_scale\"}})"
                ),
            )
        })
    };
    Ok(CameraFile {
        fx: need("fx")?,
        fy: need("fy")?,
        cx: need("cx")?,
        cy: need("cy")?,
        size,
        metres_per_unit,
    })
}

fn pixels(v: f64, key: &str, name: &Path) -> Result<u32> {
    if v.fract() == 0.0 && (0.0..=1.0e6).contains(&v) {
        Ok(v as u32)
    } else {
        Err(Error::format(
            name,
            format!("'{key}' {v} is not a whole number of pixels"),
        ))
    }
}

fn nine_numbers(v: &Value, name: &Path, key: &str) -> Result<[f64; 9]> {
    let bad = || Error::format(name, format!("'{key}' must be a list of 9 numbers"));
    let arr = v.as_array().ok_or_else(bad)?;
    if arr.len() != 9 {
        return Err(bad());
    }
    let mut k = [0.0; 9];
    for (o, x) in k.iter_mut().zip(arr) {
        *o = x.as_f64().ok_or_else(bad)?;
    }
    Ok(k)
}

fn column_to_row(k: &[f64; 9]) -> [f64; 9] {
    [k[0], k[3], k[6], k[1], k[4], k[7], k[2], k[5], k[8]]
}

/// A row-major pinhole K `[fx, s, cx; 0, fy, cy; 0, 0, 1]`; a skew or a last row
/// other than (0, 0, 1) is refused (1e-9 tolerance).
fn from_k(k: &[f64; 9], name: &Path, key: &str) -> Result<CameraFile> {
    let off = [k[1], k[3], k[6], k[7]];
    if off.iter().any(|v| v.abs() > 1e-9) || (k[8] - 1.0).abs() > 1e-9 {
        return Err(Error::content(
            name,
            format!(
                "'{key}' is not a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1] (row-major here: {k:?}); \
                 skew and other forms are not supported"
            ),
        ));
    }
    Ok(CameraFile {
        fx: k[0],
        fy: k[4],
        cx: k[2],
        cy: k[5],
        size: None,
        metres_per_unit: None,
    })
}

/// One `key: value` of the YAML, with the keys of the block it sits in.
#[derive(Debug)]
struct YamlEntry {
    /// `parent.key` for an indented key, else `key`.
    key: String,
    value: String,
    line: usize,
}

/// The flat subset of YAML that `camera_info` files use: `key: value` lines, one
/// level of indented blocks (`camera_matrix:` then `  data: [...]`), flow lists that
/// may span lines, `#` comments, and OpenCV's `%YAML` header and `!!opencv-matrix` tag.
fn yaml_entries(text: &str, name: &Path) -> Result<Vec<YamlEntry>> {
    let mut out: Vec<YamlEntry> = Vec::new();
    let mut parent: Option<String> = None;
    let mut open: Option<usize> = None; // index of an entry whose `[` is not closed
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        let line = match raw.find('#') {
            Some(i) => &raw[..i],
            None => raw,
        };
        if let Some(i) = open {
            out[i].value.push(' ');
            out[i].value.push_str(line.trim());
            if line.contains(']') {
                open = None;
            }
            continue;
        }
        let t = line.trim();
        if t.is_empty() || t.starts_with('%') || t == "---" {
            continue;
        }
        let indented = line.starts_with(' ') || line.starts_with('\t');
        let Some((key, value)) = t.split_once(':') else {
            return Err(Error::format(
                name,
                format!("camera_info YAML line {line_no}: expected 'key: value', got '{t}'"),
            ));
        };
        let key = key.trim().trim_matches('"').to_string();
        let value = value.trim().trim_start_matches("!!opencv-matrix").trim();
        if !indented {
            parent = value.is_empty().then(|| key.clone());
        }
        let full = match (&parent, indented) {
            (Some(p), true) => format!("{p}.{key}"),
            _ => key,
        };
        if value.starts_with('[') && !value.contains(']') {
            open = Some(out.len());
        }
        out.push(YamlEntry {
            key: full,
            value: value.to_string(),
            line: line_no,
        });
    }
    if let Some(i) = open {
        return Err(Error::format(
            name,
            format!(
                "camera_info YAML line {}: list '[' is never closed",
                out[i].line
            ),
        ));
    }
    Ok(out)
}

/// A ROS/TUM `camera_info` YAML: `image_width`, `image_height` and
/// `camera_matrix: {rows: 3, cols: 3, data: [9, row-major]}` (camera_calibration's
/// file), or the message's own `width`, `height`, `K: [9]` (ROS 2: `k`). An optional
/// `depth_scale` is metres per depth unit, as in the JSON.
pub(super) fn parse_yaml(text: &str, name: &Path) -> Result<CameraFile> {
    let entries = yaml_entries(text, name)?;
    let find = |keys: &[&str]| entries.iter().find(|e| keys.contains(&e.key.as_str()));
    let number = |e: &YamlEntry| -> Result<f64> {
        e.value.trim_matches('"').parse::<f64>().map_err(|_| {
            Error::format(
                name,
                format!(
                    "camera_info YAML line {}: {} '{}' is not a number",
                    e.line, e.key, e.value
                ),
            )
        })
    };
    let k_entry = find(&["camera_matrix.data", "K", "k"]).ok_or_else(|| {
        Error::format(
            name,
            "camera_info YAML has no camera_matrix: {data: [...]} and no K: [...] (9 numbers, row-major)",
        )
    })?;
    let inner = k_entry
        .value
        .trim()
        .strip_prefix('[')
        .and_then(|v| v.strip_suffix(']'))
        .ok_or_else(|| {
            Error::format(
                name,
                format!(
                    "camera_info YAML line {}: {} must be a list [..] of 9 numbers",
                    k_entry.line, k_entry.key
                ),
            )
        })?;
    let vals: Vec<f64> = inner
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            Error::format(
                name,
                format!(
                    "camera_info YAML line {}: {} holds a value that is not a number",
                    k_entry.line, k_entry.key
                ),
            )
        })?;
    let k: [f64; 9] = vals.as_slice().try_into().map_err(|_| {
        Error::format(
            name,
            format!(
                "camera_info YAML line {}: {} has {} numbers; a 3x3 matrix has 9",
                k_entry.line,
                k_entry.key,
                vals.len()
            ),
        )
    })?;
    let width = find(&["image_width", "width"]).map(number).transpose()?;
    let height = find(&["image_height", "height"]).map(number).transpose()?;
    let size = match (width, height) {
        (Some(w), Some(h)) => Some([
            pixels(w, "image_width", name)?,
            pixels(h, "image_height", name)?,
        ]),
        _ => None,
    };
    let metres_per_unit = find(&["depth_scale"]).map(number).transpose()?;
    Ok(CameraFile {
        size,
        metres_per_unit,
        ..from_k(&k, name, &k_entry.key)?
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open3d_json_is_column_major() {
        let j = r#"{"width": 640, "height": 480, "intrinsic_matrix": [525.0, 0, 0, 0, 526.0, 0, 319.5, 239.5, 1]}"#;
        let c = parse_json(j, Path::new("cam.json")).unwrap();
        assert_eq!((c.fx, c.fy, c.cx, c.cy), (525.0, 526.0, 319.5, 239.5));
        assert_eq!(c.size, Some([640, 480]));
        assert_eq!(c.metres_per_unit, None);
        // Row-major by mistake: cx lands in the last row.
        let j = r#"{"width": 640, "height": 480, "intrinsic_matrix": [525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]}"#;
        let e = parse_json(j, Path::new("cam.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cam.json") && e.contains("not a pinhole"), "{e}");
        let e = parse_json(r#"{"width": 640}"#, Path::new("cam.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("only one of"), "{e}");
    }

    #[test]
    fn ros_camera_info_yaml_both_spellings() {
        let y = "image_width: 640\nimage_height: 480\ncamera_name: kinect # a comment\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [525.0, 0.0, 319.5,\n         0.0, 525.0, 239.5, 0.0, 0.0, 1.0]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n";
        let c = parse_yaml(y, Path::new("cam.yaml")).unwrap();
        assert_eq!((c.fx, c.fy, c.cx, c.cy), (525.0, 525.0, 319.5, 239.5));
        assert_eq!(c.size, Some([640, 480]));
        let y = "height: 480\nwidth: 640\nK: [517.3, 0, 318.6, 0, 516.5, 255.3, 0, 0, 1]\n";
        let c = parse_yaml(y, Path::new("tum.yaml")).unwrap();
        assert_eq!((c.fx, c.fy, c.cx, c.cy), (517.3, 516.5, 318.6, 255.3));
        let e = parse_yaml("K: [1, 2, 3]\n", Path::new("tum.yaml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("tum.yaml") && e.contains("line 1") && e.contains("3 numbers"),
            "{e}"
        );
        let e = parse_yaml("K: [1, 0, 3,\n", Path::new("tum.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("never closed"), "{e}");
    }
}
