//! The common ground of the top-down heatmaps: a map frame sized to the scan (and
//! anything else to show), the scan in grey from above, a continuous field splatted
//! from weighted points with a Gaussian kernel, drawn through a colour ramp with its
//! colour bar; under every map a 1 m scale bar, metre ticks of canonical x and y, and
//! (where points are coloured by height) the height legend.

use super::canvas::{Canvas, Rgba};
use super::palette::heat_ramp;
use super::raster::Pt;
use super::text::TextStyle;
use super::topdown_view::TopdownView;
use crate::cloud::PointCloud;
use crate::humans::skeleton::bones;
use crate::humans::{Joint, Skeleton};

/// Points above this are dropped (ceilings), metres.
pub const CEILING_CUT: f32 = 2.3;

/// Share of a cloud's points each side of each axis a map may leave out (0.002).
pub const TRIM_SHARE: f32 = 0.002;

/// Smallest cloud whose outermost points a map may leave out (1000 points).
pub const TRIM_MIN_POINTS: usize = 1000;

/// Height of the band under a map for the x ticks, the scale bar and the height
/// legend, pixels.
pub const SCALE_BAND: f32 = 46.0;

/// A map and the picture around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapFrame {
    /// World to pixel.
    pub view: TopdownView,
    /// Picture width, pixels.
    pub width: u32,
    /// Picture height, pixels.
    pub height: u32,
}

/// Margins of a map picture, pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapLayout {
    /// Band above the map (title), pixels.
    pub top: f32,
    /// Panel right of the map (colour bar, legend), pixels.
    pub right: f32,
    /// Margin on the other sides, pixels.
    pub margin: f32,
}

/// The frame showing the points of `cloud` below [`CEILING_CUT`] and every point of
/// `extra` (x, y), with 0.2 m to spare: `px_per_m` pixels per metre unless the map
/// would exceed `max_size` pixels a side. Of a cloud of [`TRIM_MIN_POINTS`] or more,
/// the [`TRIM_SHARE`] of points farthest out on each side of each axis may fall
/// outside (a lidar's stray returns through a window, 10 m out, would otherwise shrink
/// the room to a corner of the picture).
pub fn map_frame(
    cloud: &PointCloud,
    extra: &[[f32; 2]],
    px_per_m: f32,
    max_size: u32,
    layout: &MapLayout,
) -> MapFrame {
    let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
    let mut grow = |x: f32, y: f32| {
        if x.is_finite() && y.is_finite() {
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
    };
    let (mut xs, mut ys): (Vec<f32>, Vec<f32>) = cloud
        .points
        .iter()
        .filter(|p| p.z < CEILING_CUT && p.x.is_finite() && p.y.is_finite())
        .map(|p| (p.x, p.y))
        .unzip();
    if xs.len() >= TRIM_MIN_POINTS {
        let k = (TRIM_SHARE * xs.len() as f32) as usize;
        for v in [&mut xs, &mut ys] {
            let n = v.len();
            let lo = *v.select_nth_unstable_by(k, f32::total_cmp).1;
            let hi = *v.select_nth_unstable_by(n - 1 - k, f32::total_cmp).1;
            v.clear();
            v.extend([lo, hi]);
        }
    }
    for (&x, &y) in xs.iter().zip(&ys) {
        grow(x, y);
    }
    for p in extra {
        grow(p[0], p[1]);
    }
    if !(lo[0].is_finite() && hi[0] > lo[0] && hi[1] > lo[1]) {
        lo = [0.0, 0.0];
        hi = [1.0, 1.0];
    }
    let pad = 0.2;
    let world_min = [lo[0] - pad, lo[1] - pad];
    let world_max = [hi[0] + pad, hi[1] + pad];
    let (ex, ey) = (world_max[0] - world_min[0], world_max[1] - world_min[1]);
    let max = max_size.max(200) as f32;
    let m = layout.margin;
    let s = px_per_m
        .min((max - 2.0 * m - layout.right) / ex)
        .min((max - layout.top - 2.0 * m - SCALE_BAND) / ey)
        .max(10.0);
    MapFrame {
        view: TopdownView {
            px_per_m: s,
            origin: [m, layout.top + m * 0.5],
            world_min,
            world_max,
        },
        width: (2.0 * m + layout.right + ex * s).ceil() as u32,
        height: (layout.top + 1.5 * m + ey * s + SCALE_BAND).ceil() as u32,
    }
}

/// Weighted positions merged where they are within 1 mm (weights summed), sorted
/// by position; non-finite positions are dropped.
pub fn merge_by_position(points: impl Iterator<Item = ([f32; 2], f32)>) -> Vec<([f32; 2], f32)> {
    let mut keyed: Vec<((i64, i64), f32)> = points
        .filter(|(p, _)| p[0].is_finite() && p[1].is_finite())
        .map(|(p, w)| {
            let k = (
                (p[0] * 1000.0).round() as i64,
                (p[1] * 1000.0).round() as i64,
            );
            (k, w)
        })
        .collect();
    keyed.sort_by_key(|a| a.0);
    let mut out: Vec<((i64, i64), f32)> = Vec::new();
    for (k, w) in keyed {
        match out.last_mut() {
            Some((q, s)) if *q == k => *s += w,
            _ => out.push((k, w)),
        }
    }
    out.into_iter()
        .map(|((x, y), w)| ([x as f32 / 1000.0, y as f32 / 1000.0], w))
        .collect()
}

/// The top-most point per pixel in grey, darker the higher it is (floor faint); each
/// point covers a square as wide as the cloud's point spacing, so sparse fused scans
/// read as surfaces.
pub fn draw_grey_scan(canvas: &mut Canvas, view: &TopdownView, cloud: &PointCloud) {
    let (w, h) = (canvas.width() as usize, canvas.height() as usize);
    let mut top = vec![f32::NEG_INFINITY; w * h];
    let side = (point_spacing(cloud) * view.px_per_m)
        .round()
        .clamp(1.0, 4.0) as usize;
    for p in &cloud.points {
        if !(p.z > -0.2 && p.z < CEILING_CUT) {
            continue;
        }
        let q = view.to_pixel(p.x, p.y);
        if !(q[0] >= 0.0 && q[1] >= 0.0) {
            continue;
        }
        let (ix, iy) = (q[0] as usize, q[1] as usize);
        for y in iy..(iy + side).min(h) {
            for x in ix..(ix + side).min(w) {
                let t = &mut top[y * w + x];
                if p.z > *t {
                    *t = p.z;
                }
            }
        }
    }
    for (k, &z) in top.iter().enumerate() {
        if z == f32::NEG_INFINITY {
            continue;
        }
        let g = if z < 0.03 {
            222.0
        } else {
            190.0 - 80.0 * (z / 2.0).clamp(0.0, 1.0)
        } as u8;
        canvas.put((k % w) as u32, (k / w) as u32, Rgba::rgb(g, g, g + 4));
    }
}

/// A scalar field over a map's pixels (row-major, the picture's size).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatField {
    /// World to pixel.
    pub view: TopdownView,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Value per pixel (a density per square metre).
    pub values: Vec<f32>,
    /// The kernel's standard deviation, metres.
    pub sigma: f32,
}

impl HeatField {
    /// The sum of `weight * N(x; p, sigma^2 I)` over `points` (x, y, weight), a
    /// density per m^2, at every pixel centre, each point taken at the centre of its
    /// pixel; the kernel is cut at 3 sigma.
    pub fn splat(
        points: &[([f32; 2], f32)],
        view: &TopdownView,
        width: u32,
        height: u32,
        sigma: f32,
    ) -> HeatField {
        let mut values = vec![0.0f32; width as usize * height as usize];
        let s_px = (sigma * view.px_per_m).max(0.5);
        let r = (3.0 * s_px).ceil() as i64;
        let norm = 1.0 / (std::f32::consts::TAU * sigma * sigma);
        let inv = 0.5 / (s_px * s_px);
        // the kernel once, on whole-pixel offsets (centres rounded to a pixel)
        let side = (2 * r + 1) as usize;
        let kernel: Vec<f32> = (0..side * side)
            .map(|k| {
                let (dx, dy) = ((k % side) as i64 - r, (k / side) as i64 - r);
                let d2 = (dx * dx + dy * dy) as f32;
                if d2 <= (r * r) as f32 {
                    norm * (-d2 * inv).exp()
                } else {
                    0.0
                }
            })
            .collect();
        for &(p, wgt) in points {
            if !(wgt > 0.0 && wgt.is_finite()) {
                continue;
            }
            let c = view.to_pixel(p[0], p[1]);
            if !(c[0].is_finite() && c[1].is_finite()) {
                continue;
            }
            let (cx, cy) = (c[0].floor() as i64, c[1].floor() as i64);
            for y in (cy - r).max(0)..(cy + r + 1).min(height as i64) {
                let krow = ((y - cy + r) as usize) * side;
                let row = (y * width as i64) as usize;
                for x in (cx - r).max(0)..(cx + r + 1).min(width as i64) {
                    values[row + x as usize] += wgt * kernel[krow + (x - cx + r) as usize];
                }
            }
        }
        HeatField {
            view: *view,
            width,
            height,
            values,
            sigma,
        }
    }

    /// The largest value and its pixel (`(0, [0, 0])` for an all-zero field).
    pub fn peak(&self) -> (f32, [u32; 2]) {
        let mut best = (0.0f32, [0u32, 0u32]);
        for (k, &v) in self.values.iter().enumerate() {
            if v > best.0 {
                best = (v, [k as u32 % self.width, k as u32 / self.width]);
            }
        }
        best
    }

    /// The world (x, y) of pixel `(x, y)`'s centre.
    pub fn world_of(&self, x: u32, y: u32) -> [f32; 2] {
        let v = &self.view;
        [
            v.world_min[0] + (x as f32 + 0.5 - v.origin[0]) / v.px_per_m,
            v.world_max[1] - (y as f32 + 0.5 - v.origin[1]) / v.px_per_m,
        ]
    }

    /// Draws the field over the canvas: each pixel in [`heat_ramp`] of its value over
    /// `max`, transparent at zero and opaque from a third of `max` up.
    pub fn draw(&self, canvas: &mut Canvas, max: f32) {
        if max.is_nan() || max <= 0.0 {
            return;
        }
        for (k, &v) in self.values.iter().enumerate() {
            let t = v / max;
            if t < 0.01 {
                continue;
            }
            let (x, y) = (k as u32 % self.width, k as u32 / self.width);
            canvas.blend(x, y, heat_ramp(t), heat_alpha(t));
        }
    }
}

/// The opacity of a heat value `t` of the maximum.
pub fn heat_alpha(t: f32) -> f32 {
    (0.25 + 2.0 * t).min(0.92)
}

/// The total weight of `points` within `radius` metres of `at`.
pub fn mass_near(points: &[([f32; 2], f32)], at: [f32; 2], radius: f32) -> f32 {
    points
        .iter()
        .filter(|(p, _)| (p[0] - at[0]).hypot(p[1] - at[1]) <= radius)
        .map(|(_, w)| *w)
        .sum()
}

/// A vertical colour bar at `(x, y)` (top), `h` px tall: the ramp over white from 0
/// (bottom) to `max` (top), with five ticks' values, then each line of `notes`.
pub fn draw_colour_bar(
    canvas: &mut Canvas,
    at: Pt,
    h: f32,
    max: f32,
    notes: &[String],
    title: &str,
) {
    let (x, y) = (at[0], at[1]);
    let small = TextStyle::regular(12.0);
    let ink = Rgba::rgb(34, 34, 38);
    canvas.text(x, y - 4.0, title, &TextStyle::bold(12.0), ink);
    let y = y + 16.0;
    let bw = 18.0;
    canvas.fill_rect(x, y, bw, h, Rgba::WHITE);
    for k in 0..h as u32 {
        let t = 1.0 - (k as f32 + 0.5) / h;
        let c = heat_ramp(t);
        canvas.fill_rect(x, y + k as f32, bw, 1.0, c.with_alpha(heat_alpha(t)));
    }
    canvas.outline_polygon(
        &[[x, y], [x + bw, y], [x + bw, y + h], [x, y + h]],
        1.0,
        Rgba::rgb(120, 120, 128),
    );
    let fmt = |v: f32| {
        if v >= 10.0 {
            format!("{v:.0}")
        } else if v >= 1.0 {
            format!("{v:.1}")
        } else {
            format!("{v:.2}")
        }
    };
    for k in 0..=4 {
        let f = k as f32 / 4.0;
        let ty = y + h * (1.0 - f);
        canvas.line([x + bw, ty], [x + bw + 4.0, ty], 1.0, ink);
        canvas.text(x + bw + 7.0, ty - 7.0, &fmt(max * f), &small, ink);
    }
    for (k, line) in notes.iter().enumerate() {
        let ty = y + h + 6.0 + 15.0 * k as f32;
        canvas.text(x, ty, line, &small, Rgba::rgb(96, 96, 104));
    }
}

/// A skeleton from above: every bone a `width`-pixel line in `bone`, the head a disc
/// of 0.09 m (at least `min_head_px` pixels) in `head`.
pub fn draw_skeleton(
    canvas: &mut Canvas,
    view: &TopdownView,
    sk: &Skeleton,
    width: f32,
    bone: Rgba,
    head: Rgba,
    min_head_px: f32,
) {
    for &(a, b) in bones() {
        let (p, q) = (sk.joint(a), sk.joint(b));
        canvas.line(
            view.to_pixel(p.x, p.y),
            view.to_pixel(q.x, q.y),
            width,
            bone,
        );
    }
    let h = sk.joint(Joint::Head);
    canvas.fill_circle(
        view.to_pixel(h.x, h.y),
        (0.09 * view.px_per_m).max(min_head_px),
        head,
    );
}

/// Metres between axis ticks: 1 m unless that is under 45 pixels, then 2 or 5 m.
pub fn tick_step(px_per_m: f32) -> f32 {
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .find(|s| s * px_per_m >= 45.0)
        .unwrap_or(10.0)
}

/// Ticks every [`tick_step`] metres of canonical x under the map's bottom edge and of
/// canonical y left of its left edge, each labelled in metres.
pub fn draw_axis_ticks(canvas: &mut Canvas, view: &TopdownView) {
    let ink = Rgba::rgb(34, 34, 38);
    let small = TextStyle::regular(11.0);
    let step = tick_step(view.px_per_m);
    let [x0, y0] = view.to_pixel(view.world_min[0], view.world_min[1]);
    let [x1, y1] = view.to_pixel(view.world_max[0], view.world_max[1]);
    let label = |v: f32| format!("{}", (v / step).round() * step);
    let mut v = (view.world_min[0] / step).ceil() * step;
    while v <= view.world_max[0] {
        let x = view.to_pixel(v, 0.0)[0];
        canvas.line([x, y0], [x, y0 + 5.0], 1.0, ink);
        let t = label(v);
        canvas.text(x - small.width(&t) * 0.5, y0 + 6.0, &t, &small, ink);
        v += step;
    }
    let mut v = (view.world_min[1] / step).ceil() * step;
    while v <= view.world_max[1] {
        let y = view.to_pixel(0.0, v)[1];
        canvas.line([x0 - 5.0, y], [x0, y], 1.0, ink);
        let t = label(v);
        canvas.text(x0 - 6.0 - small.width(&t), y - 6.0, &t, &small, ink);
        v += step;
    }
    canvas.text(x1 + 3.0, y0 + 6.0, "x", &small, ink);
    canvas.text(x0 - 10.0, y1 - 14.0, "y", &small, ink);
}

/// The colours of a height legend: `ramp(z)` for z in 0..`top` metres.
pub struct HeightLegend<'a> {
    /// Top of the ramp, metres.
    pub top: f32,
    /// Colour of a height, metres.
    pub ramp: &'a dyn Fn(f32) -> Rgba,
}

/// Under a map made by [`map_frame`]: the axis ticks ([`draw_axis_ticks`]), a 1 m
/// scale bar, the note that x and y are canonical metres, and the height legend when
/// points are coloured by height.
pub fn draw_map_scale(canvas: &mut Canvas, view: &TopdownView, heights: Option<&HeightLegend>) {
    let ink = Rgba::rgb(34, 34, 38);
    let small = TextStyle::regular(12.0);
    draw_axis_ticks(canvas, view);
    let y = view.to_pixel(0.0, view.world_min[1])[1] + 30.0;
    let x0 = view.origin[0];
    let x1 = x0 + view.px_per_m;
    canvas.line([x0, y], [x1, y], 3.0, ink);
    canvas.line([x0, y - 5.0], [x0, y + 5.0], 1.5, ink);
    canvas.line([x1, y - 5.0], [x1, y + 5.0], 1.5, ink);
    let mut x = x1 + 6.0;
    x += canvas.text(x, y - 7.0, "1 m", &small, ink) + 16.0;
    x += canvas.text(x, y - 7.0, "x, y: canonical frame, m", &small, ink) + 24.0;
    if let Some(h) = heights {
        x += canvas.text(x, y - 7.0, "height 0", &small, ink) + 4.0;
        let w = 120.0;
        for k in 0..w as u32 {
            let z = (k as f32 + 0.5) / w * h.top;
            canvas.fill_rect(x + k as f32, y - 6.0, 1.0, 12.0, (h.ramp)(z));
        }
        canvas.outline_polygon(
            &[
                [x, y - 6.0],
                [x + w, y - 6.0],
                [x + w, y + 6.0],
                [x, y + 6.0],
            ],
            1.0,
            Rgba::rgb(120, 120, 128),
        );
        canvas.text(x + w + 4.0, y - 7.0, &format!("{} m", h.top), &small, ink);
    }
}

/// The typical distance between neighbouring points of a surface-sampled cloud,
/// metres: from the mean count of points per occupied 5 cm cell, `m`, as
/// `0.05 sqrt(1.3 / m)` (a surface cuts a cell over about 1.3 cell faces of area on
/// average). 0.01 for fewer than 10 points.
pub fn point_spacing(cloud: &PointCloud) -> f32 {
    let n = cloud.points.len();
    if n < 10 {
        return 0.01;
    }
    let step = (n / 100_000).max(1);
    let mut cells = std::collections::HashSet::new();
    let mut count = 0usize;
    for p in cloud.points.iter().step_by(step) {
        cells.insert((
            (p.x / 0.05).floor() as i32,
            (p.y / 0.05).floor() as i32,
            (p.z / 0.05).floor() as i32,
        ));
        count += 1;
    }
    let m = count as f32 * step as f32 / cells.len().max(1) as f32;
    (0.05 * (1.3 / m).sqrt()).clamp(0.001, 0.05)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Point3;

    const LAYOUT: MapLayout = MapLayout {
        top: 40.0,
        right: 0.0,
        margin: 20.0,
    };

    /// `n` points on a 2 x 2 m grid, plus three stray returns 20 m out along x.
    fn room_with_strays(n: usize) -> PointCloud {
        let side = (n as f32).sqrt().ceil() as usize;
        let mut pts: Vec<Point3> = (0..n)
            .map(|k| {
                let (i, j) = (k % side, k / side);
                Point3::new(
                    2.0 * i as f32 / side as f32,
                    2.0 * j as f32 / side as f32,
                    0.0,
                )
            })
            .collect();
        pts.extend((0..3).map(|k| Point3::new(20.0 + k as f32, 1.0, 0.5)));
        PointCloud::from_points(pts)
    }

    #[test]
    fn a_map_leaves_out_a_big_clouds_stray_returns_but_never_the_extras() {
        let f = map_frame(&room_with_strays(4000), &[], 100.0, 4000, &LAYOUT);
        assert!(f.view.world_max[0] < 2.3, "{:?}", f.view);
        assert!(f.view.world_min[0] > -0.3, "{:?}", f.view);
        // What the picture must show (objects, people) is always in.
        let f = map_frame(&room_with_strays(4000), &[[6.0, 1.0]], 100.0, 4000, &LAYOUT);
        assert!(f.view.world_max[0] >= 6.2 - 1e-4, "{:?}", f.view);
        // A small cloud is shown whole.
        let f = map_frame(&room_with_strays(500), &[], 100.0, 4000, &LAYOUT);
        assert!(f.view.world_max[0] >= 22.2 - 1e-4, "{:?}", f.view);
    }
}
