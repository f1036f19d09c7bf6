//! Outlines of surface masks: the convex hull (Andrew's monotone chain),
//! counter-clockwise.

/// Convex hull of `pts`, counter-clockwise, without repeated or collinear points.
/// Fewer than 3 distinct points come back as they are (deduplicated).
pub fn convex_hull(pts: &[[f32; 2]]) -> Vec<[f32; 2]> {
    let mut p: Vec<[f32; 2]> = pts.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: &[f32; 2], a: &[f32; 2], b: &[f32; 2]| {
        (a[0] - o[0]) as f64 * (b[1] - o[1]) as f64 - (a[1] - o[1]) as f64 * (b[0] - o[0]) as f64
    };
    let mut hull: Vec<[f32; 2]> = Vec::with_capacity(2 * p.len());
    // Lower hull left to right, then upper hull right to left.
    for q in &p {
        while hull.len() >= 2 && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 0.0 {
            hull.pop();
        }
        hull.push(*q);
    }
    let lower = hull.len() + 1;
    for q in p.iter().rev().skip(1) {
        while hull.len() >= lower && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 0.0 {
            hull.pop();
        }
        hull.push(*q);
    }
    hull.pop();
    hull
}

/// Signed area (positive when counter-clockwise), m² for metre coordinates.
pub fn signed_area(poly: &[[f32; 2]]) -> f32 {
    let n = poly.len();
    let mut a = 0.0f64;
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        a += p[0] as f64 * q[1] as f64 - q[0] as f64 * p[1] as f64;
    }
    (a / 2.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn square_hull_is_ccw() {
        let pts = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
            [0.5, 0.0],
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        assert!((signed_area(&h) - 1.0).abs() < 1e-6);
    }

    proptest! {
        #[test]
        fn hull_contains_every_point(pts in proptest::collection::vec((-5.0f32..5.0, -5.0f32..5.0), 3..60)) {
            let pts: Vec<[f32; 2]> = pts.into_iter().map(|(x, y)| [x, y]).collect();
            let h = convex_hull(&pts);
            prop_assume!(h.len() >= 3);
            prop_assert!(signed_area(&h) > 0.0);
            for p in &pts {
                for i in 0..h.len() {
                    let (a, b) = (h[i], h[(i + 1) % h.len()]);
                    let c = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
                    prop_assert!(c >= -1e-3, "point {:?} outside edge {:?}-{:?}", p, a, b);
                }
            }
        }
    }
}
