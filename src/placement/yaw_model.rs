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

pub use crate::model::VonMises;

/// The maximum-likelihood von Mises of `angles` (mean in closed form, kappa by
/// inverting A(kappa), capped at [`MAX_KAPPA`]); `None` for no angles.
pub fn fit_yaws(angles: &[f64]) -> Option<VonMises> {
    VonMises::fit(angles, None, MAX_KAPPA)
}

/// kappa cos(a - mu): the log density of `v` at `a` up to a constant.
pub fn log_score(v: &VonMises, a: f64) -> f64 {
    v.kappa() * (a - v.mu()).cos()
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
            per: std::array::from_fn(|i| fit_yaws(&angles[i])),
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
        if m.kappa() == 0.0 {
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
        let (s, c) = (yaw as f64 - m.mu()).sin_cos();
        // cos(yaw - mu - bearing) with bearing = atan2(uy, ux).
        m.kappa() * (c * ux + s * uy)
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
        let a = fit_yaws(&tight).unwrap();
        let b = fit_yaws(&loose).unwrap();
        assert!((a.mu() - 1.0).abs() < 1e-9 && (b.mu() - 1.0).abs() < 1e-9);
        assert!(a.kappa() > 10.0 && b.kappa() < 3.0, "{a:?} {b:?}");
        assert!(a.kappa() <= MAX_KAPPA);
        // Across the +-pi seam.
        let seam = fit_yaws(&[3.1, -3.1]).unwrap();
        assert!((seam.mu().abs() - std::f64::consts::PI).abs() < 1e-9);
        assert!(fit_yaws(&[]).is_none());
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
        m.per[Category::Monitor.index()] = Some(VonMises::new(0.7, 3.0).unwrap());
        for (x, y, yaw) in [(0.5f32, 0.4f32, 0.0f32), (3.0, 2.0, 2.5), (-1.0, 1.0, -2.0)] {
            let a = m.score(Category::Monitor, &frame, x, y, yaw);
            let b = log_score(
                &m.per[Category::Monitor.index()].unwrap(),
                relative_yaw(&frame, x, y, yaw),
            );
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
        assert_eq!(m.score(Category::Book, &frame, 1.0, 1.0, 0.0), 0.0);
    }
}
