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

#[test]
#[ignore]
fn dump_images() {
    use place_cloud::cloud::Layout;
    for name in [
        "pcl/milk_cartoon_all_small_clorox.pcd",
        "pcl/grabber/frame_20121214T142255.814212.pcd",
        "mosd/test50.pcd",
        "pcl/table_scene_mug_stereo_textured.pcd",
        "pcl/office1.pcd",
        "pcl-data/region_growing_rgb_tutorial.pcd",
    ] {
        let path = shared_or_skip!(name);
        let raw = read_pcd(&path).unwrap();
        let Layout::Organised {
            width,
            height,
            pixels,
        } = &raw.layout
        else {
            continue;
        };
        let mut img = vec![0u8; (*width * *height * 3) as usize];
        if let Some(cs) = &raw.colors {
            for (c, &px) in cs.iter().zip(pixels) {
                img[px as usize * 3..px as usize * 3 + 3].copy_from_slice(c);
            }
        }
        let out = format!("/tmp/scene_{}.png", name.replace('/', "_"));
        let f = std::fs::File::create(&out).unwrap();
        let mut enc = png::Encoder::new(f, *width, *height);
        enc.set_color(png::ColorType::Rgb);
        enc.write_header().unwrap().write_image_data(&img).unwrap();
    }
}

#[test]
#[ignore]
fn dump_height_images() {
    use place_cloud::cloud::Layout;
    for name in [
        "pcl/milk_cartoon_all_small_clorox.pcd",
        "pcl/grabber/frame_20121214T142255.814212.pcd",
        "mosd/test50.pcd",
        "pcl/table_scene_mug_stereo_textured.pcd",
    ] {
        let path = shared_or_skip!(name);
        let raw = read_pcd(&path).unwrap();
        let c = downsample(&raw, 0.02);
        let mut rng = place_cloud::rng::stream(0, "dump", 0);
        let (mut pl, _) =
            fit_plane_ransac(&c.points, &RansacSettings::default(), &mut rng).unwrap();
        if pl.offset < 0.0 {
            pl = pl.flipped();
        }
        let Layout::Organised {
            width,
            height,
            pixels,
        } = &raw.layout
        else {
            continue;
        };
        let mut img = vec![0u8; (*width * *height * 3) as usize];
        let mut hist = [0usize; 40];
        for (p, &px) in raw.points.iter().zip(pixels) {
            let h = pl.distance(p);
            let b = ((h + 0.5) * 20.0).clamp(0.0, 39.0) as usize;
            hist[b] += 1;
            let col = if h.abs() < 0.02 {
                [128, 128, 128]
            } else if h < 0.0 {
                [0, 0, (255.0 * (-h / 0.5).min(1.0)) as u8 + 0]
            } else {
                [(255.0 * (h / 0.5).min(1.0)) as u8, 60, 0]
            };
            img[px as usize * 3..px as usize * 3 + 3].copy_from_slice(&col);
        }
        println!(
            "{name}: plane {:?} {}\n hist (5cm bins from -0.5): {:?}",
            pl.normal, pl.offset, hist
        );
        let out = format!("/tmp/height_{}.png", name.replace('/', "_"));
        let f = std::fs::File::create(&out).unwrap();
        let mut enc = png::Encoder::new(f, *width, *height);
        enc.set_color(png::ColorType::Rgb);
        enc.write_header().unwrap().write_image_data(&img).unwrap();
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
    let on = surface_point_mask(&raw, table, 0.02);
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
        println!("== {name}: {:?} h {:.3} ({} pts, {:.1} ms incl. read)", frame.source, frame.sensor_height, ds.len(), t0.elapsed().as_secs_f64() * 1e3);
        for s in &surfaces {
            println!("   #{} {:?} z {:.3} area {:.3} support {} cells {}x{} poly {}", s.id, s.kind, s.height, s.area, s.support_points, s.grid.nx, s.grid.ny, s.polygon.len());
        }
        if name.starts_with("mosd") {
            println!("   IoU {:?}", table_iou(name));
        }
    }
}
