//! Learned orientation preferences: a von Mises distribution per category over the
//! object's yaw relative to the bearing toward the room centre ("a monitor faces into
//! the room"), the room-independent orientation the open-area, height and
//! room-relative baselines take from training (paper section 5: "place objects in
//! orientations closest to those in the training set").

use super::room_frame::RoomFrame;
use super::room_info::RoomInfo;
use super::Example;
use crate::math::wrap_angle;
use crate::objects::Category;

/// Largest concentration of a learned von Mises (a category seen a few times, all
/// alike, must not collapse to a spike).
pub const MAX_KAPPA: f64 = 20.0;

/// A von Mises distribution: mean direction and concentration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VonMises {
    /// Mean direction, radians.
    pub mu: f64,
    /// Concentration (0: uniform).
    pub kappa: f64,
}

impl VonMises {
    /// Maximum-likelihood fit (mean in closed form, kappa by the Best-Fisher
    /// approximation of A^-1(R), capped at [`MAX_KAPPA`]); `None` for no angles.
    pub fn fit(angles: &[f64]) -> Option<VonMises> {
        if angles.is_empty() {
            return None;
        }
        let n = angles.len() as f64;
        let (s, c) = angles
            .iter()
            .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
        let r = ((s * s + c * c).sqrt() / n).min(1.0);
        let mu = if r < 1e-12 { 0.0 } else { s.atan2(c) };
        Some(VonMises {
            mu,
            kappa: kappa_from_r(r).min(MAX_KAPPA),
        })
    }

    /// kappa cos(a - mu): the log density up to a constant.
    pub fn log_score(&self, a: f64) -> f64 {
        self.kappa * (a - self.mu).cos()
    }
}

/// Best & Fisher (1981) approximation of the inverse of A(kappa) = I1/I0.
pub fn kappa_from_r(r: f64) -> f64 {
    if r < 0.53 {
        2.0 * r + r.powi(3) + 5.0 * r.powi(5) / 6.0
    } else if r < 0.85 {
        -0.4 + 1.39 * r + 0.43 / (1.0 - r)
    } else if r < 1.0 - 1e-9 {
        1.0 / (r.powi(3) - 4.0 * r.powi(2) + 3.0 * r)
    } else {
        f64::INFINITY
    }
}

/// The yaw of an object at (x, y) relative to the bearing toward the room centre.
pub fn relative_yaw(frame: &RoomFrame, x: f32, y: f32, yaw: f32) -> f64 {
    wrap_angle(yaw as f64 - frame.bearing_to_centre(x, y) as f64)
}

/// One von Mises per category (categories with a front only).
#[derive(Debug, Clone, Default)]
pub struct YawModels {
    per: [Option<VonMises>; 19],
}

impl YawModels {
    /// Fits the relative yaws of every labelled object with a front.
    pub fn fit(examples: &[Example<'_>]) -> YawModels {
        let mut angles: Vec<Vec<f64>> = vec![Vec::new(); 19];
        for ex in examples {
            let info = RoomInfo::of(ex.room);
            for o in ex.arrangement {
                if o.category.info().has_front {
                    angles[o.category.index()].push(relative_yaw(
                        &info.frame,
                        o.position.x,
                        o.position.y,
                        o.yaw,
                    ));
                }
            }
        }
        YawModels {
            per: std::array::from_fn(|i| VonMises::fit(&angles[i])),
        }
    }

    /// The model of `category`, if it has one.
    pub fn get(&self, category: Category) -> Option<&VonMises> {
        self.per[category.index()].as_ref()
    }

    /// Log score (kappa cos) of yaw `yaw` at (x, y) for `category`; 0 without a model.
    /// The same as `log_score(relative_yaw(..))`, by vectors (no atan2).
    pub fn score(&self, category: Category, frame: &RoomFrame, x: f32, y: f32, yaw: f32) -> f64 {
        let Some(m) = self.get(category) else {
            return 0.0;
        };
        if m.kappa == 0.0 {
            return 0.0;
        }
        let [cx, cy] = frame.centre();
        let (dx, dy) = ((cx - x) as f64, (cy - y) as f64);
        let r = (dx * dx + dy * dy).sqrt();
        let (ux, uy) = if r < 1e-3 {
            (1.0, 0.0)
        } else {
            (dx / r, dy / r)
        };
        let (s, c) = (yaw as f64 - m.mu).sin_cos();
        // cos(yaw - mu - bearing) with bearing = atan2(uy, ux).
        m.kappa * (c * ux + s * uy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn von_mises_fit_recovers_mean_and_orders_kappa() {
        let tight: Vec<f64> = (0..50)
            .map(|k| 1.0 + 0.05 * ((k % 5) as f64 - 2.0))
            .collect();
        let loose: Vec<f64> = (0..50)
            .map(|k| 1.0 + 0.6 * ((k % 5) as f64 - 2.0))
            .collect();
        let a = VonMises::fit(&tight).unwrap();
        let b = VonMises::fit(&loose).unwrap();
        assert!((a.mu - 1.0).abs() < 1e-9 && (b.mu - 1.0).abs() < 1e-9);
        assert!(a.kappa > 10.0 && b.kappa < 3.0, "{a:?} {b:?}");
        // Across the +-pi seam.
        let seam = VonMises::fit(&[3.1, -3.1]).unwrap();
        assert!((seam.mu.abs() - std::f64::consts::PI).abs() < 1e-9);
        assert!(VonMises::fit(&[]).is_none());
    }

    #[test]
    fn vector_score_matches_the_angle_form() {
        let frame = RoomFrame {
            theta: 0.3,
            lo: [0.0, 0.0],
            hi: [4.0, 3.0],
            source: "none",
        };
        let mut m = YawModels::default();
        m.per[Category::Monitor.index()] = Some(VonMises {
            mu: 0.7,
            kappa: 3.0,
        });
        for (x, y, yaw) in [(0.5f32, 0.4f32, 0.0f32), (3.0, 2.0, 2.5), (-1.0, 1.0, -2.0)] {
            let a = m.score(Category::Monitor, &frame, x, y, yaw);
            let b = m.per[Category::Monitor.index()]
                .unwrap()
                .log_score(relative_yaw(&frame, x, y, yaw));
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
        assert_eq!(m.score(Category::Book, &frame, 1.0, 1.0, 0.0), 0.0);
    }

    #[test]
    fn kappa_approximation_inverts_bessel_ratio() {
        // A(kappa) = I1/I0 by series; check A(kappa_from_r(r)) ~ r within 3%.
        let a = |k: f64| {
            let (mut i0, mut i1, mut t) = (0.0, 0.0, 1.0f64);
            for m in 0..60 {
                let mf = m as f64;
                if m > 0 {
                    t *= (k / 2.0).powi(2) / (mf * mf);
                }
                i0 += t;
                i1 += t * (k / 2.0) / (mf + 1.0);
            }
            i1 / i0
        };
        for r in [0.1, 0.3, 0.5, 0.6, 0.8, 0.9, 0.95] {
            let got = a(kappa_from_r(r));
            assert!((got - r).abs() < 0.03 * r, "r {r}: A(kappa) {got}");
        }
    }
}
