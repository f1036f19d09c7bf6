//! Exact k nearest neighbours of every point of a cloud at once: a bucketed,
//! implicitly laid-out KD-tree whose points are stored in tree order. Each leaf gathers
//! one candidate set (every point within an adaptive radius of the leaf's box) and
//! answers all its queries from it; a query with fewer than k candidates within the
//! radius falls back to the ball bounded by its k-th nearest candidate (gathered from
//! the tree), and a leaf with fewer than k candidates to an exact tree search.
//!
//! The inner loops are branch-free: the gather and the distance filter write every
//! point and advance a count (AVX-512 compress when the CPU has it, the same keys
//! either way), and the k nearest are picked by a quickselect with an out-of-place
//! branch-free partition. Leaf bounding boxes prune the gather. Neighbours are chosen
//! by (squared distance, tree position), so the result is unique whatever the thread
//! count or instruction set.
//!
//! The single-query API ([`super::KdTree`]) uses kiddo; this is the batch path behind
//! [`super::KdTree::knn_all`] and [`super::KdTree::map_knn`]: on a 1M-point room,
//! normals took 12 s with per-point kiddo queries and 3.5 s with this (busy machine).

use rayon::prelude::*;

/// Target points per leaf.
const LEAF: usize = 16;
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
    /// Bounding box `[lo, hi]` of each leaf's points, leaves left to right.
    leaf_box: Vec<[[f32; 3]; 2]>,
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
        let pts: Vec<[f32; 3]> = items.iter().map(|x| x.0).collect();
        let perm = items.iter().map(|x| x.1).collect();
        let mut t = AllKnn {
            pts,
            perm,
            axis,
            split,
            depth,
            leaf_box: Vec::new(),
        };
        t.leaf_box = t
            .leaf_ranges()
            .par_iter()
            .with_min_len(256)
            .map(|&(lo, hi)| {
                let mut b = [[f32::INFINITY; 3], [f32::NEG_INFINITY; 3]];
                for p in &t.pts[lo..hi] {
                    for a in 0..3 {
                        b[0][a] = b[0][a].min(p[a]);
                        b[1][a] = b[1][a].max(p[a]);
                    }
                }
                b
            })
            .collect();
        t
    }

    /// `f(original index, neighbour original indices, squared distances)` for every point,
    /// neighbours in no particular order, results in original point order.
    /// `k` must be in `1..=n`.
    pub(crate) fn map<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(usize, &[u32], &[f32]) -> T + Sync,
    {
        self.map_leaves(k, true, |j, idx, d2, _| f(self.perm[j] as usize, idx, d2))
    }

    /// Like [`AllKnn::map`], but `f(original index, neighbour tree positions, points in
    /// tree order)`: neighbour coordinates are read from the tree-ordered copy, which is
    /// spatially local (no scattered gather from the caller's array).
    pub(crate) fn map_tree<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(usize, &[u32], &[[f32; 3]]) -> T + Sync,
    {
        self.map_leaves(k, false, |j, _, _, tree| {
            f(self.perm[j] as usize, tree, &self.pts)
        })
    }

    /// Runs the leaf-batched search and maps every query's row with
    /// `g(tree position, neighbour indices, squared distances, neighbour tree positions)`,
    /// results in original point order. With `full` false, the indices and distances
    /// are left empty (only tree positions are wanted).
    fn map_leaves<T, G>(&self, k: usize, full: bool, g: G) -> Vec<T>
    where
        T: Copy + Send + Sync,
        G: Fn(usize, &[u32], &[f32], &[u32]) -> T + Sync,
    {
        let per_leaf: Vec<Vec<T>> = self
            .leaf_ranges()
            .par_iter()
            .map_init(
                || Scratch::new(k),
                |s, &(lo, hi)| {
                    let mut out = Vec::with_capacity(hi - lo);
                    self.leaf_knn(lo, hi, k, full, s, &mut |j, idx, d2, tree| {
                        out.push(g(j, idx, d2, tree))
                    });
                    out
                },
            )
            .collect();
        let in_tree_order: Vec<T> = per_leaf.into_iter().flatten().collect();
        self.to_point_order(&in_tree_order, 1)
    }

    /// All rows at once: `k` original indices and squared distances per point, nearest
    /// first (the set chosen by (distance, tree position), listed by (distance, index)), in
    /// original point order. `k` must be in `1..=n`.
    pub(crate) fn rows(&self, k: usize) -> (Vec<u32>, Vec<f32>) {
        let per_leaf: Vec<(Vec<u32>, Vec<f32>)> = self
            .leaf_ranges()
            .par_iter()
            .map_init(
                || (Scratch::new(k), Vec::with_capacity(k)),
                |(s, pairs): &mut (Scratch, Vec<(f32, u32)>), &(lo, hi)| {
                    let (mut ri, mut rd) = (
                        Vec::with_capacity((hi - lo) * k),
                        Vec::with_capacity((hi - lo) * k),
                    );
                    self.leaf_knn(lo, hi, k, true, s, &mut |_, idx, d2, _| {
                        pairs.clear();
                        pairs.extend(d2.iter().copied().zip(idx.iter().copied()));
                        pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                        ri.extend(pairs.iter().map(|x| x.1));
                        rd.extend(pairs.iter().map(|x| x.0));
                    });
                    (ri, rd)
                },
            )
            .collect();
        let mut t_idx = Vec::with_capacity(self.pts.len() * k);
        let mut t_d2 = Vec::with_capacity(self.pts.len() * k);
        for (i, d) in per_leaf {
            t_idx.extend(i);
            t_d2.extend(d);
        }
        (
            self.to_point_order(&t_idx, k),
            self.to_point_order(&t_d2, k),
        )
    }

    /// Rows of `width` values in tree order -> rows in original point order.
    fn to_point_order<T: Copy + Send + Sync>(&self, tree_rows: &[T], width: usize) -> Vec<T> {
        let n = self.pts.len();
        let mut rank = vec![0u32; n];
        for (j, &i) in self.perm.iter().enumerate() {
            rank[i as usize] = j as u32;
        }
        rank.par_iter()
            .with_min_len(1024)
            .flat_map_iter(|&j| {
                tree_rows[j as usize * width..(j as usize + 1) * width]
                    .iter()
                    .copied()
            })
            .collect()
    }

    /// Tree-order ranges of the leaves, left to right.
    fn leaf_ranges(&self) -> Vec<(usize, usize)> {
        let mut ranges = vec![(0, self.pts.len())];
        for _ in 0..self.depth {
            ranges = ranges
                .iter()
                .flat_map(|&(lo, hi)| {
                    let mid = lo + (hi - lo) / 2;
                    [(lo, mid), (mid, hi)]
                })
                .collect();
        }
        ranges
    }

    /// The kNN of every query in the leaf `[lo, hi)` at once: one candidate set for the
    /// leaf, from a radius bound that covers most of its queries; the rest (strays,
    /// edges) get a tree search of their own. Emits `(tree position, original indices,
    /// squared distances)` per query in tree order.
    fn leaf_knn(
        &self,
        lo: usize,
        hi: usize,
        k: usize,
        full: bool,
        s: &mut Scratch,
        emit: &mut impl FnMut(usize, &[u32], &[f32], &[u32]),
    ) {
        let n = self.pts.len();
        let (mut blo, mut bhi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for q in &self.pts[lo..hi] {
            for a in 0..3 {
                blo[a] = blo[a].min(q[a]);
                bhi[a] = bhi[a].max(q[a]);
            }
        }
        // Search radius: from the previous leaf's k-th distances when there is one
        // (neighbouring leaves have similar density), else the k-th distance of the
        // leaf's middle point within a tree-order window. Any radius gives exact
        // results; a good one only saves work.
        let r2 = if s.next_r2.is_finite() {
            s.next_r2
        } else {
            let q = &self.pts[lo + (hi - lo) / 2];
            let w0 = lo.saturating_sub(k).min(n - k);
            let w1 = (hi + k).min(n).max(w0 + k);
            s.window.clear();
            s.window
                .extend(self.pts[w0..w1].iter().map(|p| dist2(p, q)));
            *s.window.select_nth_unstable_by(k - 1, f32::total_cmp).1
        };
        s.leaf.clear();
        let mut off = [0f32; 3];
        // Gathered a little wider than r2 (1e-5, against rounding in the pruning
        // sums), so no point within r2 of a query is lost.
        let reach = r2 * (1.0 + 1e-5);
        self.gather(0, 0, n, 0, &blo, &bhi, 0.0, &mut off, reach, &mut s.leaf);
        s.kth.clear();

        for (j, q) in (lo..hi).zip(&self.pts[lo..hi]) {
            // Keys `(distance bits, tree position)` of the candidates within r2: squared
            // distances are >= +0, so the bit pattern orders like the value, and one u64
            // compare is (distance, position).
            let m = s.leaf.keys_within(q, r2, &mut s.dist, &mut s.keys);
            s.out_idx.clear();
            s.out_d2.clear();
            s.out_tree.clear();
            if m >= k {
                // k points within r2 of q: the true k-th distance is <= r2, and every
                // point that close to q is within r2 of the leaf box, so a candidate.
                s.kth.push(select_k(&mut s.keys[..m], k, &mut s.tmp));
                emit_keys(
                    &self.perm,
                    &s.keys[..k],
                    full,
                    &mut s.out_tree,
                    &mut s.out_idx,
                    &mut s.out_d2,
                );
            } else if let Some(m) = self.ball_keys(q, k, s) {
                s.kth.push(select_k(&mut s.keys[..m], k, &mut s.tmp));
                emit_keys(
                    &self.perm,
                    &s.keys[..k],
                    full,
                    &mut s.out_tree,
                    &mut s.out_idx,
                    &mut s.out_d2,
                );
            } else {
                self.query(q, j, &mut s.best);
                s.kth.push(s.best.worst);
                s.out_idx.extend(
                    s.best.idx[..s.best.len]
                        .iter()
                        .map(|&t| self.perm[t as usize]),
                );
                s.out_d2.extend_from_slice(&s.best.d2[..s.best.len]);
                s.out_tree.extend_from_slice(&s.best.idx[..s.best.len]);
            }
            emit(j, &s.out_idx, &s.out_d2, &s.out_tree);
        }
        // Next radius: covers 80 % of this leaf's queries, with a margin.
        s.kth.sort_unstable_by(f32::total_cmp);
        s.next_r2 = s.kth[(s.kth.len() * 4) / 5] * 1.2;
    }

    /// The fallback for a query `q` of the current leaf with fewer than `k` candidates
    /// within the leaf radius: the k-th smallest candidate distance bounds q's true
    /// k-th distance, so every true neighbour lies in that ball. Gathers the ball
    /// (radius inflated by 1e-5 against rounding in the gather's pruning sums) and
    /// writes the keys within the bound to `s.keys`; returns their number, or `None`
    /// when the leaf has fewer than `k` candidates (or, defensively, the ball fewer
    /// than `k` keys), for the plain tree search.
    fn ball_keys(&self, q: &[f32; 3], k: usize, s: &mut Scratch) -> Option<usize> {
        if s.leaf.len() < k {
            return None;
        }
        s.leaf.distances(q, &mut s.dist);
        let bound = *s.dist.select_nth_unstable_by(k - 1, f32::total_cmp).1;
        s.ball.clear();
        let mut off = [0f32; 3];
        let n = self.pts.len();
        let reach = bound * (1.0 + 1e-5);
        self.gather(0, 0, n, 0, q, q, 0.0, &mut off, reach, &mut s.ball);
        let m = s.ball.keys_within(q, bound, &mut s.dist, &mut s.keys);
        (m >= k).then_some(m)
    }

    /// Collects (SoA) every point within squared distance `r2` of the box `[blo, bhi]`.
    #[allow(clippy::too_many_arguments)]
    fn gather(
        &self,
        node: usize,
        lo: usize,
        hi: usize,
        level: u32,
        blo: &[f32; 3],
        bhi: &[f32; 3],
        rd: f32,
        off: &mut [f32; 3],
        r2: f32,
        s: &mut Cands,
    ) {
        if level == self.depth {
            // The leaf's own bounding box is far tighter than its cell (points lie on
            // surfaces): skip the leaf when even that is out of reach.
            let [llo, lhi] = &self.leaf_box[node + 1 - (1usize << self.depth)];
            let g = |a: usize| (llo[a] - bhi[a]).max(blo[a] - lhi[a]).max(0.0);
            let (gx, gy, gz) = (g(0), g(1), g(2));
            if gx * gx + gy * gy + gz * gz <= r2 {
                s.push_within(&self.pts[lo..hi], lo, blo, bhi, r2);
            }
            return;
        }
        let a = self.axis[node] as usize;
        let sv = self.split[node];
        let mid = lo + (hi - lo) / 2;
        let old = off[a];
        // Left child: x_a <= sv; right child: x_a >= sv. Gaps only grow as regions shrink.
        let gl = (blo[a] - sv).max(0.0).max(old);
        let rl = rd - old * old + gl * gl;
        if rl <= r2 {
            off[a] = gl;
            self.gather(2 * node + 1, lo, mid, level + 1, blo, bhi, rl, off, r2, s);
            off[a] = old;
        }
        let gr = (sv - bhi[a]).max(0.0).max(old);
        let rr = rd - old * old + gr * gr;
        if rr <= r2 {
            off[a] = gr;
            self.gather(2 * node + 2, mid, hi, level + 1, blo, bhi, rr, off, r2, s);
            off[a] = old;
        }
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
            if best.better(d, (w0 + j) as u32) {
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
                if best.better(d, t as u32) && (t < seeded.0 || t >= seeded.1) {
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
        if far_rd <= best.worst {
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

/// Candidate points (SoA): coordinates and tree positions.
#[derive(Default)]
struct Cands {
    /// Buffers, valid up to `n` (their length is the capacity in use).
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    i: Vec<u32>,
    n: usize,
}

impl Cands {
    fn clear(&mut self) {
        self.n = 0;
    }

    fn len(&self) -> usize {
        self.n
    }

    /// Tree positions of the candidates.
    fn positions(&self) -> &[u32] {
        &self.i[..self.n]
    }

    /// Appends the points of `pts` (tree positions from `first`) within squared
    /// distance `r2` of the box `[blo, bhi]`. Branch-free: every point is written past
    /// the end, and the length only advances over the kept ones.
    fn push_within(
        &mut self,
        pts: &[[f32; 3]],
        first: usize,
        blo: &[f32; 3],
        bhi: &[f32; 3],
        r2: f32,
    ) {
        let cap = self.n + pts.len();
        if cap > self.i.len() {
            let grow = cap.max(2 * self.i.len()).max(256);
            self.x.resize(grow, 0.0);
            self.y.resize(grow, 0.0);
            self.z.resize(grow, 0.0);
            self.i.resize(grow, 0);
        }
        let (x, y, z, i) = (
            &mut self.x[..cap],
            &mut self.y[..cap],
            &mut self.z[..cap],
            &mut self.i[..cap],
        );
        let mut m = self.n;
        for (t, p) in (first..).zip(pts) {
            let g = |a: usize| (blo[a] - p[a]).max(p[a] - bhi[a]).max(0.0);
            let (gx, gy, gz) = (g(0), g(1), g(2));
            x[m] = p[0];
            y[m] = p[1];
            z[m] = p[2];
            i[m] = t as u32;
            m += (gx * gx + gy * gy + gz * gz <= r2) as usize;
        }
        self.n = m;
    }

    /// Squared distance from `q` to every candidate, into `out` (a loop the compiler
    /// vectorises).
    fn distances(&self, q: &[f32; 3], out: &mut Vec<f32>) {
        let n = self.n;
        out.clear();
        out.extend(
            self.x[..n]
                .iter()
                .zip(&self.y[..n])
                .zip(&self.z[..n])
                .map(|((x, y), z)| {
                    let (dx, dy, dz) = (x - q[0], y - q[1], z - q[2]);
                    dx * dx + dy * dy + dz * dz
                }),
        );
    }
}

impl Cands {
    /// Keys `(distance bits << 32 | position)` of the candidates within squared
    /// distance `r2` of `q`, in candidate order, at the front of `keys`; returns their
    /// number. `dist` is scratch space. Uses AVX-512 when the CPU has it (the same
    /// IEEE operations, no FMA: the same keys).
    fn keys_within(
        &self,
        q: &[f32; 3],
        r2: f32,
        dist: &mut Vec<f32>,
        keys: &mut Vec<u64>,
    ) -> usize {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f") {
            let n = self.n;
            if keys.len() < n + 16 {
                keys.resize(n + 16, 0);
            }
            // SAFETY: the CPU supports AVX-512F (checked just above); `keys` has room
            // for a full vector past any count.
            return unsafe {
                keys_within_avx512(
                    &self.x[..n],
                    &self.y[..n],
                    &self.z[..n],
                    &self.i[..n],
                    q,
                    r2,
                    keys,
                )
            };
        }
        self.distances(q, dist);
        filter_keys(dist, self.positions(), r2, keys)
    }
}

/// [`Cands::keys_within`] with AVX-512F: 16 distances per step, the kept keys packed
/// with a register compress (fast on every AVX-512 CPU, unlike a compress to memory).
/// `keys.len()` must be at least `x.len() + 16`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn keys_within_avx512(
    x: &[f32],
    y: &[f32],
    z: &[f32],
    pos: &[u32],
    q: &[f32; 3],
    r2: f32,
    keys: &mut [u64],
) -> usize {
    use std::arch::x86_64::*;
    let n = x.len();
    debug_assert!(y.len() == n && z.len() == n && pos.len() == n && keys.len() >= n + 16);
    let (qx, qy, qz, rv) = (
        _mm512_set1_ps(q[0]),
        _mm512_set1_ps(q[1]),
        _mm512_set1_ps(q[2]),
        _mm512_set1_ps(r2),
    );
    let out = keys.as_mut_ptr();
    let (mut m, mut j) = (0usize, 0usize);
    while j + 16 <= n {
        // SAFETY (loads): j + 16 <= n for all four slices; (stores): m <= j, and
        // keys.len() >= n + 16 >= m + 8.
        let dx = _mm512_sub_ps(_mm512_loadu_ps(x.as_ptr().add(j)), qx);
        let dy = _mm512_sub_ps(_mm512_loadu_ps(y.as_ptr().add(j)), qy);
        let dz = _mm512_sub_ps(_mm512_loadu_ps(z.as_ptr().add(j)), qz);
        let d = _mm512_add_ps(
            _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)),
            _mm512_mul_ps(dz, dz),
        );
        let mask = _mm512_cmp_ps_mask::<_CMP_LE_OQ>(d, rv);
        let db = _mm512_castps_si512(d);
        let p = _mm512_loadu_si512(pos.as_ptr().add(j) as *const __m512i);
        let key = |dh: __m256i, ph: __m256i| {
            _mm512_or_si512(
                _mm512_slli_epi64::<32>(_mm512_cvtepu32_epi64(dh)),
                _mm512_cvtepu32_epi64(ph),
            )
        };
        let lo = key(_mm512_castsi512_si256(db), _mm512_castsi512_si256(p));
        let hi = key(
            _mm512_extracti64x4_epi64::<1>(db),
            _mm512_extracti64x4_epi64::<1>(p),
        );
        let (mlo, mhi) = ((mask & 0xff) as u8, (mask >> 8) as u8);
        _mm512_storeu_si512(
            out.add(m) as *mut __m512i,
            _mm512_maskz_compress_epi64(mlo, lo),
        );
        m += mlo.count_ones() as usize;
        _mm512_storeu_si512(
            out.add(m) as *mut __m512i,
            _mm512_maskz_compress_epi64(mhi, hi),
        );
        m += mhi.count_ones() as usize;
        j += 16;
    }
    for t in j..n {
        let (dx, dy, dz) = (x[t] - q[0], y[t] - q[1], z[t] - q[2]);
        let d = dx * dx + dy * dy + dz * dz;
        keys[m] = ((d.to_bits() as u64) << 32) | pos[t] as u64;
        m += (d <= r2) as usize;
    }
    m
}

/// Keys `(distance bits << 32 | position)` of the entries with `dist <= r2`, written to
/// the front of `keys`; returns their number.
fn filter_keys(dist: &[f32], pos: &[u32], r2: f32, keys: &mut Vec<u64>) -> usize {
    if keys.len() < dist.len() {
        keys.resize(dist.len(), 0);
    }
    let out = &mut keys[..dist.len()];
    let mut m = 0;
    for (&d, &i) in dist.iter().zip(pos) {
        out[m] = ((d.to_bits() as u64) << 32) | i as u64;
        m += (d <= r2) as usize;
    }
    m
}

/// Appends the row of `keys` `(distance bits, tree position)`: tree positions and, if
/// `full`, original indices (through `perm`) and squared distances.
fn emit_keys(
    perm: &[u32],
    keys: &[u64],
    full: bool,
    tree: &mut Vec<u32>,
    idx: &mut Vec<u32>,
    d2: &mut Vec<f32>,
) {
    tree.extend(keys.iter().map(|&key| key as u32));
    if full {
        idx.extend(keys.iter().map(|&key| perm[key as u32 as usize]));
        d2.extend(keys.iter().map(|&key| f32::from_bits((key >> 32) as u32)));
    }
}

/// Moves the `k` smallest keys to the front of `keys` (`k <= keys.len()`) and returns
/// the largest of them as a squared distance. `tmp` is scratch space.
/// The keys must be distinct (they are: each holds a tree position).
fn select_k(keys: &mut [u64], k: usize, tmp: &mut Vec<u64>) -> f32 {
    debug_assert!(k >= 1 && k <= keys.len());
    if tmp.len() < keys.len() {
        tmp.resize(keys.len(), 0);
    }
    // Quickselect with median-of-3 pivots, down to ranges of two. The partition is
    // branch-free and out of place: smaller keys are compacted at the front of the
    // range (behind the read cursor), the others go to `tmp`, so no load waits on a
    // store of the previous step.
    let (mut lo, mut hi) = (0, keys.len());
    while lo < k && k < hi && hi - lo > 2 {
        let mid = lo + (hi - lo) / 2;
        let (a, b, c) = (keys[lo], keys[mid], keys[hi - 1]);
        let pivot = a.max(b).min(a.min(b).max(c));
        // Distinct keys and a median of three: at least one key on each side, so the
        // range shrinks.
        let r = &mut keys[lo..hi];
        let t = &mut tmp[..r.len()];
        let (mut ns, mut nl) = (0, 0);
        for j in 0..r.len() {
            let x = r[j];
            let small = x < pivot;
            r[ns] = x;
            t[nl] = x;
            ns += small as usize;
            nl += (!small) as usize;
        }
        let p = lo + ns;
        if p > k {
            hi = p;
        } else {
            // Continue among the larger keys: put them back after the smaller ones.
            keys[p..hi].copy_from_slice(&tmp[..nl]);
            lo = p;
        }
    }
    if lo < k && k < hi && hi - lo == 2 && keys[lo] > keys[lo + 1] {
        keys.swap(lo, lo + 1);
    }
    let worst = keys[..k].iter().fold(0u64, |m, &x| m.max(x));
    f32::from_bits((worst >> 32) as u32)
}

/// Per-thread buffers of the leaf-batch kNN.
struct Scratch {
    window: Vec<f32>,
    dist: Vec<f32>,
    kth: Vec<f32>,
    next_r2: f32,
    /// The leaf's candidates.
    leaf: Cands,
    /// A fallback query's ball.
    ball: Cands,
    keys: Vec<u64>,
    tmp: Vec<u64>,
    out_idx: Vec<u32>,
    out_d2: Vec<f32>,
    out_tree: Vec<u32>,
    best: Best,
}

impl Scratch {
    fn new(k: usize) -> Scratch {
        Scratch {
            window: Vec::new(),
            dist: Vec::new(),
            kth: Vec::new(),
            next_r2: f32::INFINITY,
            leaf: Cands::default(),
            ball: Cands::default(),
            keys: Vec::new(),
            tmp: Vec::new(),
            out_idx: Vec::with_capacity(k),
            out_d2: Vec::with_capacity(k),
            out_tree: Vec::with_capacity(k),
            best: Best::new(k),
        }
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

    /// Whether `(d, i)` beats the worst kept pair in the (distance, position) order.
    #[inline]
    fn better(&self, d: f32, i: u32) -> bool {
        d < self.worst || (d == self.worst && self.len == self.k && i < self.idx[0])
    }

    /// Inserts `(d, i)`; the caller checked [`Best::better`]. Ordered by (distance,
    /// position), so the kept set is unique whatever the visiting order.
    #[inline]
    fn insert(&mut self, d: f32, i: u32) {
        let gt = |d1: f32, i1: u32, d2: f32, i2: u32| d1 > d2 || (d1 == d2 && i1 > i2);
        let (d2, idx) = (&mut self.d2[..self.k], &mut self.idx[..self.k]);
        if self.len < self.k {
            // Sift up.
            let mut c = self.len;
            self.len += 1;
            while c > 0 {
                let p = (c - 1) / 2;
                if !gt(d, i, d2[p], idx[p]) {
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
                let m = if r < n && gt(d2[r], idx[r], d2[l], idx[l]) {
                    r
                } else {
                    l
                };
                if !gt(d2[m], idx[m], d, i) {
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
    #[cfg(test)]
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
    use proptest::prelude::*;

    /// Brute force: the k smallest (squared distance, tree position) per point, listed
    /// by (distance, original index), in original point order.
    fn brute_rows(t: &AllKnn, k: usize) -> (Vec<u32>, Vec<f32>) {
        let n = t.pts.len();
        let mut rows: Vec<(Vec<u32>, Vec<f32>)> = vec![(Vec::new(), Vec::new()); n];
        for (j, q) in t.pts.iter().enumerate() {
            let mut all: Vec<(f32, u32)> = t
                .pts
                .iter()
                .enumerate()
                .map(|(i, p)| (dist2(p, q), i as u32))
                .collect();
            // Selected by (distance, tree position), listed by (distance, index).
            all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut row: Vec<(f32, u32)> = all[..k]
                .iter()
                .map(|x| (x.0, t.perm[x.1 as usize]))
                .collect();
            row.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            rows[t.perm[j] as usize] = (
                row.iter().map(|x| x.1).collect(),
                row.iter().map(|x| x.0).collect(),
            );
        }
        let idx = rows.iter().flat_map(|r| r.0.clone()).collect();
        let d2 = rows.iter().flat_map(|r| r.1.clone()).collect();
        (idx, d2)
    }

    fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
        /// Every row (leaf batch, ball fallback or tree-search fallback) is exactly the
        /// brute-force k nearest by (distance, tree position), for 1 or 3 threads: dense
        /// patches with duplicates, isolated strays and far clusters exercise all paths.
        #[test]
        fn rows_match_brute_force(
            patch in proptest::collection::vec((0i32..40, 0i32..40, -2i32..3), 20..1500),
            strays in proptest::collection::vec((-50.0f32..50.0, -50.0f32..50.0, -5.0f32..5.0), 0..40),
            k in 1usize..33,
        ) {
            let mut pts: Vec<[f32; 3]> = patch.iter()
                .map(|&(x, y, z)| [x as f32 * 0.01, y as f32 * 0.01, z as f32 * 0.002])
                .collect();
            pts.extend(strays.iter().map(|&(x, y, z)| [x, y, z]));
            let k = k.min(pts.len());
            let t = AllKnn::build(&pts);
            let want = brute_rows(&t, k);
            let one = in_pool(1, || t.rows(k));
            let three = in_pool(3, || t.rows(k));
            prop_assert!(one == want, "rows differ from brute force (k {})", k);
            prop_assert!(three == one);
            // map_tree hands the same neighbour sets (as tree positions).
            let sets: Vec<[u64; 2]> = in_pool(3, || t.map_tree(k, |i, nb, tree| {
                let mut s: Vec<u32> = nb.iter().map(|&j| t.perm[j as usize]).collect();
                s.sort_unstable();
                let h = s.iter().fold(0u64, |h, &x| h.wrapping_mul(1_000_003).wrapping_add(x as u64));
                [i as u64, h ^ (tree.len() as u64) << 48]
            }));
            for (i, sv) in sets.iter().enumerate() {
                let mut s: Vec<u32> = want.0[i * k..(i + 1) * k].to_vec();
                s.sort_unstable();
                let h = s.iter().fold(0u64, |h, &x| h.wrapping_mul(1_000_003).wrapping_add(x as u64));
                prop_assert_eq!(*sv, [i as u64, h ^ (pts.len() as u64) << 48]);
            }
        }
    }

    /// Both filter paths (the scalar one, and AVX-512F when this CPU has it) and the
    /// dispatching `keys_within` write exactly the keys of a brute-force oracle over
    /// the raw points (squared distance by [`dist2`], `<= r2`, candidate order),
    /// including a radius of 0 that keeps only the exact duplicates of the query.
    #[test]
    fn vector_filter_equals_scalar_filter() {
        let mut c = Cands::default();
        let pts: Vec<[f32; 3]> = (0..1000u32)
            .map(|i| {
                let h = i.wrapping_mul(2_654_435_761);
                [
                    (h % 1000) as f32 * 1e-3,
                    ((h >> 10) % 1000) as f32 * 1e-3,
                    (i % 7) as f32 * 0.01,
                ]
            })
            .collect();
        let first = 5;
        let mut checked = 0;
        for len in [0usize, 1, 15, 16, 17, 33, 500, 1000] {
            c.clear();
            c.push_within(&pts[..len], first, &[0.0; 3], &[0.0; 3], f32::INFINITY);
            assert_eq!(c.len(), len);
            for (q, r2) in [
                ([0.5, 0.5, 0.0], 0.05f32),
                ([0.1, 0.9, 0.03], 0.3),
                ([2.0, 2.0, 2.0], 0.0),
                (pts[0], 0.0),
                (pts[20], 0.0),
            ] {
                let want: Vec<u64> = pts[..len]
                    .iter()
                    .enumerate()
                    .filter_map(|(t, p)| {
                        let d = dist2(p, &q);
                        (d <= r2).then(|| ((d.to_bits() as u64) << 32) | (first + t) as u64)
                    })
                    .collect();
                checked += want.len();
                let (mut d, mut keys) = (Vec::new(), Vec::new());
                let m = c.keys_within(&q, r2, &mut d, &mut keys);
                assert_eq!(keys[..m], want[..], "dispatched, len {len} q {q:?} r2 {r2}");
                c.distances(&q, &mut d);
                let m = filter_keys(&d, c.positions(), r2, &mut keys);
                assert_eq!(keys[..m], want[..], "scalar, len {len} q {q:?} r2 {r2}");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx512f") {
                    keys.resize(len + 16, 0);
                    // SAFETY: AVX-512F is present (checked); `keys` has len + 16 slots.
                    let m = unsafe {
                        keys_within_avx512(
                            &c.x[..len],
                            &c.y[..len],
                            &c.z[..len],
                            &c.i[..len],
                            &q,
                            r2,
                            &mut keys,
                        )
                    };
                    assert_eq!(keys[..m], want[..], "avx512, len {len} q {q:?} r2 {r2}");
                }
            }
        }
        // The oracle is not empty: the radius-0 queries keep their duplicates.
        assert!(checked > 500, "{checked} keys checked");
        #[cfg(target_arch = "x86_64")]
        eprintln!(
            "avx512f: {} ({checked} keys checked)",
            std::arch::is_x86_feature_detected!("avx512f")
        );
    }

    #[test]
    fn select_k_moves_the_k_smallest_to_the_front() {
        for n in [1usize, 2, 5, 16, 17, 40, 300] {
            for k in [1, n / 2, n].into_iter().filter(|&k| k >= 1) {
                let mut v: Vec<u64> = (0..n as u64).map(|i| (i * 7919 % 10007) << 8 | i).collect();
                let mut want = v.clone();
                want.sort_unstable();
                let worst = select_k(&mut v, k, &mut Vec::new());
                let mut front = v[..k].to_vec();
                front.sort_unstable();
                assert_eq!(front, want[..k]);
                assert_eq!(worst, f32::from_bits((want[k - 1] >> 32) as u32));
            }
        }
    }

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
        pts.extend_from_within(..40); // duplicates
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
