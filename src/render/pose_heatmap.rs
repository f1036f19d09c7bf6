//! Where the imagined people stood and sat, seen from above: the density of the
//! sampled poses' pelvis positions weighted by how many object samples each
//! explained, over the scan in grey, with the most used poses drawn as stick
//! figures in their type's colour and a legend of the types.

use super::arrangement_topdown::draw_surfaces;
use super::canvas::{Canvas, Rgba};
use super::palette::series_color;
use super::text::TextStyle;
use super::topdown_map::{
    draw_colour_bar, draw_grey_scan, draw_skeleton, map_frame, mass_near, HeatField, MapLayout,
};
use super::topdown_view::TopdownView;
use crate::cloud::PointCloud;
use crate::humans::skeleton::bones;
use crate::humans::{Joint, PoseType, Skeleton};
use crate::placement::UsedPose;
use crate::scene::Surface;

/// What to draw.
#[derive(Debug, Clone)]
pub struct PoseHeatmap<'a> {
    /// The title line.
    pub title: String,
    /// The scan, canonical frame.
    pub cloud: &'a PointCloud,
    /// The support surfaces.
    pub surfaces: &'a [Surface],
    /// Every sampled pose with its count, most used first.
    pub poses: &'a [UsedPose],
    /// How many of the most used poses to draw as stick figures (default 6).
    pub figures: usize,
}

const INK: Rgba = Rgba::rgb(34, 34, 38);
const TITLE_H: f32 = 40.0;
const PANEL_W: f32 = 190.0;
/// The kernel's standard deviation for pelvis positions, metres.
pub const POSE_SIGMA: f32 = 0.10;

/// The colour of a pose type in pose pictures.
pub fn pose_type_color(kind: PoseType) -> Rgba {
    series_color(kind.index())
}

/// The pelvis positions weighted by count, summed over activities and facings
/// (positions within 1 mm are one); weights sum to 1.
pub fn pose_points(poses: &[UsedPose]) -> Vec<([f32; 2], f32)> {
    let total: f64 = poses.iter().map(|p| p.count as f64).sum();
    if total <= 0.0 {
        return Vec::new();
    }
    super::topdown_map::merge_by_position(poses.iter().map(|p| {
        (
            [p.pose.root.x, p.pose.root.y],
            (p.count as f64 / total) as f32,
        )
    }))
}

/// The field drawn by [`render_pose_heatmap`] (density of the pelvis per m^2).
pub fn pose_heat_field(pic: &PoseHeatmap<'_>, px_per_m: f32, max_size: u32) -> HeatField {
    let points = pose_points(pic.poses);
    let mut extra: Vec<[f32; 2]> = Vec::new();
    for p in pic.poses.iter().take(pic.figures) {
        extra.extend(p.pose.skeleton.joints.iter().map(|j| [j.x, j.y]));
    }
    extra.extend(points.iter().map(|p| p.0));
    let layout = MapLayout {
        top: TITLE_H,
        right: PANEL_W,
        margin: 20.0,
    };
    let frame = map_frame(pic.cloud, &extra, px_per_m, max_size, &layout);
    HeatField::splat(&points, &frame.view, frame.width, frame.height, POSE_SIGMA)
}

/// Draws the picture, `px_per_m` pixels per metre, at most `max_size` pixels a side.
pub fn render_pose_heatmap(pic: &PoseHeatmap<'_>, px_per_m: f32, max_size: u32) -> Canvas {
    let field = pose_heat_field(pic, px_per_m, max_size);
    let view = field.view;
    let mut canvas = Canvas::new(field.width, field.height, super::topdown_view::BACKGROUND);
    draw_grey_scan(&mut canvas, &view, pic.cloud);
    let (peak, _) = field.peak();
    field.draw(&mut canvas, peak);
    draw_surfaces(&mut canvas, &view, pic.surfaces);
    let total: u64 = pic.poses.iter().map(|p| p.count).sum::<u64>().max(1);
    // least used first so the most used is on top
    for (rank, p) in pic.poses.iter().take(pic.figures).enumerate().rev() {
        draw_figure(
            &mut canvas,
            &view,
            &p.pose.skeleton,
            pose_type_color(p.pose.kind),
        );
        let t = p.pose.skeleton.joint(Joint::Torso);
        let q = view.to_pixel(t.x, t.y);
        canvas.text(
            q[0] + 8.0,
            q[1] + 4.0,
            &format!("{}", rank + 1),
            &TextStyle::bold(13.0),
            INK,
        );
    }
    canvas.text(20.0, 11.0, &pic.title, &TextStyle::bold(18.0), INK);
    // panel: colour bar, then the figures' legend
    let x = field.width as f32 - PANEL_W + 10.0;
    let bar_h = (field.height as f32 * 0.35).clamp(60.0, 220.0);
    let points = pose_points(pic.poses);
    let (_, peak_px) = field.peak();
    let near = mass_near(&points, field.world_of(peak_px[0], peak_px[1]), 0.25);
    draw_colour_bar(
        &mut canvas,
        [x, TITLE_H + 10.0],
        bar_h,
        1.0,
        &[
            "density, 1 = peak".to_string(),
            format!("{:.0}% within 25 cm", 100.0 * near),
            "of the peak".to_string(),
        ],
        "pelvis density",
    );
    let mut y = TITLE_H + bar_h + 100.0;
    let small = TextStyle::regular(12.0);
    canvas.text(x, y, "most used poses", &TextStyle::bold(12.0), INK);
    y += 18.0;
    for (rank, p) in pic.poses.iter().take(pic.figures).enumerate() {
        if y + 30.0 > field.height as f32 {
            break;
        }
        let c = pose_type_color(p.pose.kind);
        canvas.fill_rect(x, y + 3.0, 10.0, 10.0, c);
        let share = 100.0 * p.count as f64 / total as f64;
        let share = if share < 1.0 {
            "<1".to_string()
        } else {
            format!("{share:.0}")
        };
        canvas.text(
            x + 16.0,
            y,
            &format!(
                "{} {} {share}%",
                rank + 1,
                p.pose.kind.name().replace('_', " ")
            ),
            &small,
            INK,
        );
        canvas.text(
            x + 16.0,
            y + 14.0,
            p.activity.name(),
            &small,
            Rgba::rgb(96, 96, 104),
        );
        y += 32.0;
    }
    super::topdown_map::draw_map_scale(&mut canvas, &view, None);
    canvas
}

/// A stick figure from above in `color` over a white halo, the head a disc.
pub fn draw_figure(canvas: &mut Canvas, view: &TopdownView, sk: &Skeleton, color: Rgba) {
    for &(a, b) in bones() {
        let (p, q) = (sk.joint(a), sk.joint(b));
        canvas.line(
            view.to_pixel(p.x, p.y),
            view.to_pixel(q.x, q.y),
            4.0,
            Rgba::WHITE.with_alpha(0.8),
        );
    }
    let c = color.darker(0.2);
    draw_skeleton(canvas, view, sk, 2.2, c, c.with_alpha(0.9), 3.0);
}
