//! A top-down picture of a benchmark room: furniture, scan points and every
//! labeller's placements, so a person can see that the labels look like real rooms
//! (issue 3, "Pictures").
//!
//! World frame from above (x right, y up on the page), the room `[0, sx] x [0, sy]`
//! with a thin wall band, 1 m grid, the scan's top-most point per pixel (ceiling
//! removed) coloured by height or by its scan colour, each furniture box as a
//! translucent footprint coloured by kind (higher boxes over lower ones) with its
//! name, a bar inside its front edge and its support regions dashed, the sensor
//! viewpoints, and each labeller's placements as small oriented
//! boxes in the labeller's colour with a tick on the object's front (+y) side and a
//! two-letter category tag. A side panel holds the legend; a 1 m scale bar and the
//! axes sit under the map.

use super::{FurnitureKind, SceneFile};
use crate::cloud::PointCloud;
use crate::render::canvas::{Canvas, LabelStyle, Rgba};
use crate::render::palette::{category_tag, ramp, series_color};
use crate::render::raster::Pt;
use crate::render::text::TextStyle;
use crate::render::topdown_view::{TopdownView, BACKGROUND, FLOOR};
use crate::Error;
use std::path::Path;

/// How scan points are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PointColoring {
    /// By height above the floor (a blue-to-yellow ramp over 0-2 m). The default.
    #[default]
    Height,
    /// By the scan's own point colour (falls back to height when the cloud has none).
    Scan,
}

/// Settings of the top-down picture.
#[derive(Debug, Clone, PartialEq)]
pub struct TopdownSettings {
    /// Map scale, pixels per metre (lowered to fit `max_size`). Default 150.
    pub px_per_m: f32,
    /// Largest width or height of the whole image, pixels. Default 1400.
    pub max_size: u32,
    /// Point colouring. Default [`PointColoring::Height`].
    pub points: PointColoring,
    /// Draw the scan points. Default true.
    pub draw_points: bool,
    /// Which labellers to draw (indices into `labellings`); `None` for all. Default None.
    pub labellers: Option<Vec<usize>>,
}

impl Default for TopdownSettings {
    fn default() -> Self {
        TopdownSettings {
            px_per_m: 150.0,
            max_size: 1400,
            points: PointColoring::Height,
            draw_points: true,
            labellers: None,
        }
    }
}

/// The fill colour of a furniture kind in pictures (woods for tables, greys and
/// blues for upholstery, stone for counters).
pub fn furniture_color(kind: FurnitureKind) -> Rgba {
    match kind {
        FurnitureKind::Desk => Rgba::rgb(176, 124, 70),
        FurnitureKind::OfficeChair => Rgba::rgb(72, 78, 104),
        FurnitureKind::Sofa => Rgba::rgb(112, 138, 168),
        FurnitureKind::Armchair => Rgba::rgb(146, 118, 160),
        FurnitureKind::CoffeeTable => Rgba::rgb(150, 102, 64),
        FurnitureKind::SideTable => Rgba::rgb(196, 150, 96),
        FurnitureKind::DiningTable => Rgba::rgb(136, 92, 52),
        FurnitureKind::DiningChair => Rgba::rgb(104, 80, 62),
        FurnitureKind::TvStand => Rgba::rgb(86, 86, 90),
        FurnitureKind::Counter => Rgba::rgb(160, 164, 160),
        FurnitureKind::Bookcase => Rgba::rgb(204, 176, 128),
        FurnitureKind::Door => Rgba::rgb(124, 80, 46),
    }
}

/// The snake_case name of a furniture kind, as in `scene.json`, with spaces.
pub fn furniture_name(kind: FurnitureKind) -> &'static str {
    match kind {
        FurnitureKind::Desk => "desk",
        FurnitureKind::OfficeChair => "office chair",
        FurnitureKind::Sofa => "sofa",
        FurnitureKind::Armchair => "armchair",
        FurnitureKind::CoffeeTable => "coffee table",
        FurnitureKind::SideTable => "side table",
        FurnitureKind::DiningTable => "dining table",
        FurnitureKind::DiningChair => "dining chair",
        FurnitureKind::TvStand => "tv stand",
        FurnitureKind::Counter => "counter",
        FurnitureKind::Bookcase => "bookcase",
        FurnitureKind::Door => "door",
    }
}

/// Writes `path` (PNG, atomically): the room of `scene` seen from above, with the
/// `scan` points (in the scan's own frame; `scene.world_from_scan` maps them), the
/// furniture boxes and each labeller's placements. Default [`TopdownSettings`].
pub fn write_room_topdown(scene: &SceneFile, scan: &PointCloud, path: &Path) -> crate::Result<()> {
    write_room_topdown_with(scene, scan, path, &TopdownSettings::default())
}

/// [`write_room_topdown`] with explicit settings.
pub fn write_room_topdown_with(
    scene: &SceneFile,
    scan: &PointCloud,
    path: &Path,
    settings: &TopdownSettings,
) -> crate::Result<()> {
    let (canvas, _) = render_room_topdown(scene, scan, settings)?;
    canvas.write_png(path)
}

const WALL: Rgba = Rgba::rgb(120, 118, 112);
const INK: Rgba = Rgba::rgb(34, 34, 38);
const MUTED: Rgba = Rgba::rgb(96, 96, 104);
const MARGIN: f32 = 24.0;
const TITLE_H: f32 = 58.0;
const BOTTOM_H: f32 = 52.0;
const PANEL_W: f32 = 330.0;
/// World margin around the room, metres (walls, door leaves).
const ROOM_PAD: f32 = 0.25;
/// Heights over which the ramp runs, metres.
const RAMP_TOP: f32 = 2.0;

/// Draws the picture of [`write_room_topdown`] in memory; also returns where the map
/// lies, so callers (and tests) can find a world point's pixel.
pub fn render_room_topdown(
    scene: &SceneFile,
    scan: &PointCloud,
    settings: &TopdownSettings,
) -> crate::Result<(Canvas, TopdownView)> {
    let [sx, sy] = scene.room_size;
    if !(sx.is_finite() && sy.is_finite() && sx > 0.0 && sy > 0.0 && sx < 1000.0 && sy < 1000.0) {
        return Err(Error::invalid(
            "room_size",
            format!("{} x {} m is not a room", sx, sy),
        ));
    }
    if !scene.world_from_scan.iter().all(|v| v.is_finite()) {
        return Err(Error::invalid(
            "world_from_scan",
            "the scan-to-world matrix has a non-finite entry",
        ));
    }
    if !(settings.px_per_m.is_finite() && settings.px_per_m > 0.0) || settings.max_size < 200 {
        return Err(Error::invalid(
            "topdown settings",
            "px_per_m must be positive and max_size at least 200",
        ));
    }
    let world_min = [-ROOM_PAD, -ROOM_PAD];
    let world_max = [sx + ROOM_PAD, sy + ROOM_PAD];
    let (ex, ey) = (world_max[0] - world_min[0], world_max[1] - world_min[1]);
    let max = settings.max_size as f32;
    let s = settings
        .px_per_m
        .min((max - PANEL_W - 3.0 * MARGIN) / ex)
        .min((max - TITLE_H - BOTTOM_H - 2.0 * MARGIN) / ey)
        .max(10.0);
    let map_w = (ex * s).ceil();
    let map_h = (ey * s).ceil();
    let view = TopdownView {
        px_per_m: s,
        origin: [MARGIN, TITLE_H + MARGIN * 0.5],
        world_min,
        world_max,
    };
    let legend = Legend::new(scene, settings);
    let width = (MARGIN * 2.0 + map_w + MARGIN + PANEL_W).ceil() as u32;
    let height = (TITLE_H + MARGIN * 0.5 + map_h + BOTTOM_H)
        .max(TITLE_H + legend.height() + MARGIN)
        .ceil() as u32;
    let mut canvas = Canvas::new(width, height, BACKGROUND);

    draw_room(&mut canvas, &view, scene);
    if settings.draw_points {
        draw_points(&mut canvas, &view, scene, scan, settings.points);
    }
    draw_furniture(&mut canvas, &view, scene);
    draw_viewpoints(&mut canvas, &view, scene);
    let shown: Vec<usize> = (0..scene.labellings.len())
        .filter(|k| settings.labellers.as_ref().is_none_or(|o| o.contains(k)))
        .collect();
    let mut labels = LabelSpace::default();
    let names = place_furniture_names(&view, scene, &shown, &mut labels);
    draw_placements(&mut canvas, &view, scene, &shown, &mut labels);
    for (at, text) in names {
        canvas.label(at, text, &name_style());
    }
    draw_title(&mut canvas, scene, scan, shown.len());
    draw_scale(&mut canvas, &view, map_h);
    legend.draw(&mut canvas, MARGIN * 2.0 + map_w, TITLE_H);
    Ok((canvas, view))
}

fn draw_room(canvas: &mut Canvas, view: &TopdownView, scene: &SceneFile) {
    let [sx, sy] = scene.room_size;
    let t = 0.08;
    let outer = rect_px(view, [-t, -t], [sx + t, sy + t]);
    canvas.fill_polygon(&outer, WALL);
    canvas.fill_polygon(&rect_px(view, [0.0, 0.0], [sx, sy]), FLOOR);
    // 1 m grid
    let grid = Rgba::rgb(0, 0, 0).with_alpha(0.07);
    let mut x = 1.0;
    while x < sx {
        canvas.line(view.to_pixel(x, 0.0), view.to_pixel(x, sy), 1.0, grid);
        x += 1.0;
    }
    let mut y = 1.0;
    while y < sy {
        canvas.line(view.to_pixel(0.0, y), view.to_pixel(sx, y), 1.0, grid);
        y += 1.0;
    }
}

fn rect_px(view: &TopdownView, a: [f32; 2], b: [f32; 2]) -> [Pt; 4] {
    [
        view.to_pixel(a[0], a[1]),
        view.to_pixel(b[0], a[1]),
        view.to_pixel(b[0], b[1]),
        view.to_pixel(a[0], b[1]),
    ]
}

/// The top-most scan point per pixel (points near the ceiling dropped), drawn as a
/// small light dot.
fn draw_points(
    canvas: &mut Canvas,
    view: &TopdownView,
    scene: &SceneFile,
    scan: &PointCloud,
    coloring: PointColoring,
) {
    let m = &scene.world_from_scan;
    let (w, h) = (canvas.width() as usize, canvas.height() as usize);
    // per pixel: (top z, colour index)
    let mut top: Vec<(f32, u32)> = vec![(f32::NEG_INFINITY, u32::MAX); w * h];
    let ceiling_cut = scene.wall_height - 0.15;
    for (i, p) in scan.points.iter().enumerate() {
        let (px, py, pz) = (p.x as f64, p.y as f64, p.z as f64);
        let wx = (m[0] * px + m[1] * py + m[2] * pz + m[3]) as f32;
        let wy = (m[4] * px + m[5] * py + m[6] * pz + m[7]) as f32;
        let wz = (m[8] * px + m[9] * py + m[10] * pz + m[11]) as f32;
        if !(wz > -0.2 && wz < ceiling_cut) {
            continue;
        }
        let q = view.to_pixel(wx, wy);
        if !(q[0] >= 0.0 && q[1] >= 0.0) {
            continue;
        }
        let (ix, iy) = (q[0] as usize, q[1] as usize);
        if ix >= w || iy >= h {
            continue;
        }
        let cell = &mut top[iy * w + ix];
        if wz > cell.0 {
            *cell = (wz, i as u32);
        }
    }
    let colors = match coloring {
        PointColoring::Scan => scan.colors.as_deref(),
        PointColoring::Height => None,
    };
    for (k, &(z, i)) in top.iter().enumerate() {
        if i == u32::MAX {
            continue;
        }
        let c = [(k % w) as f32 + 0.5, (k / w) as f32 + 0.5];
        let floor = z < 0.03;
        let color = match colors {
            Some(cs) => Rgba::from_rgb(cs[i as usize]).with_alpha(if floor { 0.25 } else { 0.6 }),
            None if floor => Rgba::rgb(150, 150, 150).with_alpha(0.22),
            None => ramp(z / RAMP_TOP).lighter(0.15).with_alpha(0.55),
        };
        canvas.dot(c, 0.75, color);
    }
}

fn draw_furniture(canvas: &mut Canvas, view: &TopdownView, scene: &SceneFile) {
    // every box of every piece, lowest top first, so higher boxes draw over lower
    let mut parts: Vec<(f32, FurnitureKind, [Pt; 4])> = Vec::new();
    for f in &scene.furniture {
        for p in &f.parts {
            let b = p.bottom_center;
            let fp = view.footprint([b[0], b[1]], p.yaw, p.size[0], p.size[1]);
            parts.push((b[2] + p.size[2], f.kind, fp));
        }
    }
    parts.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, kind, fp) in &parts {
        let c = furniture_color(*kind);
        canvas.fill_polygon(fp, c.with_alpha(0.5));
        canvas.outline_polygon(fp, 1.0, c.darker(0.35).with_alpha(0.9));
    }
    // support regions (where objects may rest): thin dashed outlines; counter
    // sections that are not plain worktop are named
    let small = LabelStyle {
        text: TextStyle::regular(11.0),
        color: MUTED,
        background: Rgba::TRANSPARENT,
        pad: 0.0,
    };
    for f in &scene.furniture {
        let edge = furniture_color(f.kind).darker(0.55).with_alpha(0.55);
        for r in &f.supports {
            let fp = view.footprint([r.center.x, r.center.y], r.yaw, r.extent[0], r.extent[1]);
            canvas.dashed(&fp, 1.0, [4.0, 3.0], true, edge);
            if r.name == "stove" || r.name == "sink" {
                canvas.label(view.to_pixel(r.center.x, r.center.y), &r.name, &small);
            }
        }
    }
    for f in &scene.furniture {
        let b = f.bottom_center;
        // the front side (+y local): a short dark bar just inside the front edge
        let (s, c) = f.yaw.sin_cos();
        let fy = f.size[1] * 0.5;
        let half = (f.size[0] * 0.2).min(0.25);
        let inset = 0.04f32.min(fy * 0.5);
        let at = |lx: f32, ly: f32| view.to_pixel(b[0] + c * lx - s * ly, b[1] + s * lx + c * ly);
        let dark = furniture_color(f.kind).darker(0.5);
        canvas.line(at(-half, fy - inset), at(half, fy - inset), 2.5, dark);
    }
}

fn name_style() -> LabelStyle {
    LabelStyle {
        text: TextStyle::regular(13.0),
        color: INK,
        background: Rgba::WHITE.with_alpha(0.72),
        pad: 3.0,
    }
}

/// Where each piece's name goes: the first of a few spots on or beside the piece
/// (centre, towards its back, front and sides, then just outside its front and back)
/// whose box covers no placement and no other name; else the spot covering the least.
fn place_furniture_names(
    view: &TopdownView,
    scene: &SceneFile,
    shown: &[usize],
    labels: &mut LabelSpace,
) -> Vec<(Pt, &'static str)> {
    let mut boxes: Vec<[f32; 4]> = Vec::new();
    for &k in shown {
        for p in &scene.labellings[k].placements {
            let info = p.category.info();
            let fp = view.footprint(
                [p.position[0], p.position[1]],
                p.yaw,
                info.size.x,
                info.size.y,
            );
            boxes.push(bounds(&fp, 3.0));
        }
    }
    let style = name_style();
    let mut out = Vec::new();
    for f in &scene.furniture {
        if f.kind == FurnitureKind::Door {
            continue;
        }
        let text = furniture_name(f.kind);
        let (w, h) = (
            style.text.width(text) + 2.0 * style.pad,
            style.text.line_height() + style.pad,
        );
        let b = f.bottom_center;
        let (s, c) = f.yaw.sin_cos();
        let (hw, hd) = (f.size[0] * 0.5, f.size[1] * 0.5);
        let gap = (h * 0.7) / view.px_per_m;
        let spots = [
            (0.0, 0.0),
            (0.0, -hd * 0.6),
            (0.0, hd * 0.6),
            (-hw * 0.55, 0.0),
            (hw * 0.55, 0.0),
            (0.0, hd + gap),
            (0.0, -hd - gap),
        ];
        let mut best: Option<(f32, [f32; 4], Pt)> = None;
        for (lx, ly) in spots {
            let at = view.to_pixel(b[0] + c * lx - s * ly, b[1] + s * lx + c * ly);
            let r = [at[0] - w * 0.5, at[1] - h * 0.5, w, h];
            let cost: f32 = boxes
                .iter()
                .chain(&labels.taken)
                .map(|t| overlap(&r, t))
                .sum();
            if best.as_ref().is_none_or(|(bc, ..)| cost < *bc) {
                best = Some((cost, r, at));
            }
            if cost == 0.0 {
                break;
            }
        }
        if let Some((_, r, at)) = best {
            labels.taken.push(r);
            out.push((at, text));
        }
    }
    out
}

/// The pixel bounding rectangle `[x, y, w, h]` of points, grown by `pad`.
fn bounds(pts: &[Pt], pad: f32) -> [f32; 4] {
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for p in pts {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    [x0 - pad, y0 - pad, x1 - x0 + 2.0 * pad, y1 - y0 + 2.0 * pad]
}

/// Overlap area of two rectangles `[x, y, w, h]`, pixels.
fn overlap(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let w = (a[0] + a[2]).min(b[0] + b[2]) - a[0].max(b[0]);
    let h = (a[1] + a[3]).min(b[1] + b[3]) - a[1].max(b[1]);
    w.max(0.0) * h.max(0.0)
}

fn draw_viewpoints(canvas: &mut Canvas, view: &TopdownView, scene: &SceneFile) {
    let grey = Rgba::rgb(70, 70, 80);
    for v in &scene.viewpoints {
        let e = view.to_pixel(v.eye[0], v.eye[1]);
        let (dx, dy) = (v.target[0] - v.eye[0], v.target[1] - v.eye[1]);
        let n = (dx * dx + dy * dy).sqrt();
        canvas.fill_circle(e, 4.0, grey);
        if n > 1e-6 {
            let t = view.to_pixel(v.eye[0] + dx / n * 0.35, v.eye[1] + dy / n * 0.35);
            canvas.arrow(e, t, 1.5, 7.0, grey);
        }
    }
}

fn draw_placements(
    canvas: &mut Canvas,
    view: &TopdownView,
    scene: &SceneFile,
    shown: &[usize],
    labels: &mut LabelSpace,
) {
    let tag = TextStyle::regular(11.0);
    for &k in shown {
        let labelling = &scene.labellings[k];
        let color = series_color(k);
        for p in &labelling.placements {
            let info = p.category.info();
            let c = [p.position[0], p.position[1]];
            let fp = view.footprint(c, p.yaw, info.size.x, info.size.y);
            canvas.fill_polygon(&fp, color.with_alpha(0.28));
            canvas.outline_polygon(&fp, 1.5, color);
            // front tick: from the middle of the +y edge outwards
            let (s, co) = p.yaw.sin_cos();
            let hd = info.size.y * 0.5;
            let len = (4.0 / view.px_per_m).max(0.04);
            let a = view.to_pixel(c[0] - s * hd, c[1] + co * hd);
            let b = view.to_pixel(c[0] - s * (hd + len), c[1] + co * (hd + len));
            canvas.line(a, b, 2.0, color);
        }
    }
    // tags last, so no later box covers them
    for &k in shown {
        let color = series_color(k);
        for p in &scene.labellings[k].placements {
            let centre = view.to_pixel(p.position[0], p.position[1]);
            let text = category_tag(p.category);
            if let Some(r) = labels.place(centre, text, &tag) {
                canvas.fill_rect(r[0], r[1], r[2], r[3], Rgba::WHITE.with_alpha(0.7));
                canvas.text(r[0] + 1.0, r[1], text, &tag, color.darker(0.2));
            }
        }
    }
}

/// Rectangles already taken by category tags; a new tag goes to the first free spot
/// near its object, or is left out.
#[derive(Default)]
struct LabelSpace {
    taken: Vec<[f32; 4]>,
}

impl LabelSpace {
    fn place(&mut self, at: Pt, text: &str, style: &TextStyle) -> Option<[f32; 4]> {
        let (w, h) = (style.width(text) + 2.0, style.line_height() - 1.0);
        let offsets = [
            [0.0, 0.0],
            [0.0, -h],
            [0.0, h],
            [w, 0.0],
            [-w, 0.0],
            [w, -h],
            [-w, -h],
            [w, h],
            [-w, h],
        ];
        for o in offsets {
            let r = [at[0] - w * 0.5 + o[0], at[1] - h * 0.5 + o[1], w, h];
            let free = self.taken.iter().all(|t| {
                r[0] >= t[0] + t[2]
                    || t[0] >= r[0] + r[2]
                    || r[1] >= t[1] + t[3]
                    || t[1] >= r[1] + r[3]
            });
            if free {
                self.taken.push(r);
                return Some(r);
            }
        }
        None
    }
}

fn draw_title(canvas: &mut Canvas, scene: &SceneFile, scan: &PointCloud, shown: usize) {
    let room_type = match scene.room_type {
        crate::synth::RoomType::Kitchen => "kitchen",
        crate::synth::RoomType::LivingRoom => "living room",
        crate::synth::RoomType::Office => "office",
    };
    let title = format!(
        "{}  -  {}, {:.2} x {:.2} m",
        scene.name, room_type, scene.room_size[0], scene.room_size[1]
    );
    canvas.text(MARGIN, 10.0, &title, &TextStyle::bold(20.0), INK);
    let instances: usize = scene.objects.iter().map(|o| o.count).sum();
    let labellers = if shown == scene.labellings.len() {
        format!("{} labellers", shown)
    } else {
        format!("{} labellers ({} shown)", scene.labellings.len(), shown)
    };
    let sub = format!(
        "seed {}  |  {} furniture pieces  |  {} objects ({} categories)  |  {}  |  {} scan points  |  top view, world frame",
        scene.seed,
        scene.furniture.len(),
        instances,
        scene.objects.len(),
        labellers,
        scan.len()
    );
    canvas.text(MARGIN, 34.0, &sub, &TextStyle::regular(13.0), MUTED);
}

fn draw_scale(canvas: &mut Canvas, view: &TopdownView, map_h: f32) {
    crate::render::topdown_map::draw_axis_ticks(canvas, view);
    let y = view.origin[1] + map_h + 36.0;
    let x0 = view.origin[0];
    let x1 = x0 + view.px_per_m;
    canvas.line([x0, y], [x1, y], 3.0, INK);
    canvas.line([x0, y - 6.0], [x0, y + 6.0], 2.0, INK);
    canvas.line([x1, y - 6.0], [x1, y + 6.0], 2.0, INK);
    let half = x0 + view.px_per_m * 0.5;
    canvas.line([half, y - 4.0], [half, y + 4.0], 1.5, INK);
    let small = TextStyle::regular(13.0);
    canvas.text(x1 + 8.0, y - 8.0, "1 m", &small, INK);
    // axes
    let ax = x1 + 60.0;
    canvas.arrow([ax, y + 8.0], [ax + 26.0, y + 8.0], 1.5, 7.0, INK);
    canvas.arrow([ax, y + 8.0], [ax, y - 18.0], 1.5, 7.0, INK);
    canvas.text(ax + 29.0, y, "x", &small, INK);
    canvas.text(ax + 5.0, y - 22.0, "y", &small, INK);
    canvas.fill_circle([ax + 60.0, y + 2.0], 4.0, Rgba::rgb(70, 70, 80));
    canvas.arrow(
        [ax + 60.0, y + 2.0],
        [ax + 80.0, y + 2.0],
        1.5,
        7.0,
        Rgba::rgb(70, 70, 80),
    );
    canvas.text(ax + 86.0, y - 6.0, "sensor viewpoint", &small, MUTED);
}

/// The side panel: labellers and their traits, furniture kinds, category tags, the
/// point colour ramp.
struct Legend {
    labellers: Vec<(Rgba, String, String)>,
    furniture: Vec<FurnitureKind>,
    objects: Vec<String>,
    ramp: bool,
}

const LINE: f32 = 17.0;
const HEAD: f32 = 26.0;

impl Legend {
    fn new(scene: &SceneFile, settings: &TopdownSettings) -> Legend {
        let labellers = scene
            .labellings
            .iter()
            .enumerate()
            .filter(|(k, _)| settings.labellers.as_ref().is_none_or(|o| o.contains(k)))
            .map(|(k, l)| {
                let t = &l.traits;
                let hand = if t.right_handed { "right" } else { "left" };
                (
                    series_color(k),
                    format!(
                        "L{} {}-handed, noise {:.0} cm / {:.0} deg",
                        l.labeller,
                        hand,
                        t.position_noise * 100.0,
                        t.yaw_noise.to_degrees()
                    ),
                    format!("books: {}, laptop: {}", t.books, t.laptop),
                )
            })
            .collect();
        let mut furniture: Vec<FurnitureKind> = scene.furniture.iter().map(|f| f.kind).collect();
        furniture.sort();
        furniture.dedup();
        let objects = scene
            .objects
            .iter()
            .map(|o| {
                format!(
                    "{} {} x{}",
                    category_tag(o.category),
                    o.category.name(),
                    o.count
                )
            })
            .collect();
        Legend {
            labellers,
            furniture,
            objects,
            ramp: settings.draw_points && settings.points == PointColoring::Height,
        }
    }

    fn height(&self) -> f32 {
        let mut h = HEAD + self.labellers.len() as f32 * LINE * 2.3;
        h += HEAD + self.furniture.len().div_ceil(2) as f32 * LINE;
        h += HEAD + self.objects.len().div_ceil(2) as f32 * LINE;
        if self.ramp {
            h += HEAD + 30.0;
        }
        h + 20.0
    }

    fn draw(&self, canvas: &mut Canvas, x: f32, y: f32) {
        let head = TextStyle::bold(16.0);
        let body = TextStyle::regular(13.0);
        let small = TextStyle::regular(12.0);
        let mut y = y + 6.0;
        canvas.text(x, y, "Labellers", &head, INK);
        y += HEAD;
        for (color, line1, line2) in &self.labellers {
            let sw = [
                [x, y + 2.0],
                [x + 16.0, y + 2.0],
                [x + 16.0, y + 12.0],
                [x, y + 12.0],
            ];
            canvas.fill_polygon(&sw, color.with_alpha(0.28));
            canvas.outline_polygon(&sw, 1.5, *color);
            canvas.line([x + 8.0, y + 2.0], [x + 8.0, y - 2.0], 2.0, *color);
            canvas.text(x + 24.0, y - 1.0, line1, &body, INK);
            canvas.text(x + 24.0, y + LINE - 3.0, line2, &small, MUTED);
            y += LINE * 2.3;
        }
        canvas.text(x, y, "Furniture (tick = front)", &head, INK);
        y += HEAD;
        let col = PANEL_W * 0.5;
        for (k, kind) in self.furniture.iter().enumerate() {
            let (cx, cy) = (x + (k % 2) as f32 * col, y + (k / 2) as f32 * LINE);
            let c = furniture_color(*kind);
            canvas.fill_rect(cx, cy + 1.0, 16.0, 11.0, c.with_alpha(0.5));
            canvas.outline_polygon(
                &[
                    [cx, cy + 1.0],
                    [cx + 16.0, cy + 1.0],
                    [cx + 16.0, cy + 12.0],
                    [cx, cy + 12.0],
                ],
                1.0,
                c.darker(0.35),
            );
            canvas.text(cx + 22.0, cy - 1.0, furniture_name(*kind), &body, INK);
        }
        y += self.furniture.len().div_ceil(2) as f32 * LINE;
        canvas.text(x, y + 4.0, "Objects (tag, category, count)", &head, INK);
        y += HEAD + 4.0;
        for (k, line) in self.objects.iter().enumerate() {
            let (cx, cy) = (x + (k % 2) as f32 * col, y + (k / 2) as f32 * LINE);
            canvas.text(cx, cy, line, &body, INK);
        }
        y += self.objects.len().div_ceil(2) as f32 * LINE;
        if self.ramp {
            canvas.text(x, y + 4.0, "Scan points: top height", &head, INK);
            y += HEAD + 4.0;
            let w = 200.0;
            for i in 0..w as usize {
                let t = i as f32 / (w - 1.0);
                canvas.fill_rect(x + i as f32, y, 1.0, 10.0, ramp(t).lighter(0.15));
            }
            canvas.text(x, y + 11.0, "0", &small, MUTED);
            canvas.text(x + w - 22.0, y + 11.0, "2 m", &small, MUTED);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_colours_differ_from_furniture() {
        use crate::render::palette::SERIES;
        use FurnitureKind::*;
        let kinds = [
            Desk,
            OfficeChair,
            Sofa,
            Armchair,
            CoffeeTable,
            SideTable,
            DiningTable,
            DiningChair,
            TvStand,
            Counter,
            Bookcase,
            Door,
        ];
        for s in SERIES.iter().take(5) {
            for k in kinds {
                let f = furniture_color(k);
                let d: i32 = (0..3).map(|i| (s.0[i] as i32 - f.0[i] as i32).abs()).sum();
                assert!(d > 90, "{s:?} vs {k:?}: {d}");
            }
        }
    }
}
