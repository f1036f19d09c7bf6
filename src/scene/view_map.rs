//! What the sensor saw in front of what: the nearest return per viewing direction,
//! for telling hidden surface from free space in single views.

use crate::cloud::PointCloud;
use crate::math::Point3;

/// Angular bin of the sensor's view map, radians (1 degree).
const VIEW_BIN: f32 = 0.017_453_3;

/// The nearest return per viewing direction from the sensor: what hides what.
pub(super) struct ViewMap {
    sensor: Point3,
    az0: i32,
    el0: i32,
    naz: usize,
    nel: usize,
    range: Vec<f32>,
}

impl ViewMap {
    fn key(sensor: &Point3, p: &Point3) -> (i32, i32, f32) {
        let d = p - sensor;
        let flat = (d.x * d.x + d.y * d.y).sqrt();
        let az = (d.y.atan2(d.x) / VIEW_BIN).floor() as i32;
        let el = (d.z.atan2(flat) / VIEW_BIN).floor() as i32;
        (az, el, d.norm())
    }

    pub(super) fn new(cloud: &PointCloud, sensor: Point3) -> ViewMap {
        let keys: Vec<(i32, i32, f32)> =
            cloud.points.iter().map(|p| Self::key(&sensor, p)).collect();
        let (mut a0, mut a1, mut e0, mut e1) = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
        for &(a, e, _) in &keys {
            a0 = a0.min(a);
            a1 = a1.max(a);
            e0 = e0.min(e);
            e1 = e1.max(e);
        }
        let naz = (a1 - a0 + 1).max(1) as usize;
        let nel = (e1 - e0 + 1).max(1) as usize;
        let mut range = vec![f32::INFINITY; naz * nel];
        for &(a, e, r) in &keys {
            let i = (e - e0) as usize * naz + (a - a0) as usize;
            range[i] = range[i].min(r);
        }
        ViewMap {
            sensor,
            az0: a0,
            el0: e0,
            naz,
            nel,
            range,
        }
    }

    /// True when something was seen in front of `p` along its ray from the sensor.
    pub(super) fn hidden(&self, p: &Point3) -> bool {
        let (a, e, r) = Self::key(&self.sensor, p);
        let (a, e) = (a - self.az0, e - self.el0);
        if a < 0 || e < 0 || a as usize >= self.naz || e as usize >= self.nel {
            return false;
        }
        self.range[e as usize * self.naz + a as usize] < r - 0.05
    }

    /// Where the return hiding `p` is (on `p`'s ray at the nearest range of its
    /// direction), when `p` is [`ViewMap::hidden`].
    pub(super) fn hider(&self, p: &Point3) -> Option<Point3> {
        if !self.hidden(p) {
            return None;
        }
        let (a, e, r) = Self::key(&self.sensor, p);
        let i = (e - self.el0) as usize * self.naz + (a - self.az0) as usize;
        Some(self.sensor + (p - self.sensor) * (self.range[i] / r.max(1e-6)))
    }
}
