//! The objects' current placements in a uniform grid over their horizontal
//! footprints ([`Posterior::footprint`]), so testing one placement against every
//! other object (the feasibility of Eq. 3) costs the objects near it, not all of
//! them: a sweep stays linear in the number of objects. A posterior without
//! footprints gets one cell, the plain scan over every object.

use super::Posterior;

/// Most cells along each axis.
const MAX_CELLS: usize = 512;

/// One indexed object in a cell: what a test needs without touching the posterior,
/// so most neighbours are rejected from the cell's own memory.
#[derive(Debug, Clone, Copy)]
struct Entry {
    /// The object and its indexed placement.
    j: u32,
    b: u32,
    /// The first cell (x0, y0) of its footprint, to test a pair once.
    first: [u16; 2],
    /// Its footprint (x0, y0, x1, y1), metres; NaN when the posterior gives none.
    footprint: [f32; 4],
}

/// Which placement of each object is indexed, and where.
#[derive(Debug, Clone)]
pub(crate) struct ConflictIndex {
    /// Cells along x and y.
    dims: [usize; 2],
    cells: Vec<Vec<Entry>>,
    /// The placement each object is indexed at (None: not indexed).
    at: Vec<Option<usize>>,
    /// Per object, per placement: the cells (x0, x1, y0, y1) under its footprint;
    /// empty when the posterior gives no footprints (then one cell holds everything).
    ranges: Vec<Vec<[u16; 4]>>,
}

impl ConflictIndex {
    /// An empty index over the footprints of every placement of `post`; the cell is
    /// the median footprint side of the objects' first placements (so a box covers
    /// a few cells), at most [`MAX_CELLS`] per axis. Cost: one footprint per
    /// placement.
    pub fn new<P: Posterior>(post: &P) -> Self {
        let n = post.n_objects();
        let mut lo = [f32::INFINITY; 2];
        let mut hi = [f32::NEG_INFINITY; 2];
        let mut sides = Vec::with_capacity(n);
        let mut spatial = n > 0;
        'objects: for i in 0..n {
            for a in 0..post.n_placements(i) {
                let Some(f) = post
                    .footprint(i, a)
                    .filter(|f| f.iter().all(|v| v.is_finite()))
                else {
                    spatial = false;
                    break 'objects;
                };
                if a == 0 {
                    sides.push((f[2] - f[0]).max(f[3] - f[1]));
                }
                lo = [lo[0].min(f[0]), lo[1].min(f[1])];
                hi = [hi[0].max(f[2]), hi[1].max(f[3])];
            }
        }
        if !(spatial && lo[0] <= hi[0] && lo[1] <= hi[1]) {
            return ConflictIndex {
                dims: [1, 1],
                cells: vec![Vec::new()],
                at: vec![None; n],
                ranges: Vec::new(),
            };
        }
        sides.sort_by(f32::total_cmp);
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let median = sides.get(sides.len() / 2).copied().unwrap_or(extent);
        let cell = median
            .max(extent / MAX_CELLS as f32)
            .max(f32::MIN_POSITIVE)
            .max(extent * 1e-6);
        let dim = |k: usize| (((hi[k] - lo[k]) / cell) as usize + 1).min(MAX_CELLS);
        let dims = [dim(0), dim(1)];
        let c = |v: f32, k: usize| (((v - lo[k]) / cell).max(0.0) as usize).min(dims[k] - 1) as u16;
        let ranges = (0..n)
            .map(|i| {
                (0..post.n_placements(i))
                    .map(|a| {
                        let f = post.footprint(i, a).expect("footprints checked above");
                        [c(f[0], 0), c(f[2], 0), c(f[1], 1), c(f[3], 1)]
                    })
                    .collect()
            })
            .collect();
        ConflictIndex {
            dims,
            cells: vec![Vec::new(); dims[0] * dims[1]],
            at: vec![None; n],
            ranges,
        }
    }

    /// The cells (x0..=x1, y0..=y1) under object `i`'s footprint at placement `a`.
    #[inline]
    fn range<P: Posterior>(&self, _post: &P, i: usize, a: usize) -> [usize; 4] {
        match self.ranges.get(i) {
            Some(r) => r[a].map(usize::from),
            None => [0; 4],
        }
    }

    /// Object `i`'s footprint at placement `a` (x0, y0, x1, y1), all NaN for a
    /// posterior without footprints.
    #[inline]
    fn footprint<P: Posterior>(&self, post: &P, i: usize, a: usize) -> [f32; 4] {
        if self.ranges.is_empty() {
            return [f32::NAN; 4];
        }
        post.footprint(i, a)
            .map_or([f32::NAN; 4], |f| [f[0], f[1], f[2], f[3]])
    }

    /// Indexes object `j` at placement `b` (replacing where it was).
    pub fn set<P: Posterior>(&mut self, post: &P, j: usize, b: usize) {
        if self.at[j] == Some(b) {
            return;
        }
        self.remove(post, j);
        let [x0, x1, y0, y1] = self.range(post, j, b);
        let entry = Entry {
            j: j as u32,
            b: b as u32,
            first: [x0 as u16, y0 as u16],
            footprint: self.footprint(post, j, b),
        };
        for y in y0..=y1 {
            for x in x0..=x1 {
                self.cells[y * self.dims[0] + x].push(entry);
            }
        }
        self.at[j] = Some(b);
    }

    /// Takes object `j` out of the index.
    pub fn remove<P: Posterior>(&mut self, post: &P, j: usize) {
        let Some(b) = self.at[j].take() else {
            return;
        };
        let [x0, x1, y0, y1] = self.range(post, j, b);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = &mut self.cells[y * self.dims[0] + x];
                if let Some(k) = c.iter().position(|e| e.j == j as u32) {
                    c.swap_remove(k);
                }
            }
        }
    }

    /// Takes every object out of the index.
    pub fn clear<P: Posterior>(&mut self, post: &P) {
        for j in 0..self.at.len() {
            self.remove(post, j);
        }
    }

    /// True when object `i` at placement `o` conflicts with an indexed object other
    /// than `i` (at its indexed placement).
    pub fn conflicts<P: Posterior>(&self, post: &P, i: usize, o: usize) -> bool {
        let [x0, x1, y0, y1] = self.range(post, i, o);
        let f = self.footprint(post, i, o);
        for y in y0..=y1 {
            for x in x0..=x1 {
                for e in &self.cells[y * self.dims[0] + x] {
                    let j = e.j as usize;
                    if j == i {
                        continue;
                    }
                    // An object over several of these cells is tested once, in the
                    // first cell the two ranges share.
                    let [u0, v0] = e.first.map(usize::from);
                    if (x0.max(u0), y0.max(v0)) != (x, y) {
                        continue;
                    }
                    // Footprints apart: a conflict implies that they overlap
                    // ([`Posterior::footprint`]). NaN footprints never reject.
                    let g = &e.footprint;
                    if f[2] < g[0] || g[2] < f[0] || f[3] < g[1] || g[3] < f[1] {
                        continue;
                    }
                    if post.conflicts(i, o, j, e.b as usize) {
                        return true;
                    }
                }
            }
        }
        false
    }
}
