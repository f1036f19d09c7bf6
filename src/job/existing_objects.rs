//! Objects already in the scene (`--existing`): an `arrangement.json` from an earlier
//! run, or a JSON list of objects in the scan's or the canonical frame.

use crate::math::{Point3, Rigid, Vector3};
use crate::objects::{Catalogue, Category};
use crate::placement::PlacedObject;
use crate::report::ARRANGEMENT_FORMAT;
use crate::{Error, Result};
use std::path::Path;

/// Largest object side accepted, m.
const MAX_SIZE_M: f64 = 10.0;
/// Farthest an object may be from the scan's origin, m (a room is far smaller).
const MAX_DISTANCE_M: f64 = 1000.0;
/// Largest |yaw| accepted, rad (a few turns; more is a unit mistake).
const MAX_YAW_RAD: f64 = 100.0;

/// `v` as exactly `n` finite numbers, or what is wrong with it.
fn numbers(v: &serde_json::Value, n: usize) -> std::result::Result<Vec<f64>, String> {
    let a = v
        .as_array()
        .ok_or_else(|| format!("must be a list of {n} numbers, not {v}"))?;
    if a.len() != n {
        return Err(format!("must have {n} numbers, not {}", a.len()));
    }
    a.iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("[{i}] must be a finite number, not {x}"))
        })
        .collect()
}

/// Whether a position (m) is within [`MAX_DISTANCE_M`] of the origin.
fn check_position(p: &[f64]) -> std::result::Result<(), String> {
    if p.iter().any(|x| x.abs() > MAX_DISTANCE_M) {
        return Err(format!(
            "{p:?} is more than {MAX_DISTANCE_M} m from the scan's origin: not a position in metres"
        ));
    }
    Ok(())
}

/// Objects already in the scene, canonical frame. Every field is checked: an error
/// names the file, the object (`objects[k]`) and the field.
pub fn read_existing(
    path: &Path,
    canonical_from_sensor: &Rigid,
    catalogue: &Catalogue,
) -> Result<Vec<PlacedObject>> {
    let bad = |msg: String| Error::format(path, msg);
    let text = crate::input_file::read_text_file(path, crate::input_file::MAX_TEXT_BYTES)?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let is_arrangement = v.get("format").and_then(|f| f.as_str()) == Some(ARRANGEMENT_FORMAT);
    let frame = if is_arrangement {
        "arrangement"
    } else {
        v.get("frame").and_then(|f| f.as_str()).unwrap_or("scan")
    };
    if !matches!(frame, "scan" | "canonical" | "arrangement") {
        return Err(bad(format!(
            "\"frame\" must be \"scan\" or \"canonical\", not \"{frame}\""
        )));
    }
    let list = v
        .get("objects")
        .and_then(|o| o.as_array())
        .ok_or_else(|| bad("no \"objects\" list".into()))?;
    let mut out: Vec<PlacedObject> = Vec::new();
    for (k, o) in list.iter().enumerate() {
        let at = |msg: &str| bad(format!("objects[{k}]: {msg}"));
        if is_arrangement && o.get("placed").and_then(|p| p.as_bool()) != Some(true) {
            continue;
        }
        let name = o
            .get("category")
            .and_then(|c| c.as_str())
            .ok_or_else(|| at("no \"category\""))?;
        let category = Category::parse(name).map_err(|e| at(&e.to_string()))?;
        let size = match o.get("size") {
            None => catalogue.size(category),
            Some(v) => {
                let s = numbers(v, 3).map_err(|m| at(&format!("\"size\" {m}")))?;
                if !s.iter().all(|&x| x > 0.0 && x <= MAX_SIZE_M) {
                    return Err(at(&format!(
                        "\"size\" must be three sizes in (0, {MAX_SIZE_M}] m, not {s:?}"
                    )));
                }
                Vector3::new(s[0] as f32, s[1] as f32, s[2] as f32)
            }
        };
        let (position, yaw) = if frame == "arrangement" {
            let m = o
                .get("pose_sensor")
                .ok_or_else(|| at("no 4x4 \"pose_sensor\""))
                .and_then(|v| numbers(v, 16).map_err(|m| at(&format!("\"pose_sensor\" {m}"))))?;
            check_position(&[m[3], m[7], m[11]])
                .map_err(|m| at(&format!("\"pose_sensor\" {m}")))?;
            let p = canonical_from_sensor * nalgebra::Point3::new(m[3], m[7], m[11]);
            let x = canonical_from_sensor * nalgebra::Vector3::new(m[0], m[4], m[8]);
            if x.xy().norm() < 1e-6 {
                return Err(at(
                    "\"pose_sensor\" has no horizontal x axis: not a yaw rotation",
                ));
            }
            (
                Point3::new(p.x as f32, p.y as f32, p.z as f32),
                x.y.atan2(x.x) as f32,
            )
        } else {
            let p = o
                .get("position")
                .ok_or_else(|| at("no \"position\": give [x, y, z] in metres"))
                .and_then(|v| numbers(v, 3).map_err(|m| at(&format!("\"position\" {m}"))))?;
            check_position(&p).map_err(|m| at(&format!("\"position\" {m}")))?;
            let yaw = match o.get("yaw") {
                None => return Err(at("no \"yaw\": give the front's angle in radians")),
                Some(v) => v.as_f64().filter(|y| y.is_finite() && y.abs() <= MAX_YAW_RAD),
            }
            .ok_or_else(|| {
                at(&format!(
                    "\"yaw\" must be a number of radians in [-{MAX_YAW_RAD}, {MAX_YAW_RAD}], not {}",
                    o["yaw"]
                ))
            })?;
            if frame == "canonical" {
                (
                    Point3::new(p[0] as f32, p[1] as f32, p[2] as f32),
                    yaw as f32,
                )
            } else {
                let q = canonical_from_sensor * nalgebra::Point3::new(p[0], p[1], p[2]);
                // A scan-frame yaw is about the scan's up; map the front direction.
                let f = canonical_from_sensor * nalgebra::Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
                (
                    Point3::new(q.x as f32, q.y as f32, q.z as f32),
                    (-f.x).atan2(f.y) as f32,
                )
            }
        };
        let instance = out.iter().filter(|g| g.category == category).count();
        out.push(PlacedObject {
            category,
            instance,
            position,
            yaw,
            size,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(json: &str) -> Result<Vec<PlacedObject>> {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("given.json");
        std::fs::write(&p, json).unwrap();
        read_existing(&p, &Rigid::identity(), &Catalogue::default())
    }

    fn object(fields: &str) -> String {
        format!(r#"{{"frame": "canonical", "objects": [{{"category": "laptop", {fields}}}]}}"#)
    }

    #[test]
    fn a_good_object_reads() {
        let v = read(&object(r#""position": [1, 2, 0.75], "yaw": 0.5"#)).unwrap();
        assert_eq!(v.len(), 1);
        assert!((v[0].yaw - 0.5).abs() < 1e-6 && (v[0].position.z - 0.75).abs() < 1e-6);
        let v = read(&object(
            r#""position": [1, 2, 0.75], "yaw": 0, "size": [0.3, 0.2, 0.1]"#,
        ))
        .unwrap();
        assert!((v[0].size.x - 0.3).abs() < 1e-6);
    }

    #[test]
    fn every_bad_field_is_an_error_naming_the_file_and_the_field() {
        let cases = [
            (r#""position": [1, 2, 0.75], "yaw": "NaN""#, "\"yaw\""),
            (r#""position": [1, 2, 0.75], "yaw": "abc""#, "\"yaw\""),
            (r#""position": [1, 2, 0.75]"#, "no \"yaw\""),
            (r#""position": [1, 2, 0.75], "yaw": 1e300"#, "\"yaw\""),
            (r#""position": [1e30, 2, 0.75], "yaw": 0"#, "\"position\""),
            (
                r#""position": [1, "x", 0.75], "yaw": 0"#,
                "\"position\" [1]",
            ),
            (
                r#""position": [1, 2], "yaw": 0"#,
                "\"position\" must have 3",
            ),
            (r#""yaw": 0"#, "no \"position\""),
            (
                r#""position": [1, 2, 0.75], "yaw": 0, "size": [0.3, 0, 0.1]"#,
                "\"size\"",
            ),
            (
                r#""position": [1, 2, 0.75], "yaw": 0, "size": [0.3, 0.2]"#,
                "\"size\"",
            ),
            (
                r#""position": [1, 2, 0.75], "yaw": 0, "size": "big""#,
                "\"size\"",
            ),
            (
                r#""position": [1, 2, 0.75], "yaw": 0, "size": [1e30, 1, 1]"#,
                "\"size\"",
            ),
        ];
        for (fields, needle) in cases {
            let e = read(&object(fields)).unwrap_err().to_string();
            assert!(e.contains("given.json: objects[0]: "), "{fields}: {e}");
            assert!(e.contains(needle), "{fields}: '{needle}' not in {e}");
        }
        // An arrangement.json's pose far away is refused as well.
        let mut m = [0.0; 16];
        m[0] = 1.0;
        m[5] = 1.0;
        m[10] = 1.0;
        m[15] = 1.0;
        m[3] = 1e30;
        let arr = format!(
            r#"{{"format": "{ARRANGEMENT_FORMAT}", "objects": [{{"category": "laptop", "placed": true, "pose_sensor": {m:?}}}]}}"#
        );
        let e = read(&arr).unwrap_err().to_string();
        assert!(e.contains("objects[0]: \"pose_sensor\""), "{e}");
    }
}
