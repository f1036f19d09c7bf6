//! One object's placement distribution over the support surfaces, seen from above
//! (the paper's Fig. 6): the scan in grey, the surfaces outlined, each candidate's
//! probability (summed over its yaws) spread by a Gaussian kernel as wide as the
//! candidate spacing and drawn in a yellow-to-dark-red ramp with a colour bar, and
//! the chosen placement's box.

use super::arrangement_topdown::draw_surfaces;
use super::canvas::{Canvas, LabelStyle, Rgba};
use super::text::TextStyle;
use super::topdown_map::{
    draw_colour_bar, draw_grey_scan, map_frame, mass_near, HeatField, MapFrame, MapLayout,
};
use crate::cloud::PointCloud;
use crate::placement::HeatPoint;
use crate::scene::{OrientedBox, Surface};
use rayon::prelude::*;

/// What to draw.
#[derive(Debug, Clone)]
pub struct PlacementHeatmap<'a> {
    /// The title line.
    pub title: String,
    /// The scan, canonical frame.
    pub cloud: &'a PointCloud,
    /// The support surfaces.
    pub surfaces: &'a [Surface],
    /// The object's distribution over its candidates (weights summing to 1).
    pub heat: &'a [HeatPoint],
    /// The chosen placement, if any.
    pub chosen: Option<OrientedBox>,
    /// The object's label (`monitor`).
    pub label: String,
}

const INK: Rgba = Rgba::rgb(34, 34, 38);
const TITLE_H: f32 = 40.0;
const PANEL_W: f32 = 130.0;

/// The candidates' positions with their summed weight over yaws (positions within
/// 1 mm are one), sorted by position.
pub fn heat_by_position(heat: &[HeatPoint]) -> Vec<([f32; 2], f32)> {
    super::topdown_map::merge_by_position(
        heat.iter()
            .map(|h| ([h.position.x, h.position.y], h.weight.max(0.0))),
    )
}

/// The kernel width for points this far apart: 0.6 of the median distance to the
/// nearest other position (over up to 400 of them), at least 2 cm; 5 cm for fewer
/// than two positions.
pub fn kernel_sigma(points: &[([f32; 2], f32)]) -> f32 {
    if points.len() < 2 {
        return 0.05;
    }
    let step = (points.len() / 400).max(1);
    let mut nn: Vec<f32> = points
        .iter()
        .step_by(step)
        .map(|(p, _)| {
            points
                .iter()
                .map(|(q, _)| (p[0] - q[0]).hypot(p[1] - q[1]))
                .filter(|&d| d > 1e-4)
                .fold(f32::INFINITY, f32::min)
        })
        .filter(|d| d.is_finite())
        .collect();
    if nn.is_empty() {
        return 0.05;
    }
    nn.sort_by(f32::total_cmp);
    (0.6 * nn[nn.len() / 2]).clamp(0.02, 0.15)
}

/// The picture's frame for heatmaps of all of `pics` (one frame, so they share the
/// background): the scan of the first and every candidate and chosen box.
fn shared_frame(pics: &[PlacementHeatmap<'_>], px_per_m: f32, max_size: u32) -> MapFrame {
    let mut extra: Vec<[f32; 2]> = Vec::new();
    for pic in pics {
        extra.extend(pic.heat.iter().map(|h| [h.position.x, h.position.y]));
        if let Some(b) = &pic.chosen {
            extra.extend(b.corners_2d().iter().map(|c| [c.x, c.y]));
        }
    }
    let layout = MapLayout {
        top: TITLE_H,
        right: PANEL_W,
        margin: 20.0,
    };
    let empty = PointCloud::from_points(Vec::new());
    let cloud = pics.first().map(|p| p.cloud).unwrap_or(&empty);
    map_frame(cloud, &extra, px_per_m, max_size, &layout)
}

fn field_in(pic: &PlacementHeatmap<'_>, frame: &MapFrame) -> HeatField {
    let points = heat_by_position(pic.heat);
    HeatField::splat(
        &points,
        &frame.view,
        frame.width,
        frame.height,
        kernel_sigma(&points),
    )
}

/// The field drawn by [`render_placement_heatmap`] (density of the object's position
/// per m^2), in the picture's frame.
pub fn placement_heat_field(pic: &PlacementHeatmap<'_>, px_per_m: f32, max_size: u32) -> HeatField {
    let frame = shared_frame(std::slice::from_ref(pic), px_per_m, max_size);
    field_in(pic, &frame)
}

/// Draws the heatmap, `px_per_m` pixels per metre, at most `max_size` pixels a side.
pub fn render_placement_heatmap(
    pic: &PlacementHeatmap<'_>,
    px_per_m: f32,
    max_size: u32,
) -> Canvas {
    render_placement_heatmaps(std::slice::from_ref(pic), px_per_m, max_size)
        .pop()
        .expect("one picture")
}

/// [`render_placement_heatmap`] of several objects of one scan (all over the first
/// one's cloud and surfaces) in one frame: the grey scan is drawn once and the
/// heatmaps in parallel.
pub fn render_placement_heatmaps(
    pics: &[PlacementHeatmap<'_>],
    px_per_m: f32,
    max_size: u32,
) -> Vec<Canvas> {
    let Some(first) = pics.first() else {
        return Vec::new();
    };
    let frame = shared_frame(pics, px_per_m, max_size);
    let mut base = Canvas::new(frame.width, frame.height, super::topdown_view::BACKGROUND);
    draw_grey_scan(&mut base, &frame.view, first.cloud);
    pics.par_iter()
        .map(|pic| draw_heatmap(pic, &frame, base.clone()))
        .collect()
}

fn draw_heatmap(pic: &PlacementHeatmap<'_>, frame: &MapFrame, mut canvas: Canvas) -> Canvas {
    let field = field_in(pic, frame);
    let view = field.view;
    let (peak, _) = field.peak();
    field.draw(&mut canvas, peak);
    draw_surfaces(&mut canvas, &view, pic.surfaces);
    if let Some(b) = &pic.chosen {
        let c = [b.bottom_center.x, b.bottom_center.y];
        let fp = view.footprint(c, b.yaw, b.size.x, b.size.y);
        canvas.outline_polygon(&fp, 4.0, Rgba::WHITE.with_alpha(0.9));
        canvas.outline_polygon(&fp, 2.0, INK);
        let front = [(fp[2][0] + fp[3][0]) * 0.5, (fp[2][1] + fp[3][1]) * 0.5];
        let p = view.to_pixel(c[0], c[1]);
        canvas.line(p, front, 2.0, INK);
        let style = LabelStyle {
            text: TextStyle::bold(13.0),
            color: INK,
            background: Rgba::WHITE.with_alpha(0.85),
            pad: 2.0,
        };
        canvas.label(
            [p[0], p[1] - 16.0],
            &format!("{} (chosen)", pic.label),
            &style,
        );
    }
    canvas.text(20.0, 11.0, &pic.title, &TextStyle::bold(18.0), INK);
    let x = field.width as f32 - PANEL_W + 10.0;
    let h = (field.height as f32 - TITLE_H - 110.0).clamp(60.0, 320.0);
    // density per m^2 times 1 dm^2, in percent, is the density's own number
    let points = heat_by_position(pic.heat);
    let (_, peak_px) = field.peak();
    let near = mass_near(&points, field.world_of(peak_px[0], peak_px[1]), 0.10);
    draw_colour_bar(
        &mut canvas,
        [x, TITLE_H + 10.0],
        h,
        1.0,
        &[
            "density, 1 = peak".to_string(),
            format!("{:.0}% within 10 cm", 100.0 * near),
            "of the peak".to_string(),
        ],
        "placement",
    );
    super::topdown_map::draw_map_scale(&mut canvas, &frame.view, None);
    canvas
}
