//! Gravity and floor: the up direction and floor plane with no user hint (SPEC 3.3).
//!
//! 1. Candidate up directions: the dominant plane orientations of the scan (both signs),
//!    plus the priors (camera -y for camera views, +z for other scans).
//! 2. Along each, the floor is the lowest large plane ([`super::floor_candidates`]); it
//!    must have (almost) nothing below it and the sensor above it.
//! 3. Each floor is scored by agreement with the prior, its size, and walls
//!    (large planes perpendicular to it); the best wins, and the margin over the best
//!    clearly different up is the confidence.
//! 4. A camera view whose "floor" covers little of the view frustum's footprint on it
//!    (a table seen from above, with nothing beyond its edges), or a scan where every
//!    horizontal plane has points below it, has no visible floor: the dominant horizontal
//!    plane is used instead ([`UpSource::TableFallback`]), see [`Frame`].

use super::floor_candidates::{dominant_orientations, largest_plane, lowest_plane, FloorFit};
use super::plane::Plane;
use crate::cloud::PointCloud;
use crate::math::{Point3, Rigid, Vector3};

/// Height given to the table plane when a scan shows no floor (the fallback), metres:
/// the middle of the desk heights of SPEC Appendix A (0.72-0.76).
pub const FALLBACK_TABLE_HEIGHT: f32 = 0.74;

/// Largest share of points allowed below a floor (noise, reflections), 0-1.
const MAX_BELOW: f32 = 0.02;
/// Points used for the candidate search (a deterministic stride sample above this).
const WORK_POINTS: usize = 80_000;
/// A camera-view floor must cover at least this share of its frustum footprint.
const MIN_FLOOR_COVERAGE: f32 = 0.88;

/// Where the up direction came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum UpSource {
    /// Found in the data (floor plane, confirmed by walls).
    Floor,
    /// No floor: the dominant horizontal plane (a table) was used.
    TableFallback,
    /// Given by the user with `--up`.
    Hint,
}

/// Gravity settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GravitySettings {
    /// User override of up in the sensor frame (`--up x,y,z`), normalised.
    pub up_hint: Option<[f32; 3]>,
    /// Plane inlier distance, metres (default 0.02).
    pub plane_threshold: f32,
    /// Smallest plane, as a fraction of the points, that may be floor (default 0.03).
    pub min_floor_fraction: f32,
}

/// `up` scaled to unit length; an error unless it is finite and longer than 1e-6.
pub fn unit_up(up: [f32; 3]) -> crate::Result<[f32; 3]> {
    let v = Vector3::from(up);
    let n = v.norm();
    if !(n.is_finite() && n > 1e-6) {
        return Err(crate::Error::invalid(
            "up",
            format!(
                "not a direction (the up vector must be finite and not zero), got {},{},{}",
                up[0], up[1], up[2]
            ),
        ));
    }
    Ok((v / n).into())
}

impl Default for GravitySettings {
    fn default() -> Self {
        GravitySettings {
            up_hint: None,
            plane_threshold: 0.02,
            min_floor_fraction: 0.03,
        }
    }
}

/// The canonical frame of a scan: z up, floor at z = 0.
///
/// Axes: +z is up; +y is the sensor's viewing direction (camera +z) projected on the
/// floor, +x is then the camera's right, so a top-down picture reads like the camera
/// view. When the sensor looks (nearly) along up, as for z-up fused scans, +y is the
/// sensor's +y projected instead, so such scans keep their x and y. The sensor origin
/// (the cloud's `sensor_origin`, else the origin of its coordinates) maps to
/// `(0, 0, sensor_height)`.
///
/// With [`UpSource::TableFallback`] (no floor visible, e.g. a tabletop view) the
/// dominant horizontal plane is taken to be a table [`FALLBACK_TABLE_HEIGHT`] above an
/// unseen floor: the table then sits at z = 0.74 and is a `Table` surface, and nothing
/// of the scan is at floor level.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Frame {
    /// Maps sensor coordinates to canonical ones.
    pub canonical_from_sensor: Rigid,
    /// Floor normal (up) in sensor coordinates.
    pub normal_sensor: Vector3,
    /// Height of the sensor origin above the floor, metres.
    pub sensor_height: f32,
    /// How up was decided.
    pub source: UpSource,
    /// How sure the choice is, 0-1 (margin over the next-best hypothesis).
    pub confidence: f32,
    /// Points on the floor plane (or the fallback plane).
    pub floor_inliers: usize,
    /// Things a user should know (fallbacks, weak evidence).
    pub warnings: Vec<String>,
    /// Height of a horizontal plane taken as the ceiling, metres (no support is kept
    /// there); only with [`UpSource::TableFallback`] when the plane is refuted as a
    /// table and nothing lies above it.
    pub ceiling: Option<f32>,
}

/// One scored floor hypothesis (kept for diagnostics).
#[derive(Debug, Clone, Copy)]
pub struct FloorHypothesis {
    /// The floor plane, normal = up, sensor frame.
    pub plane: Plane,
    /// Share of points on it.
    pub support: f32,
    /// Share of points clearly below it.
    pub below: f32,
    /// Sensor origin height above it, metres.
    pub sensor_height: f32,
    /// Angle between its up and the prior, degrees.
    pub prior_deg: f32,
    /// Share of points on planes perpendicular to it (walls).
    pub walls: f32,
    /// Share of the view frustum's footprint on the plane that holds points
    /// (camera views only; 1 otherwise).
    pub coverage: f32,
    /// Room evidence: furniture-height slabs and a ceiling over it, 0-1.
    pub structure: f32,
    /// Overall score (higher is better); `-inf` when it cannot be a floor.
    pub score: f32,
}

/// Finds up and the floor in `cloud` (sensor frame).
///
/// Errors when the cloud has too few points or no plane at all.
pub fn find_frame<R: rand::Rng>(
    cloud: &PointCloud,
    settings: &GravitySettings,
    rng: &mut R,
) -> crate::Result<Frame> {
    find_frame_explained(cloud, settings, rng).map(|(f, _)| f)
}

/// [`find_frame`], also returning every floor hypothesis it scored (best first).
pub fn find_frame_explained<R: rand::Rng>(
    cloud: &PointCloud,
    settings: &GravitySettings,
    rng: &mut R,
) -> crate::Result<(Frame, Vec<FloorHypothesis>)> {
    let t = settings.plane_threshold;
    if !(t > 0.0 && t < 1.0) {
        return Err(crate::Error::invalid(
            "plane_threshold",
            format!("{t} m; expected a distance in (0, 1) metres"),
        ));
    }
    if !(settings.min_floor_fraction > 0.0 && settings.min_floor_fraction < 1.0) {
        return Err(crate::Error::invalid(
            "min_floor_fraction",
            format!(
                "{}; expected a fraction in (0, 1)",
                settings.min_floor_fraction
            ),
        ));
    }
    if cloud.len() < 100 {
        return Err(stage(format!(
            "{}: only {} points; at least 100 are needed to find the floor",
            cloud.provenance.path.display(),
            cloud.len()
        )));
    }
    let stride = cloud.len().div_ceil(WORK_POINTS);
    let pts: Vec<Point3> = cloud.points.iter().step_by(stride).copied().collect();
    let nrm: Option<Vec<Vector3>> = cloud
        .normals
        .as_ref()
        .map(|ns| ns.iter().step_by(stride).copied().collect());
    let nrm = nrm.as_deref();
    let origin = cloud.sensor_origin.unwrap_or(Point3::origin());
    let camera = cloud.is_organised() || looks_like_camera_view(&pts, &origin);
    // A fused scan without a viewpoint has only its coordinate origin, which may lie on
    // the floor (world-frame maps): then "the sensor is above the floor" proves nothing.
    let sensor_known = cloud.sensor_origin.is_some() || camera;
    let mut warnings = Vec::new();

    if let Some(h) = settings.up_hint {
        let up = Vector3::from(unit_up(h)?);
        let fit = lowest_plane(&pts, nrm, &up, t, settings.min_floor_fraction, true, rng);
        let plane = match fit {
            Some(f) => f.plane,
            None => {
                warnings.push(
                    "no floor plane along the given up; the floor is put at the lowest points"
                        .to_string(),
                );
                Plane {
                    normal: up,
                    offset: -lowest_height(&pts, |p| up.dot(&p.coords)),
                }
            }
        };
        let inliers = count_near(&cloud.points, &plane, t);
        return Ok((
            build_frame(&plane, &origin, UpSource::Hint, 1.0, inliers, warnings),
            Vec::new(),
        ));
    }

    let orientations = dominant_orientations(&pts);
    if orientations.is_empty() {
        return Err(stage(format!(
            "{}: no planar structure found; give --up x,y,z",
            cloud.provenance.path.display()
        )));
    }
    let evidence = Evidence {
        pts: &pts,
        normals: nrm,
        origin: &origin,
        sensor_known,
        orientations: &orientations,
        camera,
    };
    let cam_prior = -Vector3::y();
    let z_prior = Vector3::z();
    let mut hyps: Vec<FloorHypothesis> = Vec::new();
    let mut fallbacks: Vec<FloorHypothesis> = Vec::new();
    for o in &orientations {
        for up in [o.dir, -o.dir] {
            let prior_deg = if camera {
                angle_deg(&up, &cam_prior)
            } else {
                // A fused scan is z-up or in its first camera's frame: both priors.
                angle_deg(&up, &z_prior).min(angle_deg(&up, &cam_prior))
            };
            if prior_deg > 75.0 {
                continue;
            }
            let Some(fit) =
                lowest_plane(&pts, nrm, &up, t, settings.min_floor_fraction, false, rng)
            else {
                continue;
            };
            let h = evidence.hypothesis(&fit, prior_deg);
            if h.score > f32::NEG_INFINITY {
                hyps.push(h);
            } else {
                fallbacks.push(h);
            }
            // The largest slab along this up may be the table of a tabletop view
            // (the fallback when no floor is accepted).
            if let Some(big) = largest_plane(&pts, nrm, &up, t, settings.min_floor_fraction, rng) {
                let mut h = evidence.hypothesis(&big, prior_deg);
                h.score = f32::NEG_INFINITY;
                fallbacks.push(h);
            }
        }
    }
    hyps.sort_by(|a, b| b.score.total_cmp(&a.score));

    let best_floor = hyps.first().copied();
    match best_floor {
        Some(best) if best.coverage >= MIN_FLOOR_COVERAGE => {
            let confidence = confidence_of(&best, &hyps);
            if confidence < 0.3 {
                warnings.push(format!(
                    "the floor is uncertain (confidence {confidence:.2}); give --up x,y,z if it is wrong"
                ));
            }
            let inliers = count_near(&cloud.points, &best.plane, t);
            let frame = build_frame(
                &best.plane,
                &origin,
                UpSource::Floor,
                confidence,
                inliers,
                warnings,
            );
            Ok((frame, hyps))
        }
        _ => {
            // No visible floor: the dominant horizontal plane is a table.
            let mut all: Vec<FloorHypothesis> = hyps.iter().chain(&fallbacks).copied().collect();
            all.retain(|h| h.sensor_height > 0.05 && h.prior_deg < 75.0);
            all.sort_by(|a, b| {
                let key = |h: &FloorHypothesis| h.support * (1.0 - h.prior_deg / 90.0);
                key(b).total_cmp(&key(a))
            });
            let Some(&best) = all.first() else {
                return Err(stage(format!(
                    "{}: no floor and no horizontal plane found; give --up x,y,z",
                    cloud.provenance.path.display()
                )));
            };
            // A table stands on the floor: a plane with much of the scan far below the
            // floor it implies is no table (a wall fragment under its ceiling).
            let deep = |h: &FloorHypothesis| {
                share_below(&pts, &h.plane, FALLBACK_TABLE_HEIGHT + TABLE_FLOOR_SLACK)
            };
            let frame = if let Some(&table) = all.iter().find(|h| deep(h) <= MAX_BELOW_TABLE_FLOOR)
            {
                let inliers = count_near(&cloud.points, &table.plane, t);
                warnings.push(format!(
                    "no floor visible: up is the normal of the dominant horizontal plane \
                     ({:.0}% of the points, {:.2} m below the sensor), taken as a table \
                     {FALLBACK_TABLE_HEIGHT} m above an unseen floor",
                    100.0 * table.support,
                    table.sensor_height
                ));
                let floor = Plane {
                    normal: table.plane.normal,
                    offset: table.plane.offset + FALLBACK_TABLE_HEIGHT,
                };
                let confidence = 0.5 * confidence_of(&table, &all);
                build_frame(
                    &floor,
                    &origin,
                    UpSource::TableFallback,
                    confidence,
                    inliers,
                    warnings,
                )
            } else {
                plane_over_deep_scan(cloud, &pts, &best, &all, &origin, t, warnings)
            };
            let mut report = hyps;
            report.extend(fallbacks);
            Ok((frame, report))
        }
    }
}

/// Slack below the floor a table fallback implies before points there refute it,
/// metres (0.30): a counter is up to ~0.9-1.0 m high, depth noise and reflections
/// reach a little further.
const TABLE_FLOOR_SLACK: f32 = 0.30;
/// Largest share of points allowed that far below a fallback table's floor.
const MAX_BELOW_TABLE_FLOOR: f32 = 0.05;
/// Largest share of points above a plane taken as the ceiling (noise, a lamp cord).
const MAX_ABOVE_CEILING: f32 = 0.01;

/// The "lowest points" of `pts` along a height `h`: its 0.5 % quantile (robust to a
/// few stray points below the rest), 0 for no points.
fn lowest_height(pts: &[Point3], h: impl Fn(&Point3) -> f32) -> f32 {
    let mut hs: Vec<f32> = pts.iter().map(h).collect();
    if hs.is_empty() {
        return 0.0;
    }
    let k = hs.len() / 200;
    *hs.select_nth_unstable_by(k, f32::total_cmp).1
}

/// Share of `pts` more than `depth` metres below `plane` (its normal is up).
fn share_below(pts: &[Point3], plane: &Plane, depth: f32) -> f32 {
    let n = pts.iter().filter(|p| plane.distance(p) < -depth).count();
    n as f32 / pts.len().max(1) as f32
}

/// No floor, and the dominant horizontal plane `best` has much of the scan farther
/// below it than any table's floor: up is still its normal, but the floor is put at
/// the lowest points (0.5 % quantile: heights are then lower bounds), and when
/// nothing lies above the plane it is the ceiling (`Frame::ceiling`, where nothing is
/// placed): a fused fragment of a wall under its ceiling.
fn plane_over_deep_scan(
    cloud: &PointCloud,
    pts: &[Point3],
    best: &FloorHypothesis,
    all: &[FloorHypothesis],
    origin: &Point3,
    t: f32,
    mut warnings: Vec<String>,
) -> Frame {
    let above = pts
        .iter()
        .filter(|p| best.plane.distance(p) > 2.5 * t)
        .count() as f32
        / pts.len().max(1) as f32;
    let height = (-lowest_height(pts, |p| best.plane.distance(p))).max(0.0);
    let ceiling = above <= MAX_ABOVE_CEILING;
    warnings.push(format!(
        "no floor visible: the dominant horizontal plane ({:.0}% of the points) has {:.0}% \
         of the scan more than {:.2} m below it, so it is no table; {} the floor is put \
         at the lowest points, {height:.2} m below it (heights are lower bounds); give \
         --up x,y,z if this is wrong",
        100.0 * best.support,
        100.0 * share_below(pts, &best.plane, FALLBACK_TABLE_HEIGHT + TABLE_FLOOR_SLACK),
        FALLBACK_TABLE_HEIGHT + TABLE_FLOOR_SLACK,
        if ceiling {
            "nothing lies above it, so it is taken as the ceiling (nothing is put there);"
        } else {
            "it is kept as a high surface;"
        }
    ));
    let floor = Plane {
        normal: best.plane.normal,
        offset: best.plane.offset + height,
    };
    let inliers = count_near(&cloud.points, &best.plane, t);
    let mut frame = build_frame(
        &floor,
        origin,
        UpSource::TableFallback,
        0.25 * confidence_of(best, all),
        inliers,
        warnings,
    );
    frame.ceiling = ceiling.then_some(height);
    frame
}

fn stage(problem: String) -> crate::Error {
    crate::Error::Stage {
        stage: "gravity",
        problem,
    }
}

/// What one scan offers every floor hypothesis: the work points, their normals, the
/// viewpoint and the dominant orientations.
struct Evidence<'a> {
    pts: &'a [Point3],
    normals: Option<&'a [Vector3]>,
    origin: &'a Point3,
    /// False for a fused scan with no viewpoint: its coordinate origin proves nothing.
    sensor_known: bool,
    orientations: &'a [super::floor_candidates::Orientation],
    camera: bool,
}

impl Evidence<'_> {
    /// Scores one floor fit.
    fn hypothesis(&self, fit: &FloorFit, prior_deg: f32) -> FloorHypothesis {
        let Evidence {
            pts,
            normals,
            origin,
            sensor_known,
            orientations,
            camera,
        } = *self;
        let up = fit.plane.normal;
        let sensor_height = fit.plane.distance(origin);
        let walls: f32 = orientations
            .iter()
            .filter(|o| o.dir.dot(&up).abs() < 10f32.to_radians().sin())
            .map(|o| o.weight)
            .sum();
        let coverage = if camera {
            frustum_coverage(pts, origin, &fit.plane)
        } else {
            1.0
        };
        let valid = fit.below <= MAX_BELOW
            && (!sensor_known || sensor_height > 0.1)
            && (!camera || sensor_height < 3.5);
        let prior = 1.0 - (prior_deg / 75.0).powi(2);
        let structure = room_structure(pts, normals, &fit.plane);
        let score = if valid {
            2.0 * prior + (fit.support / 0.2).min(1.0) + 0.5 * (walls / 0.2).min(1.0) + structure
                - 10.0 * fit.below
        } else {
            f32::NEG_INFINITY
        };
        FloorHypothesis {
            plane: fit.plane,
            support: fit.support,
            below: fit.below,
            sensor_height,
            prior_deg,
            walls,
            coverage,
            structure,
            score,
        }
    }
}

/// Evidence that `floor` is a room's floor from what stands on it and what is over it
/// (0-1): horizontal slabs at furniture heights (0.3-1.2 m: seats, tables) that stand
/// out of the height histogram, and a ceiling-like slab 2.1-3.4 m above.
fn room_structure(pts: &[Point3], normals: Option<&[Vector3]>, floor: &Plane) -> f32 {
    const BIN: f32 = 0.02;
    const TOP: f32 = 3.4;
    let bins = (TOP / BIN) as usize;
    let mut hist = vec![0u32; bins];
    for (i, p) in pts.iter().enumerate() {
        // With normals only points facing along up count (walls drop out).
        if normals.is_some_and(|ns| ns[i].dot(&floor.normal).abs() < 0.8) {
            continue;
        }
        let h = floor.distance(p);
        if h > 0.0 && h < TOP {
            hist[((h / BIN) as usize).min(bins - 1)] += 1;
        }
    }
    let n = pts.len().max(1) as f32;
    let slab = |b: usize| {
        hist[b.saturating_sub(1)..(b + 2).min(bins)]
            .iter()
            .sum::<u32>() as f32
    };
    // A slab stands out when it holds twice the points of the same width 10-20 cm
    // around it, and 0.3% of the points more.
    let stands_out = |b: usize| {
        let around: Vec<f32> = (5..10)
            .flat_map(|k| [b.checked_sub(k), Some(b + k).filter(|&i| i < bins)])
            .flatten()
            .map(|i| hist[i] as f32)
            .collect();
        let mean = around.iter().sum::<f32>() / around.len().max(1) as f32;
        let background = 3.0 * mean;
        slab(b) >= 2.0 * background.max(1.0) && slab(b) - background >= 0.003 * n
    };
    let (f0, f1) = ((0.3 / BIN) as usize, (1.2 / BIN) as usize);
    let mut furniture = 0;
    let mut b = f0;
    while b < f1 {
        if slab(b) >= 0.003 * n
            && stands_out(b)
            && (b == 0 || slab(b) >= slab(b - 1))
            && slab(b) >= slab(b + 1)
        {
            furniture += 1;
            b += 5; // 10 cm apart
        } else {
            b += 1;
        }
    }
    let ceiling = ((2.1 / BIN) as usize..bins - 1).any(|b| slab(b) >= 0.02 * n && stands_out(b));
    0.25 * furniture.min(2) as f32 + if ceiling { 0.5 } else { 0.0 }
}

/// Margin of `best` over the best hypothesis whose up differs by more than 15 degrees,
/// mapped to 0-1.
fn confidence_of(best: &FloorHypothesis, hyps: &[FloorHypothesis]) -> f32 {
    let rival = hyps
        .iter()
        .filter(|h| h.score > f32::NEG_INFINITY)
        .filter(|h| angle_deg(&h.plane.normal, &best.plane.normal) > 15.0)
        .map(|h| h.score)
        .fold(f32::NEG_INFINITY, f32::max);
    if rival == f32::NEG_INFINITY {
        return 1.0;
    }
    (1.0 - (-(best.score - rival).max(0.0) / 0.7).exp()).clamp(0.0, 1.0)
}

fn angle_deg(a: &Vector3, b: &Vector3) -> f32 {
    a.normalize()
        .dot(&b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

fn count_near(points: &[Point3], plane: &Plane, t: f32) -> usize {
    super::plane::count_inliers(points, plane, t)
}

/// Kinect-like field of view, as tangents (horizontal, vertical half angles).
const FOV_TAN: (f32, f32) = (0.62, 0.47);
/// The inner part of the field of view used for coverage (Kinect borders are often blank).
const INNER_TAN: (f32, f32) = (0.56, 0.42);
/// Farthest floor hit counted in the coverage, metres.
const COVERAGE_RANGE: f32 = 5.0;

/// True when (almost) every point lies in front of `origin` within a camera frustum
/// looking along +z: a single view in its camera frame, even if stored unorganised.
fn looks_like_camera_view(pts: &[Point3], origin: &Point3) -> bool {
    let inside = pts
        .iter()
        .filter(|p| {
            let d = *p - origin;
            d.z > 0.1 && (d.x / d.z).abs() < FOV_TAN.0 * 1.3 && (d.y / d.z).abs() < FOV_TAN.1 * 1.3
        })
        .count();
    inside as f32 > 0.99 * pts.len() as f32
}

/// Share of the angular bins whose ray from the sensor hits `plane` within 5 m that
/// hold points. A floor fills its footprint (or is hidden by things standing on it); a
/// table seen from above leaves the rays beyond its edges empty or hitting lower things.
fn frustum_coverage(pts: &[Point3], origin: &Point3, plane: &Plane) -> f32 {
    const NX: usize = 40;
    const NY: usize = 30;
    let mut seen = vec![false; NX * NY];
    let bin = |tx: f32, ty: f32| -> Option<usize> {
        let bx = ((tx / INNER_TAN.0 + 1.0) * 0.5 * NX as f32).floor();
        let by = ((ty / INNER_TAN.1 + 1.0) * 0.5 * NY as f32).floor();
        (bx >= 0.0 && by >= 0.0 && bx < NX as f32 && by < NY as f32)
            .then(|| by as usize * NX + bx as usize)
    };
    for p in pts {
        let d = p - origin;
        if d.z > 0.05 {
            if let Some(b) = bin(d.x / d.z, d.y / d.z) {
                seen[b] = true;
            }
        }
    }
    let h = plane.distance(origin);
    let (mut foot, mut covered) = (0usize, 0usize);
    for by in 0..NY {
        for bx in 0..NX {
            let tx = ((bx as f32 + 0.5) / NX as f32 * 2.0 - 1.0) * INNER_TAN.0;
            let ty = ((by as f32 + 0.5) / NY as f32 * 2.0 - 1.0) * INNER_TAN.1;
            let r = Vector3::new(tx, ty, 1.0).normalize();
            let down = -plane.normal.dot(&r);
            if down <= 1e-3 || h / down > COVERAGE_RANGE {
                continue;
            }
            foot += 1;
            // A bin counts as seen when it or a 4-neighbour holds points (small
            // dropouts on dark or glossy things are not a missing floor).
            let near = |x: usize, y: usize| seen[y * NX + x];
            let hit = near(bx, by)
                || (bx > 0 && near(bx - 1, by))
                || (bx + 1 < NX && near(bx + 1, by))
                || (by > 0 && near(bx, by - 1))
                || (by + 1 < NY && near(bx, by + 1));
            covered += hit as usize;
        }
    }
    if foot < 20 {
        return 0.0;
    }
    covered as f32 / foot as f32
}

/// The frame with `floor` at z = 0 (normal = up) and the sensor origin above (0, 0).
fn build_frame(
    floor: &Plane,
    origin: &Point3,
    source: UpSource,
    confidence: f32,
    inliers: usize,
    warnings: Vec<String>,
) -> Frame {
    let z = floor.normal.cast::<f64>().normalize();
    let zs = nalgebra::Vector3::<f64>::z();
    let forward = if zs.dot(&z).abs() < 0.8 {
        zs
    } else {
        nalgebra::Vector3::<f64>::y()
    };
    let y = (forward - forward.dot(&z) * z).normalize();
    let x = y.cross(&z);
    let r = nalgebra::Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
    let rot = nalgebra::UnitQuaternion::from_rotation_matrix(
        &nalgebra::Rotation3::from_matrix_unchecked(r),
    );
    let h = floor.distance(origin) as f64;
    let o = origin.coords.cast::<f64>();
    let t = nalgebra::Vector3::new(0.0, 0.0, h) - rot * o;
    Frame {
        canonical_from_sensor: Rigid::from_parts(t.into(), rot),
        normal_sensor: floor.normal,
        sensor_height: h as f32,
        source,
        confidence,
        floor_inliers: inliers,
        warnings,
        ceiling: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A synthetic camera view: floor 1.2 m below a camera pitched 30 degrees down,
    /// a wall 4 m ahead, and a desk top.
    fn room(pitch_deg: f32) -> PointCloud {
        let mut rng = crate::rng::Rng::seed_from_u64(1);
        let mut world = Vec::new(); // z up, camera at (0, 0, 1.2) looking along +y
        for _ in 0..20_000 {
            let (x, y) = (
                rng.random_range(-2.0..2.0f32),
                rng.random_range(0.3..4.0f32),
            );
            world.push(Point3::new(x, y, rng.random_range(-0.005..0.005)));
        }
        for _ in 0..15_000 {
            let (x, z) = (
                rng.random_range(-2.0..2.0f32),
                rng.random_range(0.0..2.5f32),
            );
            world.push(Point3::new(x, 4.0, z));
        }
        for _ in 0..5_000 {
            let (x, y) = (
                rng.random_range(-0.6..0.6f32),
                rng.random_range(1.5..2.2f32),
            );
            world.push(Point3::new(x, y, 0.75));
        }
        // world -> camera: camera x = world x, camera z = forward pitched down.
        let p = pitch_deg.to_radians();
        let fwd = Vector3::new(0.0, p.cos(), -p.sin());
        let down = Vector3::new(0.0, -p.sin(), -p.cos());
        let pts = world
            .iter()
            .map(|w| {
                let d = w - Point3::new(0.0, 0.0, 1.2);
                Point3::new(d.x, down.dot(&d), fwd.dot(&d))
            })
            .filter(|c| c.z > 0.1 && (c.x / c.z).abs() < 0.6 && (c.y / c.z).abs() < 0.45)
            .collect();
        let mut c = PointCloud::from_points(pts);
        c.sensor_origin = Some(Point3::origin());
        c
    }

    #[test]
    fn finds_a_tilted_floor() {
        for pitch in [0.0f32, 20.0, 40.0] {
            let c = room(pitch);
            let mut rng = crate::rng::stream(0, "gravity", 0);
            let f = find_frame(&c, &GravitySettings::default(), &mut rng).unwrap();
            assert_eq!(f.source, UpSource::Floor, "pitch {pitch}");
            assert!(
                (f.sensor_height - 1.2).abs() < 0.02,
                "pitch {pitch}: {}",
                f.sensor_height
            );
            let tilt = angle_deg(&f.normal_sensor, &-Vector3::y());
            assert!((tilt - pitch).abs() < 1.0, "pitch {pitch}: tilt {tilt}");
            // The sensor maps to (0, 0, h); the floor to z = 0.
            let o = f.canonical_from_sensor * nalgebra::Point3::<f64>::origin();
            assert!(o.x.abs() < 1e-6 && o.y.abs() < 1e-6 && (o.z - 1.2).abs() < 0.02);
        }
    }

    /// A fused fragment of a wall under its ceiling, no floor, in its first camera's
    /// frame (y down, looking along +z at the wall 2 m ahead) as Open3D's
    /// `fragment.pcd` is: the wall 2.4 m wide from 2.1 m below the ceiling up to it,
    /// and a 0.2 m strip of ceiling, 0.95 m below the coordinate origin (a fused
    /// fragment's origin need not be where a camera was). The strip is the only
    /// horizontal plane, but most points lie more than 1.04 m below it, so it is no
    /// table: it is the ceiling, and the floor is put at the lowest points. With a
    /// short wall (0.5 m) it is still taken as a table at 0.74 m.
    #[test]
    fn a_wall_under_its_ceiling_is_no_table() {
        let fragment = |wall: f32| {
            let mut rng = crate::rng::Rng::seed_from_u64(3);
            // World: x right, y forward, z up; camera = (x, -z, y).
            let cam = |x: f32, y: f32, z: f32| Point3::new(x, -z, y);
            let mut pts = Vec::new();
            for _ in 0..20_000 {
                let (x, z) = (rng.random_range(-1.2..1.2f32), rng.random_range(-wall..0.0));
                pts.push(cam(x, 2.0, -0.95 + z));
            }
            for _ in 0..3_000 {
                let (x, y) = (
                    rng.random_range(-1.2..1.2f32),
                    rng.random_range(1.8..2.0f32),
                );
                pts.push(cam(x, y, -0.95 + rng.random_range(-0.003..0.003)));
            }
            PointCloud::from_points(pts)
        };
        let mut rng = crate::rng::stream(0, "gravity", 0);
        let f = find_frame(&fragment(2.1), &GravitySettings::default(), &mut rng).unwrap();
        assert_eq!(f.source, UpSource::TableFallback);
        assert!(f.normal_sensor.y < -0.99, "{:?}", f.normal_sensor);
        let c = f.ceiling.expect("the strip is the ceiling");
        assert!((c - 2.1).abs() < 0.03, "ceiling {c}");
        assert!(
            f.warnings.iter().any(|w| w.contains("ceiling")),
            "{:?}",
            f.warnings
        );
        let mut rng = crate::rng::stream(0, "gravity", 0);
        let f = find_frame(&fragment(0.5), &GravitySettings::default(), &mut rng).unwrap();
        assert_eq!(f.ceiling, None);
        let strip = f.canonical_from_sensor * nalgebra::Point3::new(0.0, 0.95, 1.9);
        assert!(
            (strip.z - f64::from(FALLBACK_TABLE_HEIGHT)).abs() < 0.01,
            "{strip}"
        );
    }

    /// A fused z-up room scan, 5 x 4 x 2.6 m, with a desk and a sofa seat, unorganised.
    fn fused_room() -> Vec<Point3> {
        let mut rng = crate::rng::Rng::seed_from_u64(2);
        let mut pts = Vec::new();
        let mut rect = |n: usize, f: &dyn Fn(f32, f32) -> Point3, pts: &mut Vec<Point3>| {
            for _ in 0..n {
                pts.push(f(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)));
            }
        };
        rect(
            20_000,
            &|a, b| Point3::new(-2.5 + 5.0 * a, -2.0 + 4.0 * b, 0.0),
            &mut pts,
        );
        rect(
            15_000,
            &|a, b| Point3::new(-2.5 + 5.0 * a, -2.0 + 4.0 * b, 2.6),
            &mut pts,
        );
        rect(
            10_000,
            &|a, b| Point3::new(-2.5, -2.0 + 4.0 * a, 2.6 * b),
            &mut pts,
        );
        rect(
            10_000,
            &|a, b| Point3::new(2.5, -2.0 + 4.0 * a, 2.6 * b),
            &mut pts,
        );
        rect(
            10_000,
            &|a, b| Point3::new(-2.5 + 5.0 * a, -2.0, 2.6 * b),
            &mut pts,
        );
        rect(
            10_000,
            &|a, b| Point3::new(-2.5 + 5.0 * a, 2.0, 2.6 * b),
            &mut pts,
        );
        rect(
            3_000,
            &|a, b| Point3::new(1.0 + 1.4 * a, 1.2 + 0.7 * b, 0.74),
            &mut pts,
        );
        rect(
            3_000,
            &|a, b| Point3::new(-2.3 + 2.0 * a, -1.0 + 0.8 * b, 0.44),
            &mut pts,
        );
        pts
    }

    #[test]
    fn fused_scans_z_up_or_in_a_camera_frame() {
        // z up, origin at 1.2 m: the prior and the data agree.
        let pts: Vec<Point3> = fused_room()
            .iter()
            .map(|p| p - Vector3::new(0.0, 0.0, 1.2))
            .collect();
        let c = PointCloud::from_points(pts.clone());
        let mut rng = crate::rng::stream(0, "gravity", 0);
        let f = find_frame(&c, &GravitySettings::default(), &mut rng).unwrap();
        assert_eq!(f.source, UpSource::Floor);
        assert!(f.normal_sensor.z > 0.999, "{:?}", f.normal_sensor);
        assert!((f.sensor_height - 1.2).abs() < 0.02);
        assert!(f.confidence > 0.5, "{}", f.confidence);
        // The same scan in its first camera's frame (x right, y down, z forward).
        let cam: Vec<Point3> = pts.iter().map(|p| Point3::new(p.x, -p.z, p.y)).collect();
        let c = PointCloud::from_points(cam);
        let f = find_frame(&c, &GravitySettings::default(), &mut rng).unwrap();
        let right = f.normal_sensor.dot(&-Vector3::y()) > 0.999;
        // Either the floor is found along -y, or the choice is reported as unsure.
        assert!(
            right || f.confidence < 0.5,
            "up {:?} conf {}",
            f.normal_sensor,
            f.confidence
        );
        eprintln!(
            "camera-frame fused scan: up {:?}, confidence {:.2}",
            f.normal_sensor, f.confidence
        );
    }

    #[test]
    fn up_hint_is_obeyed() {
        let c = room(10.0);
        let s = GravitySettings {
            up_hint: Some([0.0, -1.0, 0.0]),
            ..GravitySettings::default()
        };
        let mut rng = crate::rng::stream(0, "gravity", 0);
        let f = find_frame(&c, &s, &mut rng).unwrap();
        assert_eq!(f.source, UpSource::Hint);
        assert!(angle_deg(&f.normal_sensor, &-Vector3::y()) < 1e-3);
    }

    #[test]
    fn tiny_cloud_is_an_error() {
        let c = PointCloud::from_points(vec![Point3::origin(); 5]);
        let mut rng = crate::rng::stream(0, "gravity", 0);
        assert!(find_frame(&c, &GravitySettings::default(), &mut rng).is_err());
    }
}
