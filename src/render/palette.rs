//! Colours and short names shared by the pictures: one colour per labeller (or method), a two-letter tag per object category, and a height
//! colour ramp.

use super::canvas::Rgba;
use crate::objects::Category;

/// Saturated colours for labellers (or methods), distinct from the furniture
/// colours: blue, red, green, purple, orange, teal, magenta, olive.
pub const SERIES: [Rgba; 8] = [
    Rgba::rgb(31, 100, 220),
    Rgba::rgb(220, 30, 40),
    Rgba::rgb(20, 150, 40),
    Rgba::rgb(150, 60, 200),
    Rgba::rgb(245, 130, 0),
    Rgba::rgb(0, 160, 170),
    Rgba::rgb(220, 40, 160),
    Rgba::rgb(120, 130, 0),
];

/// The colour of series (labeller, method) `k`; repeats after [`SERIES`].
pub fn series_color(k: usize) -> Rgba {
    SERIES[k % SERIES.len()]
}

/// A two-letter tag for a category, for labels on small boxes.
pub fn category_tag(c: Category) -> &'static str {
    match c {
        Category::Book => "Bk",
        Category::CleanTool => "Cl",
        Category::Laptop => "Lp",
        Category::Monitor => "Mo",
        Category::Keyboard => "Kb",
        Category::Mouse => "Ms",
        Category::Pen => "Pn",
        Category::Deco => "Dc",
        Category::Dishware => "Di",
        Category::Pan => "Pa",
        Category::Cushion => "Cu",
        Category::Tv => "TV",
        Category::DeskLight => "DL",
        Category::FloorLight => "FL",
        Category::Utensil => "Ut",
        Category::Food => "Fd",
        Category::Shoe => "Sh",
        Category::Remote => "Rm",
        Category::Phone => "Ph",
    }
}

/// A colour ramp for `t` in [0, 1] (clamped): deep blue -> teal -> green -> yellow,
/// a viridis-like ramp that stays readable when lightened.
pub fn ramp(t: f32) -> Rgba {
    const STOPS: [[f32; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    interpolate(&STOPS, t)
}

/// The heatmaps' colour ramp for `t` in [0, 1] (clamped): ColorBrewer's YlOrRd,
/// pale yellow -> orange -> red -> dark red, monotone in lightness so it reads in
/// grey and for colour-blind readers.
pub fn heat_ramp(t: f32) -> Rgba {
    const STOPS: [[f32; 3]; 6] = [
        [255.0, 237.0, 160.0],
        [254.0, 178.0, 76.0],
        [253.0, 141.0, 60.0],
        [240.0, 59.0, 32.0],
        [189.0, 0.0, 38.0],
        [110.0, 0.0, 38.0],
    ];
    interpolate(&STOPS, t)
}

/// The colour at `t` in [0, 1] (clamped; non-finite = 0) of a ramp through `stops`
/// (RGB, 0-255, evenly spaced; at least two).
fn interpolate(stops: &[[f32; 3]], t: f32) -> Rgba {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (stops.len() - 1) as f32;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f32;
    let c = |k: usize| (stops[i][k] * (1.0 - f) + stops[i + 1][k] * f).round() as u8;
    Rgba::rgb(c(0), c(1), c(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_are_unique_and_short() {
        let mut seen = std::collections::HashSet::new();
        for c in Category::ALL {
            let t = category_tag(c);
            assert!(t.len() <= 2 && seen.insert(t), "{t}");
        }
    }

    #[test]
    fn heat_ramp_darkens_monotonically() {
        let lum = |c: Rgba| 0.3 * c.0[0] as f32 + 0.59 * c.0[1] as f32 + 0.11 * c.0[2] as f32;
        let mut last = f32::INFINITY;
        for k in 0..=50 {
            let l = lum(heat_ramp(k as f32 / 50.0));
            assert!(l < last, "step {k}: {l} after {last}");
            last = l;
        }
    }

    #[test]
    fn ramp_ends() {
        assert_eq!(ramp(0.0), Rgba::rgb(68, 1, 84));
        assert_eq!(ramp(1.0), Rgba::rgb(253, 231, 37));
        assert_eq!(ramp(f32::NAN), ramp(0.0));
    }
}
