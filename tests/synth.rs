//! The benchmark generator: rooms, furniture, the virtual scan and the synth driver.

use place_cloud::math::Point3;
use place_cloud::scene::OrientedBox;
use place_cloud::synth::benchmark::{self as synth, PerceivedValidity, RoomSlot, SynthSettings};
use place_cloud::synth::furniture::SupportRegion;
use place_cloud::synth::labellers::Validity;
use place_cloud::synth::scan_room::RoomScanSettings;
use place_cloud::synth::{
    generate_room, BenchRoom, FurnitureKind, Labelling, ObjectEntry, RoomType,
};

/// Settings small enough for tests.
fn small_settings() -> SynthSettings {
    SynthSettings {
        rooms: 3,
        pictures: false,
        scan: RoomScanSettings::default(),
        ..SynthSettings::default()
    }
}

/// No objects: the labels helper's labellers are tested in tests/labels.rs.
fn no_labels(
    _: &BenchRoom,
    _: Validity<'_>,
    _: u64,
) -> place_cloud::Result<(Vec<ObjectEntry>, Vec<Labelling>)> {
    Ok((Vec::new(), Vec::new()))
}

/// Region sample points (5 cm lattice, 3 cm inside the edges), world frame.
fn region_samples(r: &SupportRegion) -> Vec<Point3> {
    let (s, c) = r.yaw.sin_cos();
    let [w, d] = r.extent;
    let (hw, hd) = ((w / 2.0 - 0.03).max(0.0), (d / 2.0 - 0.03).max(0.0));
    let (nx, ny) = (
        (2.0 * hw / 0.05).ceil() as i32,
        (2.0 * hd / 0.05).ceil() as i32,
    );
    let mut out = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let lx = -hw + 2.0 * hw * i as f32 / nx.max(1) as f32;
            let ly = -hd + 2.0 * hd * j as f32 / ny.max(1) as f32;
            out.push(Point3::new(
                r.center.x + c * lx - s * ly,
                r.center.y + s * lx + c * ly,
                r.center.z,
            ));
        }
    }
    out
}

/// The regions the labellers put objects on: tops, seats, counter sections, arms and
/// the bookcase boards below `max_board` metres.
fn used_region(kind: FurnitureKind, r: &SupportRegion, max_board: f32) -> bool {
    match kind {
        FurnitureKind::Bookcase => r.center.z < max_board,
        FurnitureKind::Door => false,
        _ => true,
    }
}

/// For every used region: (room, piece, region, height, share of its samples on a
/// perceived surface within 3 cm of its height).
fn perceived_regions(room: &synth::SynthRoom, max_board: f32) -> Vec<(String, String, f32, f32)> {
    let wfs = room.scene.viewpoints[0].world_from_camera();
    let v = PerceivedValidity::new(&room.perceived, &wfs, &Default::default(), 0.03);
    let mut out = Vec::new();
    for f in &room.room.furniture {
        for r in f
            .supports
            .iter()
            .filter(|r| used_region(f.kind, r, max_board))
        {
            let samples = region_samples(r);
            let hit = samples
                .iter()
                .filter(|p| {
                    let b = OrientedBox::new(**p, 0.0, nalgebra::Vector3::new(0.01, 0.01, 0.01));
                    let c = v.to_canonical(&b).bottom_center;
                    room.perceived
                        .surfaces
                        .iter()
                        .any(|s| (s.height - c.z).abs() <= 0.03 && s.grid.contains(c.x, c.y))
                })
                .count();
            // Scan points over the region at its height (world frame), for diagnosis.
            let wfs64 = wfs;
            let (s, c) = r.yaw.sin_cos();
            let seen = room
                .scan
                .points
                .iter()
                .filter(|p| {
                    let q = wfs64 * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64);
                    let (dx, dy) = (q.x as f32 - r.center.x, q.y as f32 - r.center.y);
                    let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
                    lx.abs() <= r.extent[0] / 2.0
                        && ly.abs() <= r.extent[1] / 2.0
                        && (q.z as f32 - r.center.z).abs() < 0.02
                })
                .count();
            let cells = (r.extent[0] * r.extent[1] / 0.0004).max(1.0);
            // Flat points of the perceived cloud there (canonical frame).
            let cfw = *v.canonical_from_world();
            let (mut flat, mut all) = (0, 0);
            let zc = (cfw
                * nalgebra::Point3::new(r.center.x as f64, r.center.y as f64, r.center.z as f64))
            .z as f32;
            for (k, p) in room.perceived.cloud.points.iter().enumerate() {
                if (p.z - zc).abs() > 0.02 {
                    continue;
                }
                let q = cfw.inverse() * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64);
                let (dx, dy) = (q.x as f32 - r.center.x, q.y as f32 - r.center.y);
                let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
                if lx.abs() <= r.extent[0] / 2.0 && ly.abs() <= r.extent[1] / 2.0 {
                    all += 1;
                    let n = room.perceived.cloud.normals.as_ref().unwrap()[k];
                    if n.z.abs() > 0.866 * n.norm() {
                        flat += 1;
                    }
                }
            }
            if hit * 2 < samples.len() {
                eprintln!(
                    "    {} {}: canonical z {zc:.3}, {all} cloud points, {flat} flat",
                    f.kind.name(),
                    r.name
                );
            }
            out.push((
                format!(
                    "{}#{} ({:.0} % pts)",
                    f.kind.name(),
                    f.id,
                    100.0 * seen as f32 / cells
                ),
                r.name.clone(),
                r.center.z,
                hit as f32 / samples.len().max(1) as f32,
            ));
        }
    }
    out
}

/// Regions the perception stage must find: desk, dining and coffee table tops,
/// counter sections, sofa and armchair seats and bookcase boards below 1 m.
/// (Chair seats, arms, side tables and TV stands are printed but not required.)
fn required(piece: &str, region: &str, z: f32) -> bool {
    let kind = piece.split('#').next().unwrap_or("");
    match kind {
        "desk" | "dining_table" | "coffee_table" | "counter" => true,
        "sofa" | "armchair" => region == "seat",
        "bookcase" => region.starts_with("board_") && z < 1.0,
        _ => false,
    }
}

/// Perception on the scanned cloud finds a surface under the regions the labellers
/// use, at the right height (3 cm): prints the whole table.
#[test]
fn perceived_surface_table() {
    let settings = small_settings();
    let mut missed = Vec::new();
    for slot in synth::room_plan(3) {
        let t = std::time::Instant::now();
        let room = synth::synth_room(&slot, &settings, &no_labels).unwrap();
        eprintln!(
            "{}: {:.1} x {:.1} m, {} pieces, {} views, {} points, {} surfaces, {:.0} ms ({:?})",
            slot.name,
            room.room.size[0],
            room.room.size[1],
            room.room.furniture.len(),
            room.scene.viewpoints.len(),
            room.scan.len(),
            room.perceived.surfaces.len(),
            t.elapsed().as_secs_f64() * 1e3,
            room.timings
        );
        debug_picture(&room);
        if std::env::var("PLACE_CLOUD_DEBUG_DIR").is_ok() {
            let mut hist = [0usize; 40];
            let ns = room.perceived.cloud.normals.as_ref().unwrap();
            for (p, n) in room.perceived.cloud.points.iter().zip(ns) {
                let b = ((p.z - 0.30) / 0.01).floor();
                if (0.0..40.0).contains(&b) && n.z.abs() > 0.866 * n.norm() {
                    hist[b as usize] += 1;
                }
            }
            eprintln!("  flat histogram 0.30..0.70 by cm: {hist:?}");
        }
        for v in &room.scene.viewpoints {
            eprintln!("  view {:?} -> {:?}", v.eye, v.target);
        }
        for s in &room.perceived.surfaces {
            eprintln!(
                "  surface {} {:?} h {:.3} area {:.2}",
                s.id, s.kind, s.height, s.area
            );
        }
        for (piece, region, z, share) in perceived_regions(&room, 1.3) {
            eprintln!(
                "  {piece:30} {region:10} z {z:.2}  perceived {:3.0} %",
                share * 100.0
            );
            if share < 0.5 && required(&piece, &region, z) {
                missed.push(format!(
                    "{} {piece} {region} ({:.0} %)",
                    slot.name,
                    share * 100.0
                ));
            }
        }
    }
    assert!(missed.is_empty(), "not perceived: {missed:#?}");
}

/// A top-down debug picture (world frame, 2 cm pixels) of the scan points, the
/// perceived surfaces (green tint) and the ground-truth regions (red outline), written
/// when PLACE_CLOUD_DEBUG_DIR is set.
fn debug_picture(room: &synth::SynthRoom) {
    let Ok(dir) = std::env::var("PLACE_CLOUD_DEBUG_DIR") else {
        return;
    };
    let px = 0.01f32;
    let (w, h) = (
        (room.room.size[0] / px) as usize + 40,
        (room.room.size[1] / px) as usize + 40,
    );
    let mut img = vec![[255u8; 3]; w * h];
    let at = |x: f32, y: f32| -> Option<usize> {
        let (i, j) = ((x / px) as i64 + 20, (y / px) as i64 + 20);
        (i >= 0 && j >= 0 && (i as usize) < w && (j as usize) < h)
            .then(|| (h - 1 - j as usize) * w + i as usize)
    };
    let wfs = room.scene.viewpoints[0].world_from_camera();
    let mut top = vec![f32::MIN; w * h];
    for (p, c) in room
        .scan
        .points
        .iter()
        .zip(room.scan.colors.as_ref().unwrap())
    {
        let q = wfs * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64);
        if q.z > 2.0 {
            continue;
        }
        if let Some(k) = at(q.x as f32, q.y as f32) {
            if q.z as f32 > top[k] {
                top[k] = q.z as f32;
                img[k] = *c;
            }
        }
    }
    let world_from_canonical = wfs * room.perceived.frame.canonical_from_sensor.inverse();
    for s in &room.perceived.surfaces {
        let g = &s.grid;
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                if !g.mask[iy * g.nx + ix] {
                    continue;
                }
                let c = g.center_of(ix, iy);
                let q = world_from_canonical
                    * nalgebra::Point3::new(c.x as f64, c.y as f64, s.height as f64);
                if let Some(k) = at(q.x as f32, q.y as f32) {
                    img[k] = [img[k][0] / 2, 128 + img[k][1] / 2, img[k][2] / 2];
                }
            }
        }
    }
    for f in &room.room.furniture {
        for r in &f.supports {
            let (s, c) = r.yaw.sin_cos();
            let [ew, ed] = r.extent;
            for t in 0..200 {
                let u = t as f32 / 200.0;
                for (lx, ly) in [
                    (-ew / 2.0 + u * ew, -ed / 2.0),
                    (-ew / 2.0 + u * ew, ed / 2.0),
                    (-ew / 2.0, -ed / 2.0 + u * ed),
                    (ew / 2.0, -ed / 2.0 + u * ed),
                ] {
                    if let Some(k) = at(r.center.x + c * lx - s * ly, r.center.y + s * lx + c * ly)
                    {
                        img[k] = [220, 0, 0];
                    }
                }
            }
        }
    }
    for v in &room.scene.viewpoints {
        for dx in -3..=3 {
            for dy in -3..=3 {
                if let Some(k) = at(v.eye[0] + dx as f32 * px, v.eye[1] + dy as f32 * px) {
                    img[k] = [0, 0, 255];
                }
            }
        }
    }
    let path = std::path::Path::new(&dir).join(format!("{}.png", room.slot.name));
    let file = std::fs::File::create(path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc.write_header().unwrap();
    wr.write_image_data(&img.concat()).unwrap();
}

/// Settings for the quick tests: 80 x 60 views.
fn tiny_settings() -> SynthSettings {
    SynthSettings {
        scan: RoomScanSettings {
            resolution: [80, 60],
            ..RoomScanSettings::default()
        },
        ..small_settings()
    }
}

#[test]
fn room_plan_keeps_the_papers_proportions() {
    let count = |n: usize, t: RoomType| {
        synth::room_plan(n)
            .iter()
            .filter(|s| s.room_type == t)
            .count()
    };
    assert_eq!(
        (
            count(20, RoomType::Kitchen),
            count(20, RoomType::LivingRoom),
            count(20, RoomType::Office)
        ),
        (7, 6, 7)
    );
    assert_eq!(
        (
            count(40, RoomType::Kitchen),
            count(40, RoomType::LivingRoom),
            count(40, RoomType::Office)
        ),
        (14, 12, 14)
    );
    assert_eq!(
        (
            count(3, RoomType::Kitchen),
            count(3, RoomType::LivingRoom),
            count(3, RoomType::Office)
        ),
        (1, 1, 1)
    );
    for n in 1..=45 {
        let plan = synth::room_plan(n);
        assert_eq!(plan.len(), n);
        let mut names: Vec<&str> = plan.iter().map(|s| s.name.as_str()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "names unique");
    }
    let plan = synth::room_plan(20);
    assert_eq!(plan[0].name, "kitchen_00");
    assert_eq!(plan[7].name, "living_room_00");
    assert_eq!(plan[19].name, "office_06");
}

fn rooms_of_every_type(per_type: u64) -> Vec<BenchRoom> {
    let mut out = Vec::new();
    for t in RoomType::ALL {
        for k in 0..per_type {
            out.push(generate_room(
                t,
                &mut place_cloud::rng::stream(11, "test-room", k),
            ));
        }
    }
    out
}

#[test]
fn generated_rooms_are_deterministic_and_vary() {
    for t in RoomType::ALL {
        let a = generate_room(t, &mut place_cloud::rng::stream(5, "r", 0));
        let b = generate_room(t, &mut place_cloud::rng::stream(5, "r", 0));
        let c = generate_room(t, &mut place_cloud::rng::stream(5, "r", 1));
        assert_eq!(a.furniture, b.furniture);
        assert_eq!(a.size, b.size);
        assert_ne!(a.size, c.size);
    }
}

#[test]
fn furniture_never_overlaps_and_stays_inside() {
    let mut kinds = std::collections::BTreeMap::new();
    for room in rooms_of_every_type(25) {
        let [sx, sy] = room.size;
        assert!((3.5..=6.0).contains(&sx) && (3.5..=6.0).contains(&sy));
        assert!((2.5..=3.0).contains(&room.wall_height));
        assert!(room.furniture.iter().any(|f| f.kind == FurnitureKind::Door));
        for (i, f) in room.furniture.iter().enumerate() {
            assert_eq!(f.id, i);
            *kinds.entry((room.room_type, f.kind)).or_insert(0) += 1;
            for p in &f.parts {
                for c in p.shape.corners_2d() {
                    assert!(
                        c.x > -1e-3 && c.y > -1e-3 && c.x < sx + 1e-3 && c.y < sy + 1e-3,
                        "{:?} part outside the room at {c:?}",
                        f.kind
                    );
                }
                assert!(p.shape.bottom_center.z >= -1e-5 && p.shape.size.z > 0.0);
                let top = p.shape.bottom_center.z + p.shape.size.z;
                assert!(top < room.wall_height, "{:?} reaches the ceiling", f.kind);
            }
            for g in &room.furniture[i + 1..] {
                for p in &f.parts {
                    for q in &g.parts {
                        assert!(
                            !p.shape.inflated(-1e-3).overlaps(&q.shape.inflated(-1e-3)),
                            "{:?} #{} overlaps {:?} #{}",
                            f.kind,
                            f.id,
                            g.kind,
                            g.id
                        );
                    }
                }
            }
            if let Some(s) = f.serves {
                assert!(s < room.furniture.len() && s != i);
            }
        }
        // Every chair serves a table or desk; sofas face a TV stand.
        for f in &room.furniture {
            let served = f.serves.map(|s| room.furniture[s].kind);
            match f.kind {
                FurnitureKind::OfficeChair => assert_eq!(served, Some(FurnitureKind::Desk)),
                FurnitureKind::DiningChair => assert_eq!(served, Some(FurnitureKind::DiningTable)),
                FurnitureKind::Sofa if room.room_type == RoomType::LivingRoom => {
                    assert_eq!(served, Some(FurnitureKind::TvStand))
                }
                _ => {}
            }
        }
    }
    use FurnitureKind as K;
    use RoomType as T;
    for (t, k) in [
        (T::Kitchen, K::Counter),
        (T::Kitchen, K::DiningTable),
        (T::Kitchen, K::DiningChair),
        (T::LivingRoom, K::Sofa),
        (T::LivingRoom, K::TvStand),
        (T::LivingRoom, K::CoffeeTable),
        (T::LivingRoom, K::Armchair),
        (T::LivingRoom, K::SideTable),
        (T::LivingRoom, K::Bookcase),
        (T::Office, K::Desk),
        (T::Office, K::OfficeChair),
        (T::Office, K::Bookcase),
    ] {
        assert!(
            kinds.get(&(t, k)).copied().unwrap_or(0) > 0,
            "no {k:?} in any {t:?}"
        );
    }
    // Every kitchen has exactly one stove and at least one sink.
    for room in rooms_of_every_type(10)
        .iter()
        .filter(|r| r.room_type == T::Kitchen)
    {
        let regions: Vec<&str> = room
            .furniture
            .iter()
            .flat_map(|f| f.supports.iter().map(|r| r.name.as_str()))
            .collect();
        assert_eq!(regions.iter().filter(|n| **n == "stove").count(), 1);
        assert_eq!(regions.iter().filter(|n| **n == "sink").count(), 1);
    }
}

/// True when world point `p` lies on the top face of one of `f`'s boxes.
fn on_a_top(f: &place_cloud::synth::Furniture, p: &Point3) -> bool {
    f.parts.iter().any(|q| {
        let top = q.shape.bottom_center.z + q.shape.size.z;
        let probe = Point3::new(p.x, p.y, top - 1e-3);
        (top - p.z).abs() < 1e-3 && q.shape.inflated(1e-3).contains(&probe)
    })
}

#[test]
fn support_regions_lie_on_box_tops_with_their_headroom() {
    for room in rooms_of_every_type(10) {
        let all = room.parts();
        for f in &room.furniture {
            for r in &f.supports {
                assert!(
                    r.extent[0] > 0.05 && r.extent[1] > 0.05,
                    "{} {}",
                    f.kind.name(),
                    r.name
                );
                assert!(
                    r.headroom > 0.1,
                    "{} {} headroom {}",
                    f.kind.name(),
                    r.name,
                    r.headroom
                );
                for p in region_samples(r) {
                    assert!(
                        on_a_top(f, &p),
                        "{} {} at {p:?} is not on a box top",
                        f.kind.name(),
                        r.name
                    );
                    // Nothing of the room inside the free space above it.
                    let h = r.headroom.min(room.wall_height - r.center.z) - 0.01;
                    let probe = Point3::new(p.x, p.y, p.z + 0.005);
                    for q in &all {
                        let (z0, z1) = q.shape.z_range();
                        let inside_xy = q.shape.inflated(-0.002).contains(&Point3::new(
                            p.x,
                            p.y,
                            (z0 + z1) / 2.0,
                        ));
                        assert!(
                            !(inside_xy && z1 > probe.z + 1e-3 && z0 < probe.z + h),
                            "{} {}: a {:?} box in its headroom",
                            f.kind.name(),
                            r.name,
                            q.kind
                        );
                    }
                }
            }
            if f.kind == FurnitureKind::Bookcase {
                let boards: Vec<&SupportRegion> = f
                    .supports
                    .iter()
                    .filter(|r| r.name.starts_with("board_"))
                    .collect();
                assert!(boards.len() >= 2);
                for w in boards.windows(2) {
                    let gap = w[1].center.z - w[0].center.z;
                    assert!((0.25..0.5).contains(&gap), "board pitch {gap}");
                    assert!(
                        (w[0].headroom - (gap - 0.02)).abs() < 0.01,
                        "headroom {} vs gap {gap}",
                        w[0].headroom
                    );
                }
            }
        }
    }
}

#[test]
fn synth_room_is_deterministic_and_seeded() {
    let settings = tiny_settings();
    let slot = RoomSlot {
        room_type: RoomType::Office,
        index: 0,
        name: "office_00".into(),
    };
    let a = synth::synth_room(&slot, &settings, &no_labels).unwrap();
    let b = synth::synth_room(&slot, &settings, &no_labels).unwrap();
    let json = |r: &synth::SynthRoom| serde_json::to_string(&r.scene).unwrap();
    assert_eq!(json(&a), json(&b));
    assert_eq!(a.scan.points, b.scan.points);
    assert_eq!(a.scan.colors, b.scan.colors);
    let other = SynthSettings {
        seed: 1,
        ..settings
    };
    let c = synth::synth_room(&slot, &other, &no_labels).unwrap();
    assert_ne!(json(&a), json(&c));
    // The scan sits in viewpoint 0's camera frame: mapped to the world, the floor is z = 0.
    let w = a.scene.viewpoints[0].world_from_camera();
    let on_floor = a
        .scan
        .points
        .iter()
        .filter(|p| {
            (w * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64))
                .z
                .abs()
                < 0.02
        })
        .count();
    assert!(
        on_floor * 10 > a.scan.len(),
        "{on_floor} of {} on the floor",
        a.scan.len()
    );
    // Perception found the floor where the world has it.
    assert!(a.perceived.frame.sensor_height > 1.4 && a.perceived.frame.sensor_height < 1.8);
}

#[test]
fn validity_follows_the_perceived_scene() {
    let settings = small_settings();
    let slot = RoomSlot {
        room_type: RoomType::Office,
        index: 0,
        name: "office_00".into(),
    };
    let room = synth::synth_room(&slot, &settings, &no_labels).unwrap();
    let wfs = room.scene.viewpoints[0].world_from_camera();
    let v = PerceivedValidity::new(&room.perceived, &wfs, &Default::default(), 0.03);
    let desk = room
        .room
        .furniture
        .iter()
        .find(|f| f.kind == FurnitureKind::Desk)
        .unwrap();
    let top = desk.support("top").unwrap();
    let size = place_cloud::objects::Category::Laptop.info().size;
    let at = |lx: f32, ly: f32, z: f32| {
        let [x, y] = desk.to_world([lx, ly]);
        OrientedBox::new(Point3::new(x, y, z), desk.yaw, size)
    };
    // On the desk's top, centre and a bit to each side: valid (one of them at least
    // may meet the chair's back, so ask for most).
    let ok = [-0.3f32, 0.0, 0.3]
        .iter()
        .filter(|&&lx| v.check(&at(lx, -0.1, top.center.z)))
        .count();
    assert!(ok >= 2, "only {ok} of 3 laptop boxes on the desk are valid");
    // Floating 20 cm above the top, or sunk into it: invalid.
    assert!(!v.check(&at(0.0, -0.1, top.center.z + 0.2)));
    assert!(!v.check(&at(0.0, -0.1, top.center.z - 0.15)));
    // Half off the desk's back edge into the wall: invalid.
    assert!(!v.check(&at(0.0, -desk.size.y / 2.0, top.center.z)));
    // On the open floor in the middle of the room's widest free spot: valid somewhere.
    let [sx, sy] = room.room.size;
    let floor_ok = (1..8)
        .flat_map(|i| (1..8).map(move |j| (i as f32 * sx / 8.0, j as f32 * sy / 8.0)))
        .filter(|&(x, y)| v.check(&OrientedBox::new(Point3::new(x, y, 0.0), 0.0, size)))
        .count();
    assert!(floor_ok >= 10, "{floor_ok} floor spots valid");
}

#[test]
fn benchmark_folder_is_complete_and_guarded() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bench");
    let settings = tiny_settings();
    let reports =
        synth::write_benchmark(&out, &settings, &no_labels, &place_cloud::Silent).unwrap();
    assert_eq!(reports.len(), 3);
    let index: synth::BenchmarkIndex =
        serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap();
    assert_eq!(index.rooms.len(), 3);
    for e in &index.rooms {
        let scene: place_cloud::synth::SceneFile =
            serde_json::from_str(&std::fs::read_to_string(out.join(&e.scene)).unwrap()).unwrap();
        assert_eq!(scene.name, e.name);
        let scan = place_cloud::cloud::read_ply(&out.join(&e.name).join("scan.ply")).unwrap();
        assert_eq!(scan.len(), e.points);
        assert!(scan.colors.is_some());
    }
    let first = std::fs::read(out.join("kitchen_00/scan.ply")).unwrap();
    // A previous benchmark may be overwritten, with the same bytes for the same seed.
    synth::write_benchmark(&out, &settings, &no_labels, &place_cloud::Silent).unwrap();
    assert_eq!(
        std::fs::read(out.join("kitchen_00/scan.ply")).unwrap(),
        first
    );
    // Nothing is left beside it.
    let names: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["bench".to_string()]);
    // Any other non-empty folder is refused, untouched.
    let other = tmp.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let err =
        synth::write_benchmark(&other, &settings, &no_labels, &place_cloud::Silent).unwrap_err();
    assert!(err.to_string().contains("refusing"), "{err}");
    assert_eq!(
        std::fs::read_to_string(other.join("notes.txt")).unwrap(),
        "mine"
    );
    // A failing labeller leaves nothing.
    let failing = |_: &BenchRoom,
                   _: Validity<'_>,
                   _: u64|
     -> place_cloud::Result<(Vec<ObjectEntry>, Vec<Labelling>)> {
        Err(place_cloud::Error::invalid("labeller", "test failure"))
    };
    let fresh = tmp.path().join("fresh");
    assert!(synth::write_benchmark(&fresh, &settings, &failing, &place_cloud::Silent).is_err());
    assert!(!fresh.exists());
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 2);
}

/// Issue 3's check that the benchmark matches what the pipeline sees: rooms written to
/// disk, read back, and perceived afresh with the default settings (as `eval` does);
/// every labelled placement of every labeller rests on a perceived surface, supported,
/// with its box free of the scan (`check_placement`, 3 cm height tolerance).
#[test]
fn labels_on_disk_pass_the_perception_check_of_their_scan() {
    use place_cloud::cloud::{read_scan, ScanSource};
    use place_cloud::objects::{CandidateSettings, Catalogue};
    use place_cloud::synth::scene_file::rigid_from_row_major;
    use place_cloud::synth::SceneFile;
    use place_cloud::{Perception, PerceptionConfig};

    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bench");
    let settings = small_settings();
    synth::write_benchmark(
        &dir,
        &settings,
        &synth::rulebook_labeller,
        &place_cloud::Silent,
    )
    .unwrap();
    let catalogue = Catalogue::default();
    let mut checked = 0;
    for slot in synth::room_plan(settings.rooms) {
        let scene = SceneFile::load(&dir.join(&slot.name).join("scene.json")).unwrap();
        let cloud = read_scan(&ScanSource::File(dir.join(&slot.name).join(&scene.scan))).unwrap();
        let perceived = Perception::new(&PerceptionConfig::default())
            .unwrap()
            .run(&cloud)
            .unwrap();
        let world_from_scan = rigid_from_row_major(&scene.world_from_scan);
        let validity = PerceivedValidity::new(
            &perceived,
            &world_from_scan,
            &CandidateSettings::default(),
            0.03,
        );
        let mut failed = Vec::new();
        for l in &scene.labellings {
            for p in &l.placements {
                let b =
                    OrientedBox::new(Point3::from(p.position), p.yaw, catalogue.size(p.category));
                checked += 1;
                if !validity.check(&b) {
                    failed.push(format!(
                        "L{} {} {} ({})",
                        l.labeller, p.category, p.instance, p.rule
                    ));
                }
            }
        }
        assert!(
            failed.is_empty(),
            "{}: {} placements fail: {failed:?}",
            slot.name,
            failed.len()
        );
    }
    assert!(checked > 100, "only {checked} placements checked");
}
