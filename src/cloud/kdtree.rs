//! A 3D KD-tree over a cloud's points (kiddo), for kNN and radius queries.

use crate::math::Point3;

/// An immutable KD-tree over points; items are point indices.
pub struct KdTree {
    _private: (),
}

impl KdTree {
    /// Builds the tree over `points`.
    pub fn build(points: &[Point3]) -> Self {
        let _ = points;
        unimplemented!("cloud::kdtree::KdTree::build")
    }
}
