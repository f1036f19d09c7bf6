//! The top-down picture of an arrangement on a real scan: the scan's points seen from
//! above (coloured by height), the support surfaces outlined with their ids, every
//! placed object as a labelled box with a tick on its front, and the imagined people
//! who explain them as stick figures with a line to each object they use.

use super::canvas::{Canvas, LabelStyle, Rgba};
use super::palette::ramp;
use super::raster::Pt;
use super::text::TextStyle;
use super::topdown_map::{draw_map_scale, draw_skeleton, map_frame, HeightLegend, MapFrame};
use super::topdown_map::{MapLayout, CEILING_CUT};
use super::topdown_view::{TopdownView, BACKGROUND};
use crate::cloud::PointCloud;
use crate::humans::{Joint, Skeleton};
use crate::scene::{OrientedBox, Surface, SurfaceKind};

/// One object in the picture.
#[derive(Debug, Clone)]
pub struct PictureObject {
    /// Its label (`monitor`, `book 2`).
    pub label: String,
    /// Its box, canonical frame.
    pub b: OrientedBox,
    /// Its colour.
    pub color: [u8; 3],
    /// Index into [`ArrangementPicture::people`] of the person who explains it.
    pub person: Option<usize>,
}

/// What to draw.
#[derive(Debug, Clone)]
pub struct ArrangementPicture<'a> {
    /// The title line.
    pub title: String,
    /// The scan, canonical frame.
    pub cloud: &'a PointCloud,
    /// The support surfaces.
    pub surfaces: &'a [Surface],
    /// Placed (and given) objects.
    pub objects: Vec<PictureObject>,
    /// The explaining people, with a caption each (`sitting upright, working`).
    pub people: Vec<(Skeleton, String)>,
}

const INK: Rgba = Rgba::rgb(34, 34, 38);
const MUTED: Rgba = Rgba::rgb(96, 96, 104);
const PERSON: Rgba = Rgba::rgb(40, 40, 48);
const MARGIN: f32 = 24.0;
const TITLE_H: f32 = 40.0;
/// Heights over which the point colour ramp runs, metres.
const RAMP_TOP: f32 = 2.0;

/// Draws the picture, `px_per_m` pixels per metre, at most `max_size` pixels a side.
pub fn render_arrangement_topdown(
    pic: &ArrangementPicture<'_>,
    px_per_m: f32,
    max_size: u32,
) -> Canvas {
    // Extent: every point below the ceiling cut, every object and person.
    let mut extra: Vec<[f32; 2]> = Vec::new();
    for o in &pic.objects {
        extra.extend(o.b.corners_2d().iter().map(|c| [c.x, c.y]));
    }
    for (s, _) in &pic.people {
        extra.extend(s.joints.iter().map(|j| [j.x, j.y]));
    }
    let layout = MapLayout {
        top: TITLE_H,
        right: 0.0,
        margin: MARGIN,
    };
    let MapFrame {
        view,
        width,
        height,
    } = map_frame(pic.cloud, &extra, px_per_m, max_size, &layout);
    let mut canvas = Canvas::new(width, height, BACKGROUND);

    draw_points(&mut canvas, &view, pic.cloud);
    draw_surfaces(&mut canvas, &view, pic.surfaces);
    for o in &pic.objects {
        if let Some(k) = o.person {
            if let Some((sk, _)) = pic.people.get(k) {
                let r = sk.joint(Joint::Torso);
                let c = o.b.bottom_center;
                canvas.line(
                    view.to_pixel(r.x, r.y),
                    view.to_pixel(c.x, c.y),
                    1.2,
                    Rgba::from_rgb(o.color).with_alpha(0.7),
                );
            }
        }
    }
    for (sk, caption) in &pic.people {
        draw_person(&mut canvas, &view, sk, caption);
    }
    for o in &pic.objects {
        draw_object(&mut canvas, &view, o);
    }
    let title = LabelStyle {
        text: TextStyle::bold(20.0),
        color: INK,
        background: Rgba::TRANSPARENT,
        pad: 0.0,
    };
    let w = title.text.width(&pic.title);
    canvas.label([MARGIN + w * 0.5, TITLE_H * 0.5 + 4.0], &pic.title, &title);
    let heights = HeightLegend {
        top: RAMP_TOP,
        ramp: &|z| ramp(z / RAMP_TOP).lighter(0.2),
    };
    draw_map_scale(&mut canvas, &view, Some(&heights));
    canvas
}

/// The top-most point per pixel, coloured by height (floor points faint).
fn draw_points(canvas: &mut Canvas, view: &TopdownView, cloud: &PointCloud) {
    let (w, h) = (canvas.width() as usize, canvas.height() as usize);
    let mut top = vec![f32::NEG_INFINITY; w * h];
    for p in &cloud.points {
        if !(p.z > -0.2 && p.z < CEILING_CUT) {
            continue;
        }
        let q = view.to_pixel(p.x, p.y);
        if q[0] < 0.0 || q[1] < 0.0 {
            continue;
        }
        let (ix, iy) = (q[0] as usize, q[1] as usize);
        if ix < w && iy < h && p.z > top[iy * w + ix] {
            top[iy * w + ix] = p.z;
        }
    }
    for (k, &z) in top.iter().enumerate() {
        if z == f32::NEG_INFINITY {
            continue;
        }
        let c = [(k % w) as f32 + 0.5, (k / w) as f32 + 0.5];
        let color = if z < 0.03 {
            Rgba::rgb(150, 150, 150).with_alpha(0.25)
        } else {
            ramp(z / RAMP_TOP).lighter(0.2).with_alpha(0.55)
        };
        canvas.dot(c, 0.8, color);
    }
}

pub(crate) fn draw_surfaces(canvas: &mut Canvas, view: &TopdownView, surfaces: &[Surface]) {
    let small = LabelStyle {
        text: TextStyle::regular(12.0),
        color: MUTED,
        background: Rgba::rgb(255, 255, 255).with_alpha(0.7),
        pad: 2.0,
    };
    for s in surfaces {
        if s.polygon.len() < 3 {
            continue;
        }
        let poly: Vec<Pt> = s
            .polygon
            .iter()
            .map(|p| view.to_pixel(p[0], p[1]))
            .collect();
        let edge = if s.kind == SurfaceKind::Floor {
            Rgba::rgb(120, 140, 170).with_alpha(0.6)
        } else {
            Rgba::rgb(60, 60, 70).with_alpha(0.8)
        };
        canvas.dashed(&poly, 1.2, [5.0, 3.0], true, edge);
        if s.kind != SurfaceKind::Floor {
            let n = poly.len() as f32;
            let c = poly
                .iter()
                .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
            let name = serde_json::to_value(s.kind)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default();
            canvas.label(c, &format!("{} {} {:.2} m", s.id, name, s.height), &small);
        }
    }
}

fn draw_object(canvas: &mut Canvas, view: &TopdownView, o: &PictureObject) {
    let b = &o.b;
    let c = [b.bottom_center.x, b.bottom_center.y];
    let fp = view.footprint(c, b.yaw, b.size.x, b.size.y);
    let color = Rgba::from_rgb(o.color);
    canvas.fill_polygon(&fp, color.with_alpha(0.45));
    canvas.outline_polygon(&fp, 1.8, color.darker(0.3));
    // front tick: from the centre to the middle of the front edge (+y local)
    let front = [(fp[2][0] + fp[3][0]) * 0.5, (fp[2][1] + fp[3][1]) * 0.5];
    canvas.line(view.to_pixel(c[0], c[1]), front, 2.0, color.darker(0.5));
    let style = LabelStyle {
        text: TextStyle::bold(13.0),
        color: INK,
        background: Rgba::rgb(255, 255, 255).with_alpha(0.8),
        pad: 2.0,
    };
    let p = view.to_pixel(c[0], c[1]);
    canvas.label([p[0], p[1] - 14.0], &o.label, &style);
}

fn draw_person(canvas: &mut Canvas, view: &TopdownView, sk: &Skeleton, caption: &str) {
    draw_skeleton(
        canvas,
        view,
        sk,
        2.5,
        PERSON.with_alpha(0.8),
        PERSON.with_alpha(0.85),
        0.0,
    );
    // facing: from the neck toward the mean of the hands' horizontal offset
    let style = LabelStyle {
        text: TextStyle::regular(12.0),
        color: Rgba::rgb(255, 255, 255),
        background: PERSON.with_alpha(0.75),
        pad: 2.0,
    };
    let t = sk.joint(Joint::Torso);
    let p = view.to_pixel(t.x, t.y);
    canvas.label([p[0], p[1] + 0.2 * view.px_per_m], caption, &style);
}
