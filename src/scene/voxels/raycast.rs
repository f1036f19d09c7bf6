//! Free space by ray casting (SPEC 3.5): 3D DDA (Amanatides & Woo 1987) from the
//! sensor to every point, marking the voxels a ray crosses before its hit as seen-free.

use crate::math::Point3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Grid geometry the traversal needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GridGeom {
    pub origin: [f64; 3],
    pub size: f64,
    pub dims: [usize; 3],
}

impl GridGeom {
    /// The voxel containing `p`, clamped into the grid.
    fn clamped_voxel(&self, p: [f64; 3]) -> [i64; 3] {
        let mut v = [0i64; 3];
        for a in 0..3 {
            let i = ((p[a] - self.origin[a]) / self.size).floor() as i64;
            v[a] = i.clamp(0, self.dims[a] as i64 - 1);
        }
        v
    }

    #[inline]
    fn index(&self, v: [i64; 3]) -> usize {
        (v[2] as usize * self.dims[1] + v[1] as usize) * self.dims[0] + v[0] as usize
    }
}

/// Calls `mark` on every voxel the segment `from -> to` crosses, from the voxel of
/// `from` up to but excluding the voxel of `to` (the hit). Both ends are clamped into
/// the grid. Each axis steps exactly `|end - start|` times, so rounding can neither
/// loop nor leave the box between the two voxels.
pub(crate) fn traverse(g: &GridGeom, from: [f64; 3], to: [f64; 3], mut mark: impl FnMut(usize)) {
    let start = g.clamped_voxel(from);
    let end = g.clamped_voxel(to);
    let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
    let strides = [1i64, g.dims[0] as i64, (g.dims[0] * g.dims[1]) as i64];
    let mut idx = g.index(start) as i64;
    let mut stride = [0i64; 3];
    let mut remaining = [0u64; 3];
    let mut t_max = [f64::INFINITY; 3];
    let mut t_delta = [0.0f64; 3];
    for a in 0..3 {
        remaining[a] = (end[a] - start[a]).unsigned_abs();
        if remaining[a] == 0 {
            continue;
        }
        if end[a] > start[a] {
            stride[a] = strides[a];
            let boundary = g.origin[a] + (start[a] + 1) as f64 * g.size;
            t_max[a] = if d[a] > 0.0 {
                (boundary - from[a]) / d[a]
            } else {
                0.0
            };
            t_delta[a] = if d[a] > 0.0 { g.size / d[a] } else { 0.0 };
        } else {
            stride[a] = -strides[a];
            let boundary = g.origin[a] + start[a] as f64 * g.size;
            t_max[a] = if d[a] < 0.0 {
                (boundary - from[a]) / d[a]
            } else {
                0.0
            };
            t_delta[a] = if d[a] < 0.0 { -g.size / d[a] } else { 0.0 };
        }
    }
    let steps = remaining[0] + remaining[1] + remaining[2];
    for _ in 0..steps {
        mark(idx as usize);
        // The axis whose boundary comes first, among those with steps left.
        let a = if t_max[0] <= t_max[1] && t_max[0] <= t_max[2] {
            0
        } else if t_max[1] <= t_max[2] {
            1
        } else {
            2
        };
        idx += stride[a];
        remaining[a] -= 1;
        t_max[a] = if remaining[a] == 0 {
            f64::INFINITY
        } else {
            t_max[a] + t_delta[a]
        };
    }
}

/// A bitset that many threads may set at once; the result is the union of all sets,
/// whatever the order, so ray casting is deterministic for any thread count.
pub(crate) struct AtomicBits {
    words: Vec<AtomicU64>,
}

impl AtomicBits {
    pub fn new(len: usize) -> Self {
        AtomicBits {
            words: (0..len.div_ceil(64)).map(|_| AtomicU64::new(0)).collect(),
        }
    }

    #[inline]
    pub fn set(&self, i: usize) {
        let w = &self.words[i / 64];
        let bit = 1u64 << (i % 64);
        // Skip the atomic read-modify-write when the bit is already there (most
        // voxels near the sensor are crossed by thousands of rays).
        if w.load(Ordering::Relaxed) & bit == 0 {
            w.fetch_or(bit, Ordering::Relaxed);
        }
    }

    #[inline]
    pub fn get(&self, i: usize) -> bool {
        self.words[i / 64].load(Ordering::Relaxed) & (1u64 << (i % 64)) != 0
    }
}

/// The voxels crossed by rays from `sensor` to each of `points` (hit voxels excluded).
pub(crate) fn free_space(g: &GridGeom, sensor: Point3, points: &[Point3]) -> AtomicBits {
    let total = g.dims.iter().product::<usize>();
    let bits = AtomicBits::new(total);
    let from = [sensor.x as f64, sensor.y as f64, sensor.z as f64];
    points.par_chunks(2048).for_each(|chunk| {
        for p in chunk {
            let to = [p.x as f64, p.y as f64, p.z as f64];
            traverse(g, from, to, |i| bits.set(i));
        }
    });
    bits
}

/// The sensor's field of view, recovered from the directions of its points. Their
/// gnomonic projection about the mean view direction (a virtual pinhole image) maps
/// a pinhole camera's image rectangle to a convex quadrilateral, since it keeps
/// straight lines straight; the convex hull of the projected points is that view
/// (less any invalid border). A direction outside it (above, below or beside the
/// view, or behind the sensor) could never have been observed.
pub(crate) struct ViewHull {
    sensor: [f64; 3],
    /// Mean view direction and two axes across it.
    axes: [[f64; 3]; 3],
    /// Lowest v of the hull and the row height.
    v0: f64,
    /// Per row of the hull: the span of u inside it.
    rows: Vec<(f64, f64)>,
}

/// Row height of the rasterised hull (tangent units, ~0.1 degree).
const ROW: f64 = 0.002;
/// Largest |u|, |v| of the virtual image (tangent units, ~72 degrees).
const HALF: f64 = 3.0;

impl ViewHull {
    /// The hull of the rays from `sensor` to `points`; `None` when the view is too
    /// wide for one pinhole image (a panorama), or there are too few points.
    pub fn new(sensor: Point3, points: &[Point3]) -> Option<ViewHull> {
        let s = [sensor.x as f64, sensor.y as f64, sensor.z as f64];
        let dir = |p: &Point3| {
            let d = [p.x as f64 - s[0], p.y as f64 - s[1], p.z as f64 - s[2]];
            let n = dot(d, d).sqrt();
            (n > 1e-9).then(|| [d[0] / n, d[1] / n, d[2] / n])
        };
        let mut m = [0.0f64; 3];
        let mut count = 0usize;
        for d in points.iter().filter_map(dir) {
            for a in 0..3 {
                m[a] += d[a];
            }
            count += 1;
        }
        let n = dot(m, m).sqrt();
        if count < 3 || n < 1e-9 {
            return None;
        }
        let m = [m[0] / n, m[1] / n, m[2] / n];
        // Axes across the view: horizontal-ish, then the third by cross product.
        let helper = if m[2].abs() < 0.9 {
            [0.0, 0.0, 1.0]
        } else {
            [1.0, 0.0, 0.0]
        };
        let e1 = normalise(cross(m, helper));
        let e2 = cross(e1, m);
        let axes = [m, e1, e2];
        let mut uv: Vec<[f64; 2]> = Vec::with_capacity(count);
        let mut outside = 0usize;
        for d in points.iter().filter_map(dir) {
            match project(&axes, d) {
                Some(p) => uv.push(p),
                None => outside += 1,
            }
        }
        // More than 1% of the rays beyond ~72 degrees off the mean: not one image.
        if outside * 100 > count || uv.len() < 3 {
            return None;
        }
        let hull = convex_hull(uv);
        if hull.len() < 3 {
            return None;
        }
        let v0 = hull.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        let v1 = hull.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
        let nrows = ((v1 - v0) / ROW).ceil().max(1.0) as usize;
        let rows = (0..nrows)
            .map(|r| {
                let v = v0 + (r as f64 + 0.5) * ROW;
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for k in 0..hull.len() {
                    let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
                    if (a[1] - v) * (b[1] - v) <= 0.0 && a[1] != b[1] {
                        let u = a[0] + (v - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                        lo = lo.min(u);
                        hi = hi.max(u);
                    } else if a[1] == v {
                        lo = lo.min(a[0]).min(b[0]);
                        hi = hi.max(a[0]).max(b[0]);
                    }
                }
                (lo, hi)
            })
            .collect();
        Some(ViewHull {
            sensor: s,
            axes,
            v0,
            rows,
        })
    }

    /// True when the direction from the sensor to `p` lies outside the view.
    #[inline]
    pub fn outside(&self, p: [f64; 3]) -> bool {
        let d = [
            p[0] - self.sensor[0],
            p[1] - self.sensor[1],
            p[2] - self.sensor[2],
        ];
        // Gnomonic coordinates are ratios: no need to normalise d.
        let f = dot(d, self.axes[0]);
        if f <= 1e-9 {
            return dot(d, d) > 1e-18;
        }
        let (u, v) = (dot(d, self.axes[1]) / f, dot(d, self.axes[2]) / f);
        let r = (v - self.v0) / ROW;
        if !(r >= 0.0 && r < self.rows.len() as f64) {
            return true;
        }
        let (lo, hi) = self.rows[r as usize];
        u < lo || u > hi
    }
}

/// Gnomonic coordinates of a unit direction about `axes[0]`, if in front and within
/// [`HALF`].
fn project(axes: &[[f64; 3]; 3], d: [f64; 3]) -> Option<[f64; 2]> {
    let f = dot(d, axes[0]);
    if f <= 1e-6 {
        return None;
    }
    let (u, v) = (dot(d, axes[1]) / f, dot(d, axes[2]) / f);
    (u.abs() < HALF && v.abs() < HALF).then_some([u, v])
}

/// Convex hull (Andrew's monotone chain), counter-clockwise, no collinear points.
fn convex_hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let turn = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(64);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalise(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn geom() -> GridGeom {
        GridGeom {
            origin: [-1.0, -1.0, -1.0],
            size: 0.1,
            dims: [20, 20, 20],
        }
    }

    /// Brute force: voxels containing a dense sampling of the segment.
    fn sampled(g: &GridGeom, a: [f64; 3], b: [f64; 3]) -> std::collections::BTreeSet<usize> {
        let mut out = std::collections::BTreeSet::new();
        let n = 20000;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let p = [
                a[0] + t * (b[0] - a[0]),
                a[1] + t * (b[1] - a[1]),
                a[2] + t * (b[2] - a[2]),
            ];
            out.insert(g.index(g.clamped_voxel(p)));
        }
        out
    }

    #[test]
    fn straight_ray_marks_the_voxels_before_the_hit() {
        let g = geom();
        let mut seen = Vec::new();
        traverse(&g, [0.05, 0.05, 0.05], [0.55, 0.05, 0.05], |i| seen.push(i));
        // Voxels x = 10..=14 at y = z = 10; the hit voxel x = 15 excluded.
        let want: Vec<usize> = (10..15).map(|x| g.index([x, 10, 10])).collect();
        assert_eq!(seen, want);
    }

    proptest! {
        #[test]
        fn dda_matches_dense_sampling(
            a in proptest::array::uniform3(-0.99f64..0.99),
            b in proptest::array::uniform3(-0.99f64..0.99),
        ) {
            let g = geom();
            let mut seen = std::collections::BTreeSet::new();
            traverse(&g, a, b, |i| { seen.insert(i); });
            let mut want = sampled(&g, a, b);
            want.remove(&g.index(g.clamped_voxel(b)));
            // Dense sampling can miss a voxel the segment only grazes (a corner cut
            // shorter than the sampling step); the DDA must contain every sampled one
            // and add at most a handful of grazed voxels.
            prop_assert!(want.is_subset(&seen), "missed {:?}", want.difference(&seen).collect::<Vec<_>>());
            prop_assert!(seen.len() <= want.len() + 3);
        }
    }
}
