//! The measured point spacing of a cloud: the median nearest-neighbour distance, so
//! grids and minimum supports can follow the density of the data (sparse fused
//! clouds at ~5 cm spacing, dense scans down-sampled to 2 cm).

use crate::cloud::KdTree;
use crate::math::Point3;

/// Points sampled (evenly strided) for the median.
const SAMPLES: usize = 4096;

/// Below this density nothing small can be trusted: spacing above it, metres (8 cm:
/// a 0.45 m chair seat then holds fewer than ~25 points).
pub const SPARSE_SPACING: f32 = 0.08;

/// Median distance from a point to its nearest other point, metres, over up to
/// 4096 evenly strided points; `None` for fewer than 2 points. Coincident
/// points count as 0. Cost: one KD-tree build, O(n log n), and up to 4096 queries.
pub fn point_spacing(points: &[Point3]) -> Option<f32> {
    if points.len() < 2 {
        return None;
    }
    let tree = KdTree::build(points);
    let stride = points.len().div_ceil(SAMPLES).max(1);
    let mut d: Vec<f32> = points
        .iter()
        .step_by(stride)
        .filter_map(|p| tree.knn(p, 2).get(1).map(|&(_, d2)| d2.sqrt()))
        .filter(|d| d.is_finite())
        .collect();
    if d.is_empty() {
        return None;
    }
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f32::total_cmp);
    Some(*m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_spacing_is_measured() {
        for step in [0.02f32, 0.05, 0.1] {
            let pts: Vec<Point3> = (0..40 * 40)
                .map(|i| Point3::new((i % 40) as f32 * step, (i / 40) as f32 * step, 0.0))
                .collect();
            let s = point_spacing(&pts).unwrap();
            assert!((s - step).abs() < 1e-4 * step.max(1.0), "{s} vs {step}");
        }
        assert_eq!(point_spacing(&[Point3::origin()]), None);
    }
}
