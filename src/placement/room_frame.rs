//! The room's own axes and extent, found from the perceived scan, for the baselines'
//! room-relative coordinates (paper section 5, "Room - object context") and the yaw
//! models' reference direction (the room centre).
//!
//! Gravity fixes only z, so the canonical x axis is arbitrary: the room's axes come
//! from the dominant wall direction (the mode of the horizontal normals' angles,
//! modulo 90 degrees), its extent from the 1st-99th percentiles of the cloud's points
//! along them, the first axis (u) along the longer side. Which end of an axis is which
//! cannot be told from the geometry alone, so relative coordinates are *folded*:
//! 0 at a wall, 1 at the centre line (see [`RoomFrame::relative`]).

use crate::math::Point3;
use crate::objects::surface_orientation;
use crate::scene::SurfaceKind;
use crate::Scene;
use std::f32::consts::FRAC_PI_2;

/// Points sampled for the extent and wall direction (a strided subset).
const MAX_SAMPLES: usize = 20_000;
/// Smallest extent of a room side, metres (guards a degenerate scan).
pub const MIN_EXTENT: f32 = 1.0;
/// Percentile of the extent at each end (robust to stray points through windows).
const TAIL: f64 = 0.01;

/// A room's axes and extent in the canonical frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoomFrame {
    /// Direction of the room's u axis (its longer side), radians in [0, pi).
    pub theta: f32,
    /// Lower ends of the extent along (u, v), metres.
    pub lo: [f32; 2],
    /// Upper ends of the extent along (u, v), metres (at least [`MIN_EXTENT`] above `lo`).
    pub hi: [f32; 2],
    /// Where the direction came from: `"walls"`, `"floor"` or `"none"`.
    pub source: &'static str,
}

impl RoomFrame {
    /// The frame of a perceived scene (see the module doc). Never fails: a scan with
    /// no usable walls takes the floor surface's orientation, an empty one the
    /// canonical axes around the origin.
    pub fn of(scene: &Scene) -> RoomFrame {
        let pts = &scene.cloud.points;
        let stride = pts.len().div_ceil(MAX_SAMPLES).max(1);
        let (theta, source) = match wall_direction(scene, stride) {
            Some(t) => (t, "walls"),
            None => match scene
                .surfaces
                .iter()
                .filter(|s| s.kind == SurfaceKind::Floor)
                .max_by(|a, b| a.area.total_cmp(&b.area))
            {
                Some(f) => (surface_orientation(f), "floor"),
                None => (0.0, "none"),
            },
        };
        let mut frame = RoomFrame::extent_along(pts, stride, theta);
        frame.source = source;
        let ext = |f: &RoomFrame, a: usize| f.hi[a] - f.lo[a];
        if ext(&frame, 1) > ext(&frame, 0) {
            let mut turned = RoomFrame::extent_along(pts, stride, theta + FRAC_PI_2);
            turned.source = source;
            frame = turned;
        }
        frame
    }

    fn extent_along(pts: &[Point3], stride: usize, theta: f32) -> RoomFrame {
        let theta = theta.rem_euclid(std::f32::consts::PI);
        let (s, c) = theta.sin_cos();
        let mut us = Vec::with_capacity(pts.len() / stride + 1);
        let mut vs = Vec::with_capacity(pts.len() / stride + 1);
        for p in pts.iter().step_by(stride) {
            if p.x.is_finite() && p.y.is_finite() {
                us.push(c * p.x + s * p.y);
                vs.push(-s * p.x + c * p.y);
            }
        }
        let (u0, u1) = tails(&mut us);
        let (v0, v1) = tails(&mut vs);
        let grow = |a: f32, b: f32| {
            let m = 0.5 * (a + b);
            let h = 0.5 * (b - a).max(MIN_EXTENT);
            (m - h, m + h)
        };
        let (u0, u1) = grow(u0, u1);
        let (v0, v1) = grow(v0, v1);
        RoomFrame {
            theta,
            lo: [u0, v0],
            hi: [u1, v1],
            source: "none",
        }
    }

    /// (u, v) of a canonical point, metres along the room's axes.
    pub fn uv(&self, x: f32, y: f32) -> [f32; 2] {
        let (s, c) = self.theta.sin_cos();
        [c * x + s * y, -s * x + c * y]
    }

    /// The room's centre (x, y), canonical frame.
    pub fn centre(&self) -> [f32; 2] {
        let (s, c) = self.theta.sin_cos();
        let u = 0.5 * (self.lo[0] + self.hi[0]);
        let v = 0.5 * (self.lo[1] + self.hi[1]);
        [c * u - s * v, s * u + c * v]
    }

    /// Extent (u side, v side), metres; u is the longer.
    pub fn extent(&self) -> [f32; 2] {
        [self.hi[0] - self.lo[0], self.hi[1] - self.lo[1]]
    }

    /// Folded relative coordinates of (x, y) along (u, v), each in [0, 1]: 0 at (or
    /// beyond) a wall, 1 on the centre line. Folding makes them independent of which
    /// end of an axis is which, which the scan cannot tell.
    pub fn relative(&self, x: f32, y: f32) -> [f32; 2] {
        let [u, v] = self.uv(x, y);
        let fold = |t: f32, lo: f32, hi: f32| {
            let r = ((t - lo) / (hi - lo)).clamp(0.0, 1.0);
            1.0 - (2.0 * r - 1.0).abs()
        };
        [
            fold(u, self.lo[0], self.hi[0]),
            fold(v, self.lo[1], self.hi[1]),
        ]
    }

    /// Bearing (radians) from (x, y) toward the room centre; 0 at the centre itself.
    pub fn bearing_to_centre(&self, x: f32, y: f32) -> f32 {
        let [cx, cy] = self.centre();
        let (dx, dy) = (cx - x, cy - y);
        if dx * dx + dy * dy < 1e-6 {
            0.0
        } else {
            dy.atan2(dx)
        }
    }
}

/// The 1st and 99th percentiles of `v` (0, 0 when empty).
fn tails(v: &mut [f32]) -> (f32, f32) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let n = v.len();
    let k0 = ((n - 1) as f64 * TAIL).round() as usize;
    let k1 = ((n - 1) as f64 * (1.0 - TAIL)).round() as usize;
    let a = *v.select_nth_unstable_by(k0, |a, b| a.total_cmp(b)).1;
    let b = *v.select_nth_unstable_by(k1, |a, b| a.total_cmp(b)).1;
    (a, b)
}

/// The dominant wall direction in [0, pi/2): the mode of the angles (modulo 90
/// degrees) of normals within 30 degrees of horizontal, on a 1-degree histogram
/// smoothed over +-2 degrees, refined by the 4-fold circular mean within +-3 degrees.
/// `None` without normals or with fewer than 200 such normals.
fn wall_direction(scene: &Scene, stride: usize) -> Option<f32> {
    let normals = scene.cloud.normals.as_ref()?;
    const BINS: usize = 90;
    let mut hist = [0.0f64; BINS];
    let mut angles = Vec::new();
    for n in normals.iter().step_by(stride) {
        if !(n.z.abs() < 0.5 && n.x.is_finite() && n.y.is_finite()) {
            continue;
        }
        let a = n.y.atan2(n.x).rem_euclid(FRAC_PI_2);
        let b = ((a / FRAC_PI_2 * BINS as f32) as usize).min(BINS - 1);
        hist[b] += 1.0;
        angles.push(a);
    }
    if angles.len() < 200 {
        return None;
    }
    let smooth = |b: usize| -> f64 { (0..5).map(|k| hist[(b + BINS + k - 2) % BINS]).sum() };
    let best = (0..BINS)
        .max_by(|&a, &b| smooth(a).total_cmp(&smooth(b)).then(b.cmp(&a)))
        .unwrap_or(0);
    let centre = (best as f32 + 0.5) / BINS as f32 * FRAC_PI_2;
    // 4-fold circular mean of the angles near the mode.
    let (mut sx, mut sy) = (0.0f64, 0.0f64);
    for &a in &angles {
        let d = (a - centre + FRAC_PI_2 * 1.5).rem_euclid(FRAC_PI_2) - FRAC_PI_2 * 0.5;
        if d.abs() <= 3f32.to_radians() {
            let t = 4.0 * a as f64;
            sx += t.cos();
            sy += t.sin();
        }
    }
    let t = if sx == 0.0 && sy == 0.0 {
        centre
    } else {
        (sy.atan2(sx) / 4.0) as f32
    };
    Some(t.rem_euclid(FRAC_PI_2))
}
