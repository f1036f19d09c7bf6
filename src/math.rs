//! Scalar and vector aliases, and the one place that converts nalgebra <-> glam.
//!
//! Points and geometry use `f32` (a 1M-point cloud is 12 MB); rigid frames that are
//! reported to users (`canonical_from_sensor`) are `f64`. parry3d 0.26+ speaks glam;
//! everything else in the crate speaks nalgebra, so conversions live here only.

/// Scalar used for points and geometry.
pub type Real = f32;
/// A point in 3D, metres.
pub type Point3 = nalgebra::Point3<Real>;
/// A vector in 3D.
pub type Vector3 = nalgebra::Vector3<Real>;
/// A 2D point on a horizontal grid, metres.
pub type Point2 = nalgebra::Point2<Real>;
/// A rigid transform used for reported frames (row-major when serialised).
pub type Rigid = nalgebra::Isometry3<f64>;
/// A 4x4 matrix for reported frames.
pub type Matrix4 = nalgebra::Matrix4<f64>;

/// The canonical up axis (+z).
pub fn up() -> Vector3 {
    Vector3::z()
}

/// nalgebra vector -> glam vector (for parry3d).
#[inline]
pub fn to_glam(v: &Vector3) -> parry3d::math::Vector {
    parry3d::math::Vector::new(v.x, v.y, v.z)
}

/// nalgebra point -> glam vector (for parry3d).
#[inline]
pub fn point_to_glam(p: &Point3) -> parry3d::math::Vector {
    parry3d::math::Vector::new(p.x, p.y, p.z)
}

/// glam vector (from parry3d) -> nalgebra vector.
#[inline]
pub fn from_glam(v: parry3d::math::Vector) -> Vector3 {
    Vector3::new(v.x, v.y, v.z)
}

/// A 4x4 as 16 row-major numbers, the layout of `arrangement.json`.
pub fn row_major(m: &Matrix4) -> [f64; 16] {
    let mut out = [0.0; 16];
    for r in 0..4 {
        for c in 0..4 {
            out[r * 4 + c] = m[(r, c)];
        }
    }
    out
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut x = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if x <= -std::f64::consts::PI {
        x += two_pi;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_range() {
        for k in -20..20 {
            let a = k as f64 * 0.7;
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI && w <= std::f64::consts::PI);
            assert!(
                ((a - w) / std::f64::consts::TAU).fract().abs() < 1e-9
                    || (1.0 - ((a - w) / std::f64::consts::TAU).fract().abs()) < 1e-9
            );
        }
    }

    #[test]
    fn glam_round_trip() {
        let v = Vector3::new(1.0, -2.0, 3.5);
        assert_eq!(from_glam(to_glam(&v)), v);
    }
}
