//! An RGBA raster image to draw pictures on: anti-aliased lines of any width,
//! filled and outlined polygons, circles, dots, arrows and text, all blended
//! source-over with straight alpha; saved as PNG atomically.
//!
//! Coordinates are pixels, x right and y down; pixel `(i, j)` covers
//! `[i, i+1] x [j, j+1]`, so its centre is `(i + 0.5, j + 0.5)`.

use super::raster::{self, Pt};
use super::text::{rasterize_text, TextStyle};
use std::path::Path;

/// An 8-bit RGBA colour, straight (not premultiplied) alpha.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgba(pub [u8; 4]);

impl Rgba {
    /// Opaque white.
    pub const WHITE: Rgba = Rgba([255, 255, 255, 255]);
    /// Opaque black.
    pub const BLACK: Rgba = Rgba([0, 0, 0, 255]);
    /// Fully transparent.
    pub const TRANSPARENT: Rgba = Rgba([0, 0, 0, 0]);

    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Rgba {
        Rgba([r, g, b, 255])
    }

    /// From an RGB triple, opaque.
    pub const fn from_rgb(c: [u8; 3]) -> Rgba {
        Rgba([c[0], c[1], c[2], 255])
    }

    /// The same colour with alpha `a` in [0, 1].
    pub fn with_alpha(self, a: f32) -> Rgba {
        let mut c = self.0;
        c[3] = (a.clamp(0.0, 1.0) * 255.0).round() as u8;
        Rgba(c)
    }

    /// Mixed towards `other` by `t` in [0, 1] (RGB and alpha).
    pub fn mix(self, other: Rgba, t: f32) -> Rgba {
        let t = t.clamp(0.0, 1.0);
        let mut out = [0u8; 4];
        for (k, o) in out.iter_mut().enumerate() {
            *o = (self.0[k] as f32 * (1.0 - t) + other.0[k] as f32 * t).round() as u8;
        }
        Rgba(out)
    }

    /// Lighter by mixing `t` of white in (alpha kept).
    pub fn lighter(self, t: f32) -> Rgba {
        let a = self.0[3];
        let mut c = self.mix(Rgba::WHITE, t);
        c.0[3] = a;
        c
    }

    /// Darker by mixing `t` of black in (alpha kept).
    pub fn darker(self, t: f32) -> Rgba {
        let a = self.0[3];
        let mut c = self.mix(Rgba::BLACK, t);
        c.0[3] = a;
        c
    }
}

/// How [`Canvas::label`] draws: text over a padded rounded box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelStyle {
    /// Font size and weight.
    pub text: TextStyle,
    /// Text colour.
    pub color: Rgba,
    /// Box colour (transparent for none).
    pub background: Rgba,
    /// Padding around the text, px.
    pub pad: f32,
}

/// An RGBA image, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    width: u32,
    height: u32,
    pixels: Vec<[u8; 4]>,
}

impl Canvas {
    /// A `width x height` canvas filled with `background`.
    pub fn new(width: u32, height: u32, background: Rgba) -> Canvas {
        Canvas {
            width,
            height,
            pixels: vec![background.0; width as usize * height as usize],
        }
    }

    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The colour of pixel `(x, y)`, `None` outside.
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgba> {
        (x < self.width && y < self.height)
            .then(|| Rgba(self.pixels[(y * self.width + x) as usize]))
    }

    /// The `w x h` window with top-left pixel `(x, y)`, clipped to the image, each
    /// pixel repeated `zoom` times in x and y (nearest neighbour; `zoom` >= 1), for
    /// close-ups.
    pub fn crop(&self, x: u32, y: u32, w: u32, h: u32, zoom: u32) -> Canvas {
        let zoom = zoom.max(1);
        let x = x.min(self.width);
        let y = y.min(self.height);
        let w = w.min(self.width - x);
        let h = h.min(self.height - y);
        let mut out = Canvas::new(w * zoom, h * zoom, Rgba::TRANSPARENT);
        for j in 0..h * zoom {
            for i in 0..w * zoom {
                let src = self.pixels[((y + j / zoom) * self.width + x + i / zoom) as usize];
                out.pixels[(j * w * zoom + i) as usize] = src;
            }
        }
        out
    }

    /// All pixels, row-major RGBA bytes.
    pub fn rgba_bytes(&self) -> Vec<u8> {
        self.pixels.iter().flatten().copied().collect()
    }

    /// Sets pixel `(x, y)` to `color` (no blending). Outside pixels are ignored.
    pub fn put(&mut self, x: u32, y: u32, color: Rgba) {
        if x < self.width && y < self.height {
            self.pixels[(y * self.width + x) as usize] = color.0;
        }
    }

    /// Blends `color` into pixel `(x, y)` with extra opacity `coverage` in [0, 1]
    /// (source-over, straight alpha). Outside pixels are ignored.
    pub fn blend(&mut self, x: u32, y: u32, color: Rgba, coverage: f32) {
        if x >= self.width || y >= self.height {
            return;
        }
        let sa = color.0[3] as f32 / 255.0 * coverage.clamp(0.0, 1.0);
        if sa <= 0.0 {
            return;
        }
        let dst = &mut self.pixels[(y * self.width + x) as usize];
        let da = dst[3] as f32 / 255.0;
        let oa = sa + da * (1.0 - sa);
        if oa <= 0.0 {
            *dst = [0; 4];
            return;
        }
        for (d, &s) in dst.iter_mut().zip(&color.0).take(3) {
            let v = (s as f32 * sa + *d as f32 * da * (1.0 - sa)) / oa;
            *d = v.round().clamp(0.0, 255.0) as u8;
        }
        dst[3] = (oa * 255.0).round() as u8;
    }

    /// Fills the union of closed `contours` (non-zero winding) with `color`,
    /// anti-aliased.
    pub fn fill_path(&mut self, contours: &[Vec<Pt>], color: Rgba) {
        let (w, h) = (self.width, self.height);
        let mut hits: Vec<(u32, u32, f32)> = Vec::new();
        raster::fill_path(contours, w, h, |x, y, c| hits.push((x, y, c)));
        for (x, y, c) in hits {
            self.blend(x, y, color, c);
        }
    }

    /// Fills one polygon (any orientation, may be concave).
    pub fn fill_polygon(&mut self, polygon: &[Pt], color: Rgba) {
        self.fill_path(&[polygon.to_vec()], color);
    }

    /// Strokes the polyline through `points` with lines of `width` px and round
    /// joins and caps; closes it when `closed`. Overlaps blend once.
    pub fn stroke(&mut self, points: &[Pt], width: f32, closed: bool, color: Rgba) {
        let path = stroke_path(points, width, closed);
        self.fill_path(&path, color);
    }

    /// A dashed polyline: dashes `dash` px long with `gap` px between, `width` px
    /// wide, continuing across vertices; closed when `closed`.
    pub fn dashed(
        &mut self,
        points: &[Pt],
        width: f32,
        [dash, gap]: [f32; 2],
        closed: bool,
        color: Rgba,
    ) {
        let path = dash_path(points, width, [dash, gap], closed);
        self.fill_path(&path, color);
    }

    /// Draws `other` with its top-left pixel at `(x, y)`, blended source-over.
    pub fn blit(&mut self, other: &Canvas, x: i64, y: i64) {
        for j in 0..other.height {
            for i in 0..other.width {
                let (px, py) = (x + i as i64, y + j as i64);
                if px >= 0 && py >= 0 {
                    let c = Rgba(other.pixels[(j * other.width + i) as usize]);
                    self.blend(px as u32, py as u32, c, 1.0);
                }
            }
        }
    }

    /// A line segment `a`-`b`, `width` px wide, round caps.
    pub fn line(&mut self, a: Pt, b: Pt, width: f32, color: Rgba) {
        self.stroke(&[a, b], width, false, color);
    }

    /// The outline of a polygon, `width` px wide.
    pub fn outline_polygon(&mut self, polygon: &[Pt], width: f32, color: Rgba) {
        self.stroke(polygon, width, true, color);
    }

    /// A filled disc of `radius` px.
    pub fn fill_circle(&mut self, center: Pt, radius: f32, color: Rgba) {
        self.fill_path(&[raster::circle_contour(center, radius)], color);
    }

    /// A circle outline of `radius` px, `width` px wide.
    pub fn stroke_circle(&mut self, center: Pt, radius: f32, width: f32, color: Rgba) {
        let c = raster::circle_contour(center, radius);
        self.stroke(&c, width, true, color);
    }

    /// A small disc drawn directly per pixel (fast; for many points): coverage is
    /// `clamp(radius + 0.5 - distance, 0, 1)` from each pixel centre.
    pub fn dot(&mut self, center: Pt, radius: f32, color: Rgba) {
        if !(center[0].is_finite() && center[1].is_finite()) {
            return;
        }
        let r = radius.max(0.0);
        let x0 = (center[0] - r - 1.0).floor().max(0.0) as i64;
        let x1 = ((center[0] + r + 1.0).ceil() as i64).min(self.width as i64);
        let y0 = (center[1] - r - 1.0).floor().max(0.0) as i64;
        let y1 = ((center[1] + r + 1.0).ceil() as i64).min(self.height as i64);
        for y in y0..y1 {
            for x in x0..x1 {
                let dx = x as f32 + 0.5 - center[0];
                let dy = y as f32 + 0.5 - center[1];
                let c = (r + 0.5 - (dx * dx + dy * dy).sqrt()).clamp(0.0, 1.0);
                if c > 0.0 {
                    self.blend(x as u32, y as u32, color, c);
                }
            }
        }
    }

    /// An arrow from `from` to `to`: a `width` px shaft and a triangular head
    /// `head` px long, drawn as one shape.
    pub fn arrow(&mut self, from: Pt, to: Pt, width: f32, head: f32, color: Rgba) {
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len < 1e-6 || !len.is_finite() {
            return;
        }
        let (ux, uy) = (dx / len, dy / len);
        let head = head.min(len);
        let base = [to[0] - ux * head, to[1] - uy * head];
        let half = head * 0.45;
        let mut path = stroke_path(&[from, base], width, false);
        path.push(raster::oriented(vec![
            to,
            [base[0] - uy * half, base[1] + ux * half],
            [base[0] + uy * half, base[1] - ux * half],
        ]));
        self.fill_path(&path, color);
    }

    /// Fills the axis-aligned rectangle `[x, x+w] x [y, y+h]`.
    pub fn fill_rect(&mut self, x: f32, y: f32, w: f32, h: f32, color: Rgba) {
        self.fill_polygon(&[[x, y], [x + w, y], [x + w, y + h], [x, y + h]], color);
    }

    /// One line of text with its top-left corner at `(x, y)`; returns its width, px.
    pub fn text(&mut self, x: f32, y: f32, text: &str, style: &TextStyle, color: Rgba) -> f32 {
        let (w, h) = (self.width, self.height);
        let mut hits: Vec<(u32, u32, f32)> = Vec::new();
        let width = rasterize_text(text, x, y, style, w, h, |px, py, v| hits.push((px, py, v)));
        for (px, py, v) in hits {
            self.blend(px, py, color, v);
        }
        width
    }

    /// Text centred on `center` over a rounded box, so it reads over anything;
    /// returns the box `[x, y, w, h]`.
    pub fn label(&mut self, center: Pt, text: &str, style: &LabelStyle) -> [f32; 4] {
        let (tw, th) = (style.text.width(text), style.text.line_height());
        let (x, y) = (center[0] - tw * 0.5, center[1] - th * 0.5);
        let pad = style.pad;
        let rect = [x - pad, y - pad * 0.5, tw + 2.0 * pad, th + pad];
        if style.background.0[3] > 0 {
            self.fill_path(&[rounded_rect(rect, pad.min(4.0))], style.background);
        }
        self.text(x, y, text, &style.text, style.color);
        rect
    }

    /// The PNG encoding of the image (8-bit RGBA).
    pub fn png_bytes(&self) -> crate::Result<Vec<u8>> {
        let mut out = Vec::new();
        self.encode_png(&mut out)
            .map_err(|e| crate::Error::invalid("png", e.to_string()))?;
        Ok(out)
    }

    /// Writes the image as an 8-bit RGBA PNG to `path`, atomically (a failed write
    /// leaves no file).
    pub fn write_png(&self, path: &Path) -> crate::Result<()> {
        crate::atomic_write::write_atomic(path, |w| self.encode_png(w))
    }

    fn encode_png(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&self.rgba_bytes())
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    }
}

/// The closed contours whose union is the stroke of a polyline: one rectangle per
/// segment plus a disc at every vertex (round joins and caps), all positively
/// oriented so the non-zero rule takes their union.
pub fn stroke_path(points: &[Pt], width: f32, closed: bool) -> Vec<Vec<Pt>> {
    let mut path = Vec::new();
    if points.is_empty() || width <= 0.0 {
        return path;
    }
    let n = points.len();
    let segs = if closed && n > 2 { n } else { n - 1 };
    for k in 0..segs {
        if let Some(c) = raster::segment_contour(points[k], points[(k + 1) % n], width) {
            path.push(c);
        }
    }
    for &p in points {
        path.push(raster::circle_contour(p, width * 0.5));
    }
    path
}

/// The contours of a dashed polyline (see [`Canvas::dashed`]): one capless
/// rectangle per dash. A non-positive dash or gap gives the solid stroke.
pub fn dash_path(points: &[Pt], width: f32, [dash, gap]: [f32; 2], closed: bool) -> Vec<Vec<Pt>> {
    if !(dash > 0.0 && gap > 0.0) {
        return stroke_path(points, width, closed);
    }
    let mut path = Vec::new();
    let n = points.len();
    if n < 2 || width <= 0.0 {
        return path;
    }
    let segs = if closed && n > 2 { n } else { n - 1 };
    let period = dash + gap;
    let mut phase = 0.0f32; // distance along the line at the segment's start
    for k in 0..segs {
        let (a, b) = (points[k], points[(k + 1) % n]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if !(len > 1e-6 && len.is_finite()) {
            continue;
        }
        let at = |t: f32| [a[0] + dx * t / len, a[1] + dy * t / len];
        // dashes cover [m * period, m * period + dash) in line distance
        let mut m = (phase / period).floor();
        loop {
            let d0 = (m * period - phase).max(0.0);
            let d1 = (m * period + dash - phase).min(len);
            if d0 >= len {
                break;
            }
            if d1 > d0 {
                if let Some(c) = raster::segment_contour(at(d0), at(d1), width) {
                    path.push(c);
                }
            }
            m += 1.0;
        }
        phase += len;
    }
    path
}

/// A rectangle `[x, y, w, h]` with corners rounded by `r` px, positively oriented.
pub fn rounded_rect(rect: [f32; 4], r: f32) -> Vec<Pt> {
    let [x, y, w, h] = rect;
    let r = r.clamp(0.0, w.min(h) * 0.5);
    let mut out = Vec::new();
    let corners = [
        ([x + w - r, y + r], -90.0f32),
        ([x + w - r, y + h - r], 0.0),
        ([x + r, y + h - r], 90.0),
        ([x + r, y + r], 180.0),
    ];
    for (c, start) in corners {
        for k in 0..=4 {
            let t = (start + k as f32 * 22.5).to_radians();
            out.push([c[0] + r * t.cos(), c[1] + r * t.sin()]);
        }
    }
    raster::oriented(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blend_is_source_over() {
        let mut c = Canvas::new(2, 1, Rgba::WHITE);
        c.blend(0, 0, Rgba::rgb(0, 0, 0).with_alpha(0.5), 1.0);
        let p = c.pixel(0, 0).unwrap().0;
        assert!(p[..3].iter().all(|&v| (127..=128).contains(&v)) && p[3] == 255);
        c.blend(1, 0, Rgba::rgb(255, 0, 0), 1.0);
        assert_eq!(c.pixel(1, 0), Some(Rgba::rgb(255, 0, 0)));
        c.blend(5, 5, Rgba::BLACK, 1.0); // outside: ignored
        let mut t = Canvas::new(1, 1, Rgba::TRANSPARENT);
        t.blend(0, 0, Rgba::rgb(10, 20, 30).with_alpha(0.5), 1.0);
        assert_eq!(t.pixel(0, 0).unwrap().0, [10, 20, 30, 128]);
    }

    #[test]
    fn crop_zooms_and_clips() {
        let mut c = Canvas::new(4, 3, Rgba::WHITE);
        c.blend(2, 1, Rgba::BLACK, 1.0);
        let z = c.crop(1, 1, 10, 10, 2);
        assert_eq!((z.width(), z.height()), (6, 4));
        assert_eq!(z.pixel(2, 0), Some(Rgba::BLACK));
        assert_eq!(z.pixel(3, 1), Some(Rgba::BLACK));
        assert_eq!(z.pixel(4, 0), Some(Rgba::WHITE));
        assert_eq!(c.crop(9, 9, 2, 2, 1).width(), 0);
    }

    #[test]
    fn dashes_cover_their_share_of_the_line() {
        // a 100 px horizontal line, 4 on 6 off: dashes at 0-4, 10-14, ..., 90-94
        let mut c = Canvas::new(120, 20, Rgba::WHITE);
        c.dashed(
            &[[10.0, 10.0], [110.0, 10.0]],
            2.0,
            [4.0, 6.0],
            false,
            Rgba::BLACK,
        );
        let ink: f32 = (0..120)
            .flat_map(|x| (0..20).map(move |y| (x, y)))
            .map(|(x, y)| 1.0 - c.pixel(x, y).unwrap().0[0] as f32 / 255.0)
            .sum();
        assert!((ink - 10.0 * 4.0 * 2.0).abs() < 1.5, "ink {ink}");
        assert_eq!(c.pixel(12, 10), Some(Rgba::BLACK));
        assert_eq!(c.pixel(17, 10), Some(Rgba::WHITE));
        // the pattern runs on across a corner
        let p = dash_path(
            &[[0.0, 0.0], [7.0, 0.0], [7.0, 20.0]],
            1.0,
            [4.0, 6.0],
            false,
        );
        assert_eq!(p.len(), 3); // 0-4, 10-14 (at the corner: 7+3), 20-24
    }

    #[test]
    fn blit_composes() {
        let mut a = Canvas::new(4, 4, Rgba::WHITE);
        let mut b = Canvas::new(2, 2, Rgba::TRANSPARENT);
        b.blend(1, 1, Rgba::BLACK, 1.0);
        a.blit(&b, 2, 2);
        a.blit(&b, -1, -1);
        assert_eq!(a.pixel(3, 3), Some(Rgba::BLACK));
        assert_eq!(a.pixel(0, 0), Some(Rgba::BLACK));
        assert_eq!(a.pixel(2, 2), Some(Rgba::WHITE));
    }

    #[test]
    fn colour_helpers() {
        assert_eq!(Rgba::rgb(0, 0, 0).lighter(1.0), Rgba::WHITE);
        assert_eq!(Rgba::rgb(200, 100, 0).darker(0.5), Rgba::rgb(100, 50, 0));
        assert_eq!(Rgba::rgb(1, 2, 3).with_alpha(0.0).0[3], 0);
    }
}
