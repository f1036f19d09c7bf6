//! The coloured-surfaces export: the scan in the canonical frame with each support
//! surface's points painted in its own colour (floor grey-blue, the others distinct
//! hues) and every other point dimmed, so a person can check the surfaces in any PLY
//! viewer.

use crate::cloud::{self, PlyEncoding, PointCloud};
use crate::scene::{Surface, SurfaceKind};
use rayon::prelude::*;
use std::path::Path;

/// Points within this height of a surface (and over its cells) are painted, metres.
pub const SURFACE_TOLERANCE: f32 = 0.03;

/// Distinct hues for non-floor surfaces (cycled by surface id) and for the objects of
/// an arrangement.
pub const PALETTE: [[u8; 3]; 10] = [
    [230, 25, 75],
    [60, 180, 75],
    [255, 200, 25],
    [0, 130, 200],
    [245, 130, 48],
    [145, 30, 180],
    [70, 240, 240],
    [240, 50, 230],
    [210, 245, 60],
    [0, 128, 128],
];

/// The display colour of a surface: grey-blue for the floor, a distinct hue otherwise.
pub fn surface_color(surface: &Surface) -> [u8; 3] {
    match surface.kind {
        SurfaceKind::Floor => [120, 140, 170],
        _ => PALETTE[surface.id % PALETTE.len()],
    }
}

/// For each point of a canonical cloud, the index in `surfaces` of the surface it lies
/// on (over one of its cells, within [`SURFACE_TOLERANCE`] of its height; the nearest
/// in height wins), or `None`.
pub fn assign_surfaces(cloud: &PointCloud, surfaces: &[Surface]) -> Vec<Option<usize>> {
    cloud
        .points
        .par_iter()
        .map(|p| {
            let mut best: Option<(usize, f32)> = None;
            for (k, s) in surfaces.iter().enumerate() {
                let dz = (p.z - s.height).abs();
                if dz <= SURFACE_TOLERANCE
                    && best.is_none_or(|(_, b)| dz < b)
                    && s.grid.contains(p.x, p.y)
                {
                    best = Some((k, dz));
                }
            }
            best.map(|(k, _)| k)
        })
        .collect()
}

/// A copy of a canonical cloud with surface points in their surface's colour and the
/// rest in their own colour at 40% (mid grey at 40% when the cloud has no colours).
pub fn color_surfaces(cloud: &PointCloud, surfaces: &[Surface]) -> PointCloud {
    let owner = assign_surfaces(cloud, surfaces);
    let colors = owner
        .iter()
        .enumerate()
        .map(|(i, o)| match o {
            Some(k) => surface_color(&surfaces[*k]),
            None => {
                let c = cloud.colors.as_ref().map_or([128, 128, 128], |c| c[i]);
                c.map(|v| (v as u16 * 2 / 5) as u8)
            }
        })
        .collect();
    let mut out = cloud.clone();
    out.colors = Some(colors);
    out
}

/// Writes the coloured cloud as binary PLY, atomically.
pub fn write_surfaces_ply(path: &Path, colored: &PointCloud) -> crate::Result<()> {
    cloud::write_ply(path, colored, PlyEncoding::BinaryLittleEndian)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Point2, Point3};
    use crate::scene::SurfaceGrid;

    fn square(id: usize, kind: SurfaceKind, height: f32, x0: f32) -> Surface {
        Surface {
            id,
            kind,
            furniture: crate::scene::Furniture::from_kind(kind),
            furniture_confidence: 0.55,
            height,
            area: 1.0,
            grid: SurfaceGrid {
                origin: Point2::new(x0, 0.0),
                cell: 0.5,
                nx: 2,
                ny: 2,
                mask: vec![true; 4],
                headroom: vec![f32::INFINITY; 4],
                observed: vec![height; 4],
            },
            polygon: vec![],
            support_points: 0,
        }
    }

    #[test]
    fn points_go_to_the_surface_they_lie_on() {
        let surfaces = vec![
            square(0, SurfaceKind::Floor, 0.0, 0.0),
            square(1, SurfaceKind::Table, 0.74, 0.0),
            square(2, SurfaceKind::Table, 0.745, 5.0),
        ];
        let cloud = PointCloud::from_points(vec![
            Point3::new(0.2, 0.2, 0.01), // floor
            Point3::new(0.2, 0.2, 0.75), // table 1
            Point3::new(5.2, 0.2, 0.72), // table 2 (other grid)
            Point3::new(0.2, 0.2, 0.40), // between: none
            Point3::new(3.0, 0.2, 0.74), // outside every grid
        ]);
        assert_eq!(
            assign_surfaces(&cloud, &surfaces),
            vec![Some(0), Some(1), Some(2), None, None]
        );
        let c = color_surfaces(&cloud, &surfaces);
        let colors = c.colors.unwrap();
        assert_eq!(colors[0], [120, 140, 170]);
        assert_ne!(colors[1], colors[2]);
        assert_eq!(colors[3], [51, 51, 51]);
    }
}
