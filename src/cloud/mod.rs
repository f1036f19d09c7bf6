//! Point clouds: the type, the readers and writer (PLY, PCD, RGB-D frames), and the
//! preprocessing stages (voxel down-sampling, outlier removal, normals).

mod filter;
mod intrinsics_files;
pub(crate) mod kdtree;
mod lzf;
mod normals;
mod pcd;
mod ply;
mod ply_body;
mod ply_header;
mod read;
mod read_limits;
mod rgbd;

pub use filter::{
    remove_statistical_outliers, voxel_downsample, voxel_keys, OutlierSettings, VoxelKey,
};
pub use kdtree::{KdTree, Neighbours};
pub use normals::{estimate_normals, normals_with_curvature, NormalSettings, Orientation};
pub use pcd::{read_pcd, read_pcd_bytes};
pub use ply::{read_ply, read_ply_bytes, stage_ply, write_ply, PlyEncoding};
pub use read::{
    read_scan, read_scan_with, scan_byte_cap, ReadOptions, ScanSource, Units, DEFAULT_MAX_POINTS,
    MAX_COORDINATE_M,
};
pub use rgbd::{
    read_rgbd, read_rgbd_frame, read_rgbd_with, CameraFile, DepthSettings, Intrinsics,
    DEFAULT_DEPTH_TRUNC_M, DEFAULT_UNITS_PER_METRE,
};

use crate::math::{Point3, Vector3};
use std::path::PathBuf;

/// How the points of a cloud map to sensor pixels.
#[derive(Debug, Clone, PartialEq)]
pub enum Layout {
    /// No pixel structure (fused scans, most PLY files).
    Unorganised,
    /// A `width x height` range image; `pixels[i]` is the row-major pixel of point `i`
    /// (invalid pixels were dropped, so pixels are increasing but not contiguous).
    Organised {
        /// Image width, pixels.
        width: u32,
        /// Image height, pixels.
        height: u32,
        /// Pixel index (row * width + col) of each kept point.
        pixels: Vec<u32>,
    },
}

/// Which file format a cloud came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceFormat {
    /// PLY, any encoding.
    Ply,
    /// PCD v0.7, any encoding.
    Pcd,
    /// A depth PNG with intrinsics.
    Rgbd,
    /// Made in memory.
    Memory,
}

/// A point cloud in the sensor's (or file's) own frame, metres.
///
/// Optional attributes are either absent or exactly as long as `points`.
#[derive(Debug, Clone)]
pub struct PointCloud {
    /// Positions, metres. Always finite.
    pub points: Vec<Point3>,
    /// Per-point colour, 8-bit RGB.
    pub colors: Option<Vec<[u8; 3]>>,
    /// Per-point unit normals.
    pub normals: Option<Vec<Vector3>>,
    /// Per-point integer label (PCD/PLY `label` field), e.g. mOSD ground truth.
    pub labels: Option<Vec<u32>>,
    /// Pixel structure, for single organised views.
    pub layout: Layout,
    /// Sensor origin in the cloud's frame, when known (PCD VIEWPOINT, RGB-D frames).
    pub sensor_origin: Option<Point3>,
    /// Where the cloud came from and what was dropped on the way.
    pub provenance: Provenance,
}

/// What the reader saw.
#[derive(Debug, Clone)]
pub struct Provenance {
    /// The file read (empty for clouds made in memory).
    pub path: PathBuf,
    /// Its format.
    pub format: SourceFormat,
    /// Points the file declared (including invalid ones).
    pub declared: usize,
    /// Points dropped because a coordinate was NaN/inf or the depth was zero.
    pub invalid_dropped: usize,
}

impl PointCloud {
    /// A cloud of bare points made in memory.
    pub fn from_points(points: Vec<Point3>) -> Self {
        let n = points.len();
        PointCloud {
            points,
            colors: None,
            normals: None,
            labels: None,
            layout: Layout::Unorganised,
            sensor_origin: None,
            provenance: Provenance {
                path: PathBuf::new(),
                format: SourceFormat::Memory,
                declared: n,
                invalid_dropped: 0,
            },
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// True for a single organised view (a range image).
    pub fn is_organised(&self) -> bool {
        matches!(self.layout, Layout::Organised { .. })
    }

    /// Keeps the points whose index passes `keep`, with all their attributes.
    /// An organised layout keeps the pixels of the kept points.
    pub fn retain_indices(&self, keep: &[usize]) -> PointCloud {
        let pick = |v: &Vec<_>| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
        PointCloud {
            points: keep.iter().map(|&i| self.points[i]).collect(),
            colors: self
                .colors
                .as_ref()
                .map(|c| keep.iter().map(|&i| c[i]).collect()),
            normals: self
                .normals
                .as_ref()
                .map(|n| keep.iter().map(|&i| n[i]).collect()),
            labels: self.labels.as_ref().map(pick),
            layout: match &self.layout {
                Layout::Unorganised => Layout::Unorganised,
                Layout::Organised {
                    width,
                    height,
                    pixels,
                } => Layout::Organised {
                    width: *width,
                    height: *height,
                    pixels: keep.iter().map(|&i| pixels[i]).collect(),
                },
            },
            sensor_origin: self.sensor_origin,
            provenance: self.provenance.clone(),
        }
    }

    /// Applies a rigid transform to points, normals and the sensor origin.
    pub fn transform(&mut self, t: &crate::math::Rigid) {
        let r = t.rotation.to_rotation_matrix().matrix().cast::<f32>();
        let tr = t.translation.vector.cast::<f32>();
        for p in &mut self.points {
            *p = Point3::from(r * p.coords + tr);
        }
        if let Some(ns) = &mut self.normals {
            for n in ns {
                *n = r * *n;
            }
        }
        if let Some(o) = &mut self.sensor_origin {
            *o = Point3::from(r * o.coords + tr);
        }
    }

    /// Axis-aligned bounds (min, max); `None` for an empty cloud.
    pub fn bounds(&self) -> Option<(Point3, Point3)> {
        let first = *self.points.first()?;
        Some(
            self.points
                .iter()
                .fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p))),
        )
    }
}
