//! The object box (bottom-centre, yaw, size) and its 2D/3D geometry: corners,
//! footprint samples, and the separating-axis overlap tests used by the voxel checks
//! and by conflict resolution.

use crate::math::{Point2, Point3, Vector3};

/// An object's box: bottom-face centre, yaw about z, and size (w along local x,
/// d along local y = front, h along z), canonical frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedBox {
    /// Centre of the bottom face.
    pub bottom_center: Point3,
    /// Yaw about +z, radians.
    pub yaw: f32,
    /// (w, d, h), metres.
    pub size: Vector3,
}

impl OrientedBox {
    /// A box of `size` resting at `bottom_center`, turned by `yaw`.
    pub fn new(bottom_center: Point3, yaw: f32, size: Vector3) -> Self {
        OrientedBox {
            bottom_center,
            yaw,
            size,
        }
    }

    /// Local x (width) and y (depth, the front) axes in the canonical xy plane.
    #[inline]
    pub fn axes(&self) -> ([f32; 2], [f32; 2]) {
        let (s, c) = self.yaw.sin_cos();
        ([c, s], [-s, c])
    }

    /// Half extents along the local x and y axes.
    #[inline]
    pub fn half_extents(&self) -> [f32; 2] {
        [0.5 * self.size.x, 0.5 * self.size.y]
    }

    /// z of the bottom and top faces.
    #[inline]
    pub fn z_range(&self) -> (f32, f32) {
        (self.bottom_center.z, self.bottom_center.z + self.size.z)
    }

    /// The footprint's four corners (x, y), counter-clockwise.
    pub fn corners_2d(&self) -> [Point2; 4] {
        let (ax, ay) = self.axes();
        let [hx, hy] = self.half_extents();
        let c = [self.bottom_center.x, self.bottom_center.y];
        let p = |sx: f32, sy: f32| {
            Point2::new(
                c[0] + sx * hx * ax[0] + sy * hy * ay[0],
                c[1] + sx * hx * ax[1] + sy * hy * ay[1],
            )
        };
        [p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)]
    }

    /// Axis-aligned bounds (min, max) of the box.
    pub fn aabb(&self) -> (Point3, Point3) {
        let (ax, ay) = self.axes();
        let [hx, hy] = self.half_extents();
        let ex = hx * ax[0].abs() + hy * ay[0].abs();
        let ey = hx * ax[1].abs() + hy * ay[1].abs();
        let (z0, z1) = self.z_range();
        (
            Point3::new(self.bottom_center.x - ex, self.bottom_center.y - ey, z0),
            Point3::new(self.bottom_center.x + ex, self.bottom_center.y + ey, z1),
        )
    }

    /// The same box grown by `margin` on every side but the bottom (which stays on
    /// its support). A negative margin shrinks it.
    pub fn inflated(&self, margin: f32) -> Self {
        OrientedBox {
            bottom_center: self.bottom_center,
            yaw: self.yaw,
            size: Vector3::new(
                self.size.x + 2.0 * margin,
                self.size.y + 2.0 * margin,
                self.size.z + margin,
            ),
        }
    }

    /// True when `p` lies strictly inside the box.
    pub fn contains(&self, p: &Point3) -> bool {
        let (z0, z1) = self.z_range();
        if p.z <= z0 || p.z >= z1 {
            return false;
        }
        let (ax, ay) = self.axes();
        let [hx, hy] = self.half_extents();
        let d = [p.x - self.bottom_center.x, p.y - self.bottom_center.y];
        (d[0] * ax[0] + d[1] * ax[1]).abs() < hx && (d[0] * ay[0] + d[1] * ay[1]).abs() < hy
    }

    /// The footprint sampled on an `n x m` grid of sub-rectangle centres, about one
    /// sample per `spacing` metres along each side (at least 2, at most 64 per side).
    pub fn footprint_samples(&self, spacing: f32) -> Vec<Point2> {
        let mut out = Vec::new();
        self.for_each_footprint_sample(spacing, |p| {
            out.push(p);
            true
        });
        out
    }

    /// Calls `f` on each sample of [`OrientedBox::footprint_samples`] in order, until
    /// it returns false; returns the number of samples there are.
    pub fn for_each_footprint_sample(
        &self,
        spacing: f32,
        mut f: impl FnMut(Point2) -> bool,
    ) -> usize {
        let per_side = |len: f32| ((len / spacing.max(1e-4)).ceil() as usize).clamp(2, 64);
        let (n, m) = (per_side(self.size.x), per_side(self.size.y));
        let (ax, ay) = self.axes();
        for j in 0..m {
            let v = ((j as f32 + 0.5) / m as f32 - 0.5) * self.size.y;
            for i in 0..n {
                let u = ((i as f32 + 0.5) / n as f32 - 0.5) * self.size.x;
                let p = Point2::new(
                    self.bottom_center.x + u * ax[0] + v * ay[0],
                    self.bottom_center.y + u * ax[1] + v * ay[1],
                );
                if !f(p) {
                    return n * m;
                }
            }
        }
        n * m
    }

    /// True when the footprint strictly overlaps the axis-aligned rectangle
    /// `[lo, hi]` (2D separating axis test; touching edges do not overlap).
    pub fn footprint_overlaps_rect(&self, lo: [f32; 2], hi: [f32; 2]) -> bool {
        self.footprint().overlaps_rect(lo, hi)
    }

    /// The footprint with its axes computed once, for many rectangle tests.
    pub fn footprint(&self) -> Footprint {
        let (ax, ay) = self.axes();
        let [hx, hy] = self.half_extents();
        Footprint {
            c: [self.bottom_center.x, self.bottom_center.y],
            ax,
            ay,
            h: [hx, hy],
            ext: [
                hx * ax[0].abs() + hy * ay[0].abs(),
                hx * ax[1].abs() + hy * ay[1].abs(),
            ],
        }
    }

    /// True when two boxes overlap with positive volume: a 2D separating axis test on
    /// the footprints and an interval test on z. Boxes that only touch (a book resting
    /// on a book) do not overlap.
    pub fn overlaps(&self, other: &OrientedBox) -> bool {
        let (a0, a1) = self.z_range();
        let (b0, b1) = other.z_range();
        if a1 <= b0 || b1 <= a0 {
            return false;
        }
        let ca = self.corners_2d();
        let cb = other.corners_2d();
        let (ax, ay) = self.axes();
        let (bx, by) = other.axes();
        for axis in [ax, ay, bx, by] {
            let proj = |pts: &[Point2; 4]| {
                pts.iter()
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                        let d = p.x * axis[0] + p.y * axis[1];
                        (lo.min(d), hi.max(d))
                    })
            };
            let (alo, ahi) = proj(&ca);
            let (blo, bhi) = proj(&cb);
            // A small tolerance so boxes placed edge to edge count as touching.
            if ahi <= blo + 1e-6 || bhi <= alo + 1e-6 {
                return false;
            }
        }
        true
    }
}

/// A box's footprint (a rotated rectangle) ready for repeated overlap tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    c: [f32; 2],
    ax: [f32; 2],
    ay: [f32; 2],
    h: [f32; 2],
    ext: [f32; 2],
}

impl Footprint {
    /// True when it strictly overlaps the axis-aligned rectangle `[lo, hi]`.
    #[inline]
    pub fn overlaps_rect(&self, lo: [f32; 2], hi: [f32; 2]) -> bool {
        let c = self.c;
        if c[0] + self.ext[0] <= lo[0]
            || c[0] - self.ext[0] >= hi[0]
            || c[1] + self.ext[1] <= lo[1]
            || c[1] - self.ext[1] >= hi[1]
        {
            return false;
        }
        let rc = [0.5 * (lo[0] + hi[0]) - c[0], 0.5 * (lo[1] + hi[1]) - c[1]];
        let rh = [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])];
        for (axis, h) in [(self.ax, self.h[0]), (self.ay, self.h[1])] {
            let centre = rc[0] * axis[0] + rc[1] * axis[1];
            let radius = rh[0] * axis[0].abs() + rh[1] * axis[1].abs();
            if centre - radius >= h || centre + radius <= -h {
                return false;
            }
        }
        true
    }
}

/// A box's footprint corners and axes computed once, for many box-box tests
/// ([`boxes_overlap_prepared`]): the same arithmetic as [`boxes_overlap`], so the
/// same answers, without the four `sin_cos` a test otherwise costs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedBox {
    corners: [Point2; 4],
    axes: [[f32; 2]; 2],
    z: (f32, f32),
}

impl PreparedBox {
    /// The prepared form of `b`.
    pub fn new(b: &OrientedBox) -> Self {
        let (ax, ay) = b.axes();
        PreparedBox {
            corners: b.corners_2d(),
            axes: [ax, ay],
            z: b.z_range(),
        }
    }
}

/// [`boxes_overlap`] on prepared boxes (identical results).
#[inline]
pub fn boxes_overlap_prepared(a: &PreparedBox, b: &PreparedBox) -> bool {
    let ((a0, a1), (b0, b1)) = (a.z, b.z);
    if a0 >= b1 + STACK_GAP || b0 >= a1 + STACK_GAP {
        return false;
    }
    // Both over one common height range (as `boxes_overlap`'s columns).
    let (z0, z1) = (a0.min(b0), a1.max(b1));
    if z0 + (z1 - z0) <= z0 {
        return false;
    }
    let proj = |pts: &[Point2; 4], axis: [f32; 2]| {
        pts.iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                let d = p.x * axis[0] + p.y * axis[1];
                (lo.min(d), hi.max(d))
            })
    };
    for axis in [a.axes[0], a.axes[1], b.axes[0], b.axes[1]] {
        let (alo, ahi) = proj(&a.corners, axis);
        let (blo, bhi) = proj(&b.corners, axis);
        if ahi <= blo + 1e-6 || bhi <= alo + 1e-6 {
            return false;
        }
    }
    true
}

/// Vertical gap under which two object boxes whose footprints overlap conflict:
/// one would rest on or hover just over the other, metres (0.10).
pub const STACK_GAP: f32 = 0.10;

/// True when two placed objects' boxes conflict: their footprints overlap with
/// positive area and their height ranges overlap or are less than [`STACK_GAP`]
/// apart (a laptop 1 cm above a book on the floor would stand on it). For conflict
/// resolution between placed objects; scan points use [`OrientedBox::overlaps`].
pub fn boxes_overlap(a: &OrientedBox, b: &OrientedBox) -> bool {
    let ((a0, a1), (b0, b1)) = (a.z_range(), b.z_range());
    if a0 >= b1 + STACK_GAP || b0 >= a1 + STACK_GAP {
        return false;
    }
    // Both boxes over one common height range: the test is then on footprints.
    let (z0, z1) = (a0.min(b0), a1.max(b1));
    let column = |x: &OrientedBox| OrientedBox {
        bottom_center: Point3::new(x.bottom_center.x, x.bottom_center.y, z0),
        yaw: x.yaw,
        size: Vector3::new(x.size.x, x.size.y, z1 - z0),
    };
    column(a).overlaps(&column(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn bx(x: f32, y: f32, yaw: f32, w: f32, d: f32) -> OrientedBox {
        OrientedBox::new(Point3::new(x, y, 0.0), yaw, Vector3::new(w, d, 0.1))
    }

    #[test]
    fn corners_of_a_turned_box() {
        let b = bx(1.0, 2.0, std::f32::consts::FRAC_PI_2, 0.4, 0.2);
        // Width now runs along y, depth along -x.
        let (lo, hi) = b.aabb();
        assert!((lo.x - 0.9).abs() < 1e-5 && (hi.x - 1.1).abs() < 1e-5);
        assert!((lo.y - 1.8).abs() < 1e-5 && (hi.y - 2.2).abs() < 1e-5);
        assert!(b.contains(&Point3::new(1.0, 2.15, 0.05)));
        assert!(!b.contains(&Point3::new(1.15, 2.0, 0.05)));
    }

    #[test]
    fn objects_conflict_when_one_would_rest_on_the_other() {
        let a = bx(0.0, 0.0, 0.0, 0.3, 0.3); // 0.1 m high, on z = 0
        let mut over = bx(0.1, 0.0, 0.7, 0.3, 0.3);
        over.bottom_center.z = 0.11; // 1 cm above a's top
        assert!(!a.overlaps(&over), "as volumes they are apart");
        assert!(boxes_overlap(&a, &over) && boxes_overlap(&over, &a));
        over.bottom_center.z = 0.1 + STACK_GAP + 0.01; // a shelf above
        assert!(!boxes_overlap(&a, &over));
        over.bottom_center = Point3::new(0.4, 0.0, 0.11); // beside, not above
        assert!(!boxes_overlap(&a, &over));
    }

    proptest! {
        #[test]
        fn prepared_boxes_give_the_same_answers(
            x in -0.6f32..0.6, y in -0.6f32..0.6, z in -0.3f32..0.3,
            yaw_a in -3.2f32..3.2, yaw_b in -3.2f32..3.2,
            w in 0.0f32..0.8, d in 0.0f32..0.8, h in 0.0f32..0.3,
        ) {
            let a = OrientedBox::new(Point3::new(0.0, 0.0, 0.0), yaw_a, Vector3::new(0.4, 0.3, 0.1));
            let b = OrientedBox::new(Point3::new(x, y, z), yaw_b, Vector3::new(w, d, h));
            let (pa, pb) = (PreparedBox::new(&a), PreparedBox::new(&b));
            prop_assert_eq!(boxes_overlap_prepared(&pa, &pb), boxes_overlap(&a, &b));
            prop_assert_eq!(boxes_overlap_prepared(&pb, &pa), boxes_overlap(&b, &a));
        }
    }

    #[test]
    fn overlap_cases() {
        let a = bx(0.0, 0.0, 0.0, 1.0, 1.0);
        assert!(a.overlaps(&bx(0.9, 0.0, 0.0, 1.0, 1.0)));
        assert!(
            !a.overlaps(&bx(1.0, 0.0, 0.0, 1.0, 1.0)),
            "edge to edge touches"
        );
        // A diamond whose corner would reach into the square along x only if close.
        let d = std::f32::consts::FRAC_PI_4;
        assert!(!a.overlaps(&bx(1.25, 1.25, d, 0.5, 0.5)));
        assert!(a.overlaps(&bx(0.6, 0.6, d, 0.5, 0.5)));
        assert!(!a.overlaps(&bx(0.7, 0.7, d, 0.5, 0.5)));
        // Same footprint, stacked: touching in z does not overlap.
        let mut up = a;
        up.bottom_center.z = 0.1;
        assert!(!a.overlaps(&up));
        up.bottom_center.z = 0.09;
        assert!(a.overlaps(&up));
    }

    /// Brute force: do the footprints share a sample point?
    fn sampled_overlap(a: &OrientedBox, b: &OrientedBox) -> bool {
        let lift = |p: Point2| Point3::new(p.x, p.y, 0.05);
        a.footprint_samples(0.005)
            .into_iter()
            .any(|p| b.contains(&lift(p)))
    }

    proptest! {
        #[test]
        fn sat_agrees_with_sampling(
            x in -0.6f32..0.6, y in -0.6f32..0.6, yaw in 0.0f32..6.3,
            w in 0.05f32..0.6, d in 0.05f32..0.6, yaw0 in 0.0f32..6.3,
        ) {
            let a = bx(0.0, 0.0, yaw0, 0.5, 0.3);
            let b = bx(x, y, yaw, w, d);
            let sat = a.overlaps(&b);
            let sampled = sampled_overlap(&a, &b) || sampled_overlap(&b, &a);
            // Sampling can miss slivers thinner than its spacing; it never invents overlap.
            if sampled { prop_assert!(sat); }
            if sat && !sampled {
                // Then the overlap is a sliver: shrinking either box by 1 cm separates them.
                let mut bs = b; bs.size.x -= 0.02; bs.size.y -= 0.02;
                prop_assert!(!a.overlaps(&bs) || sampled_overlap(&a, &bs) || sampled_overlap(&bs, &a));
            }
        }

        #[test]
        fn rect_overlap_agrees_with_box_overlap(
            x in -0.6f32..0.6, y in -0.6f32..0.6, yaw in 0.0f32..6.3,
            w in 0.05f32..0.6, d in 0.05f32..0.6,
        ) {
            let b = bx(x, y, yaw, w, d);
            let rect = bx(0.05, -0.02, 0.0, 0.3, 0.2);
            let (lo, hi) = rect.aabb();
            prop_assert_eq!(b.footprint_overlaps_rect([lo.x, lo.y], [hi.x, hi.y]), b.overlaps(&rect));
        }
    }
}
