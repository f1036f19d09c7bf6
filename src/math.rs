//! Scalar and vector aliases (nalgebra), the up axis, and angle and matrix helpers.
//!
//! Points and geometry use `f32` (a 1M-point cloud is 12 MB); rigid frames that are
//! reported to users (`canonical_from_sensor`) are `f64`.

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
}
