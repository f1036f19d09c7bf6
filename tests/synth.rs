//! The benchmark generator: rooms, furniture, the virtual scan and the synth driver.

use place_cloud::benchmark::furniture::SupportRegion;
use place_cloud::benchmark::labellers::Validity;
use place_cloud::benchmark::scan_room::{self, ScanSettings};
use place_cloud::benchmark::synth::{self, PerceivedValidity, RoomSlot, SynthSettings};
use place_cloud::benchmark::{
    generate_room, BenchRoom, FurnitureKind, Labelling, ObjectEntry, RoomType,
};
use place_cloud::math::Point3;
use place_cloud::scene::OrientedBox;

/// Settings small enough for tests.
fn small_settings() -> SynthSettings {
    SynthSettings {
        rooms: 3,
        pictures: false,
        scan: ScanSettings::default(),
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
            if share < 0.5 {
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
