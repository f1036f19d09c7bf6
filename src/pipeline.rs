//! The orchestrator: one object per stage, built from one flat config whose fields
//! carry defaults. `Perception::run` reads like SPEC section 3: preprocess, gravity,
//! surfaces, voxels. Later stages (poses, sampling, arrangement) build on [`Scene`].

use crate::cloud::{self, NormalSettings, Orientation, OutlierSettings, PointCloud};
use crate::math::Point3;
use crate::scene::{
    self, Frame, GravitySettings, Surface, SurfaceSettings, VoxelGrid, VoxelSettings,
};
use std::time::Instant;

/// Every setting of the perception stages, with defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PerceptionConfig {
    /// Voxel down-sampling size, metres (default 0.02).
    pub downsample: f32,
    /// Statistical outlier removal.
    pub outliers: OutlierSettings,
    /// Normal estimation.
    pub normals: NormalSettings,
    /// Up and floor.
    pub gravity: GravitySettings,
    /// Support surfaces.
    pub surfaces: SurfaceSettings,
    /// Occupancy grid.
    pub voxels: VoxelSettings,
    /// Seed of every random choice (RANSAC).
    pub seed: u64,
    /// `--single-view X,Y,Z`: an unorganised cloud that is one view from this origin
    /// (scan frame, metres), perceived as an organised view is (default none).
    #[serde(default)]
    pub single_view: Option<[f32; 3]>,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        PerceptionConfig {
            downsample: 0.02,
            outliers: OutlierSettings::default(),
            normals: NormalSettings::default(),
            gravity: GravitySettings::default(),
            surfaces: SurfaceSettings::default(),
            voxels: VoxelSettings::default(),
            seed: 0,
            single_view: None,
        }
    }
}

impl PerceptionConfig {
    /// Smallest and largest `downsample`, metres.
    pub const DOWNSAMPLE_RANGE: std::ops::RangeInclusive<f32> = 0.001..=0.5;

    /// An error naming the bad setting, or Ok: `downsample` within
    /// [`Self::DOWNSAMPLE_RANGE`], `gravity.up_hint` a direction
    /// ([`crate::scene::unit_up`]), `single_view` finite.
    pub fn validate(&self) -> crate::Result<()> {
        let (lo, hi) = Self::DOWNSAMPLE_RANGE.into_inner();
        let v = self.downsample;
        if !(v.is_finite() && Self::DOWNSAMPLE_RANGE.contains(&v)) {
            return Err(crate::Error::invalid(
                "downsample",
                format!("must be between {lo} and {hi} metres, got {v}"),
            ));
        }
        if let Some(up) = self.gravity.up_hint {
            crate::scene::unit_up(up)?;
        }
        if let Some(o) = self.single_view {
            if !o.iter().all(|x| x.is_finite()) {
                return Err(crate::Error::invalid(
                    "single_view",
                    format!("the view origin must be finite, got {o:?}"),
                ));
            }
        }
        Ok(())
    }
}

/// A perceived scene in the canonical frame (z up, floor at z = 0).
#[derive(Debug, Clone)]
pub struct Scene {
    /// The preprocessed cloud, canonical frame, with normals.
    pub cloud: PointCloud,
    /// Up, floor, and `canonical_from_sensor`.
    pub frame: Frame,
    /// Support surfaces.
    pub surfaces: Vec<Surface>,
    /// Occupancy for collision and support checks.
    pub voxels: VoxelGrid,
    /// Sensor origin in the canonical frame, for single views.
    pub sensor: Option<Point3>,
    /// Milliseconds per stage, in order.
    pub timings_ms: Vec<(&'static str, f64)>,
}

/// The perception pipeline.
#[derive(Debug, Clone, Default)]
pub struct Perception {
    config: PerceptionConfig,
}

impl Perception {
    /// A pipeline with `config`, or the error of [`PerceptionConfig::validate`].
    pub fn new(config: &PerceptionConfig) -> crate::Result<Self> {
        config.validate()?;
        Ok(Perception { config: *config })
    }

    /// Its settings.
    pub fn config(&self) -> &PerceptionConfig {
        &self.config
    }

    /// Raw sensor-frame cloud in, canonical scene out.
    pub fn run(&self, raw: &PointCloud) -> crate::Result<Scene> {
        let c = &self.config;
        let mut timings = Vec::new();
        let mut clock = Instant::now();
        let mut lap = |name: &'static str, timings: &mut Vec<(&'static str, f64)>| {
            timings.push((name, clock.elapsed().as_secs_f64() * 1e3));
            clock = Instant::now();
        };

        let mut cloud = cloud::voxel_downsample(raw, c.downsample);
        lap("downsample", &mut timings);
        cloud = cloud::remove_statistical_outliers(&cloud, &c.outliers);
        lap("outliers", &mut timings);
        // A single view (organised, or `single_view`) is seen from its sensor: normals
        // face it, free space is ray-cast from it, seats are completed behind backrests.
        let single_view = raw.is_organised() || c.single_view.is_some();
        if let Some(o) = c.single_view {
            cloud.sensor_origin = Some(Point3::new(o[0], o[1], o[2]));
        }
        let orientation = Orientation::Toward(cloud.sensor_origin.unwrap_or(Point3::origin()));
        cloud::estimate_normals(&mut cloud, &c.normals, orientation);
        lap("normals", &mut timings);

        let mut rng = crate::rng::stream(c.seed, "gravity", 0);
        let mut frame = scene::find_frame(&cloud, &c.gravity, &mut rng)?;
        if let Some(w) = sparse_warning(&cloud) {
            frame.warnings.push(w);
        }
        cloud.transform(&frame.canonical_from_sensor);
        if !single_view {
            // Fused scans have no single viewpoint: orient normals up (SPEC 3.2).
            if let Some(normals) = &mut cloud.normals {
                for n in normals.iter_mut().filter(|n| n.z < 0.0) {
                    *n = -*n;
                }
            }
        }
        lap("gravity", &mut timings);

        let mut surfaces = scene::extract_surfaces(&cloud, &c.surfaces);
        if let Some(ceiling) = frame.ceiling {
            // Nothing stands on a ceiling (see `Frame::ceiling`).
            surfaces.retain(|s| (s.height - ceiling).abs() > CEILING_BAND);
            surfaces.iter_mut().enumerate().for_each(|(i, s)| s.id = i);
        }
        lap("surfaces", &mut timings);

        let sensor = if single_view {
            Some(cloud.sensor_origin.unwrap_or(Point3::from(
                frame.canonical_from_sensor.translation.vector.cast::<f32>(),
            )))
        } else {
            None
        };
        // Occupancy from every raw point: outlier removal may drop a small real object.
        let raw_canonical = transform_points(&raw.points, &frame.canonical_from_sensor);
        let voxels = VoxelGrid::from_points(&raw_canonical, sensor, &c.voxels);
        lap("voxels", &mut timings);

        // What each surface is (bed, sofa, counter, cabinet top...): an addition to the
        // paper, read by the `human` method and the reports.
        scene::classify_surfaces(&mut surfaces, &cloud, &voxels);
        lap("furniture", &mut timings);

        Ok(Scene {
            cloud,
            frame,
            surfaces,
            voxels,
            sensor,
            timings_ms: timings,
        })
    }
}

/// Surfaces within this height of a ceiling are the ceiling itself, metres.
const CEILING_BAND: f32 = 0.05;

/// Applies `t` to every point, in parallel (order kept).
fn transform_points(points: &[Point3], t: &crate::math::Rigid) -> Vec<Point3> {
    use rayon::prelude::*;
    let r = t.rotation.to_rotation_matrix().matrix().cast::<f32>();
    let tr = t.translation.vector.cast::<f32>();
    points
        .par_iter()
        .map(|p| Point3::from(r * p.coords + tr))
        .collect()
}

/// A warning when the preprocessed cloud is too sparse to trust small surfaces: its
/// median nearest-neighbour spacing is above [`scene::SPARSE_SPACING`] (8 cm).
pub fn sparse_warning(cloud: &PointCloud) -> Option<String> {
    let spacing = scene::point_spacing(&cloud.points)?;
    (spacing > scene::SPARSE_SPACING).then(|| {
        format!(
            "{}: the cloud is sparse (median point spacing {:.1} cm after down-sampling, \
             above {:.0} cm): seats, small tables and shelves may be missed or cut; \
             use a denser scan, or a smaller --voxel if the scan itself is denser",
            cloud.provenance.path.display(),
            spacing * 100.0,
            scene::SPARSE_SPACING * 100.0
        )
    })
}
