//! The arrangement pictures (issue 5): perspective projection and z-buffer against
//! hand-computed pixels, heatmaps peaking at the heaviest candidate or pose, the
//! Fig. 5 potential grid against a finer brute-force search, and the main job writing
//! every picture and index.html on the real office1 scan and the committed
//! generated office.

use crate::shared_or_skip;
use crate::util::repo_cloud;
use place_cloud::cloud::PointCloud;
use place_cloud::humans::{Activity, PoseCandidate, PoseType, Skeleton};
use place_cloud::math::{Point3, Vector3};
use place_cloud::model::HumanModel;
use place_cloud::objects::Category;
use place_cloud::placement::{HeatPoint, UsedPose};
use place_cloud::render::arrangement_perspective::{box_corners, PERSPECTIVE_TITLE_H};
use place_cloud::render::placement_heatmap::{heat_by_position, placement_heat_field};
use place_cloud::render::pose_heatmap::pose_heat_field;
use place_cloud::render::potential_density::{
    ln_psi_at, potential_grid, standard_pose, POTENTIAL_TITLE_H,
};
use place_cloud::render::{
    render_arrangement_perspective, ArrangementPicture, Canvas, PerspectiveSettings, PictureObject,
    PinholeCamera, PlacementHeatmap, PoseHeatmap, Rgba,
};
use place_cloud::scene::OrientedBox;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// Camera at (0, 0, 1) looking along +y, level, focal 500 px, 640 x 480.
fn camera() -> PinholeCamera {
    PinholeCamera::level(Point3::new(0.0, 0.0, 1.0), Vector3::y(), 500.0, 640, 480).unwrap()
}

fn cloud_of(points: Vec<Point3>, colors: Vec<[u8; 3]>) -> PointCloud {
    let mut c = PointCloud::from_points(points);
    c.colors = Some(colors);
    c
}

/// A grey wall at y = `y`, x in [-2, 2], z in [0, 2], 1 cm apart.
fn wall(y: f32) -> (Vec<Point3>, Vec<[u8; 3]>) {
    let mut pts = Vec::new();
    for i in 0..=400 {
        for k in 0..=200 {
            pts.push(Point3::new(-2.0 + i as f32 * 0.01, y, k as f32 * 0.01));
        }
    }
    let n = pts.len();
    (pts, vec![[200, 200, 200]; n])
}

fn red_box(y: f32) -> PictureObject {
    PictureObject {
        label: "box".into(),
        b: OrientedBox::new(Point3::new(0.0, y, 0.8), 0.0, Vector3::new(0.4, 0.4, 0.4)),
        color: [220, 30, 40],
        person: None,
    }
}

fn picture<'a>(cloud: &'a PointCloud, objects: Vec<PictureObject>) -> ArrangementPicture<'a> {
    ArrangementPicture {
        title: "test".into(),
        cloud,
        surfaces: &[],
        objects,
        people: Vec::new(),
    }
}

/// The canvas pixel of camera image position `p`.
fn px(c: &Canvas, p: [f32; 2]) -> Rgba {
    c.pixel(p[0] as u32, p[1] as u32 + PERSPECTIVE_TITLE_H)
        .unwrap()
}

#[test]
fn a_known_box_projects_to_hand_computed_pixels() {
    let cam = camera();
    let b = OrientedBox::new(Point3::new(0.0, 2.0, 1.0), 0.0, Vector3::new(0.5, 0.4, 0.2));
    let c = box_corners(&b);
    // corner 0: (-0.25, 1.8, 1.0), depth 1.8: u = 320 - 500 * 0.25 / 1.8, v = 240
    let (p0, d0) = cam.project(&c[0]).unwrap();
    assert!(
        (p0[0] - (320.0 - 500.0 * 0.25 / 1.8)).abs() < 1e-3,
        "{p0:?}"
    );
    assert!((p0[1] - 240.0).abs() < 1e-3 && (d0 - 1.8).abs() < 1e-5);
    // corner 7: (0.25, 2.2, 1.2): u = 320 + 500 * 0.25 / 2.2, v = 240 - 500 * 0.2 / 2.2
    let (p7, d7) = cam.project(&c[7]).unwrap();
    assert!(
        (p7[0] - (320.0 + 500.0 * 0.25 / 2.2)).abs() < 1e-3,
        "{p7:?}"
    );
    assert!((p7[1] - (240.0 - 500.0 * 0.2 / 2.2)).abs() < 1e-3 && (d7 - 2.2).abs() < 1e-5);
    // behind the camera: nothing
    assert!(cam.project(&Point3::new(0.0, -1.0, 1.0)).is_none());
    // a turned box: corner 1 (+x local) of yaw 90 degrees lies along +y
    let t = OrientedBox::new(
        Point3::new(0.0, 2.0, 1.0),
        std::f32::consts::FRAC_PI_2,
        b.size,
    );
    let c1 = box_corners(&t)[1];
    assert!((c1 - Point3::new(0.2, 2.25, 1.0)).norm() < 1e-5, "{c1:?}");

    // drawn: the box's front bottom edge (nearest, visible) is dark at its projected
    // midpoint, the image corner is background
    let empty = PointCloud::from_points(Vec::new());
    let pic = picture(
        &empty,
        vec![PictureObject {
            label: "b".into(),
            b,
            color: [220, 30, 40],
            person: None,
        }],
    );
    let img = render_arrangement_perspective(&pic, &cam, &PerspectiveSettings::default());
    assert_eq!(
        (img.width(), img.height()),
        (640, 480 + PERSPECTIVE_TITLE_H)
    );
    let mid = Point3::from((c[0].coords + c[1].coords) * 0.5);
    let (pm, _) = cam.project(&mid).unwrap();
    let edge = px(&img, pm);
    assert!(
        edge.0[0] > 100 && edge.0[1] < 60 && edge.0[2] < 60,
        "edge pixel {edge:?} is not the box's dark red"
    );
    assert_eq!(px(&img, [5.0, 470.0]), Rgba::rgb(250, 249, 246));
}

#[test]
fn the_z_buffer_puts_a_near_box_in_front_of_a_far_wall_and_hides_one_behind_it() {
    let cam = camera();
    let (w, c) = wall(3.0);
    let cloud = cloud_of(w, c);
    let settings = PerspectiveSettings::default();
    let bare = render_arrangement_perspective(&picture(&cloud, vec![]), &cam, &settings);
    // the face centre of a box at y = 1.5 (its front face y = 1.3) is at z = 1.0 on
    // the camera axis: pixel (320, 240)
    let centre = [320.0, 240.0];
    let wall_px = px(&bare, centre);
    assert_eq!(wall_px, Rgba::rgb(200, 200, 200), "the wall alone");
    let near =
        render_arrangement_perspective(&picture(&cloud, vec![red_box(1.5)]), &cam, &settings);
    let p = px(&near, centre);
    assert!(
        p.0[0] as i32 - p.0[1] as i32 > 40,
        "a box in front of the wall tints it red: {p:?}"
    );
    let far = render_arrangement_perspective(&picture(&cloud, vec![red_box(3.5)]), &cam, &settings);
    assert_eq!(px(&far, centre), wall_px, "a box behind the wall is hidden");

    // nearest point wins whatever the order: a blue patch at y = 1 over the wall
    let patch: Vec<Point3> = (0..=20)
        .flat_map(|i| {
            (0..=20).map(move |k| Point3::new(-0.1 + i as f32 * 0.01, 1.0, 0.9 + k as f32 * 0.01))
        })
        .collect();
    for first in [true, false] {
        let (mut pts, mut cols) = wall(3.0);
        let blue = vec![[20, 40, 230]; patch.len()];
        if first {
            pts.splice(0..0, patch.iter().copied());
            cols.splice(0..0, blue);
        } else {
            pts.extend(patch.iter().copied());
            cols.extend(blue);
        }
        let cloud = cloud_of(pts, cols);
        let img = render_arrangement_perspective(&picture(&cloud, vec![]), &cam, &settings);
        assert_eq!(
            px(&img, centre),
            Rgba::rgb(20, 40, 230),
            "patch first: {first}"
        );
    }
}

fn heat_point(x: f32, y: f32, yaw: f32, weight: f32) -> HeatPoint {
    HeatPoint {
        position: Point3::new(x, y, 0.75),
        yaw,
        surface: 1,
        weight,
    }
}

#[test]
fn a_placement_heatmap_is_hottest_at_the_heaviest_candidate() {
    // a 1 m x 1 m grid of candidates 5 cm apart, 4 yaws each; the heaviest position
    // (0.3, 0.6) gets its weight split over its yaws, so only summing finds it
    let mut heat = Vec::new();
    for i in 0..=20 {
        for j in 0..=20 {
            let (x, y) = (i as f32 * 0.05, j as f32 * 0.05);
            let heavy = i == 6 && j == 12;
            for k in 0..4 {
                let w = if heavy {
                    0.05
                } else if k == 0 {
                    0.03
                } else {
                    0.001
                };
                heat.push(heat_point(x, y, k as f32 * 1.57, w));
            }
        }
    }
    let sum: f32 = heat.iter().map(|h| h.weight).sum();
    for h in &mut heat {
        h.weight /= sum;
    }
    let by_pos = heat_by_position(&heat);
    assert_eq!(by_pos.len(), 21 * 21);
    let (x, y) = (0.3, 0.6);
    let cloud = cloud_of(
        vec![Point3::new(-0.5, -0.5, 0.0), Point3::new(1.5, 1.5, 0.0)],
        vec![[0; 3]; 2],
    );
    let pic = PlacementHeatmap {
        title: "t".into(),
        cloud: &cloud,
        surfaces: &[],
        heat: &heat,
        chosen: None,
        label: "mug".into(),
    };
    let field = placement_heat_field(&pic, 200.0, 1400);
    let (_, peak) = field.peak();
    let want = field.view.to_pixel(x, y);
    let d = (peak[0] as f32 + 0.5 - want[0]).hypot(peak[1] as f32 + 0.5 - want[1]);
    assert!(
        d <= 1.5,
        "peak pixel {peak:?}, heaviest candidate at {want:?}"
    );
    // and the drawn picture is darkest-red there, pale far from it
    let img = place_cloud::render::render_placement_heatmap(&pic, 200.0, 1400);
    let hot = img.pixel(peak[0], peak[1]).unwrap();
    let cool = field.view.to_pixel(0.9, 0.1);
    let cool = img.pixel(cool[0] as u32, cool[1] as u32).unwrap();
    let lum = |c: Rgba| c.0[0] as i32 + c.0[1] as i32 + c.0[2] as i32;
    assert!(lum(hot) + 150 < lum(cool), "hot {hot:?} vs cool {cool:?}");
}

fn used(kind: PoseType, at: [f32; 2], count: u64) -> UsedPose {
    let root = Point3::new(at[0], at[1], 0.9);
    UsedPose {
        pose: PoseCandidate {
            kind,
            root,
            yaw: 0.0,
            surface: 0,
            skeleton: Skeleton::build(kind, root, 0.0, &Default::default()),
        },
        activity: Activity::Working,
        count,
    }
}

#[test]
fn the_pose_heatmap_peaks_at_the_most_used_pelvis() {
    let poses = vec![
        used(PoseType::Standing, [2.0, 1.0], 50),
        used(PoseType::Standing, [0.5, 0.5], 20),
        used(PoseType::Reaching, [0.5, 2.0], 20),
        used(PoseType::Standing, [3.0, 3.0], 10),
    ];
    let cloud = cloud_of(
        vec![Point3::new(0.0, 0.0, 0.0), Point3::new(4.0, 4.0, 0.0)],
        vec![[0; 3]; 2],
    );
    let pic = PoseHeatmap {
        title: "t".into(),
        cloud: &cloud,
        surfaces: &[],
        poses: &poses,
        figures: 3,
    };
    let field = pose_heat_field(&pic, 100.0, 1400);
    let (_, peak) = field.peak();
    let want = field.view.to_pixel(2.0, 1.0);
    let d = (peak[0] as f32 + 0.5 - want[0]).hypot(peak[1] as f32 + 0.5 - want[1]);
    assert!(d <= 1.5, "peak {peak:?} vs {want:?}");
    let img = place_cloud::render::render_pose_heatmap(&pic, 100.0, 1400);
    assert_eq!((img.width(), img.height()), (field.width, field.height));
}

#[test]
fn the_potential_grid_peaks_where_a_finer_search_finds_the_maximum() {
    let model = HumanModel::embedded();
    for kind in [PoseType::SittingUpright, PoseType::Standing] {
        let pose = standard_pose(kind);
        for c in [
            Category::Monitor,
            Category::Keyboard,
            Category::Mouse,
            Category::Laptop,
        ] {
            let g = potential_grid(&model, c, &pose, Activity::Working, 1.5, 150);
            let (gmax, at) = g.argmax();
            // brute force at 5 mm over the same square (itself a grid: the coarse
            // grid may land a hair higher on a sharp peak)
            let mut best = (f64::NEG_INFINITY, [0.0f32; 2]);
            for i in 0..600 {
                for j in 0..600 {
                    let xy = [
                        -1.5 + (i as f32 + 0.5) * 0.005,
                        -1.5 + (j as f32 + 0.5) * 0.005,
                    ];
                    let v = ln_psi_at(&model, c, xy, &pose, Activity::Working);
                    if v > best.0 {
                        best = (v, xy);
                    }
                }
            }
            let ratio = (gmax - best.0).exp();
            let d = (at[0] - best.1[0]).hypot(at[1] - best.1[1]);
            assert!(
                ratio > 0.95 && ratio < 1.001,
                "{kind:?} {c:?}: grid peak Psi is {ratio} of the finer search's"
            );
            assert!(
                d < 0.06,
                "{kind:?} {c:?}: grid peak {at:?}, finer peak {:?}",
                best.1
            );
            // and the grid holds the potential itself
            let k = 37 * 150 + 91;
            let xy = g.cell_center(91, 37);
            assert_eq!(
                g.ln_psi[k],
                ln_psi_at(&model, c, xy, &pose, Activity::Working)
            );
        }
    }
}

// ------------------------------------------------------------------ the main job

fn png_size(path: &Path) -> (u32, u32) {
    let f = std::fs::File::open(path).unwrap();
    let dec = png::Decoder::new(std::io::BufReader::new(f));
    let mut r = dec
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    (info.width, info.height)
}

/// Runs the main job and checks every picture and index.html.
fn check_main_job(scan: &Path, objects: &str, dir: &Path) -> String {
    let _ = std::fs::remove_dir_all(dir);
    let out = Command::new(env!("CARGO_BIN_EXE_place-cloud"))
        .args([
            scan.to_str().unwrap(),
            "--objects",
            objects,
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("arrangement.json")).unwrap())
            .unwrap();
    let pngs: BTreeSet<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    let mut want: BTreeSet<String> = [
        "topdown.png",
        "perspective.png",
        "poses_heatmap.png",
        "potential.png",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for o in json["objects"].as_array().unwrap() {
        if o["placed"].as_bool().unwrap() {
            want.insert(format!("heatmap_{}.png", o["category"].as_str().unwrap()));
        }
    }
    assert_eq!(pngs, want, "pictures in {}", dir.display());
    for name in &pngs {
        let (w, h) = png_size(&dir.join(name));
        match name.as_str() {
            "perspective.png" => {
                assert_eq!(w, 960, "{name}");
                assert!(
                    (480 + PERSPECTIVE_TITLE_H..=960 + PERSPECTIVE_TITLE_H).contains(&h),
                    "{name}: {h}"
                );
            }
            "potential.png" => {
                let n = json["objects"].as_array().unwrap().len().min(6) as u32;
                assert_eq!(w, n.min(3) * 300 + 20, "{name}");
                assert_eq!(h, POTENTIAL_TITLE_H + n.div_ceil(3) * 334 + 10, "{name}");
            }
            _ => assert!(
                w >= 300 && h >= 200 && w <= 1600 && h <= 1600,
                "{name}: {w} x {h}"
            ),
        }
    }
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let linked: BTreeSet<String> = html
        .split("src=\"")
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].to_string())
        .collect();
    assert_eq!(linked, pngs, "index.html shows every picture");
    for o in json["objects"].as_array().unwrap() {
        let cat = o["category"].as_str().unwrap();
        assert!(
            html.contains(&format!("<tr><td>{cat}</td>"))
                || html.contains(&format!("<td>{cat}</td><td colspan")),
            "{cat} missing from the table"
        );
    }
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("<script"));
    // arrangement.json is the last file renamed into place: nothing newer than it
    let t = |n: &str| std::fs::metadata(dir.join(n)).unwrap().modified().unwrap();
    for n in pngs.iter().map(String::as_str).chain(["index.html"]) {
        assert!(
            t(n) <= t("arrangement.json"),
            "{n} is newer than arrangement.json"
        );
    }
    html
}

#[test]
fn the_main_job_writes_every_picture_and_index_html_on_office1() {
    let scan = shared_or_skip!("pcl/office1.pcd");
    let dir = std::env::temp_dir().join("place-cloud-render-office1");
    let html = check_main_job(
        &scan,
        "monitor,keyboard,mouse,laptop,book,desk_light,shoe",
        &dir,
    );
    assert!(html.contains("office1.pcd"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_main_job_writes_every_picture_on_a_generated_room() {
    let scan = repo_cloud("office_small.ply");
    let dir = std::env::temp_dir().join("place-cloud-render-office-small");
    check_main_job(&scan, "monitor,keyboard,book,shoe", &dir);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Milliseconds per picture of the main job (not a check: run with
/// `cargo test --release --test tests picture_timings -- --ignored --nocapture`).
#[test]
#[ignore]
fn picture_timings() {
    use place_cloud::cloud::ScanSource;
    use place_cloud::job::{arrangement_pictures, prepare_scan, FittedMethod, ScanSettings};
    use place_cloud::objects::parse_object_list;
    let office1 = shared_or_skip!("pcl/office1.pcd");
    let method = FittedMethod::fit(place_cloud::placement::Method::Dp, None, &[], 0).unwrap();
    for (scan, objects, densify) in [
        (
            office1,
            "monitor,keyboard,mouse,laptop,book,desk_light,shoe",
            1,
        ),
        (
            repo_cloud("office_small.ply"),
            "monitor,keyboard,mouse,laptop,book,desk_light,shoe",
            1,
        ),
        (
            repo_cloud("office_small.ply"),
            "monitor,keyboard,mouse,laptop,book,desk_light,shoe",
            9,
        ),
    ] {
        let request = parse_object_list(objects).unwrap();
        let mut prepared = prepare_scan(
            &ScanSource::File(scan.clone()),
            &request,
            None,
            &ScanSettings::default(),
            &place_cloud::Silent,
        )
        .unwrap();
        let result = prepared.arrange(&method, 0, "embedded").unwrap();
        if densify > 1 {
            // the same room, each point repeated with a 3 mm offset (about 1.1M points)
            let pts = prepared.raw.points.clone();
            let cols = prepared.raw.colors.clone();
            let mut all = Vec::new();
            let mut all_c = Vec::new();
            for k in 0..densify {
                let o = Vector3::new((k % 3) as f32 * 0.003, (k / 3) as f32 * 0.003, 0.0);
                all.extend(pts.iter().map(|p| p + o));
                if let Some(c) = &cols {
                    all_c.extend(c.iter().copied());
                }
            }
            prepared.raw = PointCloud::from_points(all);
            if cols.is_some() {
                prepared.raw.colors = Some(all_c);
            }
        }
        // warm up once, then time
        let _ = arrangement_pictures(&prepared, &result);
        let t = std::time::Instant::now();
        let pics = arrangement_pictures(&prepared, &result);
        let all = t.elapsed().as_secs_f64() * 1e3;
        let t = std::time::Instant::now();
        let bytes: usize = pics.iter().map(|(_, c)| c.png_bytes().unwrap().len()).sum();
        let png = t.elapsed().as_secs_f64() * 1e3;
        eprintln!(
            "{} ({} points): {} pictures in {all:.0} ms, PNG encoding {png:.0} ms ({} kB), {} threads",
            scan.display(),
            prepared.raw.points.len(),
            pics.len(),
            bytes / 1000,
            rayon::current_num_threads()
        );
    }
}
