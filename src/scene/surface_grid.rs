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
