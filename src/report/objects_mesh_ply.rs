//! `arrangement_objects.ply`: the placed boxes and the explaining skeletons' limbs as
//! one triangle mesh (binary little-endian PLY with vertex colours and a per-face
//! `object_id`), separable from the scan and read by Open3D's `read_triangle_mesh`.
//!
//! `object_id`: `k` (1..N) for object k of arrangement.json's `objects`;
//! [`SKELETON_ID_BASE`] + k for the skeleton of the person who explains object k
//! (the first object that person explains); [`GIVEN_ID_BASE`] + g for given object g
//! (1-based, in `--existing` order). The scan PLY's point `label` uses the same ids.

use crate::humans::skeleton::bones;
use crate::humans::Skeleton;
use crate::math::{Point3, Vector3};
use crate::scene::OrientedBox;
use std::io::Write;

/// The mesh's file name in the output folder.
pub const OBJECTS_MESH_FILE: &str = "arrangement_objects.ply";
/// `object_id` of the skeleton that explains object k: this + k.
pub const SKELETON_ID_BASE: i32 = 1000;
/// `object_id` of given (existing) object g: this + g.
pub const GIVEN_ID_BASE: i32 = 2000;
/// Thickness of a limb's square prism, metres (default 0.03).
pub const LIMB_THICKNESS: f32 = 0.03;

/// What is drawn into the output PLYs: boxes and skeletons, each with its colour and
/// its `object_id`.
#[derive(Debug, Clone, Default)]
pub struct Drawing {
    /// Boxes (placed and given objects), canonical frame.
    pub boxes: Vec<(OrientedBox, [u8; 3], i32)>,
    /// Explaining skeletons, canonical frame.
    pub skeletons: Vec<(Skeleton, [u8; 3], i32)>,
}

/// A triangle mesh with per-vertex colours and per-face ids.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertices, canonical frame, metres.
    pub vertices: Vec<Point3>,
    /// Vertex colours.
    pub colors: Vec<[u8; 3]>,
    /// Triangles (indices into `vertices`), counter-clockwise seen from outside.
    pub faces: Vec<[u32; 3]>,
    /// Each face's `object_id`.
    pub face_ids: Vec<i32>,
}

impl TriangleMesh {
    /// Appends a cuboid: `center`, three orthogonal half-axis vectors; 8 vertices and
    /// 12 outward-facing triangles.
    pub fn push_cuboid(&mut self, center: Point3, half: [Vector3; 3], color: [u8; 3], id: i32) {
        let base = self.vertices.len() as u32;
        for i in 0..8 {
            let s = |bit: usize| if i & (1 << bit) != 0 { 1.0 } else { -1.0 };
            self.vertices
                .push(center + half[0] * s(0) + half[1] * s(1) + half[2] * s(2));
            self.colors.push(color);
        }
        // the six faces as quads of corner indices (bit 0 = x, 1 = y, 2 = z)
        const QUADS: [[u32; 4]; 6] = [
            [0, 2, 6, 4],
            [1, 5, 7, 3],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 1, 3, 2],
            [4, 6, 7, 5],
        ];
        for q in QUADS {
            let v = |k: usize| self.vertices[(base + q[k]) as usize];
            let face_center = (v(0).coords + v(1).coords + v(2).coords + v(3).coords) * 0.25;
            let normal = (v(1) - v(0)).cross(&(v(2) - v(0)));
            let outward = normal.dot(&(face_center - center.coords)) >= 0.0;
            let [a, b, c, d] = q.map(|k| base + k);
            let tris = if outward {
                [[a, b, c], [a, c, d]]
            } else {
                [[a, c, b], [a, d, c]]
            };
            for t in tris {
                self.faces.push(t);
                self.face_ids.push(id);
            }
        }
    }

    /// Appends an object's box.
    pub fn push_box(&mut self, b: &OrientedBox, color: [u8; 3], id: i32) {
        let (ax, ay) = b.axes();
        let [hx, hy] = b.half_extents();
        let hz = 0.5 * b.size.z;
        let center = b.bottom_center + Vector3::new(0.0, 0.0, hz);
        let half = [
            Vector3::new(ax[0], ax[1], 0.0) * hx,
            Vector3::new(ay[0], ay[1], 0.0) * hy,
            Vector3::new(0.0, 0.0, hz),
        ];
        self.push_cuboid(center, half, color, id);
    }

    /// Appends a limb from `a` to `b`: a square prism [`LIMB_THICKNESS`] wide.
    pub fn push_limb(&mut self, a: &Point3, b: &Point3, color: [u8; 3], id: i32) {
        let d = b - a;
        let len = d.norm();
        if len < 1e-6 {
            return;
        }
        let u = d / len;
        let helper = if u.z.abs() < 0.9 {
            Vector3::z()
        } else {
            Vector3::x()
        };
        let v = u.cross(&helper).normalize();
        let w = u.cross(&v);
        let t = 0.5 * LIMB_THICKNESS;
        let center = Point3::from((a.coords + b.coords) * 0.5);
        self.push_cuboid(center, [u * (0.5 * len), v * t, w * t], color, id);
    }

    /// The boxes and the skeletons' limbs of `drawing`.
    pub fn of(drawing: &Drawing) -> Self {
        let mut m = TriangleMesh::default();
        for (b, color, id) in &drawing.boxes {
            m.push_box(b, *color, *id);
        }
        for (s, color, id) in &drawing.skeletons {
            for &(j, k) in bones() {
                m.push_limb(&s.joint(j), &s.joint(k), *color, *id);
            }
        }
        m
    }
}

/// Writes `mesh` as binary little-endian PLY: vertices `x y z` (float) `red green
/// blue` (uchar); faces `vertex_indices` (uchar count, int indices) and `object_id`
/// (int).
pub fn write_objects_mesh(w: &mut dyn Write, mesh: &TriangleMesh) -> std::io::Result<()> {
    let header = format!(
        "ply\nformat binary_little_endian 1.0\n\
         comment place-cloud arrangement objects: canonical frame, metres\n\
         comment object_id k = arrangement.json object k (1-based), \
         {SKELETON_ID_BASE} + k = the skeleton explaining object k, \
         {GIVEN_ID_BASE} + g = given object g\n\
         element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\n\
         element face {}\nproperty list uchar int vertex_indices\nproperty int object_id\n\
         end_header\n",
        mesh.vertices.len(),
        mesh.faces.len()
    );
    let mut body =
        Vec::with_capacity(header.len() + mesh.vertices.len() * 15 + mesh.faces.len() * 17);
    body.extend_from_slice(header.as_bytes());
    for (p, c) in mesh.vertices.iter().zip(&mesh.colors) {
        for v in [p.x, p.y, p.z] {
            body.extend_from_slice(&v.to_le_bytes());
        }
        body.extend_from_slice(c);
    }
    for (f, id) in mesh.faces.iter().zip(&mesh.face_ids) {
        body.push(3);
        for i in f {
            body.extend_from_slice(&(*i as i32).to_le_bytes());
        }
        body.extend_from_slice(&id.to_le_bytes());
    }
    w.write_all(&body)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume of a closed mesh by the divergence theorem, m³.
    fn volume(m: &TriangleMesh) -> f64 {
        m.faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| m.vertices[i as usize].coords.cast::<f64>());
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn a_box_is_closed_outward_and_has_its_volume() {
        let mut m = TriangleMesh::default();
        let b = OrientedBox::new(
            Point3::new(1.0, -2.0, 0.7),
            0.6,
            Vector3::new(0.4, 0.3, 0.1),
        );
        m.push_box(&b, [1, 2, 3], 7);
        assert_eq!((m.vertices.len(), m.faces.len()), (8, 12));
        assert!(m.face_ids.iter().all(|&i| i == 7));
        // positive volume = outward winding; 0.4 x 0.3 x 0.1 = 0.012 m³
        assert!((volume(&m) - 0.012).abs() < 1e-6, "{}", volume(&m));
        let zmin = m.vertices.iter().map(|p| p.z).fold(f32::MAX, f32::min);
        assert!((zmin - 0.7).abs() < 1e-6);
    }

    #[test]
    fn a_limb_is_a_thin_prism_along_its_bone() {
        let mut m = TriangleMesh::default();
        let (a, b) = (Point3::new(0.0, 0.0, 1.0), Point3::new(0.0, 0.0, 1.5));
        m.push_limb(&a, &b, [9, 9, 9], 1001);
        let t = LIMB_THICKNESS as f64;
        assert!((volume(&m) - 0.5 * t * t).abs() < 1e-7, "{}", volume(&m));
    }

    #[test]
    fn the_binary_file_has_the_declared_sizes() {
        let mut m = TriangleMesh::default();
        let b = OrientedBox::new(Point3::origin(), 0.0, Vector3::new(1.0, 1.0, 1.0));
        m.push_box(&b, [0, 0, 0], 1);
        let mut out = Vec::new();
        write_objects_mesh(&mut out, &m).unwrap();
        let text = String::from_utf8_lossy(&out);
        let end = text.find("end_header\n").unwrap() + "end_header\n".len();
        assert!(text.contains("element face 12\n"));
        assert_eq!(out.len() - end, 8 * 15 + 12 * 17);
    }
}
