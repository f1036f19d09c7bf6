//! Minimum-cost assignment (the Hungarian method, Kuhn-Munkres with potentials,
//! O(n^2 m)) and the matching of predicted to labelled instances within a category
//! (paper section 6; SPEC 5).

use crate::math::Point3;

/// A minimum-cost assignment of every row of `cost` (n rows, each of m >= n finite
/// entries) to a distinct column: `result[row] = column`. Empty for n = 0.
///
/// # Panics
/// If rows are ragged, there are more rows than columns, or an entry is not finite
/// (the callers build the matrix; a bad one is a bug, not bad input).
pub fn hungarian(cost: &[Vec<f64>]) -> Vec<usize> {
    let n = cost.len();
    if n == 0 {
        return Vec::new();
    }
    let m = cost[0].len();
    assert!(cost.iter().all(|r| r.len() == m), "ragged cost matrix");
    assert!(n <= m, "more rows ({n}) than columns ({m})");
    assert!(
        cost.iter().flatten().all(|c| c.is_finite()),
        "non-finite cost"
    );
    // 1-based potentials u (rows), v (columns); p[j] = row matched to column j (0: none).
    let mut u = vec![0.0f64; n + 1];
    let mut v = vec![0.0f64; m + 1];
    let mut p = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=m {
                if !used[j] {
                    let cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut result = vec![0usize; n];
    for j in 1..=m {
        if p[j] != 0 {
            result[p[j] - 1] = j - 1;
        }
    }
    result
}

/// The error of one labelled instance after matching.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstanceError {
    /// 3D distance between bottom centres, metres (the penalty if unmatched).
    pub location: f64,
    /// |dz| of the bottom centres, metres (the penalty if unmatched).
    pub height: f64,
    /// Whether no placed prediction was left for it (charged the penalties).
    pub unplaced: bool,
}

/// Matches `predicted` (the placed instances of one category; unplaced ones are left
/// out) to `labelled` (that category's labelled instances) by minimum total 3D distance
/// and returns one error per labelled instance, in `labelled` order. Labelled instances
/// left without a prediction (fewer placed than labelled) are charged
/// `location_penalty` and `height_penalty`; surplus predictions are ignored.
pub fn match_category(
    predicted: &[Point3],
    labelled: &[Point3],
    location_penalty: f64,
    height_penalty: f64,
) -> Vec<InstanceError> {
    let n = labelled.len();
    let m = predicted.len().max(n);
    // Rows: labels; columns: predictions, padded with "unplaced" columns at the penalty.
    let cost: Vec<Vec<f64>> = labelled
        .iter()
        .map(|l| {
            (0..m)
                .map(|j| match predicted.get(j) {
                    Some(p) => (p - l).norm() as f64,
                    None => location_penalty,
                })
                .collect()
        })
        .collect();
    hungarian(&cost)
        .into_iter()
        .zip(labelled)
        .map(|(j, l)| match predicted.get(j) {
            Some(p) => InstanceError {
                location: (p - l).norm() as f64,
                height: (p.z - l.z).abs() as f64,
                unplaced: false,
            },
            None => InstanceError {
                location: location_penalty,
                height: height_penalty,
                unplaced: true,
            },
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classic_three_by_three() {
        let c = vec![
            vec![4.0, 1.0, 3.0],
            vec![2.0, 0.0, 5.0],
            vec![3.0, 2.0, 2.0],
        ];
        let a = hungarian(&c);
        let total: f64 = a.iter().enumerate().map(|(i, &j)| c[i][j]).sum();
        assert_eq!(total, 5.0);
        assert_eq!(a, vec![1, 0, 2]);
    }

    #[test]
    fn rectangular_picks_cheapest_columns() {
        let c = vec![vec![9.0, 1.0, 8.0, 7.0], vec![1.0, 9.0, 9.0, 9.0]];
        assert_eq!(hungarian(&c), vec![1, 0]);
    }

    #[test]
    fn missing_predictions_are_charged_the_penalty() {
        let labelled = [Point3::new(0.0, 0.0, 0.0), Point3::new(2.0, 0.0, 0.7)];
        let predicted = [Point3::new(2.0, 0.0, 0.5)];
        let e = match_category(&predicted, &labelled, 10.0, 3.0);
        assert!(e[0].unplaced && e[0].location == 10.0 && e[0].height == 3.0);
        assert!(!e[1].unplaced);
        assert!((e[1].location - 0.2).abs() < 1e-6 && (e[1].height - 0.2).abs() < 1e-6);
    }
}
