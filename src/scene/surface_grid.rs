//! Binary raster operations for surface masks: opening, closing, hole filling and
//! connected components on a row-major `w x h` grid of cells.

/// A row-major binary raster.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Raster {
    pub w: usize,
    pub h: usize,
    pub on: Vec<bool>,
}

impl Raster {
    pub fn new(w: usize, h: usize) -> Self {
        Raster {
            w,
            h,
            on: vec![false; w * h],
        }
    }

    #[inline]
    pub fn get(&self, x: isize, y: isize) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.w
            && (y as usize) < self.h
            && self.on[y as usize * self.w + x as usize]
    }

    /// Cells with every cell of the (2r+1)^2 square around them on.
    pub fn erode(&self, r: usize) -> Raster {
        self.square(r, true)
    }

    /// Cells with any cell of the (2r+1)^2 square around them on.
    pub fn dilate(&self, r: usize) -> Raster {
        self.square(r, false)
    }

    fn square(&self, r: usize, all: bool) -> Raster {
        // Separable: rows then columns.
        let r = r as isize;
        let pass = |src: &Raster, dx: isize, dy: isize| -> Raster {
            let mut out = Raster::new(src.w, src.h);
            for y in 0..src.h as isize {
                for x in 0..src.w as isize {
                    let mut acc = all;
                    for k in -r..=r {
                        let v = src.get(x + k * dx, y + k * dy);
                        if all {
                            acc &= v;
                        } else {
                            acc |= v;
                        }
                        if acc != all {
                            break;
                        }
                    }
                    out.on[y as usize * src.w + x as usize] = acc;
                }
            }
            out
        };
        pass(&pass(self, 1, 0), 0, 1)
    }

    /// Fills enclosed holes (off regions not connected to the border, 4-connectivity)
    /// of at most `max_cells` cells.
    pub fn fill_holes(&mut self, max_cells: usize) {
        let mut label = vec![u32::MAX; self.w * self.h];
        let mut next = 0u32;
        let mut stack = Vec::new();
        for start in 0..self.on.len() {
            if self.on[start] || label[start] != u32::MAX {
                continue;
            }
            let mut cells = Vec::new();
            let mut border = false;
            label[start] = next;
            stack.push(start);
            while let Some(c) = stack.pop() {
                cells.push(c);
                let (x, y) = (c % self.w, c / self.w);
                if x == 0 || y == 0 || x + 1 == self.w || y + 1 == self.h {
                    border = true;
                }
                let mut push = |n: usize| {
                    if !self.on[n] && label[n] == u32::MAX {
                        label[n] = next;
                        stack.push(n);
                    }
                };
                if x > 0 {
                    push(c - 1);
                }
                if x + 1 < self.w {
                    push(c + 1);
                }
                if y > 0 {
                    push(c - self.w);
                }
                if y + 1 < self.h {
                    push(c + self.w);
                }
            }
            if !border && cells.len() <= max_cells {
                for c in cells {
                    self.on[c] = true;
                }
            }
            next += 1;
        }
    }

    /// 8-connected components of the on cells, each a list of cell indices, in order
    /// of their first cell.
    pub fn components(&self) -> Vec<Vec<usize>> {
        let mut seen = vec![false; self.on.len()];
        let mut out = Vec::new();
        let mut stack = Vec::new();
        for start in 0..self.on.len() {
            if !self.on[start] || seen[start] {
                continue;
            }
            let mut comp = Vec::new();
            seen[start] = true;
            stack.push(start);
            while let Some(c) = stack.pop() {
                comp.push(c);
                let (x, y) = ((c % self.w) as isize, (c / self.w) as isize);
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (nx, ny) = (x + dx, y + dy);
                        if self.get(nx, ny) {
                            let n = ny as usize * self.w + nx as usize;
                            if !seen[n] {
                                seen[n] = true;
                                stack.push(n);
                            }
                        }
                    }
                }
            }
            comp.sort_unstable();
            out.push(comp);
        }
        out
    }
}

/// Height histogram bin, metres.
pub(super) const BIN: f32 = 0.01;
/// Surfaces are searched between these heights, metres.
pub(super) const Z_RANGE: (f32, f32) = (-0.15, 2.6);

/// Heights of horizontal surfaces among the sorted heights `zs`: peaks of the slab
/// mass (+-`tol`) of the 1 cm height histogram of at least `min_mass` points, at least
/// 5 cm apart, each refined to the median height of its slab.
pub(super) fn histogram_levels(zs: &[f32], tol: f32, min_mass: u32) -> Vec<f32> {
    let bins = ((Z_RANGE.1 - Z_RANGE.0) / BIN).ceil() as usize;
    let mut hist = vec![0u32; bins];
    for z in zs.iter().filter(|z| **z > Z_RANGE.0 && **z < Z_RANGE.1) {
        let b = ((z - Z_RANGE.0) / BIN) as usize;
        hist[b.min(bins - 1)] += 1;
    }
    let half = ((tol / BIN).round() as usize).max(1);
    let slab: Vec<u32> = (0..bins)
        .map(|b| {
            hist[b.saturating_sub(half)..(b + half + 1).min(bins)]
                .iter()
                .sum()
        })
        .collect();
    let window = (0.05 / BIN) as usize;
    let mut levels = Vec::new();
    for b in 0..bins {
        let m = slab[b];
        if m < min_mass.max(1) {
            continue;
        }
        // A peak: the largest in the window (ties go to the lowest bin).
        let lo = b.saturating_sub(window);
        let hi = (b + window + 1).min(bins);
        let is_peak = (lo..hi).all(|k| slab[k] < m || (slab[k] == m && k >= b));
        if !is_peak {
            continue;
        }
        // Centre on the fullest bin of the slab (walls crossing it add a flat floor).
        let top = (b.saturating_sub(half)..(b + half + 1).min(bins))
            .max_by_key(|&k| (hist[k], std::cmp::Reverse(k)))
            .unwrap_or(b);
        let centre = Z_RANGE.0 + (top as f32 + 0.5) * BIN;
        let a = zs.partition_point(|&z| z < centre - tol);
        let e = zs.partition_point(|&z| z <= centre + tol);
        if e > a {
            // The median (the upper one of an even count, as select_nth at len / 2).
            levels.push(zs[a + (e - a) / 2]);
        }
    }
    levels
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from(rows: &[&str]) -> Raster {
        let mut r = Raster::new(rows[0].len(), rows.len());
        for (y, row) in rows.iter().enumerate() {
            for (x, ch) in row.chars().enumerate() {
                r.on[y * r.w + x] = ch == '#';
            }
        }
        r
    }

    #[test]
    fn opening_removes_thin_lines_and_keeps_blocks() {
        let r = from(&[
            "#.........",
            "#..####...",
            "#..####...",
            "#..####...",
            "#.........",
        ]);
        let o = r.erode(1).dilate(1);
        assert!(!o.on[0]); // the 1-wide line is gone
        assert_eq!(o.on.iter().filter(|&&v| v).count(), 12);
    }

    #[test]
    fn fills_small_enclosed_holes_only() {
        let mut r = from(&[
            "......", //
            ".####.", //
            ".#..#.", //
            ".####.", //
            "......",
        ]);
        r.fill_holes(1);
        assert!(!r.get(2, 2)); // hole of 2 cells > 1
        r.fill_holes(2);
        assert!(r.get(2, 2) && r.get(3, 2));
        assert!(!r.get(0, 0)); // the outside touches the border
    }

    #[test]
    fn components_are_eight_connected() {
        let r = from(&["#..#", ".#..", "...."]);
        let c = r.components();
        assert_eq!(c.len(), 2);
        assert_eq!(c[0], vec![0, 5]);
    }
}
