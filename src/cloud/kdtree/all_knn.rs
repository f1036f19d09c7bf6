//! Exact k nearest neighbours of every point of a cloud at once: a bucketed,
//! implicitly laid-out KD-tree whose points are stored in tree order, queried in that
//! same order so consecutive queries touch the same leaves (cache-friendly).
//!
//! The single-query API ([`super::KdTree`]) uses kiddo; this is the batch path behind
//! [`super::KdTree::knn_all`] and [`super::KdTree::map_knn`], measured ~3x faster than
//! per-point kiddo queries on 1M-point scans.

use rayon::prelude::*;

/// Target points per leaf.
const LEAF: usize = 32;
/// Tree levels built with `rayon::join` (below this, sequential).
const PAR_LEVELS: u32 = 6;

/// The tree: points permuted into leaf order, one split per internal node (heap order).
pub(crate) struct AllKnn {
    /// Points in tree order.
    pts: Vec<[f32; 3]>,
    /// Original index of each tree-order point.
    perm: Vec<u32>,
    /// Split axis per internal node.
    axis: Vec<u8>,
    /// Split coordinate per internal node.
    split: Vec<f32>,
    /// Number of internal levels; nodes at this depth are leaves.
    depth: u32,
}

impl AllKnn {
    pub(crate) fn build(points: &[[f32; 3]]) -> AllKnn {
        let n = points.len();
        let mut depth = 0;
        while (n >> depth) > LEAF {
            depth += 1;
        }
        let internal = (1usize << depth) - 1;
        let mut items: Vec<([f32; 3], u32)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| (*p, i as u32))
            .collect();
        let mut axis = vec![0u8; internal];
        let mut split = vec![0f32; internal];
        {
            let nodes = NodeSink {
                axis: SendPtr(axis.as_mut_ptr()),
                split: SendPtr(split.as_mut_ptr()),
            };
            build_node(&mut items, 0, 0, depth, &nodes);
        }
        let pts = items.iter().map(|x| x.0).collect();
        let perm = items.iter().map(|x| x.1).collect();
        AllKnn {
            pts,
            perm,
            axis,
            split,
            depth,
        }
    }

    /// `f(original index, neighbour original indices, squared distances)` for every point,
    /// neighbours in no particular order, results in original point order. `k` must be in `1..=n`.
    pub(crate) fn map<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(usize, &[u32], &[f32]) -> T + Sync,
    {
        let n = self.pts.len();
        let in_tree_order: Vec<T> = (0..n)
            .into_par_iter()
            .with_min_len(512)
            .map_init(
                || Best::new(k),
                |best, j| {
                    self.query(&self.pts[j], j, best);
                    for v in best.idx[..best.len].iter_mut() {
                        *v = self.perm[*v as usize];
                    }
                    f(
                        self.perm[j] as usize,
                        &best.idx[..best.len],
                        &best.d2[..best.len],
                    )
                },
            )
            .collect();
        let mut rank = vec![0u32; n];
        for (j, &i) in self.perm.iter().enumerate() {
            rank[i as usize] = j as u32;
        }
        rank.par_iter()
            .map(|&j| in_tree_order[j as usize])
            .collect()
    }

    /// All rows at once: `k` original indices and squared distances per point, in
    /// original point order. `k` must be in `1..=n`.
    pub(crate) fn rows(&self, k: usize) -> (Vec<u32>, Vec<f32>) {
        let n = self.pts.len();
        let mut t_idx = vec![0u32; n * k];
        let mut t_d2 = vec![0f32; n * k];
        t_idx
            .par_chunks_mut(k)
            .zip(t_d2.par_chunks_mut(k))
            .enumerate()
            .with_min_len(512)
            .for_each_init(
                || Best::new(k),
                |best, (j, (ri, rd))| {
                    self.query(&self.pts[j], j, best);
                    best.finish();
                    for (o, &v) in ri.iter_mut().zip(&best.idx) {
                        *o = self.perm[v as usize];
                    }
                    rd.copy_from_slice(&best.d2);
                },
            );
        let mut rank = vec![0u32; n];
        for (j, &i) in self.perm.iter().enumerate() {
            rank[i as usize] = j as u32;
        }
        let mut idx = vec![0u32; n * k];
        let mut d2 = vec![0f32; n * k];
        idx.par_chunks_mut(k)
            .zip(d2.par_chunks_mut(k))
            .zip(rank.par_iter())
            .for_each(|((ri, rd), &j)| {
                let j = j as usize;
                ri.copy_from_slice(&t_idx[j * k..(j + 1) * k]);
                rd.copy_from_slice(&t_d2[j * k..(j + 1) * k]);
            });
        (idx, d2)
    }

    /// Fills `best` with the `best.k` nearest tree-order points to `q`.
    ///
    /// `near` is the tree-order position of a point close to `q` (the query itself for
    /// self-queries): the `k` points around it in tree order are spatially close, so
    /// they seed a tight bound before the search, which then skips them.
    fn query(&self, q: &[f32; 3], near: usize, best: &mut Best) {
        best.clear();
        let n = self.pts.len();
        let w0 = near.saturating_sub(best.k / 2).min(n - best.k.min(n));
        let w1 = (w0 + best.k).min(n);
        for (j, p) in self.pts[w0..w1].iter().enumerate() {
            let d = dist2(p, q);
            if d < best.worst {
                best.insert(d, (w0 + j) as u32);
            }
        }
        let mut off = [0f32; 3];
        self.search(0, 0, n, 0, q, 0.0, &mut off, (w0, w1), best);
    }

    #[allow(clippy::too_many_arguments)]
    fn search(
        &self,
        node: usize,
        lo: usize,
        hi: usize,
        level: u32,
        q: &[f32; 3],
        rd: f32,
        off: &mut [f32; 3],
        seeded: (usize, usize),
        best: &mut Best,
    ) {
        if level == self.depth {
            for (j, p) in self.pts[lo..hi].iter().enumerate() {
                let d = dist2(p, q);
                let t = lo + j;
                if d < best.worst && (t < seeded.0 || t >= seeded.1) {
                    best.insert(d, t as u32);
                }
            }
            return;
        }
        let a = self.axis[node] as usize;
        let diff = q[a] - self.split[node];
        let mid = lo + (hi - lo) / 2;
        let (l, r) = (2 * node + 1, 2 * node + 2);
        let (near, nlo, nhi, far, flo, fhi) = if diff < 0.0 {
            (l, lo, mid, r, mid, hi)
        } else {
            (r, mid, hi, l, lo, mid)
        };
        self.search(near, nlo, nhi, level + 1, q, rd, off, seeded, best);
        let old = off[a];
        let far_rd = rd - old * old + diff * diff;
        if far_rd < best.worst {
            off[a] = diff;
            self.search(far, flo, fhi, level + 1, q, far_rd, off, seeded, best);
            off[a] = old;
        }
    }
}

#[inline]
fn dist2(p: &[f32; 3], q: &[f32; 3]) -> f32 {
    let (dx, dy, dz) = (p[0] - q[0], p[1] - q[1], p[2] - q[2]);
    dx * dx + dy * dy + dz * dz
}

/// Where `build_node` writes node splits from several threads.
struct NodeSink {
    axis: SendPtr<u8>,
    split: SendPtr<f32>,
}

struct SendPtr<T>(*mut T);
unsafe impl<T> Sync for SendPtr<T> {}
unsafe impl<T> Send for SendPtr<T> {}

fn build_node(items: &mut [([f32; 3], u32)], node: usize, level: u32, depth: u32, sink: &NodeSink) {
    if level == depth || items.len() < 2 {
        return;
    }
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for (p, _) in items.iter() {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let a = if ext[0] >= ext[1] && ext[0] >= ext[2] {
        0
    } else if ext[1] >= ext[2] {
        1
    } else {
        2
    };
    let mid = items.len() / 2;
    // Ties by original index keep the layout independent of the selection algorithm.
    items.select_nth_unstable_by(mid, |x, y| x.0[a].total_cmp(&y.0[a]).then(x.1.cmp(&y.1)));
    let s = items[mid].0[a];
    // SAFETY: each node index is written once, by the one task that owns its subtree.
    unsafe {
        *sink.axis.0.add(node) = a as u8;
        *sink.split.0.add(node) = s;
    }
    let (left, right) = items.split_at_mut(mid);
    if level < PAR_LEVELS {
        rayon::join(
            || build_node(left, 2 * node + 1, level + 1, depth, sink),
            || build_node(right, 2 * node + 2, level + 1, depth, sink),
        );
    } else {
        build_node(left, 2 * node + 1, level + 1, depth, sink);
        build_node(right, 2 * node + 2, level + 1, depth, sink);
    }
}

/// The k best candidates so far: a binary max-heap on squared distance while
/// searching, sorted ascending by (distance, tree position) by [`Best::finish`].
struct Best {
    k: usize,
    len: usize,
    d2: Vec<f32>,
    idx: Vec<u32>,
    worst: f32,
}

impl Best {
    fn new(k: usize) -> Best {
        Best {
            k,
            len: 0,
            d2: vec![0.0; k],
            idx: vec![0; k],
            worst: f32::INFINITY,
        }
    }

    fn clear(&mut self) {
        self.len = 0;
        self.worst = f32::INFINITY;
    }

    /// Inserts `(d, i)`; the caller checked `d < worst`.
    #[inline]
    fn insert(&mut self, d: f32, i: u32) {
        let (d2, idx) = (&mut self.d2[..self.k], &mut self.idx[..self.k]);
        if self.len < self.k {
            // Sift up.
            let mut c = self.len;
            self.len += 1;
            while c > 0 {
                let p = (c - 1) / 2;
                if d2[p] >= d {
                    break;
                }
                d2[c] = d2[p];
                idx[c] = idx[p];
                c = p;
            }
            d2[c] = d;
            idx[c] = i;
            if self.len == self.k {
                self.worst = d2[0];
            }
        } else {
            // Replace the root (the worst) and sift down.
            let n = self.k;
            let mut c = 0;
            loop {
                let l = 2 * c + 1;
                if l >= n {
                    break;
                }
                let r = l + 1;
                let m = if r < n && d2[r] > d2[l] { r } else { l };
                if d2[m] <= d {
                    break;
                }
                d2[c] = d2[m];
                idx[c] = idx[m];
                c = m;
            }
            d2[c] = d;
            idx[c] = i;
            self.worst = d2[0];
        }
    }

    /// Sorts the found neighbours ascending by (distance, tree position).
    fn finish(&mut self) {
        let (d2, idx) = (&mut self.d2[..self.len], &mut self.idx[..self.len]);
        for j in 1..d2.len() {
            let (d, i) = (d2[j], idx[j]);
            let mut p = j;
            while p > 0 && (d2[p - 1] > d || (d2[p - 1] == d && idx[p - 1] > i)) {
                d2[p] = d2[p - 1];
                idx[p] = idx[p - 1];
                p -= 1;
            }
            d2[p] = d;
            idx[p] = i;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force_on_a_lattice_with_ties() {
        let mut pts = Vec::new();
        for i in 0..9 {
            for j in 0..7 {
                for l in 0..3 {
                    pts.push([i as f32 * 0.1, j as f32 * 0.1, l as f32 * 0.1]);
                }
            }
        }
        pts.extend_from_slice(&pts[..40].to_vec()); // duplicates
        let t = AllKnn::build(&pts);
        for k in [1, 5, 20, 64] {
            let got: Vec<[f32; 2]> = t.map(k, |_, _, d| {
                [
                    d.iter().fold(f32::INFINITY, |a, &b| a.min(b)),
                    d.len() as f32,
                ]
            });
            let d2s: Vec<Vec<f32>> = t.map_rows(k);
            for (i, p) in pts.iter().enumerate() {
                let mut all: Vec<f32> = pts
                    .iter()
                    .map(|q| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2))
                    .collect();
                all.sort_by(f32::total_cmp);
                assert_eq!(got[i], [0.0, k as f32]);
                for (a, b) in d2s[i].iter().zip(&all[..k]) {
                    assert!((a - b).abs() <= 1e-6, "point {i} k {k}: {a} vs {b}");
                }
            }
        }
    }

    impl AllKnn {
        fn map_rows(&self, k: usize) -> Vec<Vec<f32>> {
            let mut out = vec![Vec::new(); self.pts.len()];
            let mut best = Best::new(k);
            for j in 0..self.pts.len() {
                self.query(&self.pts[j], j, &mut best);
                best.finish();
                out[self.perm[j] as usize] = best.d2[..best.len].to_vec();
            }
            out
        }
    }
}
