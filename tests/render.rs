//! Pictures: the canvas primitives against brute-force oracles, and the top-down
//! room picture (pixels where the furniture, the placements, the points and the title
//! should be; atomic writes; bad input).

use place_cloud::cloud::PointCloud;
use place_cloud::math::{Point3, Rigid};
use place_cloud::objects::Category;
use place_cloud::render::palette::{ramp, series_color};
use place_cloud::render::raster::{circle_contour, fill_path, Pt};
use place_cloud::render::topdown_view::{BACKGROUND, FLOOR};
use place_cloud::render::{Canvas, Rgba, TextStyle};
use place_cloud::synth::office_clouds::PartRecord;
use place_cloud::synth::office_clouds::{fused_scan, fused_viewpoints, office_room};
use place_cloud::synth::room_picture::furniture_color;
use place_cloud::synth::scene_file::FurnitureRecord;
use place_cloud::synth::{render_room_topdown, write_room_topdown, TopdownSettings};
use place_cloud::synth::{DepthSensor, PartKind, Viewpoint};
use place_cloud::synth::{
    FurnitureKind, LabelledPlacement, LabellerTraits, Labelling, ObjectEntry, RoomType, SceneFile,
    SCENE_FORMAT,
};
use proptest::prelude::*;

// ---------------------------------------------------------------- canvas primitives

/// Brute force: the fraction of a 32 x 32 grid of samples in pixel (x, y) that lie
/// inside the polygon (even-odd; the polygons here are simple).
fn brute_coverage(poly: &[Pt], x: u32, y: u32) -> f32 {
    let n = 32;
    let mut inside = 0;
    for j in 0..n {
        for i in 0..n {
            let px = x as f32 + (i as f32 + 0.5) / n as f32;
            let py = y as f32 + (j as f32 + 0.5) / n as f32;
            let mut c = false;
            for k in 0..poly.len() {
                let a = poly[k];
                let b = poly[(k + 1) % poly.len()];
                if (a[1] > py) != (b[1] > py) {
                    let t = (py - a[1]) / (b[1] - a[1]);
                    if px < a[0] + t * (b[0] - a[0]) {
                        c = !c;
                    }
                }
            }
            inside += c as u32;
        }
    }
    inside as f32 / (n * n) as f32
}

fn area(poly: &[Pt]) -> f32 {
    let mut s = 0.0;
    for k in 0..poly.len() {
        let a = poly[k];
        let b = poly[(k + 1) % poly.len()];
        s += a[0] * b[1] - b[0] * a[1];
    }
    (s * 0.5).abs()
}

/// A star-shaped (hence simple) polygon about (cx, cy) with the given radii.
fn star(cx: f32, cy: f32, radii: &[f32], phase: f32) -> Vec<Pt> {
    radii
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let t = phase + k as f32 / radii.len() as f32 * std::f32::consts::TAU;
            [cx + r * t.cos(), cy + r * t.sin()]
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn polygon_coverage_matches_brute_force(
        cx in 10.0f32..30.0, cy in 10.0f32..30.0,
        radii in prop::collection::vec(1.0f32..9.0, 3..9),
        phase in 0.0f32..6.3,
    ) {
        let poly = star(cx, cy, &radii, phase);
        let mut cov = vec![0.0f32; 40 * 40];
        fill_path(std::slice::from_ref(&poly), 40, 40, |x, y, c| cov[(y * 40 + x) as usize] += c);
        let total: f32 = cov.iter().sum();
        let a = area(&poly);
        // total covered area equals the polygon area (it lies inside the image)
        prop_assert!((total - a).abs() <= 0.01 * a + 0.3, "area {a}, covered {total}");
        // per pixel, within the sub-scanline quantisation of the brute force
        let mut worst = 0.0f32;
        for y in 0..40 {
            for x in 0..40 {
                let d = (cov[(y * 40 + x) as usize] - brute_coverage(&poly, x, y)).abs();
                worst = worst.max(d);
            }
        }
        prop_assert!(worst < 0.08, "worst pixel coverage error {worst}");
    }

    #[test]
    fn line_pixels_lie_near_the_segment(
        ax in 5.0f32..55.0, ay in 5.0f32..55.0,
        bx in 5.0f32..55.0, by in 5.0f32..55.0,
        width in 0.5f32..6.0,
    ) {
        let mut c = Canvas::new(60, 60, Rgba::WHITE);
        c.line([ax, ay], [bx, by], width, Rgba::BLACK);
        let dist = |px: f32, py: f32| {
            let (dx, dy) = (bx - ax, by - ay);
            let l2 = dx * dx + dy * dy;
            let t = if l2 > 0.0 { (((px - ax) * dx + (py - ay) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
            ((px - ax - t * dx).powi(2) + (py - ay - t * dy).powi(2)).sqrt()
        };
        let mut inked = 0.0;
        for y in 0..60 {
            for x in 0..60 {
                let v = 1.0 - c.pixel(x, y).unwrap().0[0] as f32 / 255.0;
                let d = dist(x as f32 + 0.5, y as f32 + 0.5);
                if v > 0.01 {
                    prop_assert!(d <= width / 2.0 + 1.0, "ink {v} at ({x},{y}), {d} px from the segment");
                }
                if d + 0.71 < width / 2.0 {
                    prop_assert!(v > 0.97, "pixel ({x},{y}) deep inside the stroke has ink {v}");
                }
                inked += v;
            }
        }
        // ink = the capsule's area, width * length + pi (w/2)^2
        let len = ((bx - ax).powi(2) + (by - ay).powi(2)).sqrt();
        let capsule = width * len + std::f32::consts::PI * width * width / 4.0;
        prop_assert!((inked - capsule).abs() <= 0.05 * capsule + 1.5, "ink {inked} vs {capsule}");
    }

    #[test]
    fn circle_and_dot_cover_their_discs(cx in 15.0f32..25.0, cy in 15.0f32..25.0, r in 1.0f32..12.0) {
        let mut cov = 0.0;
        fill_path(&[circle_contour([cx, cy], r)], 40, 40, |_, _, c| cov += c);
        let a = std::f32::consts::PI * r * r;
        prop_assert!((cov - a).abs() <= 0.01 * a + 0.3, "circle {cov} vs {a}");
        let mut c = Canvas::new(40, 40, Rgba::WHITE);
        c.dot([cx, cy], r, Rgba::BLACK);
        let mut ink = 0.0;
        for y in 0..40 {
            for x in 0..40 {
                let v = 1.0 - c.pixel(x, y).unwrap().0[0] as f32 / 255.0;
                let d = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt();
                if v > 0.01 {
                    prop_assert!(d < r + 0.5 + 0.01);
                }
                ink += v;
            }
        }
        prop_assert!((ink - a).abs() <= 0.06 * a + 1.5, "dot {ink} vs {a}");
    }
}

#[test]
fn translucent_fill_blends_once_where_stroke_pieces_overlap() {
    // a closed outline: the corner discs and segment rectangles overlap, but the
    // stroke is one path, so every inked pixel has at most the colour's alpha
    let mut c = Canvas::new(40, 40, Rgba::WHITE);
    let sq = [[10.0, 10.0], [30.0, 10.0], [30.0, 30.0], [10.0, 30.0]];
    c.outline_polygon(&sq, 4.0, Rgba::BLACK.with_alpha(0.5));
    let darkest = (0..40)
        .flat_map(|y| (0..40).map(move |x| (x, y)))
        .map(|(x, y)| c.pixel(x, y).unwrap().0[0])
        .min()
        .unwrap();
    assert!((126..=129).contains(&darkest), "darkest {darkest}");
    // the corner pixel, where two segments and a disc overlap, is at that level too
    assert!((126..=129).contains(&c.pixel(10, 10).unwrap().0[0]));
}

#[test]
fn arrow_has_a_head_at_its_tip() {
    let mut c = Canvas::new(60, 30, Rgba::WHITE);
    c.arrow([5.0, 15.0], [55.0, 15.0], 2.0, 12.0, Rgba::BLACK);
    let ink = |x: u32, y: u32| 255 - c.pixel(x, y).unwrap().0[0];
    assert!(ink(53, 14) > 100, "near the tip");
    assert!(ink(45, 11) > 200 && ink(45, 18) > 200, "head is wide");
    assert!(ink(25, 11) == 0 && ink(25, 18) == 0, "shaft is thin");
    assert!(ink(25, 14) > 200);
}

#[test]
fn text_draws_inside_its_box() {
    let mut c = Canvas::new(200, 40, Rgba::WHITE);
    let style = TextStyle::regular(16.0);
    let w = c.text(10.0, 10.0, "kitchen_03", &style, Rgba::BLACK);
    assert!((w - style.width("kitchen_03")).abs() < 1e-3 && w > 60.0);
    let mut ink = 0u32;
    for y in 0..40 {
        for x in 0..200 {
            if c.pixel(x, y).unwrap() != Rgba::WHITE {
                assert!(
                    x >= 10 && (x as f32) <= 10.0 + w + 1.0 && (10..=27).contains(&y),
                    "({x},{y})"
                );
                ink += 1;
            }
        }
    }
    assert!(ink > 80, "{ink} inked pixels");
}

// ---------------------------------------------------------------- top-down picture

fn traits(right_handed: bool) -> LabellerTraits {
    LabellerTraits {
        right_handed,
        position_noise: 0.04,
        yaw_noise: 0.15,
        books: "shelf".into(),
        laptop: "desk".into(),
    }
}

fn placement(category: Category, instance: usize, at: [f32; 3], yaw: f32) -> LabelledPlacement {
    LabelledPlacement {
        category,
        instance,
        position: at,
        yaw,
        furniture: None,
        support: "floor".into(),
        rule: "test".into(),
    }
}

fn part(kind: PartKind, c: [f32; 3], size: [f32; 3]) -> PartRecord {
    PartRecord {
        kind,
        bottom_center: c,
        yaw: 0.0,
        size,
    }
}

/// scan -> world: the camera looks along world +y from (1, 0.2, 1.5), x right,
/// y down, z forward.
fn world_from_scan() -> Rigid {
    Viewpoint {
        eye: [1.0, 0.2, 1.5],
        target: [1.0, 3.0, 1.0],
    }
    .world_from_camera()
}

fn row_major(r: &Rigid) -> [f64; 16] {
    place_cloud::math::row_major(&r.to_homogeneous())
}

/// A 5 x 4 m office by hand: a desk (top and two legs) against the back wall, a
/// bookcase on the right; labeller 0 puts a monitor and a keyboard on the desk and a
/// cushion on the floor, labeller 1 a monitor elsewhere on the desk and a book.
fn hand_scene() -> SceneFile {
    let desk = FurnitureRecord {
        id: 0,
        kind: FurnitureKind::Desk,
        bottom_center: [2.0, 3.5, 0.0],
        yaw: 0.0,
        size: [1.6, 0.8, 0.75],
        serves: None,
        parts: vec![
            part(PartKind::Desk, [2.0, 3.5, 0.72], [1.6, 0.8, 0.03]),
            part(PartKind::Desk, [1.22, 3.5, 0.0], [0.04, 0.7, 0.72]),
            part(PartKind::Desk, [2.78, 3.5, 0.0], [0.04, 0.7, 0.72]),
        ],
        supports: vec![],
    };
    let shelf = FurnitureRecord {
        id: 1,
        kind: FurnitureKind::Bookcase,
        bottom_center: [4.8, 1.5, 0.0],
        yaw: std::f32::consts::FRAC_PI_2,
        size: [0.9, 0.35, 1.8],
        serves: None,
        parts: vec![part(PartKind::Bookcase, [4.8, 1.5, 0.0], [0.35, 0.9, 1.8])],
        supports: vec![],
    };
    SceneFile {
        format: SCENE_FORMAT.into(),
        name: "office_00".into(),
        room_type: RoomType::Office,
        seed: 7,
        scan: "scan.ply".into(),
        frames: vec![],
        world_from_scan: row_major(&world_from_scan()),
        viewpoints: vec![Viewpoint {
            eye: [1.0, 0.2, 1.5],
            target: [1.0, 3.0, 1.0],
        }],
        room_size: [5.0, 4.0],
        wall_height: 2.6,
        furniture: vec![desk, shelf],
        objects: vec![
            ObjectEntry {
                category: Category::Monitor,
                count: 1,
            },
            ObjectEntry {
                category: Category::Keyboard,
                count: 1,
            },
            ObjectEntry {
                category: Category::Cushion,
                count: 1,
            },
            ObjectEntry {
                category: Category::Book,
                count: 1,
            },
        ],
        labellings: vec![
            Labelling {
                labeller: 0,
                traits: traits(true),
                placements: vec![
                    placement(Category::Monitor, 0, [2.0, 3.7, 0.75], 0.0),
                    placement(Category::Keyboard, 0, [2.0, 3.35, 0.75], 0.0),
                    placement(Category::Cushion, 0, [1.0, 1.0, 0.0], 0.3),
                ],
            },
            Labelling {
                labeller: 1,
                traits: traits(false),
                placements: vec![
                    placement(Category::Monitor, 0, [1.6, 3.7, 0.75], 0.2),
                    placement(Category::Book, 0, [4.8, 1.5, 1.2], 1.57),
                ],
            },
        ],
    }
}

/// Points given in the world, returned in the scan frame of [`hand_scene`].
fn scan_of(world: &[[f32; 3]]) -> PointCloud {
    let t = world_from_scan();
    let pts = world
        .iter()
        .map(|p| {
            let q = t.inverse_transform_point(&nalgebra::Point3::new(
                p[0] as f64,
                p[1] as f64,
                p[2] as f64,
            ));
            Point3::new(q.x as f32, q.y as f32, q.z as f32)
        })
        .collect();
    PointCloud::from_points(pts)
}

/// A 5 x 5 cm patch of points at world height 0.5 m around (3.6, 1.5), plus ceiling
/// points over it (which the picture must drop).
fn small_cloud() -> PointCloud {
    let mut w = Vec::new();
    for i in 0..10 {
        for j in 0..10 {
            let (x, y) = (3.575 + i as f32 * 0.005, 1.475 + j as f32 * 0.005);
            w.push([x, y, 0.5]);
            w.push([x + 0.5, y, 2.58]);
        }
    }
    scan_of(&w)
}

fn px(c: &Canvas, p: Pt) -> Rgba {
    c.pixel(p[0] as u32, p[1] as u32).unwrap()
}

fn close(a: Rgba, b: Rgba, tol: i32) -> bool {
    (0..4).all(|k| (a.0[k] as i32 - b.0[k] as i32).abs() <= tol)
}

/// Source-over of `src` with alpha `a` on opaque `dst`.
fn over(src: Rgba, a: f32, dst: Rgba) -> Rgba {
    let m = |k: usize| (src.0[k] as f32 * a + dst.0[k] as f32 * (1.0 - a)).round() as u8;
    Rgba([m(0), m(1), m(2), 255])
}

#[test]
fn picture_pixels_show_furniture_placements_points_and_background() {
    let scene = hand_scene();
    let scan = small_cloud();
    let (c, view) = render_room_topdown(&scene, &scan, &TopdownSettings::default()).unwrap();
    assert_eq!(view.px_per_m, 150.0);
    assert!(c.width() <= 1400 && c.height() <= 1400);
    // the map spans the room plus its margin at 150 px/m
    let a = view.to_pixel(0.0, 0.0);
    let b = view.to_pixel(5.0, 4.0);
    assert!((b[0] - a[0] - 750.0).abs() < 1e-3 && (a[1] - b[1] - 600.0).abs() < 1e-3);

    // empty floor, far from everything: the floor colour
    assert_eq!(px(&c, view.to_pixel(0.5, 2.5)), FLOOR);
    // outside the map (left margin): background
    assert_eq!(px(&c, [3.0, c.height() as f32 - 3.0]), BACKGROUND);

    // desk top, away from its label, legs and placements: desk colour at 50 % over floor
    let desk = over(furniture_color(FurnitureKind::Desk), 0.5, FLOOR);
    let got = px(&c, view.to_pixel(2.6, 3.2));
    assert!(close(got, desk, 3), "desk top {got:?}, expected {desk:?}");

    // labeller 0's keyboard, beside its tag: labeller 0's colour at 28 % over the desk
    let kb = over(series_color(0), 0.28, desk);
    let got = px(&c, view.to_pixel(2.17, 3.35));
    assert!(close(got, kb, 3), "keyboard {got:?}, expected {kb:?}");
    // labeller 1's monitor (tilted 0.2 rad), near its end: labeller 1's colour
    let (s, co) = 0.2f32.sin_cos();
    let at = [1.6 - co * 0.2, 3.7 - s * 0.2];
    let got = px(&c, view.to_pixel(at[0], at[1]));
    let mo = over(series_color(1), 0.28, desk);
    assert!(close(got, mo, 3), "monitor of L1 {got:?}, expected {mo:?}");
    // labeller 0's cushion on the floor
    let cu = over(series_color(0), 0.28, FLOOR);
    let got = px(&c, view.to_pixel(0.85, 1.1));
    assert!(close(got, cu, 3), "cushion {got:?}, expected {cu:?}");

    // the scan patch, mapped through world_from_scan: a height-coloured dot, not floor
    let got = px(&c, view.to_pixel(3.6, 1.5));
    let want = ramp(0.25).lighter(0.15);
    let d: i32 = (0..3)
        .map(|k| (got.0[k] as i32 - want.0[k] as i32).abs())
        .sum();
    let d_floor: i32 = (0..3)
        .map(|k| (got.0[k] as i32 - FLOOR.0[k] as i32).abs())
        .sum();
    assert!(
        d < d_floor && d_floor > 60,
        "point pixel {got:?}, ramp {want:?}"
    );
    // its ceiling twin half a metre away was dropped
    assert_eq!(px(&c, view.to_pixel(4.1, 1.5)), FLOOR);
}

#[test]
fn hidden_labellers_and_points_leave_the_floor_bare() {
    let scene = hand_scene();
    let settings = TopdownSettings {
        labellers: Some(vec![1]),
        draw_points: false,
        ..TopdownSettings::default()
    };
    let (c, view) = render_room_topdown(&scene, &small_cloud(), &settings).unwrap();
    assert_eq!(px(&c, view.to_pixel(0.85, 1.1)), FLOOR, "labeller 0 hidden");
    assert_eq!(px(&c, view.to_pixel(3.6, 1.5)), FLOOR, "points hidden");
    let desk = over(furniture_color(FurnitureKind::Desk), 0.5, FLOOR);
    assert!(
        close(px(&c, view.to_pixel(2.17, 3.35)), desk, 3),
        "keyboard hidden"
    );
}

#[test]
fn title_is_drawn() {
    let (c, _) =
        render_room_topdown(&hand_scene(), &small_cloud(), &TopdownSettings::default()).unwrap();
    let count = |x0: u32, x1: u32, y0: u32, y1: u32| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| c.pixel(x, y).unwrap() != BACKGROUND)
            .count()
    };
    assert!(
        count(20, 400, 8, 32) > 300,
        "title ink {}",
        count(20, 400, 8, 32)
    );
    assert_eq!(count(0, c.width(), 0, 6), 0, "nothing above the title");
}

#[test]
fn written_png_decodes_to_the_rendered_image() {
    let scene = hand_scene();
    let scan = small_cloud();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("topdown.png");
    write_room_topdown(&scene, &scan, &path).unwrap();
    let (c, _) = render_room_topdown(&scene, &scan, &TopdownSettings::default()).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (c.width(), c.height()));
    assert_eq!(info.color_type, png::ColorType::Rgba);
    assert_eq!(&buf[..info.buffer_size()], &c.rgba_bytes()[..]);
    // deterministic: a second write gives the same bytes
    let again = dir.path().join("again.png");
    write_room_topdown(&scene, &scan, &again).unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        std::fs::read(&again).unwrap()
    );
    // only the two pictures are there (no temporary files left)
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn failed_writes_leave_no_file_and_keep_the_old_one() {
    let scene = hand_scene();
    let scan = small_cloud();
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no_such_dir").join("topdown.png");
    assert!(write_room_topdown(&scene, &scan, &missing).is_err());
    assert!(!missing.exists());
    // a bad scene is refused before anything is written; an old picture stays
    let old = dir.path().join("topdown.png");
    std::fs::write(&old, b"old").unwrap();
    let mut bad = scene.clone();
    bad.world_from_scan[3] = f64::NAN;
    let e = write_room_topdown(&bad, &scan, &old).unwrap_err();
    assert!(e.to_string().contains("world_from_scan"), "{e}");
    assert_eq!(std::fs::read(&old).unwrap(), b"old");
    let mut bad = scene;
    bad.room_size = [0.0, 3.0];
    assert!(write_room_topdown(&bad, &scan, &old).is_err());
    assert_eq!(std::fs::read(&old).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn big_rooms_are_scaled_to_the_size_cap_and_empty_scans_are_fine() {
    let mut scene = hand_scene();
    scene.room_size = [30.0, 12.0];
    let (c, view) = render_room_topdown(
        &scene,
        &PointCloud::from_points(vec![]),
        &TopdownSettings::default(),
    )
    .unwrap();
    assert!(
        c.width() <= 1400 && c.height() <= 1400,
        "{} x {}",
        c.width(),
        c.height()
    );
    assert!(view.px_per_m < 150.0 && view.px_per_m > 20.0);

    // nothing in the room at all
    let mut empty = hand_scene();
    empty.furniture.clear();
    empty.labellings.clear();
    empty.objects.clear();
    empty.viewpoints.clear();
    let empty_scan = PointCloud::from_points(vec![]);
    let (c, view) = render_room_topdown(&empty, &empty_scan, &TopdownSettings::default()).unwrap();
    assert_eq!(px(&c, view.to_pixel(2.5, 3.5)), FLOOR);

    // placements far outside the room or at NaN draw nothing and do not panic
    let (base, _) = render_room_topdown(&empty, &empty_scan, &TopdownSettings::default()).unwrap();
    let mut wild = empty.clone();
    wild.labellings = vec![Labelling {
        labeller: 0,
        traits: traits(true),
        placements: vec![
            placement(Category::Tv, 0, [f32::NAN, 1.0, 0.0], 0.0),
            placement(Category::Tv, 1, [1e30, -1e30, 0.0], f32::INFINITY),
            placement(Category::Tv, 2, [-50.0, 2.0, 0.0], 0.0),
        ],
    }];
    let (c, _) = render_room_topdown(&wild, &empty_scan, &TopdownSettings::default()).unwrap();
    // only the title and legend differ (one labeller listed), not the map
    let differs_left_of_panel = (view.origin[1] as u32..c.height())
        .flat_map(|y| (0..(view.to_pixel(5.3, 0.0)[0] as u32)).map(move |x| (x, y)))
        .filter(|&(x, y)| c.pixel(x, y) != base.pixel(x, y))
        .count();
    assert_eq!(differs_left_of_panel, 0);
}

/// The bench office (synth::parts), ray-cast from its five viewpoints, with two
/// labellers' hand-made placements: the picture a person looks at. Written to
/// `$PLACE_CLOUD_RENDER_EXAMPLE` when set.
#[test]
fn example_picture_of_the_scanned_bench_office() {
    let seed = 3;
    let room = office_room(seed);
    let views = fused_viewpoints(&room, seed);
    let cloud = fused_scan(&room, &DepthSensor::kinect(320, 240), &views, seed, 0.01);
    let world_from_scan = views[0].world_from_camera();
    // one furniture record per part kind
    let kinds = [
        (PartKind::Desk, FurnitureKind::Desk),
        (PartKind::Chair, FurnitureKind::OfficeChair),
        (PartKind::Bookcase, FurnitureKind::Bookcase),
        (PartKind::Door, FurnitureKind::Door),
    ];
    let mut furniture = Vec::new();
    for (pk, fk) in kinds {
        let parts: Vec<PartRecord> = room
            .parts
            .iter()
            .filter(|p| p.kind == pk)
            .map(PartRecord::from)
            .collect();
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in &parts {
            let (s, c) = p.yaw.sin_cos();
            let r = [
                0.5 * (c.abs() * p.size[0] + s.abs() * p.size[1]),
                0.5 * (s.abs() * p.size[0] + c.abs() * p.size[1]),
            ];
            for k in 0..2 {
                lo[k] = lo[k].min(p.bottom_center[k] - r[k]);
                hi[k] = hi[k].max(p.bottom_center[k] + r[k]);
            }
            hi[2] = hi[2].max(p.bottom_center[2] + p.size[2]);
        }
        // fronts: the desk faces the room (-y), the bookcase opens to -x
        let yaw = match fk {
            FurnitureKind::Desk => std::f32::consts::PI,
            FurnitureKind::Bookcase => std::f32::consts::FRAC_PI_2,
            _ => 0.0,
        };
        let size = if fk == FurnitureKind::Bookcase {
            [hi[1] - lo[1], hi[0] - lo[0], hi[2]]
        } else {
            [hi[0] - lo[0], hi[1] - lo[1], hi[2]]
        };
        furniture.push(FurnitureRecord {
            id: furniture.len(),
            kind: fk,
            bottom_center: [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, 0.0],
            yaw,
            size,
            serves: None,
            parts,
            supports: vec![],
        });
    }
    let f = &room.facts;
    let (dx, dy, dz) = (f.desk_center[0], f.desk_center[1], f.desk_height);
    let shelf = f.shelf_heights[1];
    let bx = room.size[0] - 0.2;
    let labelling = |k: usize, right: bool, jitter: f32| Labelling {
        labeller: k,
        traits: traits(right),
        placements: {
            let side = if right { 1.0 } else { -1.0 };
            let pi = std::f32::consts::PI;
            vec![
                placement(
                    Category::Monitor,
                    0,
                    [dx + jitter, dy + 0.15, dz],
                    pi + jitter,
                ),
                placement(Category::Keyboard, 0, [dx - jitter, dy - 0.15, dz], pi),
                placement(
                    Category::Mouse,
                    0,
                    [dx + side * 0.35, dy - 0.15 + jitter, dz],
                    pi,
                ),
                placement(Category::DeskLight, 0, [dx - side * 0.55, dy + 0.2, dz], pi),
                placement(Category::Book, 0, [bx, 1.6 + jitter * 3.0, shelf], pi / 2.0),
                placement(Category::Book, 1, [bx, 1.8 - jitter * 2.0, shelf], pi / 2.0),
                placement(
                    Category::Phone,
                    0,
                    [dx + side * 0.5, dy - 0.05, dz],
                    pi + 0.3,
                ),
                placement(Category::Shoe, 0, [0.6 + jitter, 0.5, 0.0], 0.4),
            ]
        },
    };
    let scene = SceneFile {
        format: SCENE_FORMAT.into(),
        name: "office_bench".into(),
        room_type: RoomType::Office,
        seed,
        scan: "scan.ply".into(),
        frames: vec![],
        world_from_scan: row_major(&world_from_scan),
        viewpoints: views.clone(),
        room_size: room.size,
        wall_height: room.wall_height,
        furniture,
        objects: [
            (Category::Monitor, 1),
            (Category::Keyboard, 1),
            (Category::Mouse, 1),
            (Category::DeskLight, 1),
            (Category::Book, 2),
            (Category::Phone, 1),
            (Category::Shoe, 1),
        ]
        .into_iter()
        .map(|(category, count)| ObjectEntry { category, count })
        .collect(),
        labellings: vec![
            labelling(0, true, 0.0),
            labelling(1, false, 0.06),
            labelling(2, true, -0.05),
        ],
    };
    let dir = tempfile::tempdir().unwrap();
    let path = std::env::var_os("PLACE_CLOUD_RENDER_EXAMPLE")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| dir.path().join("office.png"));
    write_room_topdown(&scene, &cloud, &path).unwrap();
    let (c, view) = render_room_topdown(&scene, &cloud, &TopdownSettings::default()).unwrap();
    if std::env::var_os("PLACE_CLOUD_RENDER_EXAMPLE").is_some() {
        // a 2x close-up of the desk, for a person checking the small print
        let [x0, y0] = view.to_pixel(dx - 0.9, dy + 0.6);
        let close = c.crop(x0 as u32, y0 as u32, 400, 260, 2);
        close.write_png(&path.with_extension("desk.png")).unwrap();
        let by_colour = TopdownSettings {
            points: place_cloud::synth::PointColoring::Scan,
            labellers: Some(vec![0]),
            ..TopdownSettings::default()
        };
        let (c, _) = render_room_topdown(&scene, &cloud, &by_colour).unwrap();
        c.write_png(&path.with_extension("scan_colours.png"))
            .unwrap();
    }
    // the scan fills the room: most floor pixels a metre from the walls got a point
    let (mut hit, mut all) = (0, 0);
    for i in 0..20 {
        for j in 0..10 {
            let p = view.to_pixel(0.3 + i as f32 * 0.05, 0.3 + j as f32 * 0.05);
            all += 1;
            hit += (px(&c, p) != FLOOR) as u32;
        }
    }
    assert!(
        hit * 10 >= all * 3,
        "{hit} of {all} floor pixels show scan points"
    );
}

/// Real benchmark rooms (the synth generator, scanner and rulebook labellers): every
/// placement's pixel shows something drawn over the floor, and the picture fits the
/// size cap; every room type must render. With `$PLACE_CLOUD_RENDER_ROOMS` set to a folder, the pictures of one
/// kitchen, living room and office at full scan resolution are written there.
#[test]
fn synth_rooms_render_their_placements() {
    use place_cloud::synth::benchmark::{self as synth, RoomSlot, SynthSettings};
    use place_cloud::synth::scan_room::RoomScanSettings;
    use place_cloud::synth::RoomType;
    let out = std::env::var_os("PLACE_CLOUD_RENDER_ROOMS").map(std::path::PathBuf::from);
    let mut settings = SynthSettings::default();
    if out.is_none() {
        settings.scan = RoomScanSettings {
            resolution: [160, 120],
            ..RoomScanSettings::default()
        };
    }
    let mut rendered = 0;
    for room_type in RoomType::ALL {
        // the first of a few rooms of this type that the generator makes (its own
        // failures are tests/synth.rs's business, not the picture's)
        let Some((slot, room)) = (0..3).find_map(|index| {
            let slot = RoomSlot {
                room_type,
                index,
                name: format!("{}_{:02}", room_type.name(), index),
            };
            match synth::synth_room(&slot, &settings, &synth::rulebook_labeller) {
                Ok(room) => Some((slot, room)),
                Err(e) => {
                    eprintln!("skipped {}: {e}", slot.name);
                    None
                }
            }
        }) else {
            panic!("no {} room of 3 could be generated", room_type.name());
        };
        rendered += 1;
        let t = std::time::Instant::now();
        let (c, view) =
            render_room_topdown(&room.scene, &room.scan, &TopdownSettings::default()).unwrap();
        eprintln!(
            "{}: {} points, {} placements, {} x {} px, rendered in {:.0} ms",
            slot.name,
            room.scan.len(),
            room.scene
                .labellings
                .iter()
                .map(|l| l.placements.len())
                .sum::<usize>(),
            c.width(),
            c.height(),
            t.elapsed().as_secs_f64() * 1e3
        );
        assert!(c.width() <= 1400 && c.height() <= 1400);
        let mut placed = 0;
        for l in &room.scene.labellings {
            for p in &l.placements {
                let q = view.to_pixel(p.position[0], p.position[1]);
                assert_ne!(
                    px(&c, q),
                    FLOOR,
                    "{}: {:?} at {:?}",
                    slot.name,
                    p.category,
                    p.position
                );
                placed += 1;
            }
        }
        assert!(placed > 0, "{}: no placements", slot.name);
        if let Some(dir) = &out {
            std::fs::create_dir_all(dir).unwrap();
            c.write_png(&dir.join(format!("{}.png", slot.name)))
                .unwrap();
        }
    }
    assert_eq!(rendered, RoomType::ALL.len(), "room types rendered");
}
