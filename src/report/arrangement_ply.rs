//! The arrangement as a point cloud for any PLY viewer: the scan (canonical frame, its
//! own colours dimmed), each placed object's box drawn as coloured edges, and each
//! explaining skeleton drawn as coloured bones; each point's `label` says which.

use super::objects_mesh_ply::{Drawing, GIVEN_ID_BASE, SKELETON_ID_BASE};
use crate::cloud::PointCloud;
use crate::humans::skeleton::bones;
use crate::humans::Skeleton;
use crate::math::Point3;
use crate::scene::OrientedBox;
use std::io::Write;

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

/// The drawn scan: points with colours and, per point, its `label` (0 = scan point,
/// otherwise the `object_id` of what the point draws, as in
/// `arrangement_objects.ply`: k, [`SKELETON_ID_BASE`] + k or [`GIVEN_ID_BASE`] + g).
#[derive(Debug, Clone)]
pub struct LabelledCloud {
    /// Points (canonical frame) and colours.
    pub cloud: PointCloud,
    /// One label per point.
    pub labels: Vec<i32>,
}

/// The scan (dimmed to 50 %), boxes and skeletons as one coloured, labelled cloud.
pub fn arrangement_cloud(canonical: &PointCloud, drawing: &Drawing) -> LabelledCloud {
    let mut points = canonical.points.clone();
    let mut colors: Vec<[u8; 3]> = match &canonical.colors {
        Some(c) => c.iter().map(|c| c.map(|v| v / 2)).collect(),
        None => vec![[90, 90, 90]; points.len()],
    };
    let mut labels = vec![0; points.len()];
    let mut add = |pts: Vec<Point3>, color: [u8; 3], id: i32| {
        colors.extend(std::iter::repeat_n(color, pts.len()));
        labels.extend(std::iter::repeat_n(id, pts.len()));
        points.extend(pts);
    };
    for (b, color, id) in &drawing.boxes {
        add(box_edge_points(b, DRAW_SPACING), *color, *id);
    }
    for (s, color, id) in &drawing.skeletons {
        add(skeleton_points(s, DRAW_SPACING), *color, *id);
    }
    let mut cloud = PointCloud::from_points(points);
    cloud.colors = Some(colors);
    LabelledCloud { cloud, labels }
}

/// Writes it as binary little-endian PLY: `x y z` (float), `red green blue` (uchar),
/// `label` (int).
pub fn write_arrangement_ply(w: &mut dyn Write, c: &LabelledCloud) -> std::io::Result<()> {
    let n = c.cloud.points.len();
    let header = format!(
        "ply\nformat binary_little_endian 1.0\n\
         comment place-cloud arrangement: canonical frame, metres\n\
         comment label 0 = scan point, k = object k of arrangement.json (1-based), \
         {SKELETON_ID_BASE} + k = the skeleton explaining object k, \
         {GIVEN_ID_BASE} + g = given object g\n\
         element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\n\
         property int label\nend_header\n"
    );
    let mut body = Vec::with_capacity(header.len() + n * 19);
    body.extend_from_slice(header.as_bytes());
    let gray = [90, 90, 90];
    for (i, p) in c.cloud.points.iter().enumerate() {
        for v in [p.x, p.y, p.z] {
            body.extend_from_slice(&v.to_le_bytes());
        }
        let color = c.cloud.colors.as_ref().map_or(gray, |cs| cs[i]);
        body.extend_from_slice(&color);
        body.extend_from_slice(&c.labels[i].to_le_bytes());
    }
    w.write_all(&body)
}
