//! Anti-aliased polygon coverage: a scanline rasteriser with exact horizontal
//! coverage and [`SUBSAMPLES`] sub-scanlines per pixel row, non-zero winding rule.
//!
//! Pixel `(i, j)` covers the square `[i, i+1] x [j, j+1]` of image coordinates
//! (x right, y down). Every shape the canvas draws (lines, outlines, circles, arrow
//! heads) becomes one path of closed contours and goes through [`fill_path`], so
//! overlapping pieces of one shape are blended once.

/// Sub-scanlines per pixel row (vertical anti-aliasing levels).
pub const SUBSAMPLES: usize = 16;

/// A point in image coordinates, pixels.
pub type Pt = [f32; 2];

/// Calls `emit(x, y, coverage)` for every pixel of a `width x height` image that the
/// path (closed contours, non-zero winding) covers, with `coverage` in (0, 1] the
/// fraction of the pixel's area inside. Non-finite vertices make the path draw nothing.
pub fn fill_path(
    contours: &[Vec<Pt>],
    width: u32,
    height: u32,
    mut emit: impl FnMut(u32, u32, f32),
) {
    let mut edges: Vec<Edge> = Vec::new();
    let (mut x_min, mut x_max) = (f32::INFINITY, f32::NEG_INFINITY);
    let (mut y_min, mut y_max) = (f32::INFINITY, f32::NEG_INFINITY);
    for c in contours {
        if c.len() < 3 {
            continue;
        }
        for (k, &a) in c.iter().enumerate() {
            let b = c[(k + 1) % c.len()];
            if !(a[0].is_finite() && a[1].is_finite()) {
                return;
            }
            x_min = x_min.min(a[0]);
            x_max = x_max.max(a[0]);
            y_min = y_min.min(a[1]);
            y_max = y_max.max(a[1]);
            if a[1] == b[1] {
                continue;
            }
            let (top, bottom, dir) = if a[1] < b[1] { (a, b, 1) } else { (b, a, -1) };
            edges.push(Edge {
                y0: top[1],
                y1: bottom[1],
                x0: top[0],
                slope: (bottom[0] - top[0]) / (bottom[1] - top[1]),
                dir,
            });
        }
    }
    if edges.is_empty() || width == 0 || height == 0 {
        return;
    }
    let row0 = y_min.floor().max(0.0) as i64;
    let row1 = (y_max.ceil() as i64).min(height as i64);
    let col0 = x_min.floor().max(0.0) as i64;
    let col1 = (x_max.ceil() as i64).min(width as i64);
    if row0 >= row1 || col0 >= col1 {
        return;
    }
    let (col0, col1) = (col0 as usize, col1 as usize);
    let mut acc = vec![0.0f32; col1 - col0 + 1];
    let mut crossings: Vec<(f32, i32)> = Vec::new();
    let w = 1.0 / SUBSAMPLES as f32;
    // active edge list: edges enter in order of their top, leave past their bottom
    edges.sort_by(|a, b| a.y0.total_cmp(&b.y0));
    let mut next = 0usize;
    let mut active: Vec<usize> = Vec::new();
    for row in row0..row1 {
        acc.iter_mut().for_each(|a| *a = 0.0);
        let mut any = false;
        for k in 0..SUBSAMPLES {
            let sy = row as f32 + (k as f32 + 0.5) * w;
            while next < edges.len() && edges[next].y0 <= sy {
                active.push(next);
                next += 1;
            }
            active.retain(|&i| sy < edges[i].y1);
            crossings.clear();
            for &i in &active {
                let e = &edges[i];
                if sy >= e.y0 {
                    crossings.push((e.x0 + (sy - e.y0) * e.slope, e.dir));
                }
            }
            if crossings.len() < 2 {
                continue;
            }
            crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut winding = 0;
            for pair in crossings.windows(2) {
                winding += pair[0].1;
                if winding != 0 {
                    any = true;
                    add_span(&mut acc, col0, col1, pair[0].0, pair[1].0, w);
                }
            }
        }
        if !any {
            continue;
        }
        for (i, &a) in acc.iter().enumerate() {
            let x = col0 + i;
            if a > 1e-4 && x < col1 {
                emit(x as u32, row as u32, a.min(1.0));
            }
        }
    }
}

/// One non-horizontal polygon edge, stored top to bottom.
struct Edge {
    y0: f32,
    y1: f32,
    x0: f32,
    slope: f32,
    dir: i32,
}

/// Adds weight `w` times the covered length of `[a, b]` to each pixel column.
fn add_span(acc: &mut [f32], col0: usize, col1: usize, a: f32, b: f32, w: f32) {
    let a = a.max(col0 as f32);
    let b = b.min(col1 as f32);
    if b <= a {
        return;
    }
    let ia = a.floor() as usize;
    let ib = b.floor() as usize;
    if ia == ib {
        acc[ia - col0] += (b - a) * w;
        return;
    }
    acc[ia - col0] += (ia as f32 + 1.0 - a) * w;
    for v in &mut acc[ia + 1 - col0..ib - col0] {
        *v += w;
    }
    if ib < col1 {
        acc[ib - col0] += (b - ib as f32) * w;
    }
}

/// Twice the signed area of a contour (positive when counter-clockwise in a y-up
/// frame, i.e. clockwise on screen).
pub fn signed_area2(c: &[Pt]) -> f32 {
    let mut s = 0.0;
    for (k, a) in c.iter().enumerate() {
        let b = c[(k + 1) % c.len()];
        s += a[0] * b[1] - b[0] * a[1];
    }
    s
}

/// The contour with positive signed area (reversed if needed), so that unions of
/// several contours under the non-zero rule never cancel.
pub fn oriented(mut c: Vec<Pt>) -> Vec<Pt> {
    if signed_area2(&c) < 0.0 {
        c.reverse();
    }
    c
}

/// A regular polygon approximating the circle of `radius` pixels about `center`, with
/// enough vertices that the chord error stays under 0.1 px and the same area as the
/// circle; positively oriented.
pub fn circle_contour(center: Pt, radius: f32) -> Vec<Pt> {
    let r = radius.max(0.0);
    // chord sagitta r (1 - cos(pi/n)) < 0.1 -> n > pi / acos(1 - 0.1/r)
    let n = if r <= 0.1 {
        8
    } else {
        ((std::f32::consts::PI / (1.0 - 0.1 / r).clamp(-1.0, 1.0).acos()).ceil() as usize)
            .clamp(8, 256)
    };
    // vertices a little outside the circle, so the polygon's area is pi r^2
    let step = std::f32::consts::TAU / n as f32;
    let r = r * (std::f32::consts::TAU / (n as f32 * step.sin())).sqrt();
    (0..n)
        .map(|k| {
            let t = k as f32 * step;
            [center[0] + r * t.cos(), center[1] + r * t.sin()]
        })
        .collect()
}

/// The rectangle around segment `a`-`b` of full width `width` (no caps), positively
/// oriented; `None` for a degenerate segment.
pub fn segment_contour(a: Pt, b: Pt, width: f32) -> Option<Vec<Pt>> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt();
    if len < 1e-6 || !len.is_finite() {
        return None;
    }
    let (nx, ny) = (-dy / len * width * 0.5, dx / len * width * 0.5);
    Some(oriented(vec![
        [a[0] + nx, a[1] + ny],
        [b[0] + nx, b[1] + ny],
        [b[0] - nx, b[1] - ny],
        [a[0] - nx, a[1] - ny],
    ]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coverage_sum(contours: &[Vec<Pt>], w: u32, h: u32) -> f32 {
        let mut s = 0.0;
        fill_path(contours, w, h, |_, _, c| s += c);
        s
    }

    #[test]
    fn axis_aligned_rectangle_is_exact() {
        let r = vec![[2.25, 3.5], [10.75, 3.5], [10.75, 9.0], [2.25, 9.0]];
        let s = coverage_sum(&[r], 20, 20);
        assert!((s - 8.5 * 5.5).abs() < 1e-3, "{s}");
    }

    #[test]
    fn winding_direction_does_not_matter_and_overlaps_count_once() {
        let a = vec![[1.0, 1.0], [9.0, 1.0], [9.0, 9.0], [1.0, 9.0]];
        let mut b = a.clone();
        b.reverse();
        assert!((coverage_sum(std::slice::from_ref(&a), 12, 12) - 64.0).abs() < 1e-3);
        assert!((coverage_sum(std::slice::from_ref(&b), 12, 12) - 64.0).abs() < 1e-3);
        // two oriented copies, shifted by 4: union 8x8 + 4x8 = 96
        let c: Vec<Pt> = a.iter().map(|p| [p[0] + 4.0, p[1]]).collect();
        let s = coverage_sum(&[oriented(a), oriented(c)], 20, 12);
        assert!((s - 96.0).abs() < 1e-3, "{s}");
    }

    #[test]
    fn clipped_to_the_image() {
        let r = vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]];
        assert!((coverage_sum(&[r], 3, 4) - 12.0).abs() < 1e-3);
        let off = vec![[50.0, 50.0], [60.0, 50.0], [60.0, 60.0]];
        assert_eq!(coverage_sum(&[off], 10, 10), 0.0);
    }

    #[test]
    fn non_finite_draws_nothing() {
        let r = vec![[0.0, 0.0], [f32::NAN, 1.0], [3.0, 3.0]];
        assert_eq!(coverage_sum(&[r], 10, 10), 0.0);
    }
}
