//! Gravity, floor and support surfaces on real scans (SPEC 3.3, 3.4).

use crate::shared_or_skip;
use place_cloud::cloud::{read_pcd, PointCloud};
use place_cloud::math::Point3;
use place_cloud::scene::{fit_plane_ransac, RansacSettings};

/// The library's 2 cm voxel down-sampling.
fn downsample(cloud: &PointCloud, size: f32) -> PointCloud {
    place_cloud::cloud::voxel_downsample(cloud, size)
}

/// Raw cloud, preprocessed canonical cloud, frame, surfaces.
type Perceived = (
    PointCloud,
    PointCloud,
    place_cloud::scene::Frame,
    Vec<place_cloud::scene::Surface>,
);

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
        let Some(path) = crate::util::shared_cloud(name) else {
            continue;
        };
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
        let Some(path) = crate::util::shared_cloud(name) else {
            continue;
        };
        let c = downsample(&read_pcd(&path).unwrap(), 0.02);
        let mut rng = place_cloud::rng::stream(0, "gravity", 0);
        let t0 = std::time::Instant::now();
        let mut c = c;
        if std::env::var("NO_NORMALS").is_err() {
            let o = c.sensor_origin.unwrap_or(Point3::origin());
            place_cloud::cloud::estimate_normals(
                &mut c,
                &Default::default(),
                place_cloud::cloud::Orientation::Toward(o),
            );
        }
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
                "   n ({:+.3},{:+.3},{:+.3}) h {:.3} sup {:.3} below {:.3} prior {:.0} walls {:.3} cov {:.2} struct {:.2} score {:.2}",
                h.plane.normal.x, h.plane.normal.y, h.plane.normal.z, h.sensor_height, h.support, h.below,
                h.prior_deg, h.walls, h.coverage, h.structure, h.score
            );
        }
    }
}

/// Reads `path` and runs the perception stages up to surfaces as `Perception::run`
/// does (2 cm voxels, outliers, normals toward the sensor; frame; surfaces). With
/// `normals: false` the normals are skipped (the stages must work without them).
fn perceive_with(path: &std::path::Path, normals: bool) -> Perceived {
    use place_cloud::cloud::{self, NormalSettings, Orientation, OutlierSettings};
    use place_cloud::scene::{extract_surfaces, find_frame, GravitySettings, SurfaceSettings};
    let raw = read_pcd(path).unwrap();
    let mut ds = cloud::voxel_downsample(&raw, 0.02);
    ds = cloud::remove_statistical_outliers(&ds, &OutlierSettings::default());
    if normals {
        let o = raw.sensor_origin.unwrap_or(Point3::origin());
        cloud::estimate_normals(&mut ds, &NormalSettings::default(), Orientation::Toward(o));
    }
    let mut rng = place_cloud::rng::stream(0, "gravity", 0);
    let frame = find_frame(&ds, &GravitySettings::default(), &mut rng).unwrap();
    ds.transform(&frame.canonical_from_sensor);
    let surfaces = extract_surfaces(&ds, &SurfaceSettings::default());
    (raw, ds, frame, surfaces)
}

fn perceive(path: &std::path::Path) -> Perceived {
    perceive_with(path, true)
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
        let Some(path) = crate::util::shared_cloud(name) else {
            continue;
        };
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

/// office1's desk chair is seen from behind: its seat at ~0.50 m shows a 0.03 m² strip
/// beside the backrest, 5 cm below the box top whose 0.55 m peak holds the scan-wide
/// height histogram. The seat-band regions find it and complete it into the
/// backrest's shadow (behind the backrest, +x), not under the desk (-x).
#[test]
fn office1_desk_chair_seat_is_found_beside_its_backrest() {
    use place_cloud::scene::SurfaceKind;
    let path = shared_or_skip!("pcl/office1.pcd");
    let (_, _, _, surfaces) = perceive(&path);
    let all: Vec<_> = surfaces
        .iter()
        .map(|s| (s.kind, s.height, s.area))
        .collect();
    let chair = surfaces
        .iter()
        .find(|s| {
            s.kind == SurfaceKind::Seat
                && (s.height - 0.50).abs() < 0.02
                && s.grid.contains(-0.88, 2.6)
        })
        .unwrap_or_else(|| panic!("no chair seat at (-0.88, 2.6): {all:?}"));
    // The strip (~35 cells of 3 cm) plus at most twice that in shadow.
    assert!(
        chair.area > 0.06 && chair.area < 0.12,
        "chair seat area {:.3} m²",
        chair.area
    );
    assert!(
        chair.grid.contains(-0.72, 2.7),
        "completed behind the backrest"
    );
    assert!(
        chair.polygon.iter().all(|p| p[0] > -1.02 && p[0] < -0.5),
        "the seat stays between the desk and the backrest's right edge: {:?}",
        chair.polygon
    );
    // The box tops the scan-wide histogram finds are still there, once each.
    for h in [0.55, 0.335] {
        let n = surfaces
            .iter()
            .filter(|s| s.kind == SurfaceKind::Seat && (s.height - h).abs() < 0.01)
            .count();
        assert_eq!(n, 1, "seats at {h} m: {all:?}");
    }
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
        let Some(path) = crate::util::shared_cloud(name) else {
            continue;
        };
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
        let Some(path) = crate::util::shared_cloud(&format!("pcl-data/pairwise/capture000{k}.pcd"))
        else {
            continue;
        };
        let (_, _, frame, _) = perceive(&path);
        assert_eq!(frame.source, UpSource::Floor, "view {k}");
        heights.push(frame.sensor_height);
    }
    if heights.is_empty() {
        return; // every view skipped (shared_cloud said so)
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
        let Some(path) = crate::util::shared_cloud(name) else {
            continue;
        };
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
        let Some(path) = crate::util::shared_cloud(name) else {
            continue;
        };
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
        if crate::util::shared_cloud(name).is_none() {
            continue;
        }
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

#[test]
#[ignore]
fn dump_iou_detail() {
    use place_cloud::scene::SurfaceKind;
    for name in ["mosd/test55.pcd", "mosd/test43.pcd"] {
        let Some(path) = crate::util::shared_cloud(name) else {
            continue;
        };
        let (mut raw, _, frame, surfaces) =
            perceive_with(&path, std::env::var("NO_NORMALS").is_err());
        raw.transform(&frame.canonical_from_sensor);
        let t = surfaces
            .iter()
            .filter(|s| s.kind == SurfaceKind::Table)
            .max_by(|a, b| a.area.total_cmp(&b.area))
            .unwrap();
        let labels = raw.labels.as_ref().unwrap();
        let (mut miss_mask, mut miss_z, mut fp, mut hit, mut fp_hist) = (0, 0, 0, 0, [0usize; 5]);
        for (p, l) in raw.points.iter().zip(labels) {
            let lab = (1..=9).contains(l);
            let inm = t.grid.contains(p.x, p.y);
            let inz = (p.z - t.height).abs() <= 0.01;
            match (lab, inm, inz) {
                (true, true, true) => hit += 1,
                (true, false, _) => miss_mask += 1,
                (true, true, false) => miss_z += 1,
                (false, true, true) => {
                    fp += 1;
                    fp_hist[((p.z - t.height + 0.01) / 0.004).clamp(0.0, 4.0) as usize] += 1;
                }
                _ => {}
            }
        }
        let other = raw
            .points
            .iter()
            .zip(labels)
            .filter(|(p, l)| {
                (1..=9).contains(*l)
                    && !t.grid.contains(p.x, p.y)
                    && surfaces
                        .iter()
                        .any(|s| s.id != t.id && s.contains_point(p, 0.01))
            })
            .count();
        let outside_bbox = raw
            .points
            .iter()
            .zip(labels)
            .filter(|(p, l)| (1..=9).contains(*l) && t.grid.cell_of(p.x, p.y).is_none())
            .count();
        println!("{name}: missed on other surfaces {other}, outside the grid {outside_bbox}; surfaces {:?}", surfaces.iter().map(|s| (s.kind, s.height, s.area)).collect::<Vec<_>>());
        {
            let g = &t.grid;
            let sc = 4usize;
            let (w, h) = (g.nx * sc, g.ny * sc);
            let mut img = vec![0u8; w * h * 3];
            for iy in 0..g.ny {
                for ix in 0..g.nx {
                    if g.mask[iy * g.nx + ix] {
                        for a in 0..sc {
                            for b in 0..sc {
                                let o = ((iy * sc + a) * w + ix * sc + b) * 3;
                                img[o..o + 3].copy_from_slice(&[90, 90, 90]);
                            }
                        }
                    }
                }
            }
            for (p, l) in raw.points.iter().zip(labels) {
                let Some((ix, iy)) = g.cell_of(p.x, p.y) else {
                    continue;
                };
                let px = ((p.x - g.origin.x) / g.cell * sc as f32) as usize;
                let py = ((p.y - g.origin.y) / g.cell * sc as f32) as usize;
                if px >= w || py >= h {
                    continue;
                }
                let o = (py * w + px) * 3;
                let lab = (1..=9).contains(l);
                if lab && !g.mask[iy * g.nx + ix] {
                    img[o..o + 3].copy_from_slice(&[255, 0, 0]);
                } else if !lab && p.z - t.height > 0.01 {
                    img[o..o + 3].copy_from_slice(&[0, 120, 255]);
                }
            }
            let f =
                std::fs::File::create(format!("/tmp/mask_{}.png", name.replace('/', "_"))).unwrap();
            let mut enc = png::Encoder::new(f, w as u32, h as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.write_header().unwrap().write_image_data(&img).unwrap();
        }
        let mut red: Vec<f32> = raw
            .points
            .iter()
            .zip(labels)
            .filter(|(p, l)| (1..=9).contains(*l) && !t.grid.contains(p.x, p.y))
            .map(|(p, _)| p.z - t.height)
            .collect();
        red.sort_by(f32::total_cmp);
        if !red.is_empty() {
            println!(
                "red dz q05 {:.3} q50 {:.3} q95 {:.3}",
                red[red.len() / 20],
                red[red.len() / 2],
                red[red.len() * 19 / 20]
            );
        }
        println!("{name}: hit {hit} miss_mask {miss_mask} miss_z {miss_z} fp {fp} fp by dz (4 mm bins from -1 cm) {fp_hist:?}");
    }
}

/// Timings (not asserted; run with --ignored --nocapture): gravity and surfaces on a
/// 2 cm Kinect view, on the full 250k-point view, and on a 1M-point version of it.
#[test]
#[ignore]
fn timing_gravity_and_surfaces() {
    use place_cloud::cloud::{self, NormalSettings, Orientation};
    use place_cloud::scene::{extract_surfaces, find_frame, GravitySettings, SurfaceSettings};
    use rand::{Rng, SeedableRng};
    let path = shared_or_skip!("pcl/office1.pcd");
    let raw = read_pcd(&path).unwrap();
    let mut big = raw.clone();
    let mut rng = place_cloud::rng::Rng::seed_from_u64(5);
    big.points = (0..4)
        .flat_map(|_| raw.points.iter().copied())
        .map(|p| {
            p + place_cloud::math::Vector3::new(
                rng.random_range(-0.003..0.003),
                rng.random_range(-0.003..0.003),
                rng.random_range(-0.003..0.003),
            )
        })
        .collect();
    big.colors = None;
    big.layout = place_cloud::cloud::Layout::Unorganised;
    let mut ds = cloud::voxel_downsample(&raw, 0.02);
    cloud::estimate_normals(
        &mut ds,
        &NormalSettings::default(),
        Orientation::Toward(Point3::origin()),
    );
    for (label, c) in [("2 cm view", &ds), ("raw view", &raw), ("1M points", &big)] {
        let mut best = (f64::MAX, f64::MAX);
        for _ in 0..3 {
            let mut c = c.clone();
            let t0 = std::time::Instant::now();
            let mut rng = place_cloud::rng::stream(0, "gravity", 0);
            let f = find_frame(&c, &GravitySettings::default(), &mut rng).unwrap();
            let t1 = t0.elapsed().as_secs_f64() * 1e3;
            c.transform(&f.canonical_from_sensor);
            let t2 = std::time::Instant::now();
            let s = extract_surfaces(&c, &SurfaceSettings::default());
            let t3 = t2.elapsed().as_secs_f64() * 1e3;
            assert!(!s.is_empty());
            best = (best.0.min(t1), best.1.min(t3));
        }
        println!(
            "{label} ({} pts): gravity {:.1} ms, surfaces {:.1} ms",
            c.len(),
            best.0,
            best.1
        );
    }
    let t0 = std::time::Instant::now();
    let mut rng = place_cloud::rng::stream(0, "ransac", 0);
    let (pl, inl) = fit_plane_ransac(&big.points, &RansacSettings::default(), &mut rng).unwrap();
    println!(
        "RANSAC 1000 it on {} pts: {:.1} ms, {} inliers, n {:?}",
        big.len(),
        t0.elapsed().as_secs_f64() * 1e3,
        inl.len(),
        pl.normal
    );
}

#[test]
fn gravity_and_surfaces_work_without_normals() {
    use place_cloud::scene::{SurfaceKind, UpSource};
    let path = shared_or_skip!("pcl/office1.pcd");
    let (_, ds, frame, surfaces) = perceive_with(&path, false);
    assert!(ds.normals.is_none());
    assert_eq!(frame.source, UpSource::Floor);
    assert!(
        (1.1..=1.5).contains(&frame.sensor_height),
        "{}",
        frame.sensor_height
    );
    assert!(surfaces.iter().any(|s| s.kind == SurfaceKind::Table
        && (0.65..=0.85).contains(&s.height)
        && s.area >= 0.3));
    let path = shared_or_skip!("pcl-data/region_growing_rgb_tutorial.pcd");
    let (_, _, frame, _) = perceive_with(&path, false);
    assert!(
        (tilt_deg(&frame) - 32.0).abs() < 3.0,
        "tilt {}",
        tilt_deg(&frame)
    );
}

#[test]
#[ignore]
fn dump_desk_mask() {
    use place_cloud::scene::SurfaceKind;
    let path = shared_or_skip!("pcl/office1.pcd");
    let (_, _, _, surfaces) = perceive(&path);
    let d = surfaces
        .iter()
        .filter(|s| s.kind == SurfaceKind::Table)
        .max_by(|a, b| a.area.total_cmp(&b.area))
        .unwrap();
    let g = &d.grid;
    println!(
        "desk z {:.3} area {:.3} origin {:?} {}x{}",
        d.height, d.area, g.origin, g.nx, g.ny
    );
    for iy in (0..g.ny).rev() {
        let row: String = (0..g.nx)
            .map(|ix| {
                let c = iy * g.nx + ix;
                if !g.mask[c] {
                    ' '
                } else {
                    let h = g.headroom[c];
                    if h.is_infinite() {
                        '.'
                    } else if h > 0.3 {
                        'o'
                    } else if h > 0.1 {
                        '+'
                    } else {
                        '#'
                    }
                }
            })
            .collect();
        println!("|{row}|");
    }
}

#[test]
#[ignore]
fn dump_office_small() {
    use place_cloud::cloud::{self, NormalSettings, Orientation, OutlierSettings};
    use place_cloud::scene::{find_frame_explained, GravitySettings};
    let raw = place_cloud::cloud::read_ply(&crate::util::repo_cloud("office_small.ply")).unwrap();
    let mut ds = cloud::voxel_downsample(&raw, 0.02);
    ds = cloud::remove_statistical_outliers(&ds, &OutlierSettings::default());
    cloud::estimate_normals(
        &mut ds,
        &NormalSettings::default(),
        Orientation::Toward(Point3::origin()),
    );
    let mut rng = place_cloud::rng::stream(0, "gravity", 0);
    let (f, hyps) = find_frame_explained(&ds, &GravitySettings::default(), &mut rng).unwrap();
    println!(
        "{:?} h {:.3} up {:?} conf {:.2}",
        f.source, f.sensor_height, f.normal_sensor, f.confidence
    );
    let fl = hyps[1].plane;
    let mut hist = vec![0usize; 70];
    for p in &ds.points {
        let h = fl.distance(p);
        if h > 0.0 && h < 3.5 {
            hist[(h / 0.05) as usize] += 1;
        }
    }
    println!("n {} hist 5cm: {:?}", ds.len(), hist);
    for h in &hyps {
        println!(
            "   n ({:+.3},{:+.3},{:+.3}) h {:.3} sup {:.3} below {:.3} prior {:.0} walls {:.3} cov {:.2} struct {:.2} score {:.2}",
            h.plane.normal.x, h.plane.normal.y, h.plane.normal.z, h.sensor_height, h.support, h.below,
            h.prior_deg, h.walls, h.coverage, h.structure, h.score
        );
    }
}

#[test]
fn generated_fused_scan_in_its_first_camera_frame() {
    // clouds/office_small.ply: five views fused in the first camera's frame (y down,
    // tilted 28 degrees); the generator records the true up and sensor height.
    use place_cloud::cloud::{self, NormalSettings, Orientation, OutlierSettings};
    use place_cloud::scene::{find_frame, GravitySettings, UpSource};
    let path = crate::util::repo_cloud("office_small.ply");
    let facts: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(crate::util::repo_cloud("office_small.scene.json")).unwrap(),
    )
    .unwrap();
    let raw = cloud::read_ply(&path).unwrap();
    let mut ds = cloud::voxel_downsample(&raw, 0.02);
    ds = cloud::remove_statistical_outliers(&ds, &OutlierSettings::default());
    cloud::estimate_normals(
        &mut ds,
        &NormalSettings::default(),
        Orientation::Toward(Point3::origin()),
    );
    let mut rng = place_cloud::rng::stream(0, "gravity", 0);
    let f = find_frame(&ds, &GravitySettings::default(), &mut rng).unwrap();
    assert_eq!(f.source, UpSource::Floor);
    let up: Vec<f32> = (0..3)
        .map(|k| facts["up_in_cloud"][k].as_f64().unwrap() as f32)
        .collect();
    let dot = up[0] * f.normal_sensor.x + up[1] * f.normal_sensor.y + up[2] * f.normal_sensor.z;
    assert!(
        dot > 1f32.to_radians().cos(),
        "up {:?} vs {up:?}",
        f.normal_sensor
    );
    let h0 = facts["sensor_height"].as_f64().unwrap() as f32;
    assert!(
        (f.sensor_height - h0).abs() < 0.02,
        "{} vs {h0}",
        f.sensor_height
    );
    assert!(f.confidence >= 0.5, "confidence {}", f.confidence);
}

/// Regression: a world-frame room whose coordinate origin lies on the floor (a corner, as
/// map exports put it) lost its up: the floor was rejected because "the
/// sensor" (the origin) was not above it, and the largest wall became the floor.
#[test]
fn world_frame_room_with_origin_on_the_floor_keeps_z_up() {
    use place_cloud::scene::{SurfaceKind, UpSource};
    use rand::Rng;
    let mut rng = place_cloud::rng::stream(3, "test-room", 0);
    let (w, d, h) = (5.0f32, 4.0f32, 2.6f32);
    // (origin, u, v) of each rectangle: floor, four walls, a table top at 0.75 m.
    let patches: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([0.0, 0.0, 0.0], [w, 0.0, 0.0], [0.0, d, 0.0]),
        ([0.0, 0.0, 0.0], [w, 0.0, 0.0], [0.0, 0.0, h]),
        ([0.0, d, 0.0], [w, 0.0, 0.0], [0.0, 0.0, h]),
        ([0.0, 0.0, 0.0], [0.0, d, 0.0], [0.0, 0.0, h]),
        ([w, 0.0, 0.0], [0.0, d, 0.0], [0.0, 0.0, h]),
        ([1.5, 1.2, 0.75], [1.6, 0.0, 0.0], [0.0, 0.8, 0.0]),
    ];
    let mut points = Vec::new();
    for (o, u, v) in patches {
        let area = (u[0] + u[1] + u[2]) * (v[0] + v[1] + v[2]);
        for _ in 0..(area * 2500.0) as usize {
            let (a, b): (f32, f32) = (rng.random(), rng.random());
            let p = [0, 1, 2].map(|k| o[k] + a * u[k] + b * v[k]);
            points.push(Point3::new(p[0], p[1], p[2]));
        }
    }
    for p in points.iter_mut() {
        // +-3 mm of noise on every axis.
        for k in 0..3 {
            p[k] += (rng.random::<f32>() - 0.5) * 0.006;
        }
    }
    let raw = PointCloud::from_points(points);
    let scene = place_cloud::Perception::new(&Default::default())
        .unwrap()
        .run(&raw)
        .unwrap();
    assert_eq!(scene.frame.source, UpSource::Floor);
    assert!(
        scene.frame.normal_sensor.z > 0.999,
        "up {:?}",
        scene.frame.normal_sensor
    );
    let table = scene
        .surfaces
        .iter()
        .find(|s| s.kind == SurfaceKind::Table)
        .expect("the table top is a table");
    assert!((table.height - 0.75).abs() < 0.02, "{}", table.height);
}
