//! Support surfaces (SPEC 3.4): horizontal planar regions in the canonical frame, each
//! a connected component on a 2D grid with height, mask, polygon, area and headroom.
//!
//! Method: a height histogram of the horizontal evidence (points whose normal is within
//! `max_tilt_deg` of up, or every point when the cloud has no normals) gives the
//! surface heights; each height's slab of points is rasterised on a grid of `cell`
//! metres, cleaned (closing bridges 1-cell gaps, opening removes wall and edge lines
//! up to 2 cells wide, cells with points just above and just below the slab are walls
//! and dropped, enclosed holes up to [`MAX_HOLE_AREA`] are filled: a keyboard on
//! a desk does not split it) and split into 8-connected components.

use super::furniture_kind::Furniture;
use super::polygon::mask_outline;
use super::seat_surfaces::{grow_into_backrest_shadow, seat_band_slabs, SHADOW_GROW_CELLS};
use super::surface_grid::{histogram_levels, Raster, BIN, Z_RANGE};
use super::view_map::ViewMap;
use crate::cloud::PointCloud;
use crate::math::{Point2, Point3};

/// A coarse kind from height above the floor and size.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceKind {
    /// The floor, z ~ 0.
    Floor,
    /// Seat height, ~0.35-0.6 m, small.
    Seat,
    /// Coffee-table height, ~0.3-0.6 m, larger than a seat.
    LowTable,
    /// Table, desk or counter, ~0.6-1.1 m.
    Table,
    /// Shelf board, ~1.1-1.6 m.
    Shelf,
    /// Above ~1.6 m.
    HighShelf,
}

/// A surface's cells on a horizontal grid in the canonical frame.
#[derive(Debug, Clone)]
pub struct SurfaceGrid {
    /// Canonical (x, y) of the corner of cell (0, 0), metres.
    pub origin: Point2,
    /// Cell side, metres.
    pub cell: f32,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Row-major (index = iy * nx + ix): true where the surface is.
    pub mask: Vec<bool>,
    /// Free space above each cell up to the first obstacle, metres
    /// (`f32::INFINITY` when nothing was seen above).
    pub headroom: Vec<f32>,
    /// Row-major: mean height of the scan's points of the surface in each cell,
    /// metres, NaN where it has none. Mask cells without points were bridged (a gap
    /// between lidar rings, the shadow of an object standing on it, a filled hole).
    pub observed: Vec<f32>,
}

impl SurfaceGrid {
    /// The cell containing canonical (x, y), if inside the grid.
    pub fn cell_of(&self, x: f32, y: f32) -> Option<(usize, usize)> {
        let ix = ((x - self.origin.x) / self.cell).floor();
        let iy = ((y - self.origin.y) / self.cell).floor();
        if ix < 0.0 || iy < 0.0 || ix >= self.nx as f32 || iy >= self.ny as f32 {
            return None;
        }
        Some((ix as usize, iy as usize))
    }

    /// Canonical (x, y) of the centre of cell (ix, iy).
    pub fn center_of(&self, ix: usize, iy: usize) -> Point2 {
        Point2::new(
            self.origin.x + (ix as f32 + 0.5) * self.cell,
            self.origin.y + (iy as f32 + 0.5) * self.cell,
        )
    }

    /// True when canonical (x, y) falls on a surface cell.
    pub fn contains(&self, x: f32, y: f32) -> bool {
        self.cell_of(x, y)
            .map(|(ix, iy)| self.mask[iy * self.nx + ix])
            .unwrap_or(false)
    }
}

/// One support surface.
#[derive(Debug, Clone)]
pub struct Surface {
    /// Index in the scene's surface list.
    pub id: usize,
    /// Height class (what the paper's methods and the poses read).
    pub kind: SurfaceKind,
    /// What it most likely is, from geometry ([`super::classify_furniture`]); the
    /// height class's furniture until the pipeline's furniture stage has run.
    pub furniture: Furniture,
    /// How sure `furniture` is, 0-1.
    pub furniture_confidence: f32,
    /// Height above the floor, metres.
    pub height: f32,
    /// Area of the mask, m².
    pub area: f32,
    /// Cells, mask and headroom.
    pub grid: SurfaceGrid,
    /// Outline, canonical (x, y), counter-clockwise.
    pub polygon: Vec<[f32; 2]>,
    /// Scan points on the surface.
    pub support_points: usize,
}

/// Surface extraction settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceSettings {
    /// Grid cell, metres (default 0.03).
    pub cell: f32,
    /// Largest tilt of a surface normal from up, degrees (default 10). Per-point normals,
    /// noisier than a surface's plane, are accepted up to 3x this as evidence.
    pub max_tilt_deg: f32,
    /// Smallest surface area kept, m² (default 0.04).
    pub min_area: f32,
    /// Height tolerance of one surface, metres (default 0.02).
    pub height_tolerance: f32,
}

impl Default for SurfaceSettings {
    fn default() -> Self {
        SurfaceSettings {
            cell: 0.03,
            max_tilt_deg: 10.0,
            min_area: 0.04,
            height_tolerance: 0.02,
        }
    }
}

impl Surface {
    /// True when `p` (canonical frame) lies on this surface: over a mask cell and within
    /// `tolerance` metres of its height.
    pub fn contains_point(&self, p: &Point3, tolerance: f32) -> bool {
        (p.z - self.height).abs() <= tolerance && self.grid.contains(p.x, p.y)
    }
}

/// For every point of `cloud` (canonical frame), whether it lies on `surface`
/// (see [`Surface::contains_point`]).
pub fn surface_point_mask(cloud: &PointCloud, surface: &Surface, tolerance: f32) -> Vec<bool> {
    cloud
        .points
        .iter()
        .map(|p| surface.contains_point(p, tolerance))
        .collect()
}

/// Largest enclosed hole of a mask that is filled, m² (occluders lying on a surface).
pub const MAX_HOLE_AREA: f32 = 0.25;

/// Depth of the band above and below a slab probed for vertical structure, metres.
const WALL_PROBE: f32 = 0.06;
/// Depth of the band above a slab probed for objects standing on it, metres.
const OCCLUDER_PROBE: f32 = 0.3;
/// Per-point normal tilt allowed, as a multiple of `max_tilt_deg`.
const POINT_TILT_FACTOR: f32 = 3.0;
/// Half-width, in cells, of the shadow strips bridged between observed parts.
const SHADOW_BRIDGE: usize = 3;

impl Furniture {
    /// What a surface of height class `kind` is when no cue says more.
    pub fn from_kind(kind: SurfaceKind) -> Furniture {
        match kind {
            SurfaceKind::Floor => Furniture::Floor,
            SurfaceKind::Seat => Furniture::Seat,
            SurfaceKind::LowTable => Furniture::LowTable,
            SurfaceKind::Table => Furniture::Table,
            SurfaceKind::Shelf => Furniture::Shelf,
            SurfaceKind::HighShelf => Furniture::HighShelf,
        }
    }
}

/// The coarse kind of a horizontal surface `height` metres above the floor with `area` m².
///
/// Floor below 0.1 m; 0.1-0.6 m a seat when small (< 0.45 m², e.g. a chair) and at
/// least 0.3 m high, else a low table; 0.6-1.1 m table/desk/counter; 1.1-1.6 m shelf;
/// higher a high shelf.
pub fn kind_for(height: f32, area: f32) -> SurfaceKind {
    if height < 0.1 {
        SurfaceKind::Floor
    } else if height < 0.6 {
        if height >= 0.3 && area < 0.45 {
            SurfaceKind::Seat
        } else {
            SurfaceKind::LowTable
        }
    } else if height < 1.1 {
        SurfaceKind::Table
    } else if height < 1.6 {
        SurfaceKind::Shelf
    } else {
        SurfaceKind::HighShelf
    }
}

/// Extracts support surfaces from a cloud in the canonical frame (z up, floor z = 0).
/// Uses normals when the cloud has them. The grid cell is `settings.cell` or 1.25x the
/// measured point spacing ([`super::point_spacing`]), whichever is larger, and the
/// smallest height peak is counted in area, not points. Surfaces come ordered by kind, then by
/// decreasing area, with `id` their index. Unusable settings give no surfaces.
///
/// Two passes: the heights of the whole scan's histogram (one slab per height), then
/// seat-band regions. A chair seat a few centimetres from a larger surface's height is
/// merged into that surface's histogram peak, so each 8-connected patch of horizontal
/// evidence [`super::SEAT_BAND`] high gets its own histogram heights. A regional
/// slab (single views only) grows, up to 0.24 m from its observed cells and to at
/// most twice their number, into cells hidden from the sensor by something
/// [`super::BACKREST_RISE`] above it within [`super::BACKREST_REACH`] (its backrest;
/// a surface never hides itself), and is kept only when it has such a shadow (a chair
/// seen from behind, not a side table) and at least half `min_area` observed.
pub fn extract_surfaces(cloud: &PointCloud, settings: &SurfaceSettings) -> Vec<Surface> {
    let tol = settings.height_tolerance;
    if !(settings.cell > 0.001 && settings.cell.is_finite() && tol > 0.0 && tol.is_finite())
        || cloud.is_empty()
    {
        return Vec::new();
    }
    // The grid follows the measured density: a cell must usually hold a point, or a
    // sparse fused cloud (5 cm spacing) rasterises to speckle that the opening erases.
    let spacing = super::point_spacing(&cloud.points).unwrap_or(0.0);
    let cell = settings.cell.max(CELL_SPACINGS * spacing);
    // Per-point normals (kNN PCA on a Kinect view) scatter far more than the plane of a
    // surface: a point counts as horizontal evidence within POINT_TILT_FACTOR times the
    // surface tilt; the slab (+-height_tolerance over the whole region) keeps the
    // surface itself level.
    let cos_tilt = (settings.max_tilt_deg * POINT_TILT_FACTOR)
        .min(80.0)
        .to_radians()
        .cos();
    let flat: Vec<bool> = (0..cloud.len())
        .map(|i| {
            let z = cloud.points[i].z;
            z > Z_RANGE.0
                && z < Z_RANGE.1
                && cloud.normals.as_ref().is_none_or(|ns| {
                    let n = ns[i];
                    let len = n.norm();
                    len > 0.0 && n.z.abs() >= cos_tilt * len
                })
        })
        .collect();
    let zindex = ZIndex::new(&cloud.points);
    let mut flat_z: Vec<f32> = cloud
        .points
        .iter()
        .zip(&flat)
        .filter(|(_, f)| **f)
        .map(|(p, _)| p.z)
        .collect();
    flat_z.sort_unstable_by(f32::total_cmp);
    let levels = histogram_levels(&flat_z, tol, global_min_mass(spacing));
    let view = cloud.sensor_origin.map(|o| ViewMap::new(cloud, o));
    let ctx = SlabContext {
        cloud,
        zindex: &zindex,
        view: view.as_ref(),
        cell,
        tol,
        min_cells: (settings.min_area / (cell * cell)).ceil().max(1.0) as usize,
        max_hole: (MAX_HOLE_AREA / (cell * cell)) as usize,
    };
    let mut out: Vec<Surface> = Vec::new();
    for &level in &levels {
        let slab: Vec<usize> = zindex
            .band(level - tol, level + tol)
            .iter()
            .map(|&i| i as usize)
            .filter(|&i| flat[i] && (cloud.points[i].z - level).abs() <= tol)
            .collect();
        out.extend(ctx.slab_surfaces(level, &slab, false));
    }
    for (level, slab) in seat_band_slabs(cloud, &flat, cell, tol, &levels) {
        out.extend(ctx.slab_surfaces(level, &slab, true));
    }
    fill_headroom(cloud, &mut out, tol);
    out.sort_by(|a, b| {
        a.kind
            .cmp(&b.kind)
            .then(b.area.total_cmp(&a.area))
            .then(a.height.total_cmp(&b.height))
    });
    for (i, s) in out.iter_mut().enumerate() {
        s.id = i;
    }
    out
}

/// Smallest slab mass (points within +-tol) of a scan-wide surface height, at the
/// 2 cm reference spacing (30 points, ~0.012 m²).
const GLOBAL_MIN_MASS: u32 = 30;
/// Grid cell in measured point spacings (at least; `SurfaceSettings::cell` otherwise).
const CELL_SPACINGS: f32 = 1.25;

/// [`GLOBAL_MIN_MASS`] as an area: fewer points where the cloud is sparser than 2 cm
/// (at least 8), never more where it is denser (down-sampling caps that).
fn global_min_mass(spacing: f32) -> u32 {
    let scale = (0.02 / spacing.max(0.02)).powi(2);
    ((GLOBAL_MIN_MASS as f32 * scale).round() as u32).max(8)
}

/// What turning one height's slab of points into surfaces needs.
struct SlabContext<'a> {
    cloud: &'a PointCloud,
    zindex: &'a ZIndex,
    view: Option<&'a ViewMap>,
    cell: f32,
    tol: f32,
    min_cells: usize,
    max_hole: usize,
}

impl SlabContext<'_> {
    /// The surfaces of the slab of horizontal-evidence points `slab` around `level`
    /// (see the module doc). With `complete`, the slab is a seat-band region: it may
    /// grow into its backrest's shadow ([`super::seat_surfaces::grow_into_backrest_shadow`])
    /// and then needs only half the minimum area observed.
    fn slab_surfaces(&self, level: f32, slab: &[usize], complete: bool) -> Vec<Surface> {
        let (cloud, cell, tol) = (self.cloud, self.cell, self.tol);
        let mut out = Vec::new();
        if slab.len() < 3 {
            return out;
        }
        let (mut lo, mut hi) = (
            Point2::new(f32::MAX, f32::MAX),
            Point2::new(f32::MIN, f32::MIN),
        );
        for &i in slab {
            let p = cloud.points[i];
            lo = Point2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Point2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        // One cell of margin so morphology and hole filling see the outside (more
        // when the slab may grow into a shadow).
        let margin = if complete { SHADOW_GROW_CELLS + 2 } else { 1 };
        let m = margin as f32 * cell;
        let origin = Point2::new(
            (lo.x / cell).floor() * cell - m,
            (lo.y / cell).floor() * cell - m,
        );
        let nx = (((hi.x - origin.x) / cell).floor() as usize + 1 + margin).min(20_000);
        let ny = (((hi.y - origin.y) / cell).floor() as usize + 1 + margin).min(20_000);
        let mut raster = Raster::new(nx, ny);
        let mut counts = vec![0u32; nx * ny];
        let mut zsum = vec![0f32; nx * ny];
        let cell_of = |p: &Point3| -> Option<usize> {
            let ix = ((p.x - origin.x) / cell).floor();
            let iy = ((p.y - origin.y) / cell).floor();
            (ix >= 0.0 && iy >= 0.0 && (ix as usize) < nx && (iy as usize) < ny)
                .then(|| iy as usize * nx + ix as usize)
        };
        for &i in slab {
            if let Some(c) = cell_of(&cloud.points[i]) {
                raster.on[c] = true;
                counts[c] += 1;
                zsum[c] += cloud.points[i].z;
            }
        }
        // A cell with scan points both just above and just below the slab is a wall or
        // other vertical structure crossing it, not a surface.
        let mut above = vec![false; nx * ny];
        let mut below = vec![false; nx * ny];
        for &i in self
            .zindex
            .band(level - tol - WALL_PROBE, level + OCCLUDER_PROBE)
        {
            let p = &cloud.points[i as usize];
            let dz = p.z - level;
            if dz.abs() <= tol || dz > OCCLUDER_PROBE || dz < -(tol + WALL_PROBE) {
                continue;
            }
            if let Some(c) = cell_of(p) {
                if dz > 0.0 {
                    above[c] = true;
                } else {
                    below[c] = true;
                }
            }
        }
        // Cells with something just above and nothing below are hidden by an object
        // standing on the surface: the surface goes on under it. Empty cells and
        // cells with points below (a real edge) are not bridged.
        // A seat-band region is only its own evidence: what stands around a chair seat
        // (a desk pedestal, a bin) is not on it, and its hidden part is completed from
        // the backrest's shadow below instead.
        let mut seen = raster.clone();
        for c in 0..nx * ny {
            if above[c] && below[c] {
                raster.on[c] = false;
                seen.on[c] = false;
            } else if above[c] && !complete {
                seen.on[c] = true;
            }
        }
        let centre = |c: usize| {
            Point3::new(
                origin.x + ((c % nx) as f32 + 0.5) * cell,
                origin.y + ((c / nx) as f32 + 0.5) * cell,
                level,
            )
        };
        // Strips hidden from the sensor by objects on the surface (their shadows) are
        // bridged when at most 2 * SHADOW_BRIDGE cells wide; visible empty cells and
        // walls never are.
        if let (false, Some(view)) = (complete, self.view) {
            let closed = seen.dilate(SHADOW_BRIDGE).erode(SHADOW_BRIDGE);
            for c in 0..nx * ny {
                if closed.on[c] && !seen.on[c] && !(above[c] && below[c]) && view.hidden(&centre(c))
                {
                    seen.on[c] = true;
                }
            }
        }
        let mut hidden_seat = vec![false; nx * ny];
        if let (true, Some(view)) = (complete, self.view) {
            let walls: Vec<bool> = (0..nx * ny).map(|c| above[c] && below[c]).collect();
            for c in grow_into_backrest_shadow(&raster, &seen, &walls, level, &centre, view) {
                seen.on[c] = true;
                hidden_seat[c] = true;
            }
        }
        let mut clean = seen.dilate(1).erode(1).erode(1).dilate(1);
        clean.fill_holes(self.max_hole);
        let min_observed = if complete {
            self.min_cells.div_ceil(2)
        } else {
            self.min_cells
        };
        for comp in clean.components() {
            // Enough of it must be observed surface, not only objects standing on it
            // (or the shadow a seat's backrest casts on it).
            let observed = comp.iter().filter(|&&c| raster.on[c]).count();
            let shadow = comp.iter().filter(|&&c| hidden_seat[c]).count();
            // A seat-band region must show its backrest (its shadow): a side table or
            // a stool seen whole is left to the scan-wide levels.
            if comp.len() < self.min_cells
                || observed < min_observed
                || 3 * (observed + shadow) < comp.len()
                || (complete && shadow == 0)
            {
                continue;
            }
            // Give back the observed edge cells the opening shaved off (one ring) and the
            // completed seat cells it shaved off.
            let mut kept = raster.clone();
            for (k, h) in kept.on.iter_mut().zip(&hidden_seat) {
                *k |= *h;
            }
            let comp = regrow_edge(&comp, &kept, nx, ny);
            let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
            for &c in &comp {
                let (x, y) = (c % nx, c / nx);
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
            let (gw, gh) = (x1 - x0 + 1, y1 - y0 + 1);
            let mut mask = vec![false; gw * gh];
            // The surface's own height per cell (NaN where unseen), kept in the
            // headroom slots until `fill_headroom` replaces it.
            let mut local = vec![f32::NAN; gw * gh];
            let mut observed = vec![f32::NAN; gw * gh];
            let mut support = 0usize;
            for &c in &comp {
                let (x, y) = (c % nx - x0, c / nx - y0);
                mask[y * gw + x] = true;
                support += counts[c] as usize;
                if counts[c] > 0 {
                    local[y * gw + x] = zsum[c] / counts[c] as f32;
                    observed[y * gw + x] = local[y * gw + x];
                }
            }
            if support == 0 {
                continue;
            }
            let grid_origin = Point2::new(origin.x + x0 as f32 * cell, origin.y + y0 as f32 * cell);
            let area = comp.len() as f32 * cell * cell;
            let polygon = mask_outline(&mask, gw, gh, [grid_origin.x, grid_origin.y], cell);
            let grid = SurfaceGrid {
                origin: grid_origin,
                cell,
                nx: gw,
                ny: gh,
                mask,
                headroom: local,
                observed,
            };
            out.push(Surface {
                id: 0,
                kind: kind_for(level, area),
                furniture: Furniture::from_kind(kind_for(level, area)),
                furniture_confidence: 0.55,
                height: level,
                area,
                grid,
                polygon,
                support_points: support,
            });
        }
        out
    }
}

/// `comp` plus the observed (`raster`) cells 8-adjacent to it, sorted.
fn regrow_edge(comp: &[usize], raster: &Raster, nx: usize, ny: usize) -> Vec<usize> {
    let mut inside = vec![false; nx * ny];
    for &c in comp {
        inside[c] = true;
    }
    let mut out = comp.to_vec();
    for &c in comp {
        let (x, y) = ((c % nx) as isize, (c / nx) as isize);
        for dy in -1..=1isize {
            for dx in -1..=1isize {
                if raster.get(x + dx, y + dy) {
                    let n = (y + dy) as usize * nx + (x + dx) as usize;
                    if !inside[n] {
                        inside[n] = true;
                        out.push(n);
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out
}

/// Headroom per mask cell: distance from the surface height up to the lowest scan
/// point more than `tol` above the surface's own height in that cell (its mean there,
/// so a slightly tilted or warped top is not its own obstacle), infinite when none.
/// Expects each grid's `headroom` to hold those local heights (NaN where unseen).
fn fill_headroom(cloud: &PointCloud, surfaces: &mut [Surface], tol: f32) {
    let Some(columns) = Columns::new(&cloud.points, surfaces) else {
        return;
    };
    for s in surfaces.iter_mut() {
        let g = &mut s.grid;
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                let c = iy * g.nx + ix;
                let local = g.headroom[c];
                g.headroom[c] = f32::INFINITY;
                if !g.mask[c] {
                    continue;
                }
                let base = if local.is_finite() { local } else { s.height };
                let centre = g.center_of(ix, iy);
                let zs = columns.column(centre.x, centre.y);
                // Columns are sorted: the first z above the surface band.
                let k = zs.partition_point(|&z| z - base <= tol);
                if let Some(&z) = zs.get(k) {
                    g.headroom[c] = z - s.height;
                }
            }
        }
    }
}

/// Point indices bucketed by height (1 cm), for slices of a height band.
struct ZIndex {
    z0: f32,
    offsets: Vec<usize>,
    order: Vec<u32>,
}

impl ZIndex {
    fn new(points: &[Point3]) -> ZIndex {
        let z0 = Z_RANGE.0 - 0.5;
        let bins = ((Z_RANGE.1 + 1.0 - z0) / BIN) as usize;
        let bin = |z: f32| (((z - z0) / BIN).max(0.0) as usize).min(bins - 1);
        let mut offsets = vec![0usize; bins + 1];
        for p in points {
            offsets[bin(p.z) + 1] += 1;
        }
        for b in 0..bins {
            offsets[b + 1] += offsets[b];
        }
        let mut fill = offsets.clone();
        let mut order = vec![0u32; points.len()];
        for (i, p) in points.iter().enumerate() {
            let b = bin(p.z);
            order[fill[b]] = i as u32;
            fill[b] += 1;
        }
        ZIndex { z0, offsets, order }
    }

    /// Indices of the points with `lo <= z <= hi` (and a few from the edge bins).
    fn band(&self, lo: f32, hi: f32) -> &[u32] {
        let bins = self.offsets.len() - 1;
        let b0 = (((lo - self.z0) / BIN).max(0.0) as usize).min(bins - 1);
        let b1 = (((hi - self.z0) / BIN).max(0.0) as usize).min(bins - 1);
        &self.order[self.offsets[b0]..self.offsets[b1 + 1]]
    }
}

/// The heights of the points in each column of a grid over the surfaces' bounds,
/// sorted (compressed rows), for headroom look-ups.
struct Columns {
    origin: Point2,
    cell: f32,
    nx: usize,
    ny: usize,
    offsets: Vec<usize>,
    zs: Vec<f32>,
}

impl Columns {
    fn new(points: &[Point3], surfaces: &[Surface]) -> Option<Columns> {
        let first = surfaces.first()?;
        let cell = first.grid.cell;
        let (mut lo, mut hi) = (
            Point2::new(f32::MAX, f32::MAX),
            Point2::new(f32::MIN, f32::MIN),
        );
        for s in surfaces {
            let g = &s.grid;
            lo = Point2::new(lo.x.min(g.origin.x), lo.y.min(g.origin.y));
            hi = Point2::new(
                hi.x.max(g.origin.x + g.nx as f32 * cell),
                hi.y.max(g.origin.y + g.ny as f32 * cell),
            );
        }
        let nx = ((hi.x - lo.x) / cell).ceil() as usize + 1;
        let ny = ((hi.y - lo.y) / cell).ceil() as usize + 1;
        let index = |p: &Point3| -> Option<usize> {
            let ix = ((p.x - lo.x) / cell).floor();
            let iy = ((p.y - lo.y) / cell).floor();
            (ix >= 0.0 && iy >= 0.0 && (ix as usize) < nx && (iy as usize) < ny)
                .then(|| iy as usize * nx + ix as usize)
        };
        let mut offsets = vec![0usize; nx * ny + 1];
        for p in points {
            if let Some(c) = index(p) {
                offsets[c + 1] += 1;
            }
        }
        for c in 0..nx * ny {
            offsets[c + 1] += offsets[c];
        }
        let mut fill = offsets.clone();
        let mut zs = vec![0f32; offsets[nx * ny]];
        for p in points {
            if let Some(c) = index(p) {
                zs[fill[c]] = p.z;
                fill[c] += 1;
            }
        }
        for c in 0..nx * ny {
            zs[offsets[c]..offsets[c + 1]].sort_unstable_by(f32::total_cmp);
        }
        Some(Columns {
            origin: lo,
            cell,
            nx,
            ny,
            offsets,
            zs,
        })
    }

    /// Sorted heights of the points in the column containing (x, y).
    fn column(&self, x: f32, y: f32) -> &[f32] {
        let ix = ((x - self.origin.x) / self.cell).floor();
        let iy = ((y - self.origin.y) / self.cell).floor();
        if ix < 0.0 || iy < 0.0 || ix as usize >= self.nx || iy as usize >= self.ny {
            return &[];
        }
        let c = iy as usize * self.nx + ix as usize;
        &self.zs[self.offsets[c]..self.offsets[c + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slab(x0: f32, x1: f32, y0: f32, y1: f32, z: f32, step: f32) -> Vec<Point3> {
        let mut v = Vec::new();
        let mut x = x0;
        while x < x1 {
            let mut y = y0;
            while y < y1 {
                v.push(Point3::new(x, y, z));
                y += step;
            }
            x += step;
        }
        v
    }

    #[test]
    fn floor_desk_and_keyboard_hole() {
        let mut pts = slab(-2.0, 2.0, -2.0, 2.0, 0.0, 0.02);
        // A desk 1.2 x 0.6 at 0.74 with a keyboard-sized hole (no points) in it.
        pts.extend(
            slab(0.0, 1.2, 0.0, 0.6, 0.74, 0.02)
                .into_iter()
                .filter(|p| !(p.x > 0.4 && p.x < 0.85 && p.y > 0.2 && p.y < 0.35)),
        );
        // The keyboard top, 3 cm above the desk.
        pts.extend(slab(0.4, 0.85, 0.2, 0.35, 0.77, 0.02));
        // A wall (vertical line of points) at x = -1.9.
        for i in 0..100 {
            for j in 0..200 {
                pts.push(Point3::new(-1.9, -2.0 + j as f32 * 0.02, i as f32 * 0.02));
            }
        }
        let c = PointCloud::from_points(pts);
        let s = extract_surfaces(&c, &SurfaceSettings::default());
        let floor: Vec<_> = s.iter().filter(|s| s.kind == SurfaceKind::Floor).collect();
        let desks: Vec<_> = s.iter().filter(|s| s.kind == SurfaceKind::Table).collect();
        assert_eq!(
            floor.len(),
            1,
            "{:?}",
            s.iter()
                .map(|s| (s.kind, s.height, s.area))
                .collect::<Vec<_>>()
        );
        assert_eq!(desks.len(), 1, "the keyboard must not split the desk");
        let d = desks[0];
        assert!((d.height - 0.74).abs() < 0.005);
        assert!((d.area - 0.72).abs() < 0.06, "desk area {}", d.area);
        assert!(
            d.grid.contains(0.6, 0.3),
            "the hole under the keyboard is filled"
        );
        // Headroom: 3 cm under the keyboard, infinite elsewhere on the desk.
        let (ix, iy) = d.grid.cell_of(0.6, 0.28).unwrap();
        assert!((d.grid.headroom[iy * d.grid.nx + ix] - 0.03).abs() < 0.01);
        let (ix, iy) = d.grid.cell_of(0.1, 0.1).unwrap();
        assert!(d.grid.headroom[iy * d.grid.nx + ix].is_infinite());
        // The floor under the desk has 0.74 m of headroom.
        let f = floor[0];
        let (ix, iy) = f.grid.cell_of(0.1, 0.1).unwrap();
        assert!((f.grid.headroom[iy * f.grid.nx + ix] - 0.74).abs() < 0.01);
        // The polygon is counter-clockwise and covers the desk.
        assert!(super::super::polygon::signed_area(&d.polygon) >= d.area * 0.99);
        // Ids follow the order.
        for (i, s) in s.iter().enumerate() {
            assert_eq!(s.id, i);
        }
    }

    #[test]
    fn kinds_from_height_and_area() {
        assert_eq!(kind_for(0.02, 10.0), SurfaceKind::Floor);
        assert_eq!(kind_for(0.45, 0.2), SurfaceKind::Seat);
        assert_eq!(kind_for(0.42, 0.6), SurfaceKind::LowTable);
        assert_eq!(kind_for(0.75, 0.5), SurfaceKind::Table);
        assert_eq!(kind_for(1.3, 0.3), SurfaceKind::Shelf);
        assert_eq!(kind_for(1.9, 0.3), SurfaceKind::HighShelf);
    }

    #[test]
    fn bad_settings_give_nothing() {
        let c = PointCloud::from_points(slab(0.0, 1.0, 0.0, 1.0, 0.0, 0.02));
        let bad = SurfaceSettings {
            cell: 0.0,
            ..SurfaceSettings::default()
        };
        assert!(extract_surfaces(&c, &bad).is_empty());
    }
}
