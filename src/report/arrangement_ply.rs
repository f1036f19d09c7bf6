//! The arrangement as a point cloud for any PLY viewer: the scan (canonical frame, its
//! own colours dimmed), each placed object's box drawn as coloured edges, and each
//! explaining skeleton drawn as coloured bones.

use crate::cloud::{PlyEncoding, PointCloud};
use crate::humans::skeleton::bones;
use crate::humans::Skeleton;
use crate::math::Point3;
use crate::scene::OrientedBox;
use std::path::Path;

/// Spacing of the points drawn along box edges and bones, metres.
pub const DRAW_SPACING: f32 = 0.005;

/// Distinct bright hues, cycled by object.
pub const OBJECT_COLORS: [[u8; 3]; 10] = super::surfaces_ply::PALETTE;

/// Points along the segment a-b, `spacing` apart (both ends included).
pub fn segment_points(a: &Point3, b: &Point3, spacing: f32, out: &mut Vec<Point3>) {
    let n = ((b - a).norm() / spacing.max(1e-4)).ceil().max(1.0) as usize;
    for k in 0..=n {
        out.push(a + (b - a) * (k as f32 / n as f32));
    }
}

/// Points along the 12 edges of a box, plus a front tick from the top centre toward
/// the front face.
pub fn box_edge_points(b: &OrientedBox, spacing: f32) -> Vec<Point3> {
    let (z0, z1) = b.z_range();
    let c = b.corners_2d();
    let mut out = Vec::new();
    for k in 0..4 {
        let (p, q) = (c[k], c[(k + 1) % 4]);
        for z in [z0, z1] {
            segment_points(
                &Point3::new(p.x, p.y, z),
                &Point3::new(q.x, q.y, z),
                spacing,
                &mut out,
            );
        }
        segment_points(
            &Point3::new(p.x, p.y, z0),
            &Point3::new(p.x, p.y, z1),
            spacing,
            &mut out,
        );
    }
    // Front tick: local +y.
    let centre = Point3::new((c[0].x + c[2].x) * 0.5, (c[0].y + c[2].y) * 0.5, z1);
    let (_, ay) = b.axes();
    let half = b.half_extents()[1];
    let tip = Point3::new(centre.x + ay[0] * half, centre.y + ay[1] * half, z1);
    segment_points(&centre, &tip, spacing, &mut out);
    out
}

/// Points along a skeleton's bones, plus a small ring at the head.
pub fn skeleton_points(s: &Skeleton, spacing: f32) -> Vec<Point3> {
    let mut out = Vec::new();
    for &(a, b) in bones() {
        segment_points(&s.joint(a), &s.joint(b), spacing, &mut out);
    }
    out
}

/// The scan (dimmed to 50 %), boxes and skeletons as one coloured cloud.
pub fn arrangement_cloud(
    canonical: &PointCloud,
    boxes: &[(OrientedBox, [u8; 3])],
    skeletons: &[(Skeleton, [u8; 3])],
) -> PointCloud {
    let mut points = canonical.points.clone();
    let mut colors: Vec<[u8; 3]> = match &canonical.colors {
        Some(c) => c.iter().map(|c| c.map(|v| v / 2)).collect(),
        None => vec![[90, 90, 90]; points.len()],
    };
    for (b, color) in boxes {
        let pts = box_edge_points(b, DRAW_SPACING);
        colors.extend(std::iter::repeat_n(*color, pts.len()));
        points.extend(pts);
    }
    for (s, color) in skeletons {
        let pts = skeleton_points(s, DRAW_SPACING);
        colors.extend(std::iter::repeat_n(*color, pts.len()));
        points.extend(pts);
    }
    let mut out = PointCloud::from_points(points);
    out.colors = Some(colors);
    out
}

/// Writes it as binary PLY, atomically.
pub fn write_arrangement_ply(path: &Path, cloud: &PointCloud) -> crate::Result<()> {
    crate::cloud::write_ply(path, cloud, PlyEncoding::BinaryLittleEndian)
}
