//! What each support surface is (issue 12: "a bed is not a table"): single Kinect
//! views, by the generator's virtual sensor, of one piece of furniture built from
//! boxes, each perceived by the whole pipeline. The table stands on legs; the bed, the
//! counter and the chest are solid; the bed's top sags and has pillows and a headboard;
//! the sofa has a back along its long side.

use super::never_crash::{solid, view};
use place_cloud::scene::{Furniture, Surface, SurfaceKind};
use place_cloud::synth::{PartKind, Room};
use place_cloud::{Perception, PerceptionConfig};

/// The surfaces of a view from (2.5, 0.4, 1.6) of `parts` in a 5 x 5 m room with a wall
/// at y = 5.
fn perceive(parts: Vec<place_cloud::synth::Part>, target: [f32; 3]) -> Vec<Surface> {
    let mut all = parts;
    all.push(solid(PartKind::Floor, 2.5, 2.5, -0.1, [5.0, 5.0, 0.1]));
    all.push(solid(PartKind::Wall, 2.5, 5.05, 0.0, [5.0, 0.1, 2.6]));
    all.push(solid(PartKind::Wall, -0.05, 2.5, 0.0, [0.1, 5.0, 2.6]));
    let room = Room::from_parts("bedroom", [5.0, 5.0], 2.6, all);
    let cloud = view(&room, [2.5, 0.4, 1.6], target, 320, 240);
    Perception::new(&PerceptionConfig::default())
        .unwrap()
        .run(&cloud)
        .expect("perceived")
        .surfaces
}

/// The largest surface within 0.05 m of `height`.
fn at(surfaces: &[Surface], height: f32) -> &Surface {
    surfaces
        .iter()
        .filter(|s| (s.height - height).abs() < 0.05)
        .max_by(|a, b| a.area.total_cmp(&b.area))
        .unwrap_or_else(|| panic!("no surface near {height} m in {:?}", heights(surfaces)))
}

fn heights(surfaces: &[Surface]) -> Vec<(f32, f32, Furniture)> {
    surfaces
        .iter()
        .map(|s| (s.height, s.area, s.furniture))
        .collect()
}

#[test]
fn a_bed_is_a_bed_not_a_table() {
    // Base 2.0 x 1.6 x 0.40 m against the wall; a mattress of 0.25 m tiles whose
    // tops sag between 0.53 and 0.57 m; two pillows and a headboard at the wall.
    let (cx, cy) = (2.5, 3.95);
    let mut parts = vec![solid(PartKind::Sofa, cx, cy, 0.0, [1.6, 2.0, 0.40])];
    for i in 0..6 {
        for j in 0..8 {
            let dz = [0.0, 0.02, -0.015, 0.01, 0.03, -0.01][(i + 2 * j) % 6];
            let (x, y) = (
                cx - 0.75 + 0.25 * i as f32 + 0.125,
                cy - 1.0 + 0.25 * j as f32 + 0.125,
            );
            parts.push(solid(PartKind::Sofa, x, y, 0.40, [0.25, 0.25, 0.15 + dz]));
        }
    }
    for x in [cx - 0.4, cx + 0.4] {
        parts.push(solid(PartKind::Sofa, x, 4.7, 0.55, [0.6, 0.35, 0.14]));
    }
    parts.push(solid(PartKind::Sofa, cx, 4.97, 0.0, [1.6, 0.06, 1.05]));
    let s = perceive(parts, [cx, cy, 0.4]);
    let bed = at(&s, 0.55);
    assert_eq!(bed.furniture, Furniture::Bed, "{:?}", heights(&s));
    assert!(
        bed.furniture_confidence >= 0.7,
        "{}",
        bed.furniture_confidence
    );
}

#[test]
fn a_table_on_legs_is_a_table_and_a_chest_is_a_cabinet_top() {
    // A 1.6 x 0.9 m table at 0.75 m on four legs, and a solid 0.8 x 0.45 x 0.85 m chest.
    let mut parts = vec![solid(
        PartKind::DiningTable,
        2.2,
        3.0,
        0.71,
        [1.6, 0.9, 0.04],
    )];
    for (dx, dy) in [(-0.75, -0.4), (0.75, -0.4), (-0.75, 0.4), (0.75, 0.4)] {
        parts.push(solid(
            PartKind::DiningTable,
            2.2 + dx,
            3.0 + dy,
            0.0,
            [0.05, 0.05, 0.71],
        ));
    }
    parts.push(solid(PartKind::TvStand, 3.9, 2.6, 0.0, [0.8, 0.45, 0.85]));
    let s = perceive(parts, [3.0, 3.5, 0.5]);
    let table = at(&s, 0.75);
    assert_eq!(table.kind, SurfaceKind::Table);
    assert_eq!(table.furniture, Furniture::Table, "{:?}", heights(&s));
    let chest = at(&s, 0.85);
    assert_eq!(chest.furniture, Furniture::CabinetTop, "{:?}", heights(&s));
}

#[test]
fn a_sofa_has_a_back_and_a_counter_is_solid_and_deep() {
    // Sofa: a 2.0 x 0.9 x 0.42 m base, its back 0.2 m thick and 0.45 m above the seat
    // along the wall side, arms at both ends. Counter: 2.4 x 0.6 x 0.9 m on the left wall.
    let parts = vec![
        solid(PartKind::Sofa, 2.6, 3.6, 0.0, [2.0, 0.9, 0.42]),
        solid(PartKind::Sofa, 2.6, 3.95, 0.42, [2.0, 0.2, 0.45]),
        solid(PartKind::Sofa, 1.52, 3.6, 0.0, [0.16, 0.9, 0.62]),
        solid(PartKind::Sofa, 3.68, 3.6, 0.0, [0.16, 0.9, 0.62]),
        solid(PartKind::Counter, 0.3, 2.2, 0.0, [0.6, 2.4, 0.9]),
    ];
    let s = perceive(parts, [2.0, 3.0, 0.5]);
    let sofa = at(&s, 0.42);
    assert_eq!(sofa.furniture, Furniture::Sofa, "{:?}", heights(&s));
    let counter = at(&s, 0.90);
    assert_eq!(counter.furniture, Furniture::Counter, "{:?}", heights(&s));
}
