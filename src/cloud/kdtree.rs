//! A 3D KD-tree over a cloud's points (kiddo), for kNN and radius queries.
//!
//! Distances are squared Euclidean, metres². Items are indices into the slice the tree
//! was built from. Queries are exact; ties at the k-th distance are broken by the tree's
//! (deterministic) traversal order.

use crate::math::Point3;
use all_knn::AllKnn;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::num::NonZeroUsize;
use std::sync::OnceLock;

mod all_knn;

/// An immutable KD-tree over points; items are point indices.
pub struct KdTree {
    tree: Option<ImmutableKdTree<f32, 3>>,
    points: Vec<[f32; 3]>,
    /// The batch (all-points) kNN tree, built on first use.
    batch: OnceLock<AllKnn>,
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
        self.indices.len().checked_div(self.k).unwrap_or(0)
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
        KdTree {
            tree,
            points,
            batch: OnceLock::new(),
        }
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
    /// Each row is an independent exact query, so the result does not depend on the
    /// thread count. Uses a batch tree built on first use (see `all_knn`).
    pub fn knn_all(&self, k: usize) -> Neighbours {
        let n = self.points.len();
        let k = k.min(n);
        if k == 0 {
            return Neighbours {
                k,
                indices: Vec::new(),
                dist2: Vec::new(),
            };
        }
        let (indices, dist2) = self.batch().rows(k);
        Neighbours { k, indices, dist2 }
    }

    /// Runs `f(i, neighbour indices, squared distances)` on the `k` nearest neighbours
    /// of every point `i` the tree was built from (itself or a duplicate included; in no
    /// particular order), in parallel, and returns the results in point order.
    ///
    /// Avoids storing all `n * k` neighbours when only a per-point summary is needed
    /// (a normal, a mean distance). Deterministic for any thread count.
    pub fn map_knn<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(usize, &[u32], &[f32]) -> T + Sync,
    {
        map_knn(&self.points, k, f, Some(self.batch()))
    }

    fn batch(&self) -> &AllKnn {
        self.batch.get_or_init(|| AllKnn::build(&self.points))
    }
}

/// [`KdTree::map_knn`] without building the kiddo tree (for normals and outliers).
pub(crate) fn map_knn_points<T, F>(points: &[Point3], k: usize, f: F) -> Vec<T>
where
    T: Copy + Send + Sync,
    F: Fn(usize, &[u32], &[f32]) -> T + Sync,
{
    let pts: Vec<[f32; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
    map_knn(&pts, k, f, None)
}

/// `f(original index, neighbour tree positions, points in tree order)` for every point
/// (its k nearest neighbours, exact), results in original point order. For callers that
/// need neighbour coordinates only: they are read from the spatially ordered copy.
pub(crate) fn map_knn_coords<T, F>(points: &[Point3], k: usize, f: F) -> Vec<T>
where
    T: Copy + Send + Sync,
    F: Fn(usize, &[u32], &[[f32; 3]]) -> T + Sync,
{
    let pts: Vec<[f32; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let k = k.min(points.len());
    if k == 0 {
        return (0..points.len()).map(|i| f(i, &[], &pts)).collect();
    }
    AllKnn::build(&pts).map_tree(k, f)
}

fn map_knn<T, F>(points: &[[f32; 3]], k: usize, f: F, batch: Option<&AllKnn>) -> Vec<T>
where
    T: Copy + Send + Sync,
    F: Fn(usize, &[u32], &[f32]) -> T + Sync,
{
    let k = k.min(points.len());
    if k == 0 {
        return (0..points.len()).map(|i| f(i, &[], &[])).collect();
    }
    match batch {
        Some(b) => b.map(k, f),
        None => AllKnn::build(points).map(k, f),
    }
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
}
