//! Objects already in the scene (`--existing`): an `arrangement.json` from an earlier
//! run, or a JSON list of objects in the scan's or the canonical frame.

use crate::math::{Point3, Rigid, Vector3};
use crate::objects::{Catalogue, Category};
use crate::placement::PlacedObject;
use crate::report::ARRANGEMENT_FORMAT;
use crate::{Error, Result};
use std::path::Path;

/// Objects already in the scene, canonical frame.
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
        let nums = |key: &str, n: usize| -> Option<Vec<f64>> {
            let a = o.get(key)?.as_array()?;
            let v: Vec<f64> = a.iter().filter_map(|x| x.as_f64()).collect();
            (v.len() == n && v.iter().all(|x| x.is_finite())).then_some(v)
        };
        let size = match nums("size", 3) {
            Some(s) if s.iter().all(|&x| x > 0.0 && x <= 10.0) => {
                Vector3::new(s[0] as f32, s[1] as f32, s[2] as f32)
            }
            Some(_) => return Err(at("\"size\" must be three sizes in (0, 10] m")),
            None => catalogue.size(category),
        };
        let (position, yaw) = if frame == "arrangement" {
            let m = nums("pose_sensor", 16).ok_or_else(|| at("no 4x4 \"pose_sensor\""))?;
            let p = canonical_from_sensor * nalgebra::Point3::new(m[3], m[7], m[11]);
            let x = canonical_from_sensor * nalgebra::Vector3::new(m[0], m[4], m[8]);
            (
                Point3::new(p.x as f32, p.y as f32, p.z as f32),
                x.y.atan2(x.x) as f32,
            )
        } else {
            let p = nums("position", 3).ok_or_else(|| at("\"position\" must be [x, y, z]"))?;
            let yaw = o.get("yaw").and_then(|y| y.as_f64()).unwrap_or(0.0);
            if !yaw.is_finite() {
                return Err(at("\"yaw\" must be a finite number of radians"));
            }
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
