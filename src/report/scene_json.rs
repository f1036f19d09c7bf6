//! The scene fields every result file shares, with the names SPEC 6 fixes for
//! `arrangement.json`: `canonical_from_sensor`, `floor` and `surfaces`.

use crate::math::row_major;
use crate::scene::{Frame, Furniture, Surface, SurfaceKind};
use crate::Scene;

/// `canonical_from_sensor`, `floor` and `surfaces`: flatten this into a result file.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct SceneFields {
    /// Maps scan coordinates to the canonical frame (z up, floor z = 0): 4x4, row-major.
    pub canonical_from_sensor: [f64; 16],
    /// The floor, as the sensor saw it.
    pub floor: FloorJson,
    /// Support surfaces, canonical frame.
    pub surfaces: Vec<SurfaceJson>,
}

/// `floor` {`normal_sensor`, `sensor_height`} (SPEC 6), plus what decided it.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct FloorJson {
    /// Up (the floor normal) in sensor coordinates, unit.
    pub normal_sensor: [f64; 3],
    /// Height of the sensor origin above the floor, metres.
    pub sensor_height: f64,
}

/// One support surface: `id`, `kind`, `height`, `area`, `polygon` (SPEC 6), plus
/// headroom and support facts.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
pub struct SurfaceJson {
    /// Index in the scene's surface list.
    pub id: usize,
    /// Height class (`floor`, `seat`, `low_table`, `table`, `shelf`, `high_shelf`), as
    /// the paper's methods read it.
    pub kind: SurfaceKind,
    /// What it most likely is, from geometry (`bed`, `sofa`, `counter`, `cabinet_top`,
    /// or the height class's own); an addition to the paper.
    #[serde(default = "unknown_furniture")]
    pub furniture: Furniture,
    /// How sure `furniture` is, 0-1.
    #[serde(default)]
    pub furniture_confidence: f64,
    /// Height above the floor, metres.
    pub height: f64,
    /// Area, m².
    pub area: f64,
    /// Outline in canonical (x, y), metres, counter-clockwise.
    pub polygon: Vec<[f64; 2]>,
    /// Free space above the surface's cells.
    pub headroom: HeadroomJson,
    /// Scan points on the surface.
    pub support_points: usize,
}

/// `furniture` of a scene file written before it existed: the table's.
fn unknown_furniture() -> Furniture {
    Furniture::Table
}

/// Free space above a surface's cells, metres.
#[derive(
    Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
pub struct HeadroomJson {
    /// Smallest finite headroom (`null` when nothing was seen above any cell).
    pub min: Option<f64>,
    /// Lower median over all cells (`null` when more than half the cells are open).
    pub median: Option<f64>,
    /// Share of cells with nothing seen above them (unbounded headroom), 0-1.
    pub open_share: f64,
}

/// Rounds to 0.1 mm / 1e-4 so files stay readable and diff well.
fn r4(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

impl HeadroomJson {
    /// Summarises the headroom of a surface's masked cells.
    pub fn of(surface: &Surface) -> Self {
        let g = &surface.grid;
        let cells: Vec<f32> = g
            .mask
            .iter()
            .zip(&g.headroom)
            .filter(|(m, _)| **m)
            .map(|(_, h)| *h)
            .collect();
        let mut sorted = cells.clone();
        sorted.sort_by(f32::total_cmp);
        let open = cells.iter().filter(|h| !h.is_finite()).count();
        let finite = |h: &f32| h.is_finite().then(|| r4(*h as f64));
        HeadroomJson {
            min: sorted.first().and_then(finite),
            median: sorted
                .get(sorted.len().saturating_sub(1) / 2)
                .and_then(finite),
            open_share: if cells.is_empty() {
                0.0
            } else {
                r4(open as f64 / cells.len() as f64)
            },
        }
    }
}

impl FloorJson {
    /// From a scene's frame.
    pub fn of(frame: &Frame) -> Self {
        let n = frame.normal_sensor;
        FloorJson {
            normal_sensor: [n.x as f64, n.y as f64, n.z as f64].map(|v| (v * 1e6).round() / 1e6),
            sensor_height: r4(frame.sensor_height as f64),
        }
    }
}

impl SurfaceJson {
    /// From a scene's surface.
    pub fn of(s: &Surface) -> Self {
        SurfaceJson {
            id: s.id,
            kind: s.kind,
            furniture: s.furniture,
            furniture_confidence: r4(s.furniture_confidence as f64),
            height: r4(s.height as f64),
            area: r4(s.area as f64),
            polygon: s
                .polygon
                .iter()
                .map(|p| [r4(p[0] as f64), r4(p[1] as f64)])
                .collect(),
            headroom: HeadroomJson::of(s),
            support_points: s.support_points,
        }
    }
}

impl SceneFields {
    /// The shared fields of a perceived scene.
    pub fn of(scene: &Scene) -> Self {
        SceneFields {
            canonical_from_sensor: row_major(&scene.frame.canonical_from_sensor.to_homogeneous())
                .map(|v| (v * 1e9).round() / 1e9),
            floor: FloorJson::of(&scene.frame),
            surfaces: scene.surfaces.iter().map(SurfaceJson::of).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Point2;
    use crate::scene::SurfaceGrid;

    fn surface(headroom: Vec<f32>, mask: Vec<bool>) -> Surface {
        let n = mask.len();
        Surface {
            id: 3,
            kind: SurfaceKind::Table,
            furniture: crate::scene::Furniture::Table,
            furniture_confidence: 0.55,
            height: 0.7412345,
            area: 0.5,
            grid: SurfaceGrid {
                origin: Point2::new(0.0, 0.0),
                cell: 0.03,
                nx: n,
                ny: 1,
                observed: vec![0.7412345; n],
                mask,
                headroom,
            },
            polygon: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.5]],
            support_points: 10,
        }
    }

    #[test]
    fn headroom_summary_counts_only_masked_cells() {
        let s = surface(
            vec![0.5, f32::INFINITY, 0.2, 0.05, f32::INFINITY],
            vec![true, true, true, false, true],
        );
        let h = HeadroomJson::of(&s);
        assert_eq!(h.min, Some(0.2));
        assert_eq!(
            h.median,
            Some(0.5),
            "two of four open: the lower median is finite"
        );
        assert!((h.open_share - 0.5).abs() < 1e-9);
        let s = surface(vec![0.5, 0.1, 0.3, f32::INFINITY], vec![true; 4]);
        assert_eq!(HeadroomJson::of(&s).median, Some(0.3));
        let s = surface(vec![0.5, f32::INFINITY, f32::INFINITY], vec![true; 3]);
        assert_eq!(HeadroomJson::of(&s).median, None, "most cells open");
    }

    #[test]
    fn surface_json_uses_the_spec_field_names() {
        let v = serde_json::to_value(SurfaceJson::of(&surface(vec![1.0], vec![true]))).unwrap();
        for key in ["id", "kind", "height", "area", "polygon"] {
            assert!(v.get(key).is_some(), "missing {key}");
        }
        assert_eq!(v["kind"], "table");
        assert_eq!(v["height"], 0.7412);
        assert_eq!(v["polygon"][2], serde_json::json!([1.0, 0.5]));
    }
}
