//! Gravity, floor and support surfaces on real scans (SPEC 3.3, 3.4).

use crate::shared_or_skip;
use place_cloud::cloud::{read_pcd, PointCloud};
use place_cloud::math::Point3;
use place_cloud::scene::{fit_plane_ransac, RansacSettings};
use std::collections::HashMap;

/// Plain voxel down-sampling (centroid per voxel), so these tests do not depend on the
/// preprocessing stage.
fn downsample(cloud: &PointCloud, size: f32) -> PointCloud {
    let mut cells: HashMap<(i32, i32, i32), (usize, [f64; 3], usize)> = HashMap::new();
    for (i, p) in cloud.points.iter().enumerate() {
        let k = (
            (p.x / size).floor() as i32,
            (p.y / size).floor() as i32,
            (p.z / size).floor() as i32,
        );
        let e = cells.entry(k).or_insert((i, [0.0; 3], 0));
        e.1[0] += p.x as f64;
        e.1[1] += p.y as f64;
        e.1[2] += p.z as f64;
        e.2 += 1;
    }
    let mut v: Vec<_> = cells.into_values().collect();
    v.sort_by_key(|e| e.0);
    let keep: Vec<usize> = v.iter().map(|e| e.0).collect();
    let mut out = cloud.retain_indices(&keep);
    for (p, e) in out.points.iter_mut().zip(&v) {
        let n = e.2 as f64;
        *p = Point3::new(
            (e.1[0] / n) as f32,
            (e.1[1] / n) as f32,
            (e.1[2] / n) as f32,
        );
    }
    out
}

#[test]
#[ignore]
fn dump_planes() {
    let names = [
        "pcl/office1.pcd",
        "pcl/milk_cartoon_all_small_clorox.pcd",
        "pcl/table_scene_mug_stereo_textured.pcd",
        "pcl/grabber/frame_20121214T142255.814212.pcd",
        "pcl-data/region_growing_rgb_tutorial.pcd",
        "pcl-data/room_scan1.pcd",
        "pcl-data/room_scan2.pcd",
        "pcl-data/pairwise/capture0001.pcd",
        "pcl-data/pairwise/capture0003.pcd",
        "mosd/test43.pcd",
        "mosd/test50.pcd",
    ];
    for name in names {
        let path = shared_or_skip!(name);
        let raw = read_pcd(&path).unwrap();
        let c = downsample(&raw, 0.02);
        let (lo, hi) = c.bounds().unwrap();
        println!(
            "== {name}: raw {} ds {} organised {} origin {:?} bounds {:.2?} {:.2?}",
            raw.len(),
            c.len(),
            raw.is_organised(),
            raw.sensor_origin,
            lo.coords.as_slice(),
            hi.coords.as_slice()
        );
        let mut pts = c.points.clone();
        let n0 = pts.len();
        let mut rng = place_cloud::rng::stream(0, "dump", 0);
        for _ in 0..7 {
            let Some((pl, inl)) = fit_plane_ransac(&pts, &RansacSettings::default(), &mut rng)
            else {
                break;
            };
            let below = c.points.iter().filter(|p| pl.distance(p) < -0.05).count();
            let above = c.points.iter().filter(|p| pl.distance(p) > 0.05).count();
            println!(
                "  plane n=({:+.3},{:+.3},{:+.3}) d={:+.3} inl {} ({:.1}%) neg {:.1}% pos {:.1}%",
                pl.normal.x,
                pl.normal.y,
                pl.normal.z,
                pl.offset,
                inl.len(),
                100.0 * inl.len() as f32 / n0 as f32,
                100.0 * below as f32 / n0 as f32,
                100.0 * above as f32 / n0 as f32
            );
            let set: std::collections::HashSet<usize> = inl.into_iter().collect();
            pts = pts
                .into_iter()
                .enumerate()
                .filter(|(i, _)| !set.contains(i))
                .map(|(_, p)| p)
                .collect();
            if pts.len() < n0 / 50 {
                break;
            }
        }
    }
}

const ALL: [&str; 18] = [
    "pcl/office1.pcd",
    "pcl/milk_cartoon_all_small_clorox.pcd",
    "pcl/table_scene_mug_stereo_textured.pcd",
    "pcl/grabber/frame_20121214T142255.814212.pcd",
    "pcl/grabber/frame_20121214T142256.068683.pcd",
    "pcl/grabber/frame_20121214T142256.332395.pcd",
    "pcl-data/region_growing_rgb_tutorial.pcd",
    "pcl-data/room_scan1.pcd",
    "pcl-data/room_scan2.pcd",
    "pcl-data/pairwise/capture0001.pcd",
    "pcl-data/pairwise/capture0002.pcd",
    "pcl-data/pairwise/capture0003.pcd",
    "pcl-data/pairwise/capture0004.pcd",
    "pcl-data/pairwise/capture0005.pcd",
    "mosd/test43.pcd",
    "mosd/test50.pcd",
    "mosd/test55.pcd",
    "mosd/test60.pcd",
];

#[test]
#[ignore]
fn dump_frames() {
    use place_cloud::scene::{find_frame_explained, GravitySettings};
    for name in ALL {
        let path = shared_or_skip!(name);
        let c = downsample(&read_pcd(&path).unwrap(), 0.02);
        let mut rng = place_cloud::rng::stream(0, "gravity", 0);
        let t0 = std::time::Instant::now();
        let (f, hyps) = find_frame_explained(&c, &GravitySettings::default(), &mut rng).unwrap();
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let tilt = f
            .normal_sensor
            .dot(&-place_cloud::math::Vector3::y())
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        println!(
            "== {name} ({} pts, {ms:.1} ms): {:?} h {:.3} up ({:+.3},{:+.3},{:+.3}) tilt {tilt:.1} conf {:.2} inl {} {:?}",
            c.len(), f.source, f.sensor_height, f.normal_sensor.x, f.normal_sensor.y, f.normal_sensor.z,
            f.confidence, f.floor_inliers, f.warnings
        );
        for h in hyps.iter().take(8) {
            println!(
                "   n ({:+.3},{:+.3},{:+.3}) h {:.3} sup {:.3} below {:.3} prior {:.0} walls {:.3} cov {:.2} score {:.2}",
                h.plane.normal.x, h.plane.normal.y, h.plane.normal.z, h.sensor_height, h.support, h.below,
                h.prior_deg, h.walls, h.coverage, h.score
            );
        }
    }
}

/// Reads `path`, down-samples at 2 cm, finds the frame and extracts the surfaces.
fn perceive(
    path: &std::path::Path,
) -> (
    PointCloud,
    PointCloud,
    place_cloud::scene::Frame,
    Vec<place_cloud::scene::Surface>,
) {
    use place_cloud::scene::{extract_surfaces, find_frame, GravitySettings, SurfaceSettings};
    let raw = read_pcd(path).unwrap();
    let mut ds = downsample(&raw, 0.02);
    let mut rng = place_cloud::rng::stream(0, "gravity", 0);
    let frame = find_frame(&ds, &GravitySettings::default(), &mut rng).unwrap();
    ds.transform(&frame.canonical_from_sensor);
    let surfaces = extract_surfaces(&ds, &SurfaceSettings::default());
    (raw, ds, frame, surfaces)
}

/// IoU over points between the labelled table (labels 1..=9) and the points on the
/// largest table-kind surface.
fn table_iou(name: &str) -> Option<f32> {
    use place_cloud::scene::{surface_point_mask, SurfaceKind};
    let path = place_cloud_test_path(name)?;
    let (mut raw, _, frame, surfaces) = perceive(&path);
    let table = surfaces
        .iter()
        .filter(|s| s.kind == SurfaceKind::Table)
        .max_by(|a, b| a.area.total_cmp(&b.area))?;
    raw.transform(&frame.canonical_from_sensor);
    // Kinect noise on the mosd tables is +-7 mm (1st-99th percentile): 1 cm inliers.
    let on = surface_point_mask(&raw, table, 0.01);
    let labels = raw.labels.as_ref().unwrap();
    let (mut inter, mut union) = (0usize, 0usize);
    for (o, l) in on.iter().zip(labels) {
        let t = (1..=9).contains(l);
        inter += (*o && t) as usize;
        union += (*o || t) as usize;
    }
    Some(inter as f32 / union as f32)
}

fn place_cloud_test_path(name: &str) -> Option<std::path::PathBuf> {
    crate::util::shared_cloud(name)
}

#[test]
#[ignore]
fn dump_surfaces() {
    for name in ALL {
        let path = shared_or_skip!(name);
        let t0 = std::time::Instant::now();
        let (_, ds, frame, surfaces) = perceive(&path);
        println!(
            "== {name}: {:?} h {:.3} ({} pts, {:.1} ms incl. read)",
            frame.source,
            frame.sensor_height,
            ds.len(),
            t0.elapsed().as_secs_f64() * 1e3
        );
        for s in &surfaces {
            println!(
                "   #{} {:?} z {:.3} area {:.3} support {} cells {}x{} poly {}",
                s.id,
                s.kind,
                s.height,
                s.area,
                s.support_points,
                s.grid.nx,
                s.grid.ny,
                s.polygon.len()
            );
        }
        if name.starts_with("mosd") {
            println!("   IoU {:?}", table_iou(name));
        }
    }
}

fn tilt_deg(f: &place_cloud::scene::Frame) -> f32 {
    f.normal_sensor
        .dot(&-place_cloud::math::Vector3::y())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[test]
fn office1_floor_is_found_below_the_sensor_and_the_desk_is_a_table() {
    use place_cloud::scene::{SurfaceKind, UpSource};
    let path = shared_or_skip!("pcl/office1.pcd");
    let (_, _, frame, surfaces) = perceive(&path);
    // The largest plane is the far wall; the floor must win anyway.
    assert_eq!(frame.source, UpSource::Floor, "{:?}", frame.warnings);
    assert!(
        (1.1..=1.5).contains(&frame.sensor_height),
        "sensor {:.3} m above the floor",
        frame.sensor_height
    );
    assert!(tilt_deg(&frame) < 15.0, "tilt {}", tilt_deg(&frame));
    let desk = surfaces
        .iter()
        .filter(|s| s.kind == SurfaceKind::Table && (0.65..=0.85).contains(&s.height))
        .max_by(|a, b| a.area.total_cmp(&b.area))
        .expect("a desk");
    assert!(desk.area >= 0.3, "desk area {:.3} m²", desk.area);
    assert!(surfaces
        .iter()
        .any(|s| s.kind == SurfaceKind::Floor && s.area > 1.0));
}

#[test]
fn region_growing_camera_tilt_is_32_degrees_and_the_floor_is_the_big_plane() {
    use place_cloud::scene::UpSource;
    let path = shared_or_skip!("pcl-data/region_growing_rgb_tutorial.pcd");
    let (_, ds, frame, _) = perceive(&path);
    assert_eq!(frame.source, UpSource::Floor);
    let tilt = tilt_deg(&frame);
    assert!((tilt - 32.0).abs() < 3.0, "tilt {tilt:.1} deg");
    assert!(
        frame.floor_inliers as f32 > 0.5 * ds.len() as f32,
        "floor holds {} of {} points",
        frame.floor_inliers,
        ds.len()
    );
}

#[test]
fn bottles_on_a_carpet_stand_on_the_floor() {
    use place_cloud::scene::{SurfaceKind, UpSource};
    let path = shared_or_skip!("pcl/milk_cartoon_all_small_clorox.pcd");
    let (_, _, frame, surfaces) = perceive(&path);
    assert_eq!(frame.source, UpSource::Floor, "{:?}", frame.warnings);
    // Camera about 0.47 m above the carpet, looking 35 degrees down.
    assert!(
        (0.35..=0.6).contains(&frame.sensor_height),
        "{}",
        frame.sensor_height
    );
    assert!((tilt_deg(&frame) - 35.0).abs() < 5.0);
    assert_eq!(surfaces[0].kind, SurfaceKind::Floor);
    assert!(surfaces[0].area > 2.0);
}

#[test]
fn grabber_frames_show_a_floor_not_a_table() {
    // The README calls it a table, but an office chair's star base stands on the same
    // plane as the laptop and the box (height images): it is the floor, ~0.71 m below.
    use place_cloud::scene::UpSource;
    for name in [
        "pcl/grabber/frame_20121214T142255.814212.pcd",
        "pcl/grabber/frame_20121214T142256.068683.pcd",
        "pcl/grabber/frame_20121214T142256.332395.pcd",
    ] {
        let path = shared_or_skip!(name);
        let (_, _, frame, _) = perceive(&path);
        assert_eq!(frame.source, UpSource::Floor, "{name}");
        assert!(
            (frame.sensor_height - 0.71).abs() < 0.05,
            "{name}: {}",
            frame.sensor_height
        );
    }
}

#[test]
fn pairwise_views_agree_on_the_floor() {
    use place_cloud::scene::UpSource;
    let mut heights = Vec::new();
    for k in 1..=5 {
        let path = shared_or_skip!(&format!("pcl-data/pairwise/capture000{k}.pcd"));
        let (_, _, frame, _) = perceive(&path);
        assert_eq!(frame.source, UpSource::Floor, "view {k}");
        heights.push(frame.sensor_height);
    }
    let (lo, hi) = heights
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &h| (a.min(h), b.max(h)));
    assert!(hi - lo < 0.05, "sensor heights {heights:?}");
    assert!((0.6..=1.2).contains(&lo), "{heights:?}");
}

#[test]
fn lidar_room_scans_have_z_up() {
    use place_cloud::scene::{SurfaceKind, UpSource};
    for name in ["pcl-data/room_scan1.pcd", "pcl-data/room_scan2.pcd"] {
        let path = shared_or_skip!(name);
        let (raw, _, frame, surfaces) = perceive(&path);
        assert!(!raw.is_organised());
        assert_eq!(frame.source, UpSource::Floor, "{name}");
        assert!(
            frame.normal_sensor.z > 5f32.to_radians().cos(),
            "{name}: up {:?}",
            frame.normal_sensor
        );
        assert!(
            (1.1..=1.45).contains(&frame.sensor_height),
            "{name}: {}",
            frame.sensor_height
        );
        assert!(surfaces[0].kind == SurfaceKind::Floor && surfaces[0].area > 5.0);
    }
}

#[test]
fn tabletop_views_fall_back_to_the_table_with_a_warning() {
    use place_cloud::scene::{SurfaceKind, UpSource, FALLBACK_TABLE_HEIGHT};
    for name in [
        "mosd/test43.pcd",
        "mosd/test50.pcd",
        "mosd/test55.pcd",
        "mosd/test60.pcd",
        "pcl/table_scene_mug_stereo_textured.pcd",
    ] {
        let path = shared_or_skip!(name);
        let (_, _, frame, surfaces) = perceive(&path);
        assert_eq!(frame.source, UpSource::TableFallback, "{name}");
        assert!(
            frame.warnings.iter().any(|w| w.contains("no floor")),
            "{name}"
        );
        let t = surfaces
            .iter()
            .filter(|s| s.kind == SurfaceKind::Table)
            .max_by(|a, b| a.area.total_cmp(&b.area))
            .unwrap_or_else(|| panic!("{name}: no table surface"));
        assert!(
            (t.height - FALLBACK_TABLE_HEIGHT).abs() < 0.01,
            "{name}: {}",
            t.height
        );
        assert!(
            !surfaces.iter().any(|s| s.kind == SurfaceKind::Floor),
            "{name}"
        );
    }
}

#[test]
fn mosd_support_plane_matches_the_labelled_table() {
    for name in [
        "mosd/test43.pcd",
        "mosd/test50.pcd",
        "mosd/test55.pcd",
        "mosd/test60.pcd",
    ] {
        let _ = shared_or_skip!(name);
        let iou = table_iou(name).expect("a table surface");
        eprintln!("{name}: IoU {iou:.3}");
        assert!(iou >= 0.9, "{name}: IoU {iou:.3}");
    }
}

#[test]
fn surfaces_are_deterministic() {
    let path = shared_or_skip!("pcl/office1.pcd");
    let (_, _, f1, s1) = perceive(&path);
    let (_, _, f2, s2) = perceive(&path);
    assert_eq!(f1.canonical_from_sensor, f2.canonical_from_sensor);
    assert_eq!(s1.len(), s2.len());
    for (a, b) in s1.iter().zip(&s2) {
        assert_eq!(
            (a.kind, a.height, a.area, &a.grid.mask),
            (b.kind, b.height, b.area, &b.grid.mask)
        );
    }
}
