//! The perspective picture of an arrangement on a real scan: the scan's points seen
//! through a [`PinholeCamera`] (the sensor's own view of a single scan, or a standing
//! person's view from a corner of a fused room), splatted with a z-buffer (nearest
//! wins) and shaded with eye-dome lighting so shapes read without colour; each placed
//! object as a translucent box with its edges drawn (edges hidden behind the scan or
//! the box itself dashed and lighter) and a label; each explaining person as a stick
//! figure, hidden bones dashed; a title line.

use super::arrangement_topdown::{ArrangementPicture, PictureObject};
use super::canvas::{Canvas, LabelStyle, Rgba};
use super::palette::ramp;
use super::pinhole_camera::PinholeCamera;
use super::raster::{self, Pt};
use super::text::TextStyle;
use super::topdown_map::point_spacing;
use crate::humans::skeleton::bones;
use crate::humans::{Joint, Skeleton};
use crate::math::Point3;
use crate::scene::OrientedBox;

const BACKGROUND: Rgba = Rgba::rgb(250, 249, 246);
const INK: Rgba = Rgba::rgb(34, 34, 38);
const PERSON: Rgba = Rgba::rgb(40, 40, 48);
/// Height of the title band above the camera's image, pixels.
pub const PERSPECTIVE_TITLE_H: u32 = 36;
const TITLE_H: u32 = PERSPECTIVE_TITLE_H;

/// How the points are splatted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerspectiveSettings {
    /// Radius of a point's splat in the world, metres: its pixel radius is
    /// `focal * world_radius / depth`, clamped to `[min_radius_px, 6]`. Default 0:
    /// automatic, the larger of 8 mm and 0.75 of the cloud's [`point_spacing`] (so
    /// sparse fused rooms read as surfaces).
    pub world_radius: f32,
    /// Smallest splat radius, pixels (default 0.75).
    pub min_radius_px: f32,
    /// Leave out points above [`super::pinhole_camera::CEILING_CUT`] (default false;
    /// true for views from inside a room).
    pub cut_ceiling: bool,
    /// Eye-dome lighting strength (default 1; 0 for none).
    pub edl: f32,
}

impl Default for PerspectiveSettings {
    fn default() -> Self {
        PerspectiveSettings {
            world_radius: 0.0,
            min_radius_px: 0.75,
            cut_ceiling: false,
            edl: 1.0,
        }
    }
}

/// The scan's depth and colour per pixel of the camera's image: the nearest point
/// wins. `depth` is `f32::INFINITY` where no point falls.
#[derive(Debug, Clone)]
pub struct DepthImage {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Depth along the viewing direction per pixel, metres, row-major.
    pub depth: Vec<f32>,
    /// Colour of the nearest point per pixel.
    pub color: Vec<Rgba>,
}

impl DepthImage {
    /// The depth at pixel position `p` (`INFINITY` outside or empty).
    pub fn depth_at(&self, p: Pt) -> f32 {
        if !(p[0] >= 0.0 && p[1] >= 0.0) {
            return f32::INFINITY;
        }
        let (x, y) = (p[0] as u32, p[1] as u32);
        if x >= self.width || y >= self.height {
            return f32::INFINITY;
        }
        self.depth[(y * self.width + x) as usize]
    }
}

/// Splats `pic.cloud` through `camera` into a depth image: each point a square of
/// its splat radius, nearest wins; coloured by the scan's colour when it has one,
/// else by height (the top-down ramp over 0-2 m).
pub fn splat_points(
    pic: &ArrangementPicture<'_>,
    camera: &PinholeCamera,
    settings: &PerspectiveSettings,
) -> DepthImage {
    let (w, h) = (camera.width, camera.height);
    let n = w as usize * h as usize;
    let mut depth = vec![f32::INFINITY; n];
    let mut index = vec![u32::MAX; n];
    let cut = super::pinhole_camera::CEILING_CUT;
    let world_radius = if settings.world_radius > 0.0 {
        settings.world_radius
    } else {
        (0.75 * point_spacing(pic.cloud)).max(0.008)
    };
    for (k, p) in pic.cloud.points.iter().enumerate() {
        if settings.cut_ceiling && p.z > cut {
            continue;
        }
        let c = camera.to_camera(p);
        if c[2] < camera.near {
            continue;
        }
        let q = camera.pixel_of_camera(c);
        let r = (camera.focal * world_radius / c[2]).clamp(settings.min_radius_px, 6.0);
        let x0 = (q[0] - r).floor().max(0.0);
        let y0 = (q[1] - r).floor().max(0.0);
        let x1 = (q[0] + r).ceil().min(w as f32);
        let y1 = (q[1] + r).ceil().min(h as f32);
        if !(x0 < x1 && y0 < y1) {
            continue;
        }
        for y in y0 as usize..y1 as usize {
            let row = y * w as usize;
            for x in x0 as usize..x1 as usize {
                let i = row + x;
                if c[2] < depth[i] {
                    depth[i] = c[2];
                    index[i] = k as u32;
                }
            }
        }
    }
    let colors = pic.cloud.colors.as_ref();
    let color = index
        .iter()
        .map(|&k| {
            if k == u32::MAX {
                return BACKGROUND;
            }
            let k = k as usize;
            match colors {
                Some(c) => Rgba::from_rgb(c[k]),
                None => ramp(pic.cloud.points[k].z / 2.0).lighter(0.15),
            }
        })
        .collect();
    DepthImage {
        width: w,
        height: h,
        depth,
        color,
    }
}

/// Draws the picture through `camera` (the image is the camera's size plus a title
/// band on top).
pub fn render_arrangement_perspective(
    pic: &ArrangementPicture<'_>,
    camera: &PinholeCamera,
    settings: &PerspectiveSettings,
) -> Canvas {
    let img = splat_points(pic, camera, settings);
    let (w, h) = (camera.width, camera.height);
    let mut canvas = Canvas::new(w, h + TITLE_H, BACKGROUND);
    draw_shaded(&mut canvas, &img, settings.edl);
    let view = View {
        camera,
        depth: &img,
        oy: TITLE_H as f32,
    };
    // people behind boxes: draw people first
    for (sk, _) in &pic.people {
        draw_person(&mut canvas, &view, sk);
    }
    for o in &pic.objects {
        draw_box(&mut canvas, &view, o);
    }
    let mut taken: Vec<[f32; 4]> = Vec::new();
    for (sk, caption) in &pic.people {
        let top = sk.joint(Joint::Head) + crate::math::Vector3::new(0.0, 0.0, 0.22);
        if let Some(p) = view.pixel(&top) {
            let style = LabelStyle {
                text: TextStyle::regular(12.0),
                color: Rgba::WHITE,
                background: PERSON.with_alpha(0.75),
                pad: 2.0,
            };
            place_label(&mut canvas, &mut taken, p, caption, &style, w, h);
        }
    }
    for o in &pic.objects {
        let b = &o.b;
        let top = b.bottom_center + crate::math::Vector3::new(0.0, 0.0, b.size.z);
        if let Some(p) = view.pixel(&top) {
            let style = LabelStyle {
                text: TextStyle::bold(13.0),
                color: INK,
                background: Rgba::WHITE.with_alpha(0.85),
                pad: 2.0,
            };
            let p = [p[0], p[1] - 14.0];
            place_label(&mut canvas, &mut taken, p, &o.label, &style, w, h);
        }
    }
    canvas.fill_rect(0.0, 0.0, w as f32, TITLE_H as f32, BACKGROUND);
    canvas.text(14.0, 9.0, &pic.title, &TextStyle::bold(18.0), INK);
    canvas
}

/// A label near `p`, inside the image, moved down in 4 px steps past the labels
/// already `taken` (up to 12 tries).
fn place_label(
    canvas: &mut Canvas,
    taken: &mut Vec<[f32; 4]>,
    p: Pt,
    text: &str,
    style: &LabelStyle,
    w: u32,
    h: u32,
) {
    let tw = style.text.width(text) + 2.0 * style.pad;
    let th = style.text.line_height() + style.pad;
    let oy = TITLE_H as f32;
    let mut c = [
        p[0].clamp(tw * 0.5 + 2.0, (w as f32 - tw * 0.5 - 2.0).max(tw * 0.5)),
        p[1].clamp(oy + th * 0.5 + 2.0, oy + h as f32 - th * 0.5 - 2.0),
    ];
    for _ in 0..12 {
        let r = [c[0] - tw * 0.5, c[1] - th * 0.5, tw, th];
        let hit = taken.iter().any(|t| {
            r[0] < t[0] + t[2] && t[0] < r[0] + r[2] && r[1] < t[1] + t[3] && t[1] < r[1] + r[3]
        });
        if !hit {
            break;
        }
        c[1] += th * 0.6;
    }
    let r = canvas.label(c, text, style);
    taken.push(r);
}

/// Writes the splatted colours, darkened by eye-dome lighting: a pixel farther than
/// its neighbours 2 px away (in log depth) is shaded, so silhouettes and creases show.
fn draw_shaded(canvas: &mut Canvas, img: &DepthImage, strength: f32) {
    let (w, h) = (img.width as i64, img.height as i64);
    let d = &img.depth;
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let z = d[i];
            if !z.is_finite() {
                continue;
            }
            let mut sum = 0.0;
            if strength > 0.0 {
                for (dx, dy) in [(2, 0), (-2, 0), (0, 2), (0, -2)] {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w || ny >= h {
                        continue;
                    }
                    let n = d[(ny * w + nx) as usize];
                    // depth steps under 3% are noise or slope, not shape
                    if n.is_finite() && z > 1.03 * n {
                        sum += z / n - 1.03;
                    }
                }
            }
            let c = img.color[i].0;
            let color = if sum > 0.0 {
                let shade = (-10.0 * strength * sum).exp().max(0.3);
                let s = |v: u8| (v as f32 * shade).round() as u8;
                Rgba::rgb(s(c[0]), s(c[1]), s(c[2]))
            } else {
                Rgba::rgb(c[0], c[1], c[2])
            };
            canvas.put(x as u32, y as u32 + TITLE_H, color);
        }
    }
}

/// The camera, the scan's depth and the title offset.
struct View<'a> {
    camera: &'a PinholeCamera,
    depth: &'a DepthImage,
    oy: f32,
}

impl View<'_> {
    fn pixel(&self, p: &Point3) -> Option<Pt> {
        self.camera.project(p).map(|(q, _)| [q[0], q[1] + self.oy])
    }

    /// Whether camera point `c` is in front of the scan (within a tolerance that grows
    /// with depth, for sensor noise and splat size).
    fn visible(&self, c: [f32; 3]) -> bool {
        let q = self.camera.pixel_of_camera(c);
        c[2] <= self.depth.depth_at(q) + 0.03 + 0.01 * c[2]
    }

    /// Draws segment `a`-`b` (canonical) split into runs visible and hidden behind
    /// the scan: visible runs solid, hidden runs dashed in `hidden`. `self_hidden`
    /// draws it all hidden.
    fn segment(
        &self,
        canvas: &mut Canvas,
        (a, b): (Point3, Point3),
        width: f32,
        color: Rgba,
        hidden: Rgba,
        self_hidden: bool,
    ) {
        let cam = self.camera;
        let (mut ca, mut cb) = (cam.to_camera(&a), cam.to_camera(&b));
        // clip to the near plane
        if ca[2] < cam.near && cb[2] < cam.near {
            return;
        }
        let lerp = |p: [f32; 3], q: [f32; 3], t: f32| {
            [
                p[0] + (q[0] - p[0]) * t,
                p[1] + (q[1] - p[1]) * t,
                p[2] + (q[2] - p[2]) * t,
            ]
        };
        if ca[2] < cam.near {
            ca = lerp(ca, cb, (cam.near - ca[2]) / (cb[2] - ca[2]));
        } else if cb[2] < cam.near {
            cb = lerp(cb, ca, (cam.near - cb[2]) / (ca[2] - cb[2]));
        }
        let (pa, pb) = (cam.pixel_of_camera(ca), cam.pixel_of_camera(cb));
        let len = (pb[0] - pa[0]).hypot(pb[1] - pa[1]);
        if !len.is_finite() || len > 1e5 {
            return;
        }
        let n = ((len / 3.0).ceil() as usize).clamp(1, 2000);
        let mut runs: Vec<(bool, Vec<Pt>)> = Vec::new();
        for k in 0..n {
            let (t0, t1) = (k as f32 / n as f32, (k + 1) as f32 / n as f32);
            let vis = !self_hidden && self.visible(lerp(ca, cb, (t0 + t1) * 0.5));
            let p0 = cam.pixel_of_camera(lerp(ca, cb, t0));
            let p1 = cam.pixel_of_camera(lerp(ca, cb, t1));
            let (p0, p1) = ([p0[0], p0[1] + self.oy], [p1[0], p1[1] + self.oy]);
            // runs along a straight segment: keep only their ends
            match runs.last_mut() {
                Some((v, pts)) if *v == vis => pts[1] = p1,
                _ => runs.push((vis, vec![p0, p1])),
            }
        }
        for (vis, pts) in runs {
            if vis {
                canvas.stroke(&pts, width, false, color);
            } else {
                canvas.dashed(&pts, width * 0.7, [5.0, 4.0], false, hidden);
            }
        }
    }
}

/// The eight corners of a box, corner `i` at local `(x_i, y_i, z_i)` with bit 0 of
/// `i` choosing +x, bit 1 +y (the front) and bit 2 the top.
pub fn box_corners(b: &OrientedBox) -> [Point3; 8] {
    let (s, c) = b.yaw.sin_cos();
    let (hw, hd, h) = (b.size.x * 0.5, b.size.y * 0.5, b.size.z);
    std::array::from_fn(|i| {
        let lx = if i & 1 == 1 { hw } else { -hw };
        let ly = if i & 2 == 2 { hd } else { -hd };
        let lz = if i & 4 == 4 { h } else { 0.0 };
        Point3::new(
            b.bottom_center.x + c * lx - s * ly,
            b.bottom_center.y + s * lx + c * ly,
            b.bottom_center.z + lz,
        )
    })
}

/// The six faces of [`box_corners`], each as four corner indices around it and the
/// varying bit's axis with its side: -x, +x, -y, +y, bottom, top.
const FACES: [([usize; 4], usize, bool); 6] = [
    ([0, 2, 6, 4], 0, false),
    ([1, 3, 7, 5], 0, true),
    ([0, 1, 5, 4], 1, false),
    ([2, 3, 7, 6], 1, true),
    ([0, 1, 3, 2], 2, false),
    ([4, 5, 7, 6], 2, true),
];

fn face_index(axis: usize, positive: bool) -> usize {
    axis * 2 + positive as usize
}

fn draw_box(canvas: &mut Canvas, view: &View<'_>, o: &PictureObject) {
    let cam = view.camera;
    let corners = box_corners(&o.b);
    let center = o.b.bottom_center + crate::math::Vector3::new(0.0, 0.0, o.b.size.z * 0.5);
    let color = Rgba::from_rgb(o.color);
    // front-facing faces: the eye on the outer side of the face's plane
    let mut front = [false; 6];
    for (f, &(idx, _, _)) in FACES.iter().enumerate() {
        let fc = idx
            .iter()
            .fold(crate::math::Vector3::zeros(), |a, &i| a + corners[i].coords)
            / 4.0;
        let outward = fc - center.coords;
        front[f] = (cam.eye.coords - fc).dot(&outward) > 0.0;
    }
    // translucent front faces, only where in front of the scan
    for (f, &(idx, _, _)) in FACES.iter().enumerate() {
        if !front[f] {
            continue;
        }
        let cams: Vec<[f32; 3]> = idx.iter().map(|&i| cam.to_camera(&corners[i])).collect();
        let poly = clip_near(&cams, cam.near);
        if poly.len() < 3 {
            continue;
        }
        let px: Vec<Pt> = poly.iter().map(|&c| cam.pixel_of_camera(c)).collect();
        if px
            .iter()
            .any(|p| !p[0].is_finite() || p[0].abs() > 1e5 || p[1].abs() > 1e5)
        {
            continue;
        }
        // the face's plane in camera coordinates
        let (a, b, c) = (poly[0], poly[1], poly[2]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let mut hits: Vec<(u32, u32, f32)> = Vec::new();
        raster::fill_path(&[px], cam.width, cam.height, |x, y, cov| {
            hits.push((x, y, cov))
        });
        let fill = if idx == FACES[5].0 {
            color.with_alpha(0.42)
        } else {
            color.with_alpha(0.28)
        };
        for (x, y, cov) in hits {
            let p = [x as f32 + 0.5, y as f32 + 0.5];
            let Some(d) = cam.depth_on_plane(p, a, n) else {
                continue;
            };
            if d <= view.depth.depth_at(p) + 0.03 + 0.01 * d {
                canvas.blend(x, y + view.oy as u32, fill, cov);
            }
        }
    }
    // edges: between corners differing in one bit; hidden by the box itself when
    // both of its faces face away
    let dark = color.darker(0.35);
    let light = color.with_alpha(0.55);
    for i in 0..8usize {
        for bit in 0..3usize {
            let j = i | (1 << bit);
            if j == i {
                continue;
            }
            let faces: Vec<usize> = (0..3)
                .filter(|&a| a != bit)
                .map(|a| face_index(a, i & (1 << a) != 0))
                .collect();
            let self_hidden = !faces.iter().any(|&f| front[f]);
            view.segment(
                canvas,
                (corners[i], corners[j]),
                2.2,
                dark,
                light,
                self_hidden,
            );
        }
    }
    // front tick on the top face: centre to the middle of the front (+y) edge
    let top_c = o.b.bottom_center + crate::math::Vector3::new(0.0, 0.0, o.b.size.z);
    let front_mid = Point3::from((corners[6].coords + corners[7].coords) * 0.5);
    view.segment(canvas, (top_c, front_mid), 2.0, dark, light, false);
}

/// Sutherland-Hodgman clipping of a camera-frame polygon to depth >= `near`.
fn clip_near(poly: &[[f32; 3]], near: f32) -> Vec<[f32; 3]> {
    let mut out = Vec::new();
    let n = poly.len();
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let (ia, ib) = (a[2] >= near, b[2] >= near);
        if ia {
            out.push(a);
        }
        if ia != ib {
            let t = (near - a[2]) / (b[2] - a[2]);
            out.push([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, near]);
        }
    }
    out
}

fn draw_person(canvas: &mut Canvas, view: &View<'_>, sk: &Skeleton) {
    let solid = PERSON.with_alpha(0.9);
    let hidden = PERSON.with_alpha(0.45);
    for &(a, b) in bones() {
        view.segment(
            canvas,
            (sk.joint(a), sk.joint(b)),
            3.0,
            solid,
            hidden,
            false,
        );
    }
    let head = sk.joint(Joint::Head);
    let c = view.camera.to_camera(&head);
    if c[2] >= view.camera.near {
        let p = view.camera.pixel_of_camera(c);
        let r = (view.camera.focal * 0.09 / c[2]).clamp(2.0, 80.0);
        let (fill, ring) = if view.visible(c) {
            (PERSON.with_alpha(0.35), solid)
        } else {
            (PERSON.with_alpha(0.15), hidden)
        };
        let at = [p[0], p[1] + view.oy];
        canvas.fill_circle(at, r, fill);
        canvas.stroke_circle(at, r, 2.0, ring);
    }
}
