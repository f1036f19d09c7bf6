//! RANSAC plane fitting with a least-squares (PCA) refit on the inliers.
//!
//! Speed: by default hypotheses are scored on a fixed random subset of the points (at
//! most [`RansacSettings::score_subset`], default 16 384), the best few are
//! re-scored on every point, and the winner is refitted by PCA. On 1M points and 1000
//! iterations this is tens of milliseconds, where Open3D's `segment_plane` (which scores
//! every hypothesis on every point) takes ~1 s. With `score_subset: 0` every hypothesis is
//! scored on every point (Open3D's amount of work), tiled: each block of points is scored
//! against all hypotheses while it sits in cache, blocks in parallel, integer counts
//! summed. Deterministic for a given `rng` state, whatever the thread count.

use crate::math::{Point3, Vector3};
use rayon::prelude::*;

/// Points on which every hypothesis is scored (a random subset when there are more).
pub const SCORE_SUBSET: usize = 16_384;

/// Hypotheses re-scored on all points after the subset round.
const FINALISTS: usize = 8;

/// A plane `normal . p + offset = 0`, with `|normal| = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vector3,
    /// Signed offset, metres.
    pub offset: f32,
}

impl Plane {
    /// Signed distance of `p` to the plane, metres.
    #[inline]
    pub fn distance(&self, p: &Point3) -> f32 {
        self.normal.dot(&p.coords) + self.offset
    }

    /// The same plane with its normal reversed.
    pub fn flipped(&self) -> Plane {
        Plane {
            normal: -self.normal,
            offset: -self.offset,
        }
    }

    /// The same plane with its normal on the side of `dir` (`normal . dir >= 0`).
    pub fn oriented_along(&self, dir: &Vector3) -> Plane {
        if self.normal.dot(dir) < 0.0 {
            self.flipped()
        } else {
            *self
        }
    }

    /// The plane through three points; `None` when they are (nearly) collinear.
    pub fn through(a: &Point3, b: &Point3, c: &Point3) -> Option<Plane> {
        let n = (b - a).cross(&(c - a));
        let len = n.norm();
        if len.is_nan() || len <= 1e-9 {
            return None;
        }
        let normal = n / len;
        Some(Plane {
            normal,
            offset: -normal.dot(&a.coords),
        })
    }
}

/// RANSAC settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RansacSettings {
    /// Inlier distance, metres (default 0.02).
    pub threshold: f32,
    /// Hypotheses tried (default 1000).
    pub iterations: usize,
    /// Points each hypothesis is scored on before the finalists are re-scored on all
    /// points (default 16 384); `0` or at least the cloud size scores every
    /// hypothesis on every point.
    #[serde(default = "default_score_subset")]
    pub score_subset: usize,
}

fn default_score_subset() -> usize {
    SCORE_SUBSET
}

impl Default for RansacSettings {
    fn default() -> Self {
        RansacSettings {
            threshold: 0.02,
            iterations: 1000,
            score_subset: SCORE_SUBSET,
        }
    }
}

/// Fits the plane with most inliers; returns it and its (sorted) inlier indices.
///
/// Classic RANSAC with 3-point hypotheses, then a least-squares refit on the inliers
/// (twice: refit, recollect inliers, refit). `None` when there are fewer than 3 points,
/// the settings are unusable (threshold not positive and finite, zero iterations), or
/// every sample is degenerate.
pub fn fit_plane_ransac<R: rand::Rng>(
    points: &[Point3],
    settings: &RansacSettings,
    rng: &mut R,
) -> Option<(Plane, Vec<usize>)> {
    let n = points.len();
    let t = settings.threshold;
    if n < 3 || !(t > 0.0 && t.is_finite()) || settings.iterations == 0 {
        return None;
    }
    let m = settings.score_subset;
    if m == 0 || m >= n {
        let best = best_on_all_points(points, settings.iterations, t, rng)?;
        return Some(refine(points, best, t));
    }
    // The scoring subset, structure-of-arrays so the inner loop vectorises.
    let subset = Soa::sample(points, m, rng);
    let mut finalists: Vec<(usize, Plane)> = Vec::with_capacity(FINALISTS + 1);
    for _ in 0..settings.iterations {
        let a = rng.random_range(0..n);
        let b = rng.random_range(0..n);
        let c = rng.random_range(0..n);
        if a == b || b == c || a == c {
            continue;
        }
        let Some(plane) = Plane::through(&points[a], &points[b], &points[c]) else {
            continue;
        };
        let score = subset.count_inliers(&plane, t);
        // Keep the best FINALISTS, earliest first among equals (deterministic).
        let pos = finalists.partition_point(|(s, _)| *s >= score);
        if pos < FINALISTS {
            finalists.insert(pos, (score, plane));
            finalists.truncate(FINALISTS);
        }
    }
    if finalists.is_empty() {
        return None;
    }
    let mut best = finalists[0].1;
    let mut best_count = 0usize;
    for (_, plane) in &finalists {
        let count = count_inliers(points, plane, t);
        if count > best_count {
            best_count = count;
            best = *plane;
        }
    }
    Some(refine(points, best, t))
}

/// The hypotheses of `iterations` draws (degenerate draws skipped), in draw order.
fn hypotheses<R: rand::Rng>(points: &[Point3], iterations: usize, rng: &mut R) -> Vec<Plane> {
    let n = points.len();
    let mut out = Vec::with_capacity(iterations);
    for _ in 0..iterations {
        let a = rng.random_range(0..n);
        let b = rng.random_range(0..n);
        let c = rng.random_range(0..n);
        if a == b || b == c || a == c {
            continue;
        }
        if let Some(plane) = Plane::through(&points[a], &points[b], &points[c]) {
            out.push(plane);
        }
    }
    out
}

/// Points per tile of the full-scoring mode (12 bytes each: stays in L1/L2).
const TILE: usize = 2048;

/// Scores every hypothesis on every point; the one with most inliers (earliest on ties).
fn best_on_all_points<R: rand::Rng>(
    points: &[Point3],
    iterations: usize,
    t: f32,
    rng: &mut R,
) -> Option<Plane> {
    let planes = hypotheses(points, iterations, rng);
    if planes.is_empty() {
        return None;
    }
    let coef: Vec<[f32; 4]> = planes
        .iter()
        .map(|p| [p.normal.x, p.normal.y, p.normal.z, p.offset])
        .collect();
    let h = coef.len();
    let counts = points
        .par_chunks(TILE)
        .fold(
            || (vec![0u32; h], Soa::with_capacity(TILE)),
            |(mut counts, mut soa), chunk| {
                soa.fill(chunk);
                soa.count_many(&coef, t, &mut counts);
                (counts, soa)
            },
        )
        .map(|(c, _)| c)
        .reduce(
            || vec![0u32; h],
            |mut a, b| {
                a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                a
            },
        );
    let mut best = 0;
    for (i, &c) in counts.iter().enumerate() {
        if c > counts[best] {
            best = i;
        }
    }
    Some(planes[best])
}

/// Inliers of `best`, then two least-squares refits (refit, recollect, refit).
fn refine(points: &[Point3], mut best: Plane, t: f32) -> (Plane, Vec<usize>) {
    let mut inliers = inlier_indices(points, &best, t);
    for _ in 0..2 {
        let Some(refit) = fit_plane_lsq(points, &inliers) else {
            break;
        };
        let again = inlier_indices(points, &refit, t);
        if again.len() < 3 {
            break;
        }
        best = refit;
        inliers = again;
    }
    (best, inliers)
}

/// Least-squares plane (PCA: the centroid and the eigenvector of the smallest
/// eigenvalue of the covariance) through `points[indices]`. `None` with fewer than 3
/// points or a degenerate (collinear) set.
pub fn fit_plane_lsq(points: &[Point3], indices: &[usize]) -> Option<Plane> {
    if indices.len() < 3 {
        return None;
    }
    let (centroid, cov) = moments(indices.iter().map(|&i| &points[i]));
    plane_from_moments(&centroid, &cov)
}

/// Centroid and covariance (f64, two passes for accuracy far from the origin).
fn moments<'a>(
    pts: impl Iterator<Item = &'a Point3> + Clone,
) -> (nalgebra::Vector3<f64>, nalgebra::Matrix3<f64>) {
    let mut sum = nalgebra::Vector3::<f64>::zeros();
    let mut count = 0usize;
    for p in pts.clone() {
        sum += p.coords.cast::<f64>();
        count += 1;
    }
    let c = sum / count.max(1) as f64;
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for p in pts {
        let d = p.coords.cast::<f64>() - c;
        cov += d * d.transpose();
    }
    (c, cov / count.max(1) as f64)
}

fn plane_from_moments(
    centroid: &nalgebra::Vector3<f64>,
    cov: &nalgebra::Matrix3<f64>,
) -> Option<Plane> {
    let eig = nalgebra::SymmetricEigen::new(*cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    // Degenerate when the two largest spreads are not both clearly positive.
    let spread = eig.eigenvalues[order[1]];
    if spread.is_nan() || spread <= 1e-12 {
        return None;
    }
    let n = eig.eigenvectors.column(order[0]).into_owned();
    let n = n / n.norm();
    if !n.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some(Plane {
        normal: n.cast::<f32>(),
        offset: (-n.dot(centroid)) as f32,
    })
}

/// Number of points within `t` of `plane` (parallel, exact).
pub fn count_inliers(points: &[Point3], plane: &Plane, t: f32) -> usize {
    points
        .par_chunks(16_384)
        .map(|chunk| chunk.iter().filter(|p| plane.distance(p).abs() < t).count())
        .sum()
}

/// Indices of the points within `t` of `plane`, increasing.
pub fn inlier_indices(points: &[Point3], plane: &Plane, t: f32) -> Vec<usize> {
    const CHUNK: usize = 16_384;
    let parts: Vec<Vec<usize>> = points
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(k, chunk)| {
            chunk
                .iter()
                .enumerate()
                .filter(|(_, p)| plane.distance(p).abs() < t)
                .map(|(i, _)| k * CHUNK + i)
                .collect()
        })
        .collect();
    parts.concat()
}

/// A random subset of points as structure-of-arrays, for fast hypothesis scoring.
struct Soa {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

impl Soa {
    /// All points when there are at most `m`, else `m` drawn with replacement.
    fn sample<R: rand::Rng>(points: &[Point3], m: usize, rng: &mut R) -> Soa {
        let pick: Vec<&Point3> = if points.len() <= m {
            points.iter().collect()
        } else {
            (0..m)
                .map(|_| &points[rng.random_range(0..points.len())])
                .collect()
        };
        Soa {
            x: pick.iter().map(|p| p.x).collect(),
            y: pick.iter().map(|p| p.y).collect(),
            z: pick.iter().map(|p| p.z).collect(),
        }
    }

    fn with_capacity(m: usize) -> Soa {
        Soa {
            x: Vec::with_capacity(m),
            y: Vec::with_capacity(m),
            z: Vec::with_capacity(m),
        }
    }

    /// Replaces the contents with `pts`.
    fn fill(&mut self, pts: &[Point3]) {
        self.x.clear();
        self.y.clear();
        self.z.clear();
        self.x.extend(pts.iter().map(|p| p.x));
        self.y.extend(pts.iter().map(|p| p.y));
        self.z.extend(pts.iter().map(|p| p.z));
    }

    /// Adds to `counts[i]` the inliers of the plane `coef[i]` (a, b, c, d).
    fn count_many(&self, coef: &[[f32; 4]], t: f32, counts: &mut [u32]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { self.count_many_avx2(coef, t, counts) };
            return;
        }
        self.count_many_plain(coef, t, counts);
    }

    /// The same loop compiled for AVX2 (no FMA: results equal the plain loop's).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn count_many_avx2(&self, coef: &[[f32; 4]], t: f32, counts: &mut [u32]) {
        self.count_many_plain(coef, t, counts);
    }

    #[inline(always)]
    fn count_many_plain(&self, coef: &[[f32; 4]], t: f32, counts: &mut [u32]) {
        for (k, c) in coef.iter().zip(counts.iter_mut()) {
            *c += self.count_coef(k, t);
        }
    }

    #[inline(always)]
    fn count_coef(&self, &[a, b, c, d]: &[f32; 4], t: f32) -> u32 {
        let mut count = 0u32;
        for ((x, y), z) in self.x.iter().zip(&self.y).zip(&self.z) {
            let dist = a * x + b * y + c * z + d;
            count += (dist.abs() < t) as u32;
        }
        count
    }

    #[inline]
    fn count_inliers(&self, plane: &Plane, t: f32) -> usize {
        let (a, b, c, d) = (plane.normal.x, plane.normal.y, plane.normal.z, plane.offset);
        let mut count = 0u32;
        for ((x, y), z) in self.x.iter().zip(&self.y).zip(&self.z) {
            let dist = a * x + b * y + c * z + d;
            count += (dist.abs() < t) as u32;
        }
        count as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};

    /// `n_in` noisy points on `plane` within a 4 m square, plus `n_out` uniform outliers.
    fn synthetic(
        normal: Vector3,
        offset: f32,
        noise: f32,
        n_in: usize,
        n_out: usize,
        seed: u64,
    ) -> Vec<Point3> {
        let mut rng = crate::rng::Rng::seed_from_u64(seed);
        let n = normal.normalize();
        let helper = if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let u = n.cross(&helper).normalize();
        let v = n.cross(&u);
        let base = -offset * n;
        let mut pts = Vec::new();
        for _ in 0..n_in {
            let a: f32 = rng.random_range(-2.0..2.0);
            let b: f32 = rng.random_range(-2.0..2.0);
            let e: f32 = rng.random_range(-noise..=noise);
            pts.push(Point3::from(base + a * u + b * v + e * n));
        }
        for _ in 0..n_out {
            pts.push(Point3::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            ));
        }
        pts
    }

    fn angle_deg(a: &Vector3, b: &Vector3) -> f32 {
        a.dot(b).abs().min(1.0).acos().to_degrees()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn recovers_a_known_plane(
            nx in -1.0f32..1.0, ny in -1.0f32..1.0, nz in -1.0f32..1.0,
            offset in -2.0f32..2.0,
            outlier_share in 0.0f32..0.6,
            seed in 0u64..1000,
        ) {
            let normal = Vector3::new(nx, ny, nz);
            prop_assume!(normal.norm() > 0.2);
            let normal = normal.normalize();
            let n_out = (4000.0 * outlier_share) as usize;
            let pts = synthetic(normal, offset, 0.005, 4000, n_out, seed);
            let mut rng = crate::rng::stream(seed, "ransac-test", 0);
            let (plane, inliers) =
                fit_plane_ransac(&pts, &RansacSettings::default(), &mut rng).unwrap();
            let plane = plane.oriented_along(&normal);
            prop_assert!(angle_deg(&plane.normal, &normal) < 1.0,
                "normal off by {} deg", angle_deg(&plane.normal, &normal));
            prop_assert!((plane.offset - offset).abs() < 0.01,
                "offset {} vs {}", plane.offset, offset);
            // Every true inlier is found; few outliers sneak in (slab of 4 cm in a 6 m cube).
            prop_assert!(inliers.iter().filter(|&&i| i < 4000).count() >= 3990);
            prop_assert!(inliers.len() <= 4000 + n_out / 20 + 5);
        }
    }

    #[test]
    fn deterministic_for_a_seed() {
        let pts = synthetic(Vector3::new(0.1, 0.2, 1.0), 0.5, 0.01, 20_000, 30_000, 3);
        let run = || {
            let mut rng = crate::rng::stream(9, "ransac", 0);
            fit_plane_ransac(&pts, &RansacSettings::default(), &mut rng).unwrap()
        };
        let (a, ia) = run();
        let (b, ib) = run();
        assert_eq!(a, b);
        assert_eq!(ia, ib);
    }

    #[test]
    fn full_scoring_matches_brute_force_for_any_thread_count() {
        // 5000 points: 3 tiles, the last one partial.
        let pts = synthetic(Vector3::new(0.3, 0.1, 1.0), 0.2, 0.01, 3000, 2000, 5);
        let t = 0.02;
        let planes = hypotheses(&pts, 200, &mut crate::rng::stream(4, "ransac", 0));
        let counts: Vec<usize> = planes.iter().map(|p| count_inliers(&pts, p, t)).collect();
        let max = *counts.iter().max().unwrap();
        let first = counts.iter().position(|&c| c == max).unwrap();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let best = pool.install(|| {
                best_on_all_points(&pts, 200, t, &mut crate::rng::stream(4, "ransac", 0))
            });
            assert_eq!(best, Some(planes[first]), "{threads} threads");
        }
    }

    #[test]
    fn full_scoring_recovers_the_plane() {
        let normal = Vector3::new(-0.2, 0.5, 1.0).normalize();
        let pts = synthetic(normal, -0.7, 0.005, 20_000, 10_000, 8);
        let s = RansacSettings {
            score_subset: 0,
            ..RansacSettings::default()
        };
        let mut rng = crate::rng::stream(1, "ransac", 0);
        let (plane, inliers) = fit_plane_ransac(&pts, &s, &mut rng).unwrap();
        let plane = plane.oriented_along(&normal);
        assert!(angle_deg(&plane.normal, &normal) < 0.5);
        assert!((plane.offset + 0.7).abs() < 0.005);
        assert!(inliers.iter().filter(|&&i| i < 20_000).count() >= 19_950);
    }

    #[test]
    fn lsq_matches_exact_plane() {
        let pts = synthetic(Vector3::new(0.3, -0.4, 0.8), -1.2, 0.0, 500, 0, 1);
        let idx: Vec<usize> = (0..pts.len()).collect();
        let p = fit_plane_lsq(&pts, &idx).unwrap();
        let n = Vector3::new(0.3, -0.4, 0.8).normalize();
        let p = p.oriented_along(&n);
        assert!(angle_deg(&p.normal, &n) < 0.01);
        assert!((p.offset + 1.2).abs() < 1e-4);
    }

    #[test]
    fn degenerate_inputs_give_none() {
        let mut rng = crate::rng::stream(0, "ransac", 0);
        let s = RansacSettings::default();
        assert!(fit_plane_ransac(&[], &s, &mut rng).is_none());
        let two = [Point3::origin(), Point3::new(1.0, 0.0, 0.0)];
        assert!(fit_plane_ransac(&two, &s, &mut rng).is_none());
        let line: Vec<Point3> = (0..100).map(|i| Point3::new(i as f32, 0.0, 0.0)).collect();
        assert!(fit_plane_ransac(&line, &s, &mut rng).is_none());
        let bad = RansacSettings {
            threshold: f32::NAN,
            iterations: 10,
            ..RansacSettings::default()
        };
        let pts = synthetic(Vector3::z(), 0.0, 0.0, 100, 0, 0);
        assert!(fit_plane_ransac(&pts, &bad, &mut rng).is_none());
    }
}
