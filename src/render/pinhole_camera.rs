//! A level pinhole camera for perspective pictures of a scan: where it stands, which
//! way it looks, its focal length and image size; projection of canonical-frame
//! points to pixels; and the two viewpoints the pictures use (the sensor's own, for a
//! single view, and a standing person's from a corner of the room, for fused clouds).

use super::raster::Pt;
use crate::cloud::PointCloud;
use crate::math::{Point3, Rigid, Vector3};

/// A pinhole camera looking along `forward`, its image x along `right` and image y
/// along `down` (an orthonormal, right-handed frame: `right x down = forward`).
///
/// Pixel of a point with camera coordinates `(x, y, z)` (`z` the depth along
/// `forward`): `(center[0] + focal x / z, center[1] + focal y / z)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    /// Centre of projection, canonical frame, metres.
    pub eye: Point3,
    /// Image x direction (unit).
    pub right: Vector3,
    /// Image y direction (unit).
    pub down: Vector3,
    /// Viewing direction (unit).
    pub forward: Vector3,
    /// Focal length, pixels.
    pub focal: f32,
    /// Principal point, pixels.
    pub center: Pt,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Nearest depth drawn, metres (default 0.05).
    pub near: f32,
}

/// Points above this height are left out of views from inside a room (ceilings
/// would hide everything), metres.
pub const CEILING_CUT: f32 = super::topdown_map::CEILING_CUT;

impl PinholeCamera {
    /// A camera at `eye` looking along `forward`, kept level: image x is horizontal
    /// (`forward x z`), image y points down. `focal` in pixels, principal point at
    /// the image centre. `None` when `forward` is (nearly) vertical or not finite.
    pub fn level(
        eye: Point3,
        forward: Vector3,
        focal: f32,
        width: u32,
        height: u32,
    ) -> Option<PinholeCamera> {
        let f = forward.try_normalize(1e-6)?;
        let right = f.cross(&Vector3::z()).try_normalize(1e-3)?;
        let down = f.cross(&right);
        (focal.is_finite() && focal > 0.0 && eye.coords.iter().all(|v| v.is_finite())).then_some(
            PinholeCamera {
                eye,
                right,
                down,
                forward: f,
                focal,
                center: [width as f32 * 0.5, height as f32 * 0.5],
                width,
                height,
                near: 0.05,
            },
        )
    }

    /// Camera coordinates `(x right, y down, z depth)` of canonical point `p`.
    pub fn to_camera(&self, p: &Point3) -> [f32; 3] {
        let d = p - self.eye;
        [d.dot(&self.right), d.dot(&self.down), d.dot(&self.forward)]
    }

    /// The pixel of camera coordinates `c` (depth must be positive).
    pub fn pixel_of_camera(&self, c: [f32; 3]) -> Pt {
        [
            self.center[0] + self.focal * c[0] / c[2],
            self.center[1] + self.focal * c[1] / c[2],
        ]
    }

    /// The pixel and depth of canonical point `p`; `None` nearer than `near`.
    pub fn project(&self, p: &Point3) -> Option<(Pt, f32)> {
        let c = self.to_camera(p);
        (c[2] >= self.near).then(|| (self.pixel_of_camera(c), c[2]))
    }

    /// The depth at which the ray through pixel position `px` meets the plane
    /// through camera point `q` with camera-frame normal `n`; `None` when parallel
    /// or behind the camera.
    pub fn depth_on_plane(&self, px: Pt, q: [f32; 3], n: [f32; 3]) -> Option<f32> {
        let dir = [
            (px[0] - self.center[0]) / self.focal,
            (px[1] - self.center[1]) / self.focal,
            1.0,
        ];
        let den = n[0] * dir[0] + n[1] * dir[1] + n[2];
        if den.abs() < 1e-9 {
            return None;
        }
        let t = (n[0] * q[0] + n[1] * q[1] + n[2] * q[2]) / den;
        (t > 0.0).then_some(t)
    }

    /// The camera of `forward` from `eye` whose image frames the middle 98% (by
    /// angle, each axis) of `points` that lie ahead, plus a 4% margin: `width` px
    /// wide, its height following the framed aspect (clamped to 0.5-1.0 of the
    /// width). `None` when fewer than 10 points lie ahead or the direction is vertical.
    pub fn framing(
        eye: Point3,
        forward: Vector3,
        points: &[Point3],
        width: u32,
    ) -> Option<PinholeCamera> {
        PinholeCamera::framing_at_least(eye, forward, points, width, 0.0)
    }

    /// [`PinholeCamera::framing`] with the horizontal range of `tan` angles at least
    /// `min_range` (1.15 is a 60 degree field of view), widened about its middle;
    /// it needs only one point ahead.
    pub fn framing_at_least(
        eye: Point3,
        forward: Vector3,
        points: &[Point3],
        width: u32,
        min_range: f32,
    ) -> Option<PinholeCamera> {
        let base = PinholeCamera::level(eye, forward, 1.0, 1, 1)?;
        let step = (points.len() / 40_000).max(1);
        let (mut ax, mut ay) = (Vec::new(), Vec::new());
        for p in points.iter().step_by(step) {
            let c = base.to_camera(p);
            if c[2] > 0.1 && c[0].is_finite() && c[1].is_finite() {
                let (x, y) = (c[0] / c[2], c[1] / c[2]);
                // at most ~75 degrees off axis
                if x.abs() < 3.7 && y.abs() < 3.7 {
                    ax.push(x);
                    ay.push(y);
                }
            }
        }
        if ax.is_empty() || (ax.len() < 10 && min_range <= 0.0) {
            return None;
        }
        let range = |v: &mut Vec<f32>| {
            v.sort_by(f32::total_cmp);
            let n = v.len();
            let (lo, hi) = (v[n / 100], v[(n * 99 / 100).min(n - 1)]);
            let m = (hi - lo).max(0.05) * 0.04;
            (lo - m, hi + m)
        };
        let (mut x0, mut x1) = range(&mut ax);
        if x1 - x0 < min_range {
            let mid = 0.5 * (x0 + x1);
            x0 = mid - 0.5 * min_range;
            x1 = mid + 0.5 * min_range;
        }
        let (y0, y1) = range(&mut ay);
        let w = width.max(64) as f32;
        let focal = w / (x1 - x0);
        let mut h = focal * (y1 - y0);
        let mut y0 = y0;
        // too tall or too flat: keep the middle at the clamped aspect
        if !(0.5 * w..=w).contains(&h) {
            h = h.clamp(0.5 * w, w);
            y0 = 0.5 * (y0 + y1) - 0.5 * h / focal;
        }
        Some(PinholeCamera {
            focal,
            center: [-x0 * focal, -y0 * focal],
            width: w as u32,
            height: h.round() as u32,
            ..base
        })
    }

    /// The sensor's own view of a single scan: at `sensor`, looking along the
    /// sensor's optical axis (+z of the sensor frame, mapped by
    /// `canonical_from_sensor`), kept level, framing `cloud`. `None` when less than
    /// 85% of the points lie ahead of it (not one view: a fused or panoramic cloud).
    pub fn sensor_view(
        sensor: Point3,
        canonical_from_sensor: &Rigid,
        cloud: &PointCloud,
        width: u32,
    ) -> Option<PinholeCamera> {
        let axis = canonical_from_sensor.rotation * nalgebra::Vector3::<f64>::z();
        let forward = Vector3::new(axis.x as f32, axis.y as f32, axis.z as f32);
        let step = (cloud.points.len() / 20_000).max(1);
        let (mut ahead, mut all) = (0usize, 0usize);
        for p in cloud.points.iter().step_by(step) {
            all += 1;
            if (p - sensor).dot(&forward) > 0.05 {
                ahead += 1;
            }
        }
        if all == 0 || (ahead as f32) < 0.85 * all as f32 {
            return None;
        }
        // a camera looking straight down keeps its pitch just off vertical
        let forward = if forward.xy().norm() < 0.05 {
            Vector3::new(0.0, 0.05, -1.0)
        } else {
            forward
        };
        PinholeCamera::framing(sensor, forward, &cloud.points, width)
    }

    /// A standing person's view of a fused cloud: eyes at `eye_height` metres, up to
    /// 3 m from the centre of `focus` (the placed objects; the scan's centre when
    /// empty) in whichever of eight directions sees most of the focus unoccluded by
    /// the scan (ties: the farther eye, for the wider view), looking at that centre
    /// 0.6 m above the floor, framing the points below [`CEILING_CUT`] farther than
    /// [`CORNER_CLEARANCE`] from the eye and within the focus's spread plus 1.2 m (at
    /// least 2 m) of its centre.
    pub fn corner_view(
        cloud: &PointCloud,
        focus: &[Point3],
        eye_height: f32,
        width: u32,
    ) -> Option<PinholeCamera> {
        let step = (cloud.points.len() / 200_000).max(1);
        let below: Vec<Point3> = cloud
            .points
            .iter()
            .step_by(step)
            .filter(|p| p.z < CEILING_CUT && p.z > -0.2)
            .copied()
            .collect();
        if below.len() < 10 {
            return None;
        }
        // robust horizontal extent: 1st-99th percentiles
        let mut xs: Vec<f32> = below.iter().map(|p| p.x).collect();
        let mut ys: Vec<f32> = below.iter().map(|p| p.y).collect();
        xs.sort_by(f32::total_cmp);
        ys.sort_by(f32::total_cmp);
        let q = |v: &[f32], f: f32| v[((v.len() - 1) as f32 * f) as usize];
        let (x0, x1, y0, y1) = (q(&xs, 0.01), q(&xs, 0.99), q(&ys, 0.01), q(&ys, 0.99));
        let target = if focus.is_empty() {
            [(x0 + x1) * 0.5, (y0 + y1) * 0.5]
        } else {
            let n = focus.len() as f32;
            let s = focus
                .iter()
                .fold([0.0, 0.0], |a, p| [a[0] + p.x, a[1] + p.y]);
            [s[0] / n, s[1] / n]
        };
        let look = Point3::new(target[0], target[1], 0.6);
        let cells = OccupiedCells::new(&below, 0.06);
        let targets: Vec<Point3> = if focus.is_empty() {
            vec![look]
        } else {
            focus
                .iter()
                .map(|p| p + Vector3::new(0.0, 0.0, 0.05))
                .collect()
        };
        let mut best: Option<(usize, f32, Point3)> = None;
        for k in 0..8 {
            let a = k as f32 * std::f32::consts::FRAC_PI_4 + 0.3;
            let (dy, dx) = a.sin_cos();
            // distance to the extent's boundary along (dx, dy), at most 3 m
            let reach = |lo: f32, hi: f32, p: f32, d: f32| {
                if d > 1e-6 {
                    (hi - p) / d
                } else if d < -1e-6 {
                    (lo - p) / d
                } else {
                    f32::INFINITY
                }
            };
            let r = reach(x0, x1, target[0], dx)
                .min(reach(y0, y1, target[1], dy))
                .min(3.0)
                - 0.2;
            if r < 1.0 {
                continue;
            }
            let eye = Point3::new(target[0] + r * dx, target[1] + r * dy, eye_height);
            let hidden = targets
                .iter()
                .filter(|t| cells.blocked(&eye, t, CORNER_CLEARANCE, 0.15))
                .count();
            let better = match best {
                None => true,
                Some((h, d, _)) => hidden < h || (hidden == h && r > d),
            };
            if better {
                best = Some((hidden, r, eye));
            }
        }
        let eye = match best {
            Some((_, _, e)) => e,
            None => Point3::new(x0, y0, eye_height),
        };
        // frame the focus (its objects from the floor to 0.5 m above them) at a
        // field of view of at least 60 degrees; the whole scan when there is none
        let framed: Vec<Point3> = if focus.is_empty() {
            below
                .iter()
                .filter(|p| (*p - eye).norm() > CORNER_CLEARANCE)
                .copied()
                .collect()
        } else {
            focus
                .iter()
                .flat_map(|p| {
                    [
                        Point3::new(p.x, p.y, 0.0),
                        *p,
                        p + Vector3::new(0.0, 0.0, 0.5),
                    ]
                })
                .collect()
        };
        let mut cam = PinholeCamera::framing_at_least(eye, look - eye, &framed, width, 1.15)?;
        cam.near = CORNER_CLEARANCE;
        Some(cam)
    }
}

/// Points nearer than this to a corner view's eye are left out (walls beside the
/// viewer), metres.
pub const CORNER_CLEARANCE: f32 = 0.6;

/// Occupied cells of a point set (a hash set of cubic cells), for line-of-sight tests.
struct OccupiedCells {
    cell: f32,
    set: std::collections::HashSet<(i32, i32, i32)>,
}

impl OccupiedCells {
    fn new(points: &[Point3], cell: f32) -> Self {
        let set = points
            .iter()
            .map(|p| {
                (
                    (p.x / cell).floor() as i32,
                    (p.y / cell).floor() as i32,
                    (p.z / cell).floor() as i32,
                )
            })
            .collect();
        OccupiedCells { cell, set }
    }

    /// Whether the segment from `a` to `b` passes an occupied cell, skipping the
    /// first `skip_a` metres and the last `skip_b`.
    fn blocked(&self, a: &Point3, b: &Point3, skip_a: f32, skip_b: f32) -> bool {
        let d = b - a;
        let len = d.norm();
        let n = (len / (self.cell * 0.5)).ceil() as usize;
        (0..n).any(|k| {
            let t = k as f32 / n as f32 * len;
            if t < skip_a || t > len - skip_b {
                return false;
            }
            let p = a + d * (t / len);
            self.set.contains(&(
                (p.x / self.cell).floor() as i32,
                (p.y / self.cell).floor() as i32,
                (p.z / self.cell).floor() as i32,
            ))
        })
    }
}

/// Where a perspective picture is seen from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Viewpoint {
    /// The sensor of a single view.
    Sensor,
    /// A standing person looking at the objects in a fused room.
    Corner,
}

impl Viewpoint {
    /// Words for a title (`from the sensor`).
    pub fn describe(self) -> &'static str {
        match self {
            Viewpoint::Sensor => "seen from the sensor",
            Viewpoint::Corner => "seen by a standing person, eyes at 1.7 m",
        }
    }
}

/// The camera for a scan: the sensor's view ([`PinholeCamera::sensor_view`]) when
/// `sensor` is known and the cloud is one view, else a standing person's view at 1.7 m
/// ([`PinholeCamera::corner_view`]) looking at `focus`. `None` for an empty cloud.
pub fn scan_camera(
    sensor: Option<Point3>,
    canonical_from_sensor: &Rigid,
    cloud: &PointCloud,
    focus: &[Point3],
    width: u32,
) -> Option<(PinholeCamera, Viewpoint)> {
    if let Some(s) = sensor {
        if let Some(c) = PinholeCamera::sensor_view(s, canonical_from_sensor, cloud, width) {
            return Some((c, Viewpoint::Sensor));
        }
    }
    PinholeCamera::corner_view(cloud, focus, 1.7, width).map(|c| (c, Viewpoint::Corner))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_camera_axes_are_orthonormal_and_level() {
        let c = PinholeCamera::level(
            Point3::new(0.0, 0.0, 1.0),
            Vector3::new(0.0, 1.0, -0.3),
            500.0,
            640,
            480,
        )
        .unwrap();
        assert!(c.right.z.abs() < 1e-6, "right is horizontal");
        assert!(c.down.z < 0.0, "down points down");
        assert!((c.right.cross(&c.down) - c.forward).norm() < 1e-5);
        assert!(PinholeCamera::level(Point3::origin(), Vector3::z(), 500.0, 10, 10).is_none());
    }

    #[test]
    fn depth_on_plane_matches_projection() {
        let c = PinholeCamera::level(Point3::origin(), Vector3::y(), 400.0, 400, 300).unwrap();
        let p = Point3::new(0.3, 2.0, -0.2);
        let cam = c.to_camera(&p);
        let (px, z) = c.project(&p).unwrap();
        // a plane through p facing the camera
        let d = c.depth_on_plane(px, cam, [0.2, -0.1, -1.0]).unwrap();
        assert!((d - z).abs() < 1e-4, "{d} vs {z}");
    }
}
