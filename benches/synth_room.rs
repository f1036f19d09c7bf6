//! A seeded, room-like synthetic cloud for the benches: floor, four walls, a table and
//! a box, sampled uniformly by area with 3 mm Gaussian noise, plus 0.5 % stray points.
//! Shared by `benches/perception.rs` and `benches/ops.rs` (included with `#[path]`).

#![allow(dead_code)]

use place_cloud::cloud::PointCloud;
use place_cloud::math::Point3;
use rand::Rng as _;

/// An axis-aligned rectangle patch: a corner, two edge vectors, a colour.
struct Patch {
    o: [f32; 3],
    u: [f32; 3],
    v: [f32; 3],
    rgb: [u8; 3],
}

impl Patch {
    fn area(&self) -> f32 {
        let (u, v) = (self.u, self.v);
        let c = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
    }
}

fn patches() -> Vec<Patch> {
    let (w, d, h) = (5.0f32, 4.0f32, 2.6f32);
    let mut p = vec![
        Patch {
            o: [0.0, 0.0, 0.0],
            u: [w, 0.0, 0.0],
            v: [0.0, d, 0.0],
            rgb: [140, 120, 100],
        },
        Patch {
            o: [0.0, 0.0, 0.0],
            u: [w, 0.0, 0.0],
            v: [0.0, 0.0, h],
            rgb: [220, 220, 210],
        },
        Patch {
            o: [0.0, d, 0.0],
            u: [w, 0.0, 0.0],
            v: [0.0, 0.0, h],
            rgb: [210, 220, 220],
        },
        Patch {
            o: [0.0, 0.0, 0.0],
            u: [0.0, d, 0.0],
            v: [0.0, 0.0, h],
            rgb: [220, 210, 220],
        },
        Patch {
            o: [w, 0.0, 0.0],
            u: [0.0, d, 0.0],
            v: [0.0, 0.0, h],
            rgb: [200, 200, 200],
        },
        // Table top at 0.75 m, 1.6 x 0.8 m.
        Patch {
            o: [1.5, 1.2, 0.75],
            u: [1.6, 0.0, 0.0],
            v: [0.0, 0.8, 0.0],
            rgb: [120, 80, 40],
        },
    ];
    // A 0.4 m box on the floor: top and four sides.
    let (bx, by, s) = (3.8f32, 2.8f32, 0.4f32);
    p.push(Patch {
        o: [bx, by, s],
        u: [s, 0.0, 0.0],
        v: [0.0, s, 0.0],
        rgb: [60, 90, 160],
    });
    p.push(Patch {
        o: [bx, by, 0.0],
        u: [s, 0.0, 0.0],
        v: [0.0, 0.0, s],
        rgb: [60, 90, 160],
    });
    p.push(Patch {
        o: [bx, by + s, 0.0],
        u: [s, 0.0, 0.0],
        v: [0.0, 0.0, s],
        rgb: [60, 90, 160],
    });
    p.push(Patch {
        o: [bx, by, 0.0],
        u: [0.0, s, 0.0],
        v: [0.0, 0.0, s],
        rgb: [60, 90, 160],
    });
    p.push(Patch {
        o: [bx + s, by, 0.0],
        u: [0.0, s, 0.0],
        v: [0.0, 0.0, s],
        rgb: [60, 90, 160],
    });
    p
}

/// A standard normal draw (Box-Muller).
fn gauss<R: rand::Rng>(rng: &mut R) -> f32 {
    let u1: f32 = rng.random::<f32>().max(1e-12);
    let u2: f32 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}

/// `n` points of the room from `seed`, with colours.
pub fn room(n: usize, seed: u64) -> PointCloud {
    let mut rng = place_cloud::rng::stream(seed, "bench-room", 0);
    let patches = patches();
    let total: f32 = patches.iter().map(Patch::area).sum();
    let stray = n / 200;
    let mut points = Vec::with_capacity(n);
    let mut colors = Vec::with_capacity(n);
    let mut left = n - stray;
    for (i, p) in patches.iter().enumerate() {
        let m = if i + 1 == patches.len() {
            left
        } else {
            ((p.area() / total) * (n - stray) as f32) as usize
        }
        .min(left);
        left -= m;
        for _ in 0..m {
            let (a, b): (f32, f32) = (rng.random(), rng.random());
            let q = |k: usize| p.o[k] + a * p.u[k] + b * p.v[k];
            points.push(Point3::new(
                q(0) + 0.003 * gauss(&mut rng),
                q(1) + 0.003 * gauss(&mut rng),
                q(2) + 0.003 * gauss(&mut rng),
            ));
            colors.push(p.rgb);
        }
    }
    for _ in 0..stray {
        points.push(Point3::new(
            rng.random::<f32>() * 5.0,
            rng.random::<f32>() * 4.0,
            rng.random::<f32>() * 2.6,
        ));
        colors.push([255, 0, 0]);
    }
    let mut cloud = PointCloud::from_points(points);
    cloud.colors = Some(colors);
    cloud.sensor_origin = Some(Point3::new(2.5, 0.3, 1.4));
    cloud
}
