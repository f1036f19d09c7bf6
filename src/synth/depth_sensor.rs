//! A virtual depth sensor: ray casts a [`Room`]'s boxes through a pinhole camera, with
//! depth noise that grows with range, depth quantisation, a range window and grazing-
//! angle dropout, the way a Kinect-class sensor sees a room (SPEC 5).
//!
//! Camera frame: x right, y down, z forward (the PCL/OpenNI convention).

use super::parts::{Part, Room};
use crate::math::{Point3, Real, Vector3};
use rand::Rng;

/// Pinhole intrinsics, range window and noise model of a depth sensor.
#[derive(
    Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
pub struct DepthSensor {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Nearest valid depth, metres (Kinect: 0.4).
    pub min_depth: Real,
    /// Farthest valid depth, metres (Kinect: 4.0).
    pub max_depth: Real,
    /// Depth noise sigma(z) = `noise_a` + `noise_b` * (z - 0.4)^2, metres
    /// (Kinect: 0.0012 and 0.0019).
    pub noise_a: Real,
    /// See `noise_a`.
    pub noise_b: Real,
    /// Depth quantisation step, metres (default 0.001, the unit of a depth PNG).
    pub quantum: Real,
    /// Rays meeting a surface at more than this angle from its normal return nothing,
    /// degrees (default 80).
    pub max_incidence_deg: Real,
}

impl DepthSensor {
    /// A Kinect v1 (57° x 43° field of view, fx = fy = 525 at 640 x 480) at
    /// `width x height` pixels (the focal length scales with the width).
    pub fn kinect(width: u32, height: u32) -> Self {
        let s = width as f64 / 640.0;
        DepthSensor {
            width,
            height,
            fx: 525.0 * s,
            fy: 525.0 * s,
            cx: width as f64 / 2.0 - 0.5,
            cy: height as f64 / 2.0 - 0.5,
            min_depth: 0.4,
            max_depth: 4.0,
            noise_a: 0.0012,
            noise_b: 0.0019,
            quantum: 0.001,
            max_incidence_deg: 80.0,
        }
    }

    /// Depth noise standard deviation at depth `z`, metres.
    pub fn sigma(&self, z: Real) -> Real {
        self.noise_a + self.noise_b * (z - 0.4) * (z - 0.4)
    }
}

/// Where a sensor stands and what it looks at, world frame (z up).
#[derive(
    Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
pub struct Viewpoint {
    /// Optical centre, metres.
    pub eye: [Real; 3],
    /// A point on the optical axis, metres.
    pub target: [Real; 3],
}

impl Viewpoint {
    /// The rigid map from camera coordinates (x right, y down, z forward) to the world;
    /// the camera has no roll (its x axis is horizontal).
    pub fn world_from_camera(&self) -> crate::math::Rigid {
        let eye =
            nalgebra::Vector3::new(self.eye[0] as f64, self.eye[1] as f64, self.eye[2] as f64);
        let target = nalgebra::Vector3::new(
            self.target[0] as f64,
            self.target[1] as f64,
            self.target[2] as f64,
        );
        let forward = (target - eye).normalize();
        let right = forward.cross(&nalgebra::Vector3::z()).normalize();
        let down = forward.cross(&right);
        let m = nalgebra::Matrix3::from_columns(&[right, down, forward]);
        let rot = nalgebra::UnitQuaternion::from_matrix(&m);
        crate::math::Rigid::from_parts(nalgebra::Translation3::from(eye), rot)
    }
}

/// One simulated frame: depth along the optical axis and colour per pixel, row-major.
#[derive(Debug, Clone)]
pub struct DepthFrame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Depth z in metres, 0 where the sensor returned nothing.
    pub depth: Vec<Real>,
    /// Colour, 8-bit RGB (black where depth is 0).
    pub color: Vec<[u8; 3]>,
}

impl DepthFrame {
    /// Back-projects the valid pixels: (pixel index, camera-frame point, colour).
    pub fn points(&self, sensor: &DepthSensor) -> Vec<(u32, Point3, [u8; 3])> {
        let mut out = Vec::new();
        for (i, (&z, &c)) in self.depth.iter().zip(&self.color).enumerate() {
            if z <= 0.0 {
                continue;
            }
            let (u, v) = (
                (i as u32 % self.width) as f64,
                (i as u32 / self.width) as f64,
            );
            let x = ((u - sensor.cx) / sensor.fx) as Real * z;
            let y = ((v - sensor.cy) / sensor.fy) as Real * z;
            out.push((i as u32, Point3::new(x, y, z), c));
        }
        out
    }
}

/// The first box a ray meets: (distance along the ray, unit outward normal, part).
fn cast<'a>(
    parts: &'a [Part],
    origin: &Vector3,
    dir: &Vector3,
) -> Option<(Real, Vector3, &'a Part)> {
    let mut best: Option<(Real, Vector3, &Part)> = None;
    for p in parts {
        let b = &p.shape;
        let (s, c) = b.yaw.sin_cos();
        // Into the box frame: rotate by -yaw about the bottom centre.
        let rel = origin - b.bottom_center.coords;
        let o = Vector3::new(c * rel.x + s * rel.y, -s * rel.x + c * rel.y, rel.z);
        let d = Vector3::new(c * dir.x + s * dir.y, -s * dir.x + c * dir.y, dir.z);
        let lo = Vector3::new(-b.size.x / 2.0, -b.size.y / 2.0, 0.0);
        let hi = Vector3::new(b.size.x / 2.0, b.size.y / 2.0, b.size.z);
        let (mut t0, mut t1) = (0.0f32, Real::INFINITY);
        let mut axis = 0usize;
        let mut sign = 0.0f32;
        let mut hit = true;
        for k in 0..3 {
            if d[k].abs() < 1e-12 {
                if o[k] < lo[k] || o[k] > hi[k] {
                    hit = false;
                    break;
                }
                continue;
            }
            let (mut a, mut bb) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
            let mut sg = -1.0;
            if a > bb {
                std::mem::swap(&mut a, &mut bb);
                sg = 1.0;
            }
            if a > t0 {
                t0 = a;
                axis = k;
                sign = sg;
            }
            t1 = t1.min(bb);
            if t0 > t1 {
                hit = false;
                break;
            }
        }
        // Rays starting inside a box (t0 = 0, sign 0) see nothing of it.
        if !hit || sign == 0.0 || best.as_ref().is_some_and(|(t, _, _)| *t <= t0) {
            continue;
        }
        let mut nl = Vector3::zeros();
        nl[axis] = sign;
        let n = Vector3::new(c * nl.x - s * nl.y, s * nl.x + c * nl.y, nl.z);
        best = Some((t0, n, p));
    }
    best
}

/// A standard normal draw (Box-Muller), so the crate needs no distribution library.
fn normal<R: Rng>(rng: &mut R) -> Real {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as Real
}

/// Scans `room` from `view`: one ray per pixel, first hit, depth noise N(0, sigma(z))
/// along the ray, quantised to `sensor.quantum`; shading by incidence and a little
/// colour noise. Cost: width x height x parts ray-box tests.
pub fn scan<R: Rng>(
    room: &Room,
    sensor: &DepthSensor,
    view: &Viewpoint,
    rng: &mut R,
) -> DepthFrame {
    let pose = view.world_from_camera();
    let rot = pose.rotation.to_rotation_matrix().matrix().cast::<Real>();
    let eye = pose.translation.vector.cast::<Real>();
    let cos_max = sensor.max_incidence_deg.to_radians().cos();
    let n = (sensor.width * sensor.height) as usize;
    let mut depth = vec![0.0; n];
    let mut color = vec![[0u8; 3]; n];
    for v in 0..sensor.height {
        for u in 0..sensor.width {
            let i = (v * sensor.width + u) as usize;
            let ray_cam = Vector3::new(
                ((u as f64 - sensor.cx) / sensor.fx) as Real,
                ((v as f64 - sensor.cy) / sensor.fy) as Real,
                1.0,
            );
            let dir = (rot * ray_cam).normalize();
            let Some((t, normal_w, part)) = cast(&room.parts, &eye, &dir) else {
                continue;
            };
            let cos_inc = -normal_w.dot(&dir);
            // Noise is drawn for every pixel so dropouts do not shift the stream.
            let noise = normal(rng);
            let tint = [normal(rng), normal(rng), normal(rng)];
            let z = t / ray_cam.norm();
            if cos_inc < cos_max || z < sensor.min_depth || z > sensor.max_depth {
                continue;
            }
            let zn = z + noise * sensor.sigma(z);
            let zq = (zn / sensor.quantum).round() * sensor.quantum;
            if zq <= 0.0 {
                continue;
            }
            depth[i] = zq;
            let shade = 0.55 + 0.45 * cos_inc;
            let base = part.kind.color();
            for k in 0..3 {
                color[i][k] = (base[k] as Real * shade + 4.0 * tint[k]).clamp(0.0, 255.0) as u8;
            }
        }
    }
    DepthFrame {
        width: sensor.width,
        height: sensor.height,
        depth,
        color,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::parts::{OfficeSettings, Room};

    #[test]
    fn camera_axes_follow_the_pcl_convention() {
        let v = Viewpoint {
            eye: [0.0, 0.0, 1.5],
            target: [1.0, 0.0, 1.5],
        };
        let t = v.world_from_camera();
        let z = t.rotation * nalgebra::Vector3::z();
        let y = t.rotation * nalgebra::Vector3::y();
        assert!((z - nalgebra::Vector3::x()).norm() < 1e-9, "forward {z}");
        assert!((y + nalgebra::Vector3::z()).norm() < 1e-9, "down {y}");
    }

    #[test]
    fn floor_depth_matches_geometry_within_noise() {
        // Straight down onto the floor from 1.5 m: every pixel's world z is ~0.
        let room = Room::office(
            &OfficeSettings::default(),
            &mut crate::rng::stream(1, "room", 0),
        );
        let sensor = DepthSensor::kinect(64, 48);
        let view = Viewpoint {
            eye: [2.0, 1.2, 1.5],
            target: [2.0, 1.2001, 0.0],
        };
        let frame = scan(&room, &sensor, &view, &mut crate::rng::stream(1, "scan", 0));
        let pose = view.world_from_camera();
        let pts = frame.points(&sensor);
        assert!(pts.len() > 64 * 48 * 9 / 10, "{} valid", pts.len());
        let tol = 4.0 * sensor.sigma(1.6) + sensor.quantum;
        for (_, p, _) in &pts {
            let w = pose * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64);
            assert!(w.z.abs() < tol as f64, "floor point at z {}", w.z);
        }
    }

    #[test]
    fn ray_hits_the_nearest_box() {
        let room = Room::office(
            &OfficeSettings::default(),
            &mut crate::rng::stream(1, "room", 0),
        );
        let h = room.facts.desk_height;
        let [x, y] = room.facts.desk_center;
        let (t, n, part) = cast(
            &room.parts,
            &Vector3::new(x, y, 2.0),
            &Vector3::new(0.0, 0.0, -1.0),
        )
        .unwrap();
        assert_eq!(part.kind, crate::synth::parts::PartKind::Desk);
        assert!((t - (2.0 - h)).abs() < 1e-5);
        assert!((n - Vector3::z()).norm() < 1e-6);
    }
}
