//! The benchmark generator: rooms, furniture, the virtual scan and the synth driver.

use place_cloud::benchmark::furniture::SupportRegion;
use place_cloud::benchmark::labellers::Validity;
use place_cloud::benchmark::scan_room::{self, ScanSettings};
use place_cloud::benchmark::synth::{self, PerceivedValidity, RoomSlot, SynthSettings};
use place_cloud::benchmark::{generate_room, BenchRoom, FurnitureKind, Labelling, ObjectEntry, RoomType};
use place_cloud::math::Point3;
use place_cloud::scene::OrientedBox;

/// Settings small enough for tests.
fn small_settings() -> SynthSettings {
    SynthSettings {
        rooms: 3,
        pictures: false,
        scan: ScanSettings {
            resolution: [160, 120],
            ..ScanSettings::default()
        },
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
    let (nx, ny) = ((2.0 * hw / 0.05).ceil() as i32, (2.0 * hd / 0.05).ceil() as i32);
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
        for r in f.supports.iter().filter(|r| used_region(f.kind, r, max_board)) {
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
            out.push((
                format!("{}#{}", f.kind.name(), f.id),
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
        for (piece, region, z, share) in perceived_regions(&room, 1.3) {
            eprintln!("  {piece:18} {region:10} z {z:.2}  perceived {:3.0} %", share * 100.0);
            if share < 0.5 {
                missed.push(format!("{} {piece} {region} ({:.0} %)", slot.name, share * 100.0));
            }
        }
    }
    assert!(missed.is_empty(), "not perceived: {missed:#?}");
}
