//! Statistical outlier removal, as Open3D's `remove_statistical_outlier` (SPEC 3.2).

use crate::cloud::kdtree::map_knn_points;
use crate::cloud::PointCloud;

/// Statistical outlier removal settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OutlierSettings {
    /// Neighbours per point, the point itself included as in Open3D (default 20).
    pub k: usize,
    /// Points whose mean neighbour distance exceeds mean + `std_ratio` * std are dropped (default 2.0).
    pub std_ratio: f32,
    /// ... and also exceeds `min_ratio` times the median mean distance (default 1.5;
    /// 0 gives Open3D's rule). A cloud dominated by one uniformly dense part has a tiny
    /// std: without this floor its sparser but real parts (a one-voxel-thick table top
    /// beside a floor two voxels thick) would be cut. On real scans mean + 2 std lies at
    /// 1.4-1.6x the median already (office1 1.58x, its depth-edge mixed pixels beyond),
    /// so the floor only acts where that threshold collapses (1.2-1.3x on clean dense
    /// clouds); a floor of 2x kept office1's mixed pixels and cost it a chair seat.
    #[serde(default = "default_min_ratio")]
    pub min_ratio: f32,
}

fn default_min_ratio() -> f32 {
    1.5
}

impl Default for OutlierSettings {
    fn default() -> Self {
        OutlierSettings {
            k: 20,
            std_ratio: 2.0,
            min_ratio: default_min_ratio(),
        }
    }
}

/// Drops statistical outliers, keeping every attribute of the kept points in order.
///
/// For each point, `d` is the mean Euclidean distance to its `k` nearest neighbours
/// (itself included, as Open3D does). With `mu` and `sigma` the mean and sample standard
/// deviation of `d` over the cloud, points with `d >= mu + std_ratio * sigma` are dropped.
/// Unlike Open3D, a point whose neighbours all coincide with it (`d = 0`) is kept, and
/// a point is dropped only when also `d >= min_ratio * median(d)` (density-invariant:
/// isolated points are far from everything, not just sparser than the bulk).
/// `k < 2`, a non-finite ratio, or fewer than 3 points return the cloud unchanged.
/// Cost: one kNN query per point (parallel).
pub fn remove_statistical_outliers(cloud: &PointCloud, settings: &OutlierSettings) -> PointCloud {
    let keep = statistical_inliers(&cloud.points, settings);
    if keep.len() == cloud.len() {
        return cloud.clone();
    }
    cloud.retain_indices(&keep)
}

/// Indices of the points kept by [`remove_statistical_outliers`], ascending.
pub(crate) fn statistical_inliers(
    points: &[crate::math::Point3],
    s: &OutlierSettings,
) -> Vec<usize> {
    let n = points.len();
    if s.k < 2 || !s.std_ratio.is_finite() || n < 3 {
        return (0..n).collect();
    }
    let mean_d: Vec<f64> = map_knn_points(points, s.k, |_, _, d2| {
        d2.iter().map(|&d| (d as f64).sqrt()).sum::<f64>() / d2.len().max(1) as f64
    });
    let mu = mean_d.iter().sum::<f64>() / n as f64;
    let var = mean_d.iter().map(|d| (d - mu) * (d - mu)).sum::<f64>() / (n - 1) as f64;
    let mut threshold = mu + s.std_ratio as f64 * var.sqrt();
    if s.min_ratio > 0.0 && s.min_ratio.is_finite() {
        let mut sorted = mean_d.clone();
        let (_, median, _) = sorted.select_nth_unstable_by(n / 2, f64::total_cmp);
        threshold = threshold.max(s.min_ratio as f64 * *median);
    }
    (0..n).filter(|&i| mean_d[i] < threshold).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Point3;

    #[test]
    fn far_points_are_dropped_and_the_grid_kept() {
        let mut pts = Vec::new();
        for i in 0..30 {
            for j in 0..30 {
                pts.push(Point3::new(i as f32 * 0.01, j as f32 * 0.01, 0.0));
            }
        }
        let grid = pts.len();
        pts.push(Point3::new(5.0, 5.0, 5.0));
        pts.push(Point3::new(-3.0, 1.0, 2.0));
        let mut cloud = PointCloud::from_points(pts);
        cloud.labels = Some((0..cloud.len() as u32).collect());
        let out = remove_statistical_outliers(&cloud, &OutlierSettings::default());
        assert_eq!(out.len(), grid);
        // Attributes follow their points.
        assert_eq!(
            out.labels.as_ref().unwrap()[..],
            (0..grid as u32).collect::<Vec<_>>()[..]
        );
    }

    #[test]
    fn tiny_clouds_are_unchanged() {
        let cloud = PointCloud::from_points(vec![Point3::origin(), Point3::new(1.0, 0.0, 0.0)]);
        assert_eq!(
            remove_statistical_outliers(&cloud, &OutlierSettings::default()).len(),
            2
        );
    }
}
