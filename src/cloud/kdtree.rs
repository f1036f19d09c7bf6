//! A 3D KD-tree over a cloud's points (kiddo), for kNN and radius queries.
//!
//! Distances are squared Euclidean, metres². Items are indices into the slice the tree
//! was built from. Queries are exact; ties at the k-th distance are broken by the tree's
//! (deterministic) traversal order.

use crate::math::Point3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;
use std::num::NonZeroUsize;

/// An immutable KD-tree over points; items are point indices.
pub struct KdTree {
    tree: Option<ImmutableKdTree<f32, 3>>,
    points: Vec<[f32; 3]>,
}

/// The k nearest neighbours of every point of a cloud, flat: row `i` holds the
/// `k` neighbours of point `i` (itself included, at distance 0), nearest first.
#[derive(Debug, Clone, PartialEq)]
pub struct Neighbours {
    /// Neighbours per point: `min(k asked, number of points)`.
    pub k: usize,
    /// `k` point indices per point, row-major.
    pub indices: Vec<u32>,
    /// `k` squared distances per point, metres², row-major, ascending per row.
    pub dist2: Vec<f32>,
}

impl Neighbours {
    /// Number of query points (rows).
    pub fn len(&self) -> usize {
        if self.k == 0 {
            0
        } else {
            self.indices.len() / self.k
        }
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Neighbour indices of point `i`, nearest first.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[i * self.k..(i + 1) * self.k]
    }

    /// Squared distances of point `i`'s neighbours, metres², ascending.
    pub fn dist2_of(&self, i: usize) -> &[f32] {
        &self.dist2[i * self.k..(i + 1) * self.k]
    }
}

impl KdTree {
    /// Builds the tree over `points` (O(n log n); an empty slice gives an empty tree).
    pub fn build(points: &[Point3]) -> Self {
        let points: Vec<[f32; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
        // Item indices are u32: clouds beyond 4G points are out of scope.
        let tree = if points.is_empty() {
            None
        } else {
            ImmutableKdTree::new_from_slice(&points).ok()
        };
        KdTree { tree, points }
    }

    /// Number of points in the tree.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the tree holds no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The `k` nearest points to `p` as `(index, squared distance)`, nearest first
    /// (fewer when the tree holds fewer than `k` points).
    pub fn knn(&self, p: &Point3, k: usize) -> Vec<(usize, f32)> {
        let (Some(tree), Some(k)) = (&self.tree, NonZeroUsize::new(k)) else {
            return Vec::new();
        };
        tree.query(&[p.x, p.y, p.z])
            .nearest_n::<SquaredEuclidean<f32>>(k)
            .execute()
            .into_iter()
            .map(|r| (r.item as usize, r.distance))
            .collect()
    }

    /// All points within `radius` metres of `p` (inclusive) as `(index, squared distance)`,
    /// nearest first.
    pub fn within(&self, p: &Point3, radius: f32) -> Vec<(usize, f32)> {
        let Some(tree) = &self.tree else {
            return Vec::new();
        };
        if radius.is_nan() || radius < 0.0 {
            return Vec::new();
        }
        tree.query(&[p.x, p.y, p.z])
            .within::<SquaredEuclidean<f32>>(radius * radius)
            .execute()
            .into_iter()
            .map(|r| (r.item as usize, r.distance))
            .collect()
    }

    /// The nearest point to `p` as `(index, squared distance)`; `None` for an empty tree.
    pub fn nearest(&self, p: &Point3) -> Option<(usize, f32)> {
        let tree = self.tree.as_ref()?;
        let r = tree
            .query(&[p.x, p.y, p.z])
            .nearest_one::<SquaredEuclidean<f32>>()
            .execute();
        Some((r.item as usize, r.distance))
    }

    /// The `k` nearest neighbours of every point the tree was built from, in parallel.
    ///
    /// Each row is one independent exact query, so the result does not depend on the
    /// thread count. Queries run in spatial (Morton) order for cache locality.
    pub fn knn_all(&self, k: usize) -> Neighbours {
        let n = self.points.len();
        let k = k.min(n);
        let (Some(tree), Some(kk)) = (&self.tree, NonZeroUsize::new(k)) else {
            return Neighbours {
                k,
                indices: Vec::new(),
                dist2: Vec::new(),
            };
        };
        let order = morton_order(&self.points);
        let mut indices = vec![0u32; n * k];
        let mut dist2 = vec![0f32; n * k];
        let idx_ptr = SendPtr(indices.as_mut_ptr());
        let d2_ptr = SendPtr(dist2.as_mut_ptr());
        order.par_chunks(1024).for_each(|chunk| {
            let (ip, dp) = (&idx_ptr, &d2_ptr);
            for &pi in chunk {
                let res = tree
                    .query(&self.points[pi as usize])
                    .nearest_n::<SquaredEuclidean<f32>>(kk)
                    .execute();
                let row = pi as usize * k;
                for (j, item) in res.iter().take(k).enumerate() {
                    // SAFETY: `order` is a permutation, so each row `pi` is written by
                    // exactly one task, and `row + j < n * k`.
                    unsafe {
                        *ip.0.add(row + j) = item.item;
                        *dp.0.add(row + j) = item.distance;
                    }
                }
            }
        });
        Neighbours { k, indices, dist2 }
    }
}

impl KdTree {
    /// Runs `f(i, neighbour indices, squared distances)` on the `k` nearest neighbours
    /// of every point `i` the tree was built from (itself included, nearest first), in
    /// parallel, and returns the results in point order.
    ///
    /// Avoids storing all `n * k` neighbours when only a per-point summary is needed
    /// (a normal, a mean distance). Deterministic for any thread count.
    pub fn map_knn<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(usize, &[u32], &[f32]) -> T + Sync,
    {
        let n = self.points.len();
        let k = k.min(n);
        let (Some(tree), Some(kk)) = (&self.tree, NonZeroUsize::new(k)) else {
            return (0..n).map(|i| f(i, &[], &[])).collect();
        };
        let order = morton_order(&self.points);
        let in_order: Vec<T> = order
            .par_iter()
            .with_min_len(256)
            .map_init(
                || (Vec::with_capacity(k), Vec::with_capacity(k)),
                |(idx, d2): &mut (Vec<u32>, Vec<f32>), &pi| {
                    let res = tree
                        .query(&self.points[pi as usize])
                        .nearest_n::<SquaredEuclidean<f32>>(kk)
                        .execute();
                    idx.clear();
                    d2.clear();
                    for item in &res {
                        idx.push(item.item);
                        d2.push(item.distance);
                    }
                    f(pi as usize, idx, d2)
                },
            )
            .collect();
        let mut rank = vec![0u32; n];
        for (r, &pi) in order.iter().enumerate() {
            rank[pi as usize] = r as u32;
        }
        rank.par_iter().map(|&r| in_order[r as usize]).collect()
    }
}

/// A raw pointer that may cross threads (writes are to disjoint rows).
struct SendPtr<T>(*mut T);
unsafe impl<T> Sync for SendPtr<T> {}
unsafe impl<T> Send for SendPtr<T> {}

/// Point indices sorted by a 30-bit Morton code over the bounding box (ties by index).
pub(crate) fn morton_order(points: &[[f32; 3]]) -> Vec<u32> {
    let (lo, hi) = points
        .par_iter()
        .fold(
            || ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
            |(mut lo, mut hi), p| {
                for a in 0..3 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
                (lo, hi)
            },
        )
        .reduce(
            || ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
            |(l1, h1), (l2, h2)| {
                (
                    [l1[0].min(l2[0]), l1[1].min(l2[1]), l1[2].min(l2[2])],
                    [h1[0].max(h2[0]), h1[1].max(h2[1]), h1[2].max(h2[2])],
                )
            },
        );
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0f32, f32::max);
    let scale = if extent > 0.0 { 1023.0 / extent } else { 0.0 };
    let mut keyed: Vec<u64> = points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let q = |a: usize| ((p[a] - lo[a]) * scale).clamp(0.0, 1023.0) as u32;
            let code = spread10(q(0)) | (spread10(q(1)) << 1) | (spread10(q(2)) << 2);
            ((code as u64) << 32) | i as u64
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|k| k as u32).collect()
}

/// Spreads the low 10 bits of `x` so there are two zero bits between each.
fn spread10(x: u32) -> u32 {
    let mut x = x & 0x3ff;
    x = (x | (x << 16)) & 0x0300_00ff;
    x = (x | (x << 8)) & 0x0300_f00f;
    x = (x | (x << 4)) & 0x030c_30c3;
    x = (x | (x << 2)) & 0x0924_9249;
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_tree_answers_nothing() {
        let t = KdTree::build(&[]);
        assert!(t.is_empty());
        assert!(t.knn(&Point3::origin(), 3).is_empty());
        assert!(t.within(&Point3::origin(), 1.0).is_empty());
        assert!(t.nearest(&Point3::origin()).is_none());
        assert!(t.knn_all(5).is_empty());
    }

    #[test]
    fn knn_all_rows_belong_to_their_points() {
        let pts: Vec<Point3> = (0..50).map(|i| Point3::new(i as f32, 0.0, 0.0)).collect();
        let t = KdTree::build(&pts);
        let nb = t.knn_all(3);
        assert_eq!(nb.len(), 50);
        for i in 0..50 {
            assert_eq!(nb.of(i)[0] as usize, i);
            assert_eq!(nb.dist2_of(i)[0], 0.0);
            assert_eq!(nb.dist2_of(i)[1], 1.0);
        }
        // More neighbours than points: clamps to n.
        let few = KdTree::build(&pts[..2]).knn_all(5);
        assert_eq!(few.k, 2);
    }

    #[test]
    fn spread_interleaves() {
        assert_eq!(spread10(0b11), 0b1001);
        assert_eq!(spread10(0x3ff).count_ones(), 10);
    }
}
