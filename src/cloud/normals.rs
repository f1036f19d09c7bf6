//! Normals by PCA over the k nearest neighbours, oriented (SPEC 3.2).
//!
//! As Open3D's `estimate_normals(KDTreeSearchParamKNN(k))`: the neighbourhood is the
//! point and its `k - 1` nearest neighbours, the normal is the eigenvector of the
//! smallest eigenvalue of their 3x3 covariance, found with Eberly's robust closed-form
//! symmetric eigensolver ("A Robust Eigensolver for 3x3 Symmetric Matrices", the one
//! Open3D uses) in f64.

use super::kdtree::map_knn_coords;
use super::PointCloud;
use crate::math::{Point3, Vector3};

/// How to orient normals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// Toward a viewpoint (the sensor origin of a single view).
    Toward(Point3),
    /// Along a direction (up, for fused scans).
    Along(Vector3),
}

impl Orientation {
    /// The direction a normal at `p` should have a non-negative dot product with.
    #[inline]
    fn reference(&self, p: &Point3) -> Vector3 {
        match self {
            Orientation::Toward(o) => o - p,
            Orientation::Along(v) => *v,
        }
    }
}

/// Normal estimation settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NormalSettings {
    /// Neighbours per point, the point itself included as in Open3D (default 20).
    pub k: usize,
}

impl Default for NormalSettings {
    fn default() -> Self {
        NormalSettings { k: 20 }
    }
}

/// Sets `cloud.normals`: unit normals by kNN PCA, each flipped to agree with
/// `orientation`. Degenerate neighbourhoods (fewer than 3 points, all coincident)
/// get the orientation's reference direction. Cost: one kNN query and one 3x3
/// eigensolve per point (parallel, deterministic).
pub fn estimate_normals(
    cloud: &mut PointCloud,
    settings: &NormalSettings,
    orientation: Orientation,
) {
    let (normals, _) = normals_with_curvature(&cloud.points, settings, orientation);
    cloud.normals = Some(normals);
}

/// Unit normals (as [`estimate_normals`]) and the surface variation
/// `lambda_min / (lambda_0 + lambda_1 + lambda_2)` per point: 0 on a plane, 1/3 for
/// isotropic scatter; 0 for degenerate neighbourhoods.
pub fn normals_with_curvature(
    points: &[Point3],
    settings: &NormalSettings,
    orientation: Orientation,
) -> (Vec<Vector3>, Vec<f32>) {
    let per_point: Vec<[f32; 4]> = map_knn_coords(points, settings.k, |i, nb, tree| {
        let p = &points[i];
        let (n, curvature) =
            pca_normal(tree, p, nb).unwrap_or_else(|| (fallback(&orientation, p), 0.0));
        let n = if n.dot(&orientation.reference(p)) < 0.0 {
            -n
        } else {
            n
        };
        [n.x, n.y, n.z, curvature]
    });
    let normals = per_point
        .iter()
        .map(|v| Vector3::new(v[0], v[1], v[2]))
        .collect();
    let curvature = per_point.iter().map(|v| v[3]).collect();
    (normals, curvature)
}

/// The unit reference direction, or +z when it has no length.
fn fallback(orientation: &Orientation, p: &Point3) -> Vector3 {
    orientation
        .reference(p)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::z)
}

/// Normal and surface variation of the neighbourhood `nb` (positions in `points`) of `p`; `None` if degenerate.
fn pca_normal(points: &[[f32; 3]], p: &Point3, nb: &[u32]) -> Option<(Vector3, f32)> {
    if nb.len() < 3 {
        return None;
    }
    // Moments about `p` (the centre of the neighbourhood) to limit cancellation.
    let (mut s, mut ss) = ([0f64; 3], [0f64; 6]);
    for &j in nb {
        let q = &points[j as usize];
        let d = [
            (q[0] - p.x) as f64,
            (q[1] - p.y) as f64,
            (q[2] - p.z) as f64,
        ];
        s[0] += d[0];
        s[1] += d[1];
        s[2] += d[2];
        ss[0] += d[0] * d[0];
        ss[1] += d[0] * d[1];
        ss[2] += d[0] * d[2];
        ss[3] += d[1] * d[1];
        ss[4] += d[1] * d[2];
        ss[5] += d[2] * d[2];
    }
    let n = nb.len() as f64;
    let m = [s[0] / n, s[1] / n, s[2] / n];
    let c = Sym3 {
        a00: ss[0] / n - m[0] * m[0],
        a01: ss[1] / n - m[0] * m[1],
        a02: ss[2] / n - m[0] * m[2],
        a11: ss[3] / n - m[1] * m[1],
        a12: ss[4] / n - m[1] * m[2],
        a22: ss[5] / n - m[2] * m[2],
    };
    let (normal, lambda_min) = smallest_eigenvector(&c)?;
    let trace = c.a00 + c.a11 + c.a22;
    let variation = if trace > 0.0 {
        (lambda_min.max(0.0) / trace) as f32
    } else {
        0.0
    };
    let v = Vector3::new(normal[0] as f32, normal[1] as f32, normal[2] as f32);
    v.try_normalize(1e-6).map(|v| (v, variation))
}

/// A symmetric 3x3 matrix (upper triangle).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sym3 {
    pub a00: f64,
    pub a01: f64,
    pub a02: f64,
    pub a11: f64,
    pub a12: f64,
    pub a22: f64,
}

type V3 = [f64; 3];

#[inline]
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Sym3 {
    #[inline]
    fn mul(&self, v: V3) -> V3 {
        [
            self.a00 * v[0] + self.a01 * v[1] + self.a02 * v[2],
            self.a01 * v[0] + self.a11 * v[1] + self.a12 * v[2],
            self.a02 * v[0] + self.a12 * v[1] + self.a22 * v[2],
        ]
    }
}

/// The unit eigenvector of the smallest eigenvalue of `a`, and that eigenvalue
/// (in `a`'s units). `None` for the zero matrix or non-finite input.
pub(crate) fn smallest_eigenvector(a: &Sym3) -> Option<(V3, f64)> {
    let all = [a.a00, a.a01, a.a02, a.a11, a.a12, a.a22];
    let scale = all.iter().fold(0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let s = Sym3 {
        a00: a.a00 / scale,
        a01: a.a01 / scale,
        a02: a.a02 / scale,
        a11: a.a11 / scale,
        a12: a.a12 / scale,
        a22: a.a22 / scale,
    };
    let off = s.a01 * s.a01 + s.a02 * s.a02 + s.a12 * s.a12;
    if off <= 0.0 {
        // Diagonal: the smallest diagonal entry's axis.
        let d = [s.a00, s.a11, s.a22];
        let i = if d[0] <= d[1] && d[0] <= d[2] {
            0
        } else if d[1] <= d[2] {
            1
        } else {
            2
        };
        let mut v = [0.0; 3];
        v[i] = 1.0;
        return Some((v, d[i] * scale));
    }
    let q = (s.a00 + s.a11 + s.a22) / 3.0;
    let (b00, b11, b22) = (s.a00 - q, s.a11 - q, s.a22 - q);
    let p = ((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0).sqrt();
    let c00 = b11 * b22 - s.a12 * s.a12;
    let c01 = s.a01 * b22 - s.a12 * s.a02;
    let c02 = s.a01 * s.a12 - b11 * s.a02;
    let det = (b00 * c00 - s.a01 * c01 + s.a02 * c02) / (p * p * p);
    let half_det = (0.5 * det).clamp(-1.0, 1.0);
    let angle = half_det.acos() / 3.0;
    const TWO_THIRDS_PI: f64 = 2.094_395_102_393_195_5;
    let beta2 = angle.cos() * 2.0;
    let beta0 = (angle + TWO_THIRDS_PI).cos() * 2.0;
    let beta1 = -(beta0 + beta2);
    let eval = [q + p * beta0, q + p * beta1, q + p * beta2];
    let evec0 = if half_det >= 0.0 {
        // The largest eigenvalue is the most distinct: solve it first.
        let evec2 = eigenvector0(&s, eval[2]);
        let evec1 = eigenvector1(&s, evec2, eval[1]);
        cross(evec1, evec2)
    } else {
        eigenvector0(&s, eval[0])
    };
    Some((evec0, eval[0] * scale))
}

/// Eigenvector for a simple eigenvalue: the largest cross product of rows of `A - eI`.
fn eigenvector0(a: &Sym3, e: f64) -> V3 {
    let r0 = [a.a00 - e, a.a01, a.a02];
    let r1 = [a.a01, a.a11 - e, a.a12];
    let r2 = [a.a02, a.a12, a.a22 - e];
    let c = [cross(r0, r1), cross(r0, r2), cross(r1, r2)];
    let d = [dot(c[0], c[0]), dot(c[1], c[1]), dot(c[2], c[2])];
    let i = if d[0] >= d[1] && d[0] >= d[2] {
        0
    } else if d[1] >= d[2] {
        1
    } else {
        2
    };
    if d[i] <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let inv = 1.0 / d[i].sqrt();
    [c[i][0] * inv, c[i][1] * inv, c[i][2] * inv]
}

/// Eigenvector for eigenvalue `e`, orthogonal to the unit eigenvector `w`.
fn eigenvector1(a: &Sym3, w: V3, e: f64) -> V3 {
    let (u, v) = orthogonal_complement(w);
    let (au, av) = (a.mul(u), a.mul(v));
    let mut m00 = dot(u, au) - e;
    let mut m01 = dot(u, av);
    let mut m11 = dot(v, av) - e;
    let (abs00, abs01, abs11) = (m00.abs(), m01.abs(), m11.abs());
    let comb = |x: f64, y: f64| {
        [
            x * u[0] - y * v[0],
            x * u[1] - y * v[1],
            x * u[2] - y * v[2],
        ]
    };
    if abs00 >= abs11 {
        if abs00.max(abs01) <= 0.0 {
            return u;
        }
        if abs00 >= abs01 {
            m01 /= m00;
            m00 = 1.0 / (1.0 + m01 * m01).sqrt();
            m01 *= m00;
        } else {
            m00 /= m01;
            m01 = 1.0 / (1.0 + m00 * m00).sqrt();
            m00 *= m01;
        }
        comb(m01, m00)
    } else {
        if abs11.max(abs01) <= 0.0 {
            return u;
        }
        if abs11 >= abs01 {
            m01 /= m11;
            m11 = 1.0 / (1.0 + m01 * m01).sqrt();
            m01 *= m11;
        } else {
            m11 /= m01;
            m01 = 1.0 / (1.0 + m11 * m11).sqrt();
            m11 *= m01;
        }
        comb(m11, m01)
    }
}

/// Two unit vectors completing the unit vector `w` to a right-handed basis.
fn orthogonal_complement(w: V3) -> (V3, V3) {
    let u = if w[0].abs() > w[1].abs() {
        let inv = 1.0 / (w[0] * w[0] + w[2] * w[2]).sqrt();
        [-w[2] * inv, 0.0, w[0] * inv]
    } else {
        let inv = 1.0 / (w[1] * w[1] + w[2] * w[2]).sqrt();
        [0.0, w[2] * inv, -w[1] * inv]
    };
    (u, cross(w, u))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;
    use proptest::prelude::*;

    fn to_matrix(a: &Sym3) -> Matrix3<f64> {
        Matrix3::new(
            a.a00, a.a01, a.a02, a.a01, a.a11, a.a12, a.a02, a.a12, a.a22,
        )
    }

    proptest! {
        /// The closed form agrees with nalgebra's iterative solver on random
        /// positive semi-definite matrices (the covariances it is used on).
        #[test]
        fn eigensolver_matches_nalgebra(x in proptest::collection::vec(-1.0f64..1.0, 9),
                                        squash in 0.0f64..1.0) {
            let m = Matrix3::from_iterator(x.iter().cloned());
            let m = m * Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, squash));
            let c = m * m.transpose();
            let a = Sym3 { a00: c[(0,0)], a01: c[(0,1)], a02: c[(0,2)],
                           a11: c[(1,1)], a12: c[(1,2)], a22: c[(2,2)] };
            let (v, l) = smallest_eigenvector(&a).unwrap();
            let eig = to_matrix(&a).symmetric_eigen();
            let (imin, lmin) = eig.eigenvalues.iter().enumerate()
                .fold((0, f64::INFINITY), |b, (i, &e)| if e < b.1 { (i, e) } else { b });
            let scale = c.abs().max();
            prop_assert!((l - lmin).abs() <= 1e-9 * scale.max(1e-12));
            let vv = nalgebra::Vector3::from(v);
            prop_assert!((vv.norm() - 1.0).abs() < 1e-9);
            // Residual ||A v - l v|| small relative to the matrix scale.
            let r = (to_matrix(&a) * vv - vv * l).norm();
            prop_assert!(r <= 1e-7 * scale.max(1e-12), "residual {r}");
            // Same direction as nalgebra when the smallest eigenvalue is well separated.
            let mut others: Vec<f64> = eig.eigenvalues.iter().cloned().collect();
            others.remove(imin);
            let gap = others.iter().fold(f64::INFINITY, |g, &e| g.min(e - lmin));
            if gap > 1e-3 * scale {
                let w = eig.eigenvectors.column(imin).into_owned();
                prop_assert!(vv.dot(&w).abs() > 1.0 - 1e-6);
            }
        }
    }

    #[test]
    fn diagonal_and_zero_matrices() {
        let a = Sym3 {
            a00: 3.0,
            a01: 0.0,
            a02: 0.0,
            a11: 1.0,
            a12: 0.0,
            a22: 2.0,
        };
        assert_eq!(smallest_eigenvector(&a).unwrap(), ([0.0, 1.0, 0.0], 1.0));
        let z = Sym3 {
            a00: 0.0,
            a01: 0.0,
            a02: 0.0,
            a11: 0.0,
            a12: 0.0,
            a22: 0.0,
        };
        assert!(smallest_eigenvector(&z).is_none());
    }

    #[test]
    fn plane_normals_point_at_the_viewpoint() {
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                pts.push(Point3::new(i as f32 * 0.01, j as f32 * 0.01, 0.5));
            }
        }
        let mut cloud = PointCloud::from_points(pts);
        estimate_normals(
            &mut cloud,
            &NormalSettings::default(),
            Orientation::Toward(Point3::origin()),
        );
        for n in cloud.normals.as_ref().unwrap() {
            assert!((n - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-4, "{n:?}");
        }
        estimate_normals(
            &mut cloud,
            &NormalSettings::default(),
            Orientation::Along(Vector3::z()),
        );
        assert!(cloud.normals.as_ref().unwrap().iter().all(|n| n.z > 0.9999));
    }

    #[test]
    fn degenerate_neighbourhoods_get_the_reference() {
        let mut cloud = PointCloud::from_points(vec![Point3::new(1.0, 0.0, 0.0); 5]);
        estimate_normals(
            &mut cloud,
            &NormalSettings::default(),
            Orientation::Toward(Point3::origin()),
        );
        for n in cloud.normals.as_ref().unwrap() {
            assert!((n - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-6);
        }
    }
}
