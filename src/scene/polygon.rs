//! Outlines of surface masks, counter-clockwise: the traced outer boundary of a cell
//! mask simplified by Douglas-Peucker, and the convex hull (Andrew's monotone chain).

use std::collections::HashMap;

/// Outer outline of the on cells of a `nx x ny` row-major `mask` whose cell (0, 0) has
/// its corner at `origin` and side `cell`: the boundary traced along cell edges, with
/// staircases simplified to within `cell` metres. Counter-clockwise. Falls back to the
/// convex hull of the cells when the mask is not one simple region.
pub fn mask_outline(
    mask: &[bool],
    nx: usize,
    ny: usize,
    origin: [f32; 2],
    cell: f32,
) -> Vec<[f32; 2]> {
    let on = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < nx
            && (y as usize) < ny
            && mask[y as usize * nx + x as usize]
    };
    // Directed boundary edges, interior on the left.
    let mut edges: Vec<((i64, i64), (i64, i64))> = Vec::new();
    let mut cells = 0usize;
    for y in 0..ny as i64 {
        for x in 0..nx as i64 {
            if !on(x, y) {
                continue;
            }
            cells += 1;
            if !on(x, y - 1) {
                edges.push(((x, y), (x + 1, y)));
            }
            if !on(x + 1, y) {
                edges.push(((x + 1, y), (x + 1, y + 1)));
            }
            if !on(x, y + 1) {
                edges.push(((x + 1, y + 1), (x, y + 1)));
            }
            if !on(x - 1, y) {
                edges.push(((x, y + 1), (x, y)));
            }
        }
    }
    let to_world = |v: (i64, i64)| [origin[0] + v.0 as f32 * cell, origin[1] + v.1 as f32 * cell];
    let hull = || {
        let corners: Vec<[f32; 2]> = edges.iter().map(|e| to_world(e.0)).collect();
        convex_hull(&corners)
    };
    let mut from: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, e) in edges.iter().enumerate() {
        from.entry(e.0).or_default().push(i);
    }
    let mut used = vec![false; edges.len()];
    let mut best: Option<(f32, Vec<(i64, i64)>)> = None;
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        let mut lp = Vec::new();
        let mut e = start;
        loop {
            used[e] = true;
            lp.push(edges[e].0);
            let (a, b) = edges[e];
            let d = (b.0 - a.0, b.1 - a.1);
            // At a pinch (two cells touching at a corner) turn left first: the loop
            // then goes round the whole 8-connected region.
            let next = from.get(&b).and_then(|cands| {
                cands
                    .iter()
                    .copied()
                    .filter(|&c| !used[c])
                    .max_by_key(|&c| {
                        let (p, q) = edges[c];
                        let n = (q.0 - p.0, q.1 - p.1);
                        d.0 * n.1 - d.1 * n.0 // cross > 0: left turn
                    })
            });
            match next {
                Some(n) => e = n,
                None => break,
            }
        }
        let world: Vec<[f32; 2]> = lp.iter().map(|&v| to_world(v)).collect();
        let area = signed_area(&world);
        if best.as_ref().is_none_or(|(a, _)| area > *a) {
            best = Some((area, lp));
        }
    }
    let Some((area, lp)) = best else {
        return Vec::new();
    };
    // One simple outer loop must hold (nearly) all of the mask.
    if area < 0.95 * cells as f32 * cell * cell {
        return hull();
    }
    let world: Vec<[f32; 2]> = lp.iter().map(|&v| to_world(v)).collect();
    let simple = simplify_closed(&world, cell);
    if simple.len() < 3 || signed_area(&simple) <= 0.0 {
        return hull();
    }
    simple
}

/// Douglas-Peucker on a closed loop: vertices within `eps` of the simplified outline.
fn simplify_closed(poly: &[[f32; 2]], eps: f32) -> Vec<[f32; 2]> {
    let n = poly.len();
    if n < 4 {
        return poly.to_vec();
    }
    // Split at vertex 0 and the vertex farthest from it.
    let d2 = |a: &[f32; 2], b: &[f32; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let far = (1..n)
        .max_by(|&i, &j| d2(&poly[0], &poly[i]).total_cmp(&d2(&poly[0], &poly[j])))
        .unwrap_or(n / 2);
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[far] = true;
    let closed: Vec<[f32; 2]> = poly
        .iter()
        .chain(std::iter::once(&poly[0]))
        .copied()
        .collect();
    dp(&closed, 0, far, eps, &mut keep);
    dp(&closed, far, n, eps, &mut keep);
    (0..n).filter(|&i| keep[i]).map(|i| poly[i]).collect()
}

fn dp(p: &[[f32; 2]], i: usize, j: usize, eps: f32, keep: &mut [bool]) {
    if j <= i + 1 {
        return;
    }
    let (a, b) = (p[i], p[j]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt().max(1e-9);
    let (mut worst, mut at) = (0.0f32, i);
    for (k, q) in p.iter().enumerate().take(j).skip(i + 1) {
        let d = ((q[0] - a[0]) * dy - (q[1] - a[1]) * dx).abs() / len;
        if d > worst {
            worst = d;
            at = k;
        }
    }
    if worst > eps {
        keep[at % keep.len()] = true;
        dp(p, i, at, eps, keep);
        dp(p, at, j, eps, keep);
    }
}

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
    fn outline_of_an_l_shape_is_concave_and_ccw() {
        // 8x8 cells minus the top-right 4x4: an L of 48 cells.
        let mut mask = vec![true; 64];
        for y in 4..8 {
            for x in 4..8 {
                mask[y * 8 + x] = false;
            }
        }
        let poly = mask_outline(&mask, 8, 8, [0.0, 0.0], 1.0);
        assert_eq!(poly.len(), 6, "{poly:?}");
        assert!((signed_area(&poly) - 48.0).abs() < 1e-4);
        // Two cells touching at a corner: one loop round both, simplified within a cell.
        let diag = [true, false, false, true];
        let h = mask_outline(&diag, 2, 2, [0.0, 0.0], 1.0);
        let a = signed_area(&h);
        assert!((2.0..=4.0).contains(&a), "{h:?} {a}");
    }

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
