//! The learned potential around one skeleton, as the paper's Fig. 5: for each of a
//! few categories, `Psi(object at (x, y) | skeleton)` of Eq. 1 on a grid over the
//! horizontal plane around the person, drawn as a density with the skeleton on top,
//! one panel per category.
//!
//! At each grid point the object's height and yaw are those terms' best values: its
//! bottom at the designated joint's height plus the height term's mean (`z_joint +
//! mu_h`, not below the floor) and its yaw the orientation term's mode (`yaw_H +
//! mu_ori`); the activity is the one given (the pose's own, for the most used pose).
//! The value is [`HumanModel::ln_psi`] itself (every term of Eq. 1), so this picture
//! shows exactly what the samplers use. Each panel is normalised to its own peak.

use super::canvas::{Canvas, Rgba};
use super::palette::heat_ramp;
use super::pose_heatmap::draw_figure;
use super::text::TextStyle;
use super::topdown_map::heat_alpha;
use super::topdown_view::TopdownView;
use crate::humans::{Activity, Body, PoseCandidate, Skeleton};
use crate::math::Point3;
use crate::model::HumanModel;
use crate::objects::Category;
use rayon::prelude::*;

/// ln Psi on a square grid centred on the pose's pelvis.
#[derive(Debug, Clone, PartialEq)]
pub struct PotentialGrid {
    /// The category.
    pub category: Category,
    /// Cells per side.
    pub n: usize,
    /// Half the side, metres.
    pub half_extent: f32,
    /// The grid's centre (the pelvis), x and y, metres.
    pub center: [f32; 2],
    /// ln Psi per cell centre, row-major from the lowest y (rows) and lowest x.
    pub ln_psi: Vec<f64>,
}

impl PotentialGrid {
    /// The world (x, y) of cell `(i, j)`'s centre (`i` along x, `j` along y).
    pub fn cell_center(&self, i: usize, j: usize) -> [f32; 2] {
        let step = 2.0 * self.half_extent / self.n as f32;
        [
            self.center[0] - self.half_extent + (i as f32 + 0.5) * step,
            self.center[1] - self.half_extent + (j as f32 + 0.5) * step,
        ]
    }

    /// The largest ln Psi and its cell centre.
    pub fn argmax(&self) -> (f64, [f32; 2]) {
        let mut best = (f64::NEG_INFINITY, 0usize);
        for (k, &v) in self.ln_psi.iter().enumerate() {
            if v > best.0 {
                best = (v, k);
            }
        }
        (best.0, self.cell_center(best.1 % self.n, best.1 / self.n))
    }
}

/// ln Psi of an object of `category` at horizontal position `xy` against `pose`
/// doing `activity`, its height and yaw at their terms' best values (module doc).
pub fn ln_psi_at(
    model: &HumanModel,
    category: Category,
    xy: [f32; 2],
    pose: &PoseCandidate,
    activity: Activity,
) -> f64 {
    let t = model.theta(category);
    let z = (pose.skeleton.joint(t.joint).z as f64 + t.height.mu()).max(0.0) as f32;
    let yaw = (pose.yaw as f64 + t.ori.mu()) as f32;
    model.ln_psi(category, &Point3::new(xy[0], xy[1], z), yaw, pose, activity)
}

/// [`ln_psi_at`] at every cell centre of an `n x n` grid `2 half_extent` metres a
/// side around the pose's pelvis.
pub fn potential_grid(
    model: &HumanModel,
    category: Category,
    pose: &PoseCandidate,
    activity: Activity,
    half_extent: f32,
    n: usize,
) -> PotentialGrid {
    let n = n.max(1);
    let mut g = PotentialGrid {
        category,
        n,
        half_extent,
        center: [pose.root.x, pose.root.y],
        ln_psi: Vec::with_capacity(n * n),
    };
    for j in 0..n {
        for i in 0..n {
            let xy = g.cell_center(i, j);
            g.ln_psi
                .push(ln_psi_at(model, category, xy, pose, activity));
        }
    }
    g
}

/// A pose of `kind` at the origin facing +y (up the page), pelvis at its natural
/// height (standing; sitting on a 0.45 m seat), for a body of 1.75 m.
pub fn standard_pose(kind: crate::humans::PoseType) -> PoseCandidate {
    let body = Body::default();
    let z = if kind.is_sitting() {
        Skeleton::sitting_pelvis_height(0.45)
    } else {
        Skeleton::standing_pelvis_height(&body)
    };
    let root = Point3::new(0.0, 0.0, z);
    PoseCandidate {
        kind,
        root,
        yaw: 0.0,
        surface: 0,
        skeleton: Skeleton::build(kind, root, 0.0, &body),
    }
}

/// What to draw.
#[derive(Debug, Clone)]
pub struct PotentialPicture<'a> {
    /// The title line.
    pub title: String,
    /// The model.
    pub model: &'a HumanModel,
    /// The skeleton.
    pub pose: PoseCandidate,
    /// Its activity.
    pub activity: Activity,
    /// One panel each (at most 6 are drawn).
    pub categories: Vec<Category>,
}

const INK: Rgba = Rgba::rgb(34, 34, 38);
const PANEL: u32 = 300;
/// Height of the title band (title and legend line), pixels.
pub const POTENTIAL_TITLE_H: u32 = 52;
const TITLE_H: u32 = POTENTIAL_TITLE_H;
const CAPTION_H: u32 = 34;
/// Half the side of a panel, metres.
pub const PANEL_HALF_EXTENT: f32 = 1.5;

/// The grid's cell size, metres.
pub const GRID_STEP: f32 = 0.025;

/// Draws the panels, three to a row, each `2 * PANEL_HALF_EXTENT` metres a side at
/// about 100 px per metre, the grid at [`GRID_STEP`].
pub fn render_potential_density(pic: &PotentialPicture<'_>) -> Canvas {
    let cats: Vec<Category> = pic.categories.iter().copied().take(6).collect();
    let cols = cats.len().clamp(1, 3) as u32;
    let rows = cats.len().div_ceil(3).max(1) as u32;
    let (w, h) = (cols * PANEL + 20, TITLE_H + rows * (PANEL + CAPTION_H) + 10);
    let mut canvas = Canvas::new(w, h, super::topdown_view::BACKGROUND);
    canvas.text(14.0, 8.0, &pic.title, &TextStyle::bold(16.0), INK);
    canvas.text(
        14.0,
        30.0,
        "seen from above; blue arrow: the way the person faces; grey rings: 0.5 m and 1 m \
         from the pelvis; o: the peak",
        &TextStyle::regular(11.0),
        Rgba::rgb(96, 96, 104),
    );
    let n = (2.0 * PANEL_HALF_EXTENT / GRID_STEP).round() as usize;
    let grids: Vec<PotentialGrid> = cats
        .par_iter()
        .map(|&c| potential_grid(pic.model, c, &pic.pose, pic.activity, PANEL_HALF_EXTENT, n))
        .collect();
    for (k, grid) in grids.iter().enumerate() {
        let (col, row) = (k as u32 % 3, k as u32 / 3);
        let x0 = 10 + col * PANEL;
        let y0 = TITLE_H + row * (PANEL + CAPTION_H);
        draw_panel(&mut canvas, pic, grid, [x0, y0]);
    }
    canvas
}

fn draw_panel(canvas: &mut Canvas, pic: &PotentialPicture<'_>, grid: &PotentialGrid, at: [u32; 2]) {
    let (x0, y0) = (at[0] as f32, at[1] as f32);
    let s = PANEL as f32;
    canvas.fill_rect(x0 + 2.0, y0 + 2.0, s - 4.0, s - 4.0, Rgba::WHITE);
    let view = TopdownView {
        px_per_m: (s - 4.0) / (2.0 * grid.half_extent),
        origin: [x0 + 2.0, y0 + 2.0],
        world_min: [
            grid.center[0] - grid.half_extent,
            grid.center[1] - grid.half_extent,
        ],
        world_max: [
            grid.center[0] + grid.half_extent,
            grid.center[1] + grid.half_extent,
        ],
    };
    let (peak, at_peak) = grid.argmax();
    if peak.is_finite() {
        // per pixel, the value of the cell under its centre (no seams between cells)
        let step = 2.0 * grid.half_extent / grid.n as f32;
        let (px0, py0) = (x0 as u32 + 2, y0 as u32 + 2);
        let side = PANEL - 4;
        for py in py0..py0 + side {
            for px in px0..px0 + side {
                let wx = view.world_min[0] + (px as f32 + 0.5 - view.origin[0]) / view.px_per_m;
                let wy = view.world_max[1] - (py as f32 + 0.5 - view.origin[1]) / view.px_per_m;
                let i = ((wx - view.world_min[0]) / step).floor();
                let j = ((wy - view.world_min[1]) / step).floor();
                if !(i >= 0.0 && j >= 0.0) || i as usize >= grid.n || j as usize >= grid.n {
                    continue;
                }
                let v = grid.ln_psi[j as usize * grid.n + i as usize];
                let t = (v - peak).exp() as f32;
                if t >= 0.01 {
                    canvas.blend(px, py, heat_ramp(t), heat_alpha(t));
                }
            }
        }
    }
    // 0.5 m rings around the pelvis for scale
    let centre = view.to_pixel(grid.center[0], grid.center[1]);
    for r in [0.5f32, 1.0] {
        canvas.stroke_circle(
            centre,
            r * view.px_per_m,
            1.0,
            Rgba::rgb(150, 150, 160).with_alpha(0.6),
        );
    }
    draw_figure(canvas, &view, &pic.pose.skeleton, Rgba::rgb(40, 40, 48));

    // the facing: an arrow from 0.15 m to 0.5 m ahead of the pelvis
    let (sy, cy) = pic.pose.yaw.sin_cos();
    let r = pic.pose.root;
    let (from, to) = (
        view.to_pixel(r.x - 0.15 * sy, r.y + 0.15 * cy),
        view.to_pixel(r.x - 0.5 * sy, r.y + 0.5 * cy),
    );
    canvas.arrow(from, to, 4.5, 13.0, Rgba::WHITE.with_alpha(0.9));
    canvas.arrow(from, to, 2.0, 10.0, Rgba::rgb(31, 100, 220));
    let pk = view.to_pixel(at_peak[0], at_peak[1]);
    canvas.stroke_circle(pk, 5.0, 1.5, INK);
    canvas.outline_polygon(
        &[
            [x0 + 2.0, y0 + 2.0],
            [x0 + s - 2.0, y0 + 2.0],
            [x0 + s - 2.0, y0 + s - 2.0],
            [x0 + 2.0, y0 + s - 2.0],
        ],
        1.0,
        Rgba::rgb(160, 160, 168),
    );
    let t = pic.model.theta(grid.category);
    canvas.text(
        x0 + 4.0,
        y0 + s + 2.0,
        grid.category.name(),
        &TextStyle::bold(14.0),
        INK,
    );
    let joint = serde_json::to_value(t.joint)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    let d = (at_peak[0] - grid.center[0]).hypot(at_peak[1] - grid.center[1]);
    canvas.text(
        x0 + 4.0,
        y0 + s + 18.0,
        &format!("joint {joint}, peak {d:.2} m from the pelvis"),
        &TextStyle::regular(12.0),
        Rgba::rgb(96, 96, 104),
    );
}
