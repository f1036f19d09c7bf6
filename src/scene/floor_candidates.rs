//! Candidate up directions and floor planes for [`super::find_frame`] (SPEC 3.3).
//!
//! Up candidates are the dominant plane orientations of the scan, found without
//! per-point normals: the points are cut into cubic patches, each planar patch gives a
//! normal by PCA, and the patch normals are clustered on the sphere. For every candidate
//! orientation (both signs) the floor is the *lowest* large slab of the height histogram
//! along it, refined by RANSAC and a least-squares fit on the slab.

use super::plane::{fit_plane_lsq, fit_plane_ransac, Plane, RansacSettings};
use crate::math::{Point3, Vector3};
use std::collections::HashMap;

/// Side of the PCA patches, metres (at least; more on sparse clouds, see
/// [`PATCH_SPACINGS`]).
const PATCH: f32 = 0.15;
/// Patch side in measured point spacings: a planar patch needs ~8 points, so on a
/// cloud at 6 cm spacing a 15 cm patch (~6 points) would never count.
const PATCH_SPACINGS: f32 = 3.5;
/// Two patch normals belong to one orientation cluster within this angle.
const CLUSTER_DEG: f32 = 10.0;
/// Height histogram bin, metres.
const BIN: f32 = 0.01;
/// A point's normal agrees with a plane within 30 degrees.
const NORMAL_COS: f32 = 0.866;

/// A dominant plane orientation of the scan (unsigned: `dir` and `-dir` are the same).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Orientation {
    /// Unit direction (mean of the patch normals).
    pub dir: Vector3,
    /// Share of the points in planar patches of this orientation.
    pub weight: f32,
}

/// Dominant orientations, heaviest first.
pub(crate) fn dominant_orientations(points: &[Point3]) -> Vec<Orientation> {
    let spacing = super::point_spacing(points).unwrap_or(0.0);
    let patch = PATCH.max(PATCH_SPACINGS * spacing);
    let mut cells: HashMap<(i32, i32, i32), Vec<u32>> = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        let key = (
            (p.x / patch).floor() as i32,
            (p.y / patch).floor() as i32,
            (p.z / patch).floor() as i32,
        );
        cells.entry(key).or_default().push(i as u32);
    }
    let mut cells: Vec<_> = cells.into_iter().collect();
    cells.sort_unstable_by_key(|(k, _)| *k);
    // (normal, points) of every planar patch.
    let mut patches: Vec<(Vector3, usize)> = Vec::new();
    for (_, idx) in &cells {
        if idx.len() < 8 {
            continue;
        }
        let Some((normal, flat)) = patch_normal(points, idx) else {
            continue;
        };
        if flat {
            patches.push((normal, idx.len()));
        }
    }
    // Greedy clustering, largest patches first (stable sort keeps the order deterministic).
    patches.sort_by_key(|p| std::cmp::Reverse(p.1));
    let cos = CLUSTER_DEG.to_radians().cos();
    let mut clusters: Vec<(Vector3, f32)> = Vec::new(); // (weighted sum, weight)
    for (n, w) in patches {
        let w = w as f32;
        match clusters
            .iter_mut()
            .find(|(s, _)| s.normalize().dot(&n).abs() > cos)
        {
            Some((s, cw)) => {
                let sign = if s.dot(&n) >= 0.0 { 1.0 } else { -1.0 };
                *s += sign * w * n;
                *cw += w;
            }
            None => clusters.push((w * n, w)),
        }
    }
    let total = points.len().max(1) as f32;
    let mut out: Vec<Orientation> = clusters
        .into_iter()
        .map(|(s, w)| Orientation {
            dir: s.normalize(),
            weight: w / total,
        })
        .filter(|o| o.weight >= 0.005)
        .collect();
    out.sort_by(|a, b| b.weight.total_cmp(&a.weight));
    out.truncate(12);
    out
}

/// PCA normal of a patch and whether it is flat (thin and spread in two directions).
fn patch_normal(points: &[Point3], idx: &[u32]) -> Option<(Vector3, bool)> {
    let n = idx.len() as f64;
    let mut c = nalgebra::Vector3::<f64>::zeros();
    for &i in idx {
        c += points[i as usize].coords.cast::<f64>();
    }
    c /= n;
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for &i in idx {
        let d = points[i as usize].coords.cast::<f64>() - c;
        cov += d * d.transpose();
    }
    cov /= n;
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let (l0, l1) = (eig.eigenvalues[order[0]], eig.eigenvalues[order[1]]);
    let normal = eig.eigenvectors.column(order[0]).into_owned().cast::<f32>();
    if !normal.iter().all(|v| v.is_finite()) {
        return None;
    }
    // Thin: sd across < ~1.2 cm; spread: sd along the second axis > 3 cm.
    let flat = l0 < 1.5e-4 && l1 > 9e-4 && l0 < 0.05 * l1;
    Some((normal.normalize(), flat))
}

/// The lowest large plane along `up`, refined; `None` when no slab is large enough.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FloorFit {
    /// The plane, normal oriented along the candidate up (`normal . up > 0`).
    pub plane: Plane,
    /// Share of the points within the inlier threshold of the plane.
    pub support: f32,
    /// Share of the points more than `below_margin` under the plane.
    pub below: f32,
}

/// Finds the lowest slab along `up` holding at least `min_fraction` of the points
/// (within `threshold`), then refits the plane on that slab (RANSAC, then least
/// squares). With `keep_direction` the normal stays `up` and only the level is fitted.
pub(crate) fn lowest_plane<R: rand::Rng>(
    points: &[Point3],
    normals: Option<&[Vector3]>,
    up: &Vector3,
    threshold: f32,
    min_fraction: f32,
    keep_direction: bool,
    rng: &mut R,
) -> Option<FloorFit> {
    plane_along(
        points,
        normals,
        up,
        threshold,
        min_fraction,
        keep_direction,
        false,
        rng,
    )
}

/// The largest slab along `up` (a table over an unseen floor), refined like
/// [`lowest_plane`].
pub(crate) fn largest_plane<R: rand::Rng>(
    points: &[Point3],
    normals: Option<&[Vector3]>,
    up: &Vector3,
    threshold: f32,
    min_fraction: f32,
    rng: &mut R,
) -> Option<FloorFit> {
    plane_along(
        points,
        normals,
        up,
        threshold,
        min_fraction,
        false,
        true,
        rng,
    )
}

#[allow(clippy::too_many_arguments)]
fn plane_along<R: rand::Rng>(
    points: &[Point3],
    normals: Option<&[Vector3]>,
    up: &Vector3,
    threshold: f32,
    min_fraction: f32,
    keep_direction: bool,
    largest: bool,
    rng: &mut R,
) -> Option<FloorFit> {
    let n = points.len();
    if n < 10 {
        return None;
    }
    let heights: Vec<f32> = points.iter().map(|p| up.dot(&p.coords)).collect();
    // With normals, only points whose normal agrees with `up` are plane evidence.
    let agrees: Vec<bool> = match normals {
        Some(ns) => ns.iter().map(|m| m.dot(up).abs() >= NORMAL_COS).collect(),
        None => vec![true; n],
    };
    let (lo, hi) = heights
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &h| {
            (a.min(h), b.max(h))
        });
    let bins = (((hi - lo) / BIN).ceil() as usize + 1).min(200_000);
    let mut hist = vec![0u32; bins];
    for (&h, _) in heights.iter().zip(&agrees).filter(|(_, a)| **a) {
        let b = (((h - lo) / BIN) as usize).min(bins - 1);
        hist[b] += 1;
    }
    // Slab of +-threshold around each bin; first (lowest) one above the mass bar.
    let half = ((threshold / BIN).round() as usize).max(1);
    // Noisy per-point normals reject part of a real floor: half the bar with them.
    let bar = if normals.is_some() { 0.5 } else { 1.0 };
    let need = ((bar * min_fraction * n as f32) as u32).max(30);
    let slab = |b: usize| -> u32 {
        hist[b.saturating_sub(half)..(b + half + 1).min(bins)]
            .iter()
            .sum()
    };
    let first = if largest {
        let b = (0..bins).max_by_key(|&b| (slab(b), std::cmp::Reverse(b)))?;
        if slab(b) < need {
            return None;
        }
        b
    } else {
        (0..bins).find(|&b| slab(b) >= need)?
    };
    // Climb to the local peak of the slab mass just above the first crossing.
    let mut best = first;
    let mut best_mass = slab(first);
    for b in first..(first + 4 * half + 1).min(bins) {
        let m = slab(b);
        if m > best_mass {
            best = b;
            best_mass = m;
        }
    }
    let level = lo + (best as f32 + 0.5) * BIN;
    // Refit on a wider slab (a slightly wrong `up` smears a far floor).
    let wide = 4.0 * threshold;
    let slab_idx: Vec<usize> = (0..n)
        .filter(|&i| agrees[i] && (heights[i] - level).abs() < wide)
        .collect();
    let slab_pts: Vec<Point3> = slab_idx.iter().map(|&i| points[i]).collect();
    let mut plane = Plane {
        normal: *up,
        offset: -level,
    };
    if keep_direction {
        let mut hs: Vec<f32> = slab_idx
            .iter()
            .map(|&i| heights[i])
            .filter(|h| (h - level).abs() < threshold)
            .collect();
        if !hs.is_empty() {
            let mid = hs.len() / 2;
            let (_, m, _) = hs.select_nth_unstable_by(mid, f32::total_cmp);
            plane.offset = -*m;
        }
    } else {
        let settings = RansacSettings {
            threshold,
            iterations: 300,
            ..RansacSettings::default()
        };
        if let Some((p, _)) = fit_plane_ransac(&slab_pts, &settings, rng) {
            let p = p.oriented_along(up);
            if p.normal.dot(up) > 15f32.to_radians().cos() {
                plane = p;
            }
        }
        // Two least-squares rounds on the inliers of the whole cloud near the slab.
        for _ in 0..2 {
            let inl: Vec<usize> = (0..slab_pts.len())
                .filter(|&i| plane.distance(&slab_pts[i]).abs() < threshold)
                .collect();
            match fit_plane_lsq(&slab_pts, &inl) {
                Some(p) if p.normal.dot(up).abs() > 15f32.to_radians().cos() => {
                    plane = p.oriented_along(up)
                }
                _ => break,
            }
        }
    }
    let margin = (3.0 * threshold).max(0.05);
    let mut support = 0usize;
    let mut below = 0usize;
    for p in points {
        let d = plane.distance(p);
        if d.abs() < threshold {
            support += 1;
        } else if d < -margin {
            below += 1;
        }
    }
    Some(FloorFit {
        plane,
        support: support as f32 / n as f32,
        below: below as f32 / n as f32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_plane(f: impl Fn(f32, f32) -> Point3) -> Vec<Point3> {
        let mut v = Vec::new();
        for i in 0..60 {
            for j in 0..60 {
                v.push(f(i as f32 * 0.03, j as f32 * 0.03));
            }
        }
        v
    }

    #[test]
    fn finds_orientations_and_the_lowest_plane() {
        // A floor (z = 0), a table top (z = 0.7, smaller), a wall (x = 0).
        let mut pts = grid_plane(|a, b| Point3::new(a, b, 0.0));
        pts.extend(grid_plane(|a, b| {
            Point3::new(0.5 + a / 3.0, 0.5 + b / 3.0, 0.7)
        }));
        pts.extend(grid_plane(|a, b| Point3::new(0.0, a, b)));
        let o = dominant_orientations(&pts);
        assert!(o.len() >= 2);
        assert!(o.iter().any(|o| o.dir.z.abs() > 0.99));
        assert!(o.iter().any(|o| o.dir.x.abs() > 0.99));
        let mut rng = crate::rng::stream(0, "test", 0);
        let fit = lowest_plane(&pts, None, &Vector3::z(), 0.02, 0.03, false, &mut rng).unwrap();
        assert!(fit.plane.normal.z > 0.999);
        assert!(fit.plane.offset.abs() < 0.005);
        assert!(fit.below < 0.001);
        // Along -z the lowest plane is the table top (nothing is above it but the wall).
        let fit = lowest_plane(&pts, None, &-Vector3::z(), 0.02, 0.03, false, &mut rng).unwrap();
        assert!((fit.plane.offset - 0.7).abs() < 0.01, "{:?}", fit.plane);
    }
}
