//! Text for pictures, from the pre-rasterised Noto Sans Mono glyphs of the
//! `noto-sans-mono-bitmap` crate (font under the SIL Open Font Licence, embedded in
//! the crate: no system fonts). Raster heights 16 and 20 px are stored; other sizes
//! are resampled from the next larger one by area averaging.

use noto_sans_mono_bitmap::{get_raster, get_raster_width, FontWeight, RasterHeight};

/// How text is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextStyle {
    /// Line height in pixels (the glyph box; capitals are about 0.55 of it tall).
    /// Default 16.
    pub size: f32,
    /// Bold weight. Default false.
    pub bold: bool,
}

impl Default for TextStyle {
    fn default() -> Self {
        TextStyle {
            size: 16.0,
            bold: false,
        }
    }
}

impl TextStyle {
    /// Regular weight at `size` px line height.
    pub fn regular(size: f32) -> Self {
        TextStyle { size, bold: false }
    }

    /// Bold weight at `size` px line height.
    pub fn bold(size: f32) -> Self {
        TextStyle { size, bold: true }
    }

    fn weight(&self) -> FontWeight {
        if self.bold {
            FontWeight::Bold
        } else {
            FontWeight::Regular
        }
    }

    /// The stored raster used for this size and the scale from it to the output.
    fn raster(&self) -> (RasterHeight, f32) {
        let size = self.size.clamp(6.0, 64.0);
        let h = if size <= 16.0 {
            RasterHeight::Size16
        } else {
            RasterHeight::Size20
        };
        (h, size / h.val() as f32)
    }

    /// Advance per character, pixels.
    pub fn advance(&self) -> f32 {
        let (h, scale) = self.raster();
        get_raster_width(self.weight(), h) as f32 * scale
    }

    /// Line height, pixels.
    pub fn line_height(&self) -> f32 {
        let (h, scale) = self.raster();
        h.val() as f32 * scale
    }

    /// Width of `text` on one line, pixels.
    pub fn width(&self, text: &str) -> f32 {
        text.chars().count() as f32 * self.advance()
    }
}

/// Calls `emit(x, y, intensity)` for every pixel of a `width x height` image that
/// `text` (one line, top-left corner at `(x, y)`) inks, with intensity in (0, 1].
/// Characters the font lacks draw as `?`. Returns the drawn width, pixels.
pub fn rasterize_text(
    text: &str,
    x: f32,
    y: f32,
    style: &TextStyle,
    width: u32,
    height: u32,
    mut emit: impl FnMut(u32, u32, f32),
) -> f32 {
    if !(x.is_finite() && y.is_finite()) || x > width as f32 + 1e4 || y > height as f32 + 1e4 {
        return style.width(text);
    }
    let (h, scale) = style.raster();
    let weight = style.weight();
    let advance = style.advance();
    let fallback = get_raster('?', weight, h);
    for (k, c) in text.chars().enumerate() {
        let Some(glyph) = get_raster(c, weight, h).or(fallback) else {
            continue;
        };
        if c == ' ' {
            continue;
        }
        let gx = x + k as f32 * advance;
        if gx > width as f32 || gx < -1e4 || y < -1e4 {
            continue;
        }
        let (gw, gh) = (glyph.width(), glyph.height());
        let sample = |sx: f32, sy: f32| -> f32 {
            // box-filtered source value over the output pixel's footprint
            let (x0, x1) = (sx / scale, (sx + 1.0) / scale);
            let (y0, y1) = (sy / scale, (sy + 1.0) / scale);
            let mut sum = 0.0;
            let mut area = 0.0;
            let mut yy = y0.floor().max(0.0) as usize;
            while (yy as f32) < y1 && yy < gh {
                let oy = (y1.min(yy as f32 + 1.0) - y0.max(yy as f32)).max(0.0);
                let mut xx = x0.floor().max(0.0) as usize;
                while (xx as f32) < x1 && xx < gw {
                    let ox = (x1.min(xx as f32 + 1.0) - x0.max(xx as f32)).max(0.0);
                    let v = glyph.pixel(xx, yy).unwrap_or(0) as f32 / 255.0;
                    sum += v * ox * oy;
                    area += ox * oy;
                    xx += 1;
                }
                yy += 1;
            }
            if area > 0.0 {
                sum / ((x1 - x0) * (y1 - y0))
            } else {
                0.0
            }
        };
        let out_w = (gw as f32 * scale).ceil() as i64;
        let out_h = (gh as f32 * scale).ceil() as i64;
        let (ox, oy) = (gx.round() as i64, y.round() as i64);
        for j in 0..out_h {
            let py = oy + j;
            if py < 0 || py >= height as i64 {
                continue;
            }
            for i in 0..out_w {
                let px = ox + i;
                if px < 0 || px >= width as i64 {
                    continue;
                }
                let v = if scale == 1.0 {
                    glyph.pixel(i as usize, j as usize).unwrap_or(0) as f32 / 255.0
                } else {
                    sample(i as f32, j as f32)
                };
                if v > 0.0 {
                    emit(px as u32, py as u32, v.min(1.0));
                }
            }
        }
    }
    style.width(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ink(text: &str, style: &TextStyle) -> (f32, u32, u32, u32, u32) {
        let (mut sum, mut x0, mut x1, mut y0, mut y1) = (0.0, u32::MAX, 0, u32::MAX, 0);
        rasterize_text(text, 5.0, 5.0, style, 400, 100, |x, y, v| {
            sum += v;
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        });
        (sum, x0, x1, y0, y1)
    }

    #[test]
    fn text_inks_inside_its_box() {
        for style in [
            TextStyle::regular(16.0),
            TextStyle::bold(20.0),
            TextStyle::regular(12.0),
        ] {
            let (sum, x0, x1, y0, y1) = ink("Hello, room 3", &style);
            assert!(sum > 20.0, "{style:?}: ink {sum}");
            assert!(x0 >= 5 && (x1 as f32) <= 5.0 + style.width("Hello, room 3") + 1.0);
            assert!(y0 >= 5 && (y1 as f32) <= 5.0 + style.line_height() + 1.0);
        }
    }

    #[test]
    fn scaled_text_keeps_ink_per_area() {
        // area-averaged resampling keeps total ink proportional to the scale squared
        let (a, ..) = ink("MMMM", &TextStyle::regular(16.0));
        let (b, ..) = ink("MMMM", &TextStyle::regular(12.0));
        let ratio = b / a;
        assert!((ratio - 0.5625).abs() < 0.08, "ratio {ratio}");
    }

    #[test]
    fn far_or_non_finite_positions_draw_nothing() {
        for (x, y) in [
            (f32::NAN, 0.0),
            (0.0, f32::INFINITY),
            (1e30, 5.0),
            (-1e30, -1e30),
        ] {
            let mut n = 0;
            rasterize_text("abc", x, y, &TextStyle::default(), 50, 50, |_, _, _| n += 1);
            assert_eq!(n, 0, "({x}, {y})");
        }
    }

    #[test]
    fn spaces_and_unknown_chars() {
        let (sum, ..) = ink("   ", &TextStyle::default());
        assert_eq!(sum, 0.0);
        let (q, ..) = ink("?", &TextStyle::default());
        let (u, ..) = ink("\u{4e2d}", &TextStyle::default());
        assert!(q > 0.0 && (q - u).abs() < 1e-3);
    }
}
