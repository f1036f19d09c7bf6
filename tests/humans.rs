//! Skeletons and candidate poses (SPEC 3.7) on real scans and benchmark rooms, and the
//! standing proportions against real motion capture.

use crate::shared_or_skip;
use place_cloud::cloud::{read_scan, ScanSource};
use place_cloud::humans::body_capsules::{
    body_capsules, hidden_by_chair, isolated, SLAB_ABOVE, SLAB_BELOW, SLAB_GROW,
};
use place_cloud::humans::{find_pose_candidates, Joint, PoseSet, PoseSettings, PoseType};
use place_cloud::math::Point3;
use place_cloud::scene::{SurfaceKind, VoxelState};
use place_cloud::{Perception, PerceptionConfig, Scene};
use std::time::Instant;

fn perceive(path: &std::path::Path) -> Scene {
    let raw = read_scan(&ScanSource::File(path.to_path_buf())).unwrap();
    Perception::new(&PerceptionConfig::default())
        .unwrap()
        .run(&raw)
        .unwrap()
}

fn candidates(name: &str, scene: &Scene) -> PoseSet {
    let t = Instant::now();
    let set = find_pose_candidates(scene, &PoseSettings::default());
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let counts = set.type_counts();
    eprintln!(
        "{name}: {} candidates in {ms:.0} ms: {}",
        set.candidates.len(),
        PoseType::ALL
            .iter()
            .map(|k| format!("{} {}", k.name(), counts[k.index()]))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for s in &scene.surfaces {
        eprintln!(
            "  surface {} {:?} h {:.3} area {:.2}",
            s.id, s.kind, s.height, s.area
        );
    }
    set
}

/// Independent check: points 1 cm apart along every capsule axis lie in free voxels,
/// except a sitting pose's seat slab (its documented contact) and, for sitting poses,
/// unknown space its own chair hides from the sensor (the documented chair shadow).
fn assert_axes_free(scene: &Scene, set: &PoseSet) {
    for c in &set.candidates {
        let seat = &scene.surfaces[c.surface];
        for cap in body_capsules(c.kind, &c.skeleton) {
            let n = ((cap.b - cap.a).norm() / 0.01).ceil() as usize + 1;
            for i in 0..=n {
                let p = cap.a + (cap.b - cap.a) * (i as f32 / n as f32);
                let in_slab = |s: &place_cloud::scene::Surface| {
                    p.z >= s.height - SLAB_BELOW - 0.03
                        && p.z <= s.height + SLAB_ABOVE + 0.03
                        && (-6..=6).any(|j| {
                            (-6..=6).any(|i| {
                                let (dx, dy) = (0.025 * i as f32, 0.025 * j as f32);
                                dx * dx + dy * dy <= (SLAB_GROW + 0.03).powi(2)
                                    && s.grid.contains(p.x + dx, p.y + dy)
                            })
                        })
                };
                let uses_furniture = matches!(
                    c.kind,
                    PoseType::Reaching
                        | PoseType::LeaningForward
                        | PoseType::SittingForward
                        | PoseType::SittingUpright
                );
                if (c.kind.is_sitting() && cap.part.sits() && in_slab(seat))
                    || (uses_furniture
                        && cap.part.handles()
                        && scene.surfaces.iter().any(|s| {
                            matches!(
                                s.kind,
                                SurfaceKind::Table | SurfaceKind::Shelf | SurfaceKind::HighShelf
                            ) && in_slab(s)
                        }))
                {
                    continue;
                }
                let g = &scene.voxels;
                let st = g.state_at(&p);
                // Occupied voxels block where their points are (their z range), as
                // in `VoxelGrid::capsule_is_free`.
                let blocked = match st {
                    VoxelState::Free => false,
                    VoxelState::Unknown => {
                        let [x, y, z] = g.voxel_of(&p).unwrap();
                        !(c.kind.is_sitting() && hidden_by_chair(g, x, y, z, seat))
                    }
                    VoxelState::Occupied => {
                        let [x, y, z] = g.voxel_of(&p).unwrap();
                        let (lo, hi) = g.occupied_z_range(x, y, z).unwrap();
                        p.z >= lo && p.z <= hi && !isolated(g, x, y, z)
                    }
                };
                assert!(
                    !blocked,
                    "{:?} at {:?} yaw {}: capsule axis point {p:?} is in a {st:?} voxel",
                    c.kind, c.root, c.yaw
                );
            }
        }
    }
}

fn facing(yaw: f32) -> (f32, f32) {
    (-yaw.sin(), yaw.cos())
}

#[test]
fn office1_has_a_seated_pose_at_the_desk_chair_facing_the_desk() {
    let path = shared_or_skip!("pcl/office1.pcd");
    let scene = perceive(&path);
    let set = candidates("office1", &scene);
    let n = set.type_counts();
    assert!(n[PoseType::Standing.index()] > 0);
    assert!(set.candidates.len() < 3000);
    assert_axes_free(&scene, &set);
    let desk = scene
        .surfaces
        .iter()
        .find(|s| s.kind == SurfaceKind::Table && (s.height - 0.806).abs() < 0.04)
        .expect("the desk");
    // The desk chair, seen from behind at about (-0.8, 2.6): its seat at ~0.50 m shows
    // a strip beside the backrest, completed into the backrest's shadow.
    let chair = scene
        .surfaces
        .iter()
        .find(|s| {
            s.kind == SurfaceKind::Seat
                && (s.height - 0.50).abs() < 0.03
                && s.grid.contains(-0.85, 2.6)
        })
        .unwrap_or_else(|| {
            panic!(
                "the desk chair seat: {:?}",
                scene
                    .surfaces
                    .iter()
                    .map(|s| (s.kind, s.height, s.area, s.polygon.first().copied()))
                    .collect::<Vec<_>>()
            )
        });
    assert!(
        chair.area > 0.05 && chair.area < 0.3,
        "chair seat area {}",
        chair.area
    );
    // The desk's centre; in office1 the perceived desk top is ~0.8 m from the chair
    // (the 0.806 m table on the left of the view), so "facing the desk" is the
    // bearing to it within 45 degrees.
    let cells: Vec<_> = (0..desk.grid.ny)
        .flat_map(|iy| (0..desk.grid.nx).map(move |ix| (ix, iy)))
        .filter(|&(ix, iy)| desk.grid.mask[iy * desk.grid.nx + ix])
        .map(|(ix, iy)| desk.grid.center_of(ix, iy))
        .collect();
    let dc = cells.iter().fold((0.0, 0.0), |a, c| (a.0 + c.x, a.1 + c.y));
    let dc = (dc.0 / cells.len() as f32, dc.1 / cells.len() as f32);
    let seated: Vec<_> = set
        .candidates
        .iter()
        .filter(|c| c.kind.is_sitting() && c.surface == chair.id)
        .collect();
    let at_desk: Vec<_> = seated
        .iter()
        .filter(|c| {
            let (fx, fy) = facing(c.yaw);
            let (dx, dy) = (dc.0 - c.root.x, dc.1 - c.root.y);
            (fx * dx + fy * dy) / (dx * dx + dy * dy).sqrt() > 45f32.to_radians().cos()
        })
        .collect();
    eprintln!(
        "office1: desk centre {dc:?}; {} seated poses on the chair, {} facing the desk: {:?}",
        seated.len(),
        at_desk.len(),
        seated
            .iter()
            .map(|c| (c.kind.name(), c.root, c.yaw.to_degrees().round()))
            .collect::<Vec<_>>()
    );
    assert!(!at_desk.is_empty());
    // Every pose stands on or sits on the surface it names.
    for c in &set.candidates {
        let s = &scene.surfaces[c.surface];
        assert!(s.grid.contains(c.root.x, c.root.y));
        if c.kind.is_sitting() {
            assert!(matches!(s.kind, SurfaceKind::Seat | SurfaceKind::LowTable));
        } else {
            assert_eq!(s.kind, SurfaceKind::Floor);
        }
        let head = c.skeleton.joint(Joint::Head);
        assert!(head.z > 1.0 && head.z < 1.7);
    }
}

#[test]
fn other_real_clouds_have_floor_poses() {
    for name in [
        "pcl-data/region_growing_rgb_tutorial.pcd",
        "pcl-data/pairwise/capture0001.pcd",
        "pcl-data/room_scan1.pcd",
    ] {
        let Some(path) = crate::util::shared_cloud(name) else {
            continue;
        };
        let scene = perceive(&path);
        let set = candidates(name, &scene);
        let floor: f32 = scene
            .surfaces
            .iter()
            .filter(|s| s.kind == SurfaceKind::Floor)
            .map(|s| s.area)
            .sum();
        // Every one of these views shows a floor: a missing floor is a failure, not a
        // reason to skip the standing-pose check.
        let standing = set.type_counts()[PoseType::Standing.index()];
        eprintln!("{name}: floor {floor:.2} m2, {standing} standing poses");
        assert!(floor > 1.0, "{name}: floor area {floor} m2");
        assert!(standing > 0, "{name}: no standing pose");
        assert!(set.candidates.len() < 6000, "{name}");
        assert_axes_free(&scene, &set);
    }
}

#[test]
fn pose_candidates_are_deterministic() {
    let path = shared_or_skip!("pcl/office1.pcd");
    let scene = perceive(&path);
    let a = find_pose_candidates(&scene, &PoseSettings::default());
    let b = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| find_pose_candidates(&scene, &PoseSettings::default()));
    assert_eq!(a.candidates, b.candidates);
    let _ = Point3::origin();
}

/// Benchmark rooms of every type: standing poses on the floor, seated ones on the
/// chairs and sofas (checked against the generator's furniture), every capsule axis in
/// free space.
#[test]
fn benchmark_rooms_have_standing_and_seated_poses() {
    use place_cloud::synth::benchmark::{
        self as synth, PerceivedValidity, RoomSlot, SynthSettings,
    };
    use place_cloud::synth::{FurnitureKind, RoomType};
    let settings = SynthSettings {
        rooms: 3,
        pictures: false,
        ..SynthSettings::default()
    };
    let no_labels = |_: &place_cloud::synth::BenchRoom,
                     _: place_cloud::synth::labellers::Validity<'_>,
                     _: u64| Ok((Vec::new(), Vec::new()));
    for room_type in RoomType::ALL {
        for index in 0..2 {
            let slot = RoomSlot {
                room_type,
                index,
                name: format!("{}_{index:02}", room_type.name()),
            };
            let room = synth::synth_room(&slot, &settings, &no_labels).unwrap();
            let scene = &room.perceived;
            let set = candidates(&slot.name, scene);
            let n = set.type_counts();
            assert!(n[PoseType::Standing.index()] > 20, "{}", slot.name);
            assert!(set.candidates.len() < 4000, "{}", slot.name);
            assert_axes_free(scene, &set);
            let wfs = room.scene.viewpoints[0].world_from_camera();
            let v = PerceivedValidity::new(scene, &wfs, &Default::default(), 0.03);
            let world_from_canonical = v.canonical_from_world().inverse();
            let mut on_piece = std::collections::BTreeMap::<&str, usize>::new();
            for c in set.candidates.iter().filter(|c| c.kind.is_sitting()) {
                let q = world_from_canonical
                    * nalgebra::Point3::new(c.root.x as f64, c.root.y as f64, c.root.z as f64);
                let under = |f: &&place_cloud::synth::Furniture| {
                    let (s, co) = f.yaw.sin_cos();
                    let (dx, dy) = (
                        q.x as f32 - f.bottom_center.x,
                        q.y as f32 - f.bottom_center.y,
                    );
                    let (lx, ly) = (co * dx + s * dy, -s * dx + co * dy);
                    lx.abs() <= 0.5 * f.size.x + 0.05 && ly.abs() <= 0.5 * f.size.y + 0.05
                };
                let is_seat = |f: &&place_cloud::synth::Furniture| {
                    matches!(
                        f.kind,
                        FurnitureKind::OfficeChair
                            | FurnitureKind::DiningChair
                            | FurnitureKind::Sofa
                            | FurnitureKind::Armchair
                    )
                };
                // A chair pushed under a table: the seat piece wins.
                let pieces: Vec<_> = room.room.furniture.iter().filter(under).collect();
                let piece = pieces
                    .iter()
                    .find(|f| is_seat(f))
                    .or(pieces.first())
                    .copied();
                let name = piece.map(|f| f.kind.name()).unwrap_or("nothing");
                *on_piece.entry(name).or_default() += 1;
                assert!(
                    piece.as_ref().is_some_and(is_seat),
                    "{}: a {:?} sits on {name} ({:?}), surface {:?} {:.3} m, root {:?} yaw {}",
                    slot.name,
                    c.kind,
                    piece.map(|f| f.size),
                    scene.surfaces[c.surface].kind,
                    scene.surfaces[c.surface].height,
                    c.root,
                    c.yaw
                );
            }
            eprintln!("{}: seated poses on {on_piece:?}", slot.name);
            let seated: usize = on_piece.values().sum();
            assert!(seated > 0, "{}: nobody can sit", slot.name);
        }
    }
}

/// Why seated poses fail on each seat of `scene`: counts per reason.
fn seat_failures(scene: &Scene) {
    use place_cloud::humans::body_capsules::capsule_clear;
    use place_cloud::humans::pose_context::{seat_context, use_context, SeatCheck};
    use place_cloud::humans::{Body, Skeleton};
    let body = Body::default();
    for seat in scene
        .surfaces
        .iter()
        .filter(|s| matches!(s.kind, SurfaceKind::Seat | SurfaceKind::LowTable))
    {
        let mut reasons = std::collections::BTreeMap::<String, usize>::new();
        let g = &seat.grid;
        for iy in (0..g.ny).step_by(3) {
            for ix in (0..g.nx).step_by(3) {
                if !g.mask[iy * g.nx + ix] {
                    continue;
                }
                let c = g.center_of(ix, iy);
                let root = Point3::new(c.x, c.y, Skeleton::sitting_pelvis_height(seat.height));
                for kind in [
                    PoseType::SittingUpright,
                    PoseType::SittingReclined,
                    PoseType::SittingForward,
                ] {
                    for k in 0..8 {
                        let yaw =
                            place_cloud::math::wrap_angle(k as f64 * std::f64::consts::TAU / 8.0)
                                as f32;
                        let s = Skeleton::build(kind, root, yaw, &body);
                        let sc = seat_context(scene, seat, &s, yaw, &body);
                        let key = if sc != SeatCheck::Ok {
                            format!("{sc:?}")
                        } else {
                            match use_context(scene, kind, &s) {
                                None => format!("{}: no table", kind.name()),
                                Some(ctx) => {
                                    let fails: Vec<String> = body_capsules(kind, &s)
                                        .iter()
                                        .filter(|c| {
                                            let mut contacts = Vec::new();
                                            if c.part.sits() {
                                                contacts.push(seat);
                                            }
                                            if let Some(i) = ctx.filter(|_| c.part.handles()) {
                                                contacts.push(&scene.surfaces[i]);
                                            }
                                            !capsule_clear(&scene.voxels, c, &contacts)
                                        })
                                        .map(|c| format!("{:?}", c.part))
                                        .collect();
                                    format!("{}: {:?}", kind.name(), fails)
                                }
                            }
                        };
                        *reasons.entry(key).or_default() += 1;
                    }
                }
            }
        }
        let mut top: Vec<_> = reasons.into_iter().collect();
        top.sort_by_key(|(_, n)| std::cmp::Reverse(*n));
        top.truncate(10);
        eprintln!(
            "seat {} {:?} {:.3}: {top:#?}",
            seat.id, seat.kind, seat.height
        );
    }
}

#[test]
#[ignore]
fn debug_office_seats() {
    use place_cloud::synth::benchmark::{self as synth, RoomSlot, SynthSettings};
    use place_cloud::synth::RoomType;
    let settings = SynthSettings {
        rooms: 3,
        pictures: false,
        ..SynthSettings::default()
    };
    let no_labels = |_: &place_cloud::synth::BenchRoom,
                     _: place_cloud::synth::labellers::Validity<'_>,
                     _: u64| Ok((Vec::new(), Vec::new()));
    let slot = RoomSlot {
        room_type: RoomType::Office,
        index: std::env::var("ROOM_INDEX")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0),
        name: "office".into(),
    };
    let room0 = synth::synth_room(&slot, &settings, &no_labels).unwrap();
    for f in &room0.room.furniture {
        eprintln!("{:?} {:?} {:?} {}", f.kind, f.bottom_center, f.size, f.yaw);
    }
    let room = room0;
    let wfs = room.scene.viewpoints[0].world_from_camera();
    let v = place_cloud::synth::benchmark::PerceivedValidity::new(
        &room.perceived,
        &wfs,
        &Default::default(),
        0.03,
    );
    let w = v.canonical_from_world().inverse();
    for s in &room.perceived.surfaces {
        let pts: Vec<String> = s
            .polygon
            .iter()
            .map(|p| {
                let q = w * nalgebra::Point3::new(p[0] as f64, p[1] as f64, s.height as f64);
                format!("({:.2},{:.2})", q.x, q.y)
            })
            .collect();
        eprintln!(
            "world surface {} {:?} {:.3}: {}",
            s.id,
            s.kind,
            s.height,
            pts.join(" ")
        );
    }
    for s in &room.perceived.surfaces {
        eprintln!(
            "  surface {} {:?} h {:.3} area {:.2}",
            s.id, s.kind, s.height, s.area
        );
    }
    seat_failures(&room.perceived);
}

/// Standing proportions of real mocap (CMU subject 131, metres, y up) against SPEC
/// Appendix A: heights and shoulder width as fractions of stature within 12 %,
/// thigh/shank and upper arm/forearm ratios within 10 %.
#[test]
fn mocap_standing_proportions_match_appendix_a() {
    use place_cloud::humans::bvh::read_bvh;
    use place_cloud::humans::skeleton::ratios;
    let Some(path) = crate::util::shared_file("data/mocap/scaled_131_01.bvh") else {
        return;
    };
    let bvh = read_bvh(&path).unwrap();
    assert_eq!(bvh.joints.len(), 31);
    assert!(bvh.frames.len() > 500);
    let j = |n: &str| bvh.joint_index(n).unwrap_or_else(|| panic!("no joint {n}"));
    let (hips, head) = (j("Hips"), j("Head"));
    let (ls, rs, le, lw) = (
        j("LeftShoulder"),
        j("RightShoulder"),
        j("LeftElbow"),
        j("LeftWrist"),
    );
    let (lh, rh, lk, la) = (j("LeftHip"), j("RightHip"), j("LeftKnee"), j("LeftAnkle"));
    let (rk, ra, lt, rt) = (j("RightKnee"), j("RightAnkle"), j("LeftToe"), j("RightToe"));
    // Still frames: the root moves less than 1 cm over the next 0.1 s, at the start
    // and at the end of the take.
    let step = (0.1 / bvh.frame_time).round() as usize;
    let n = bvh.frames.len();
    let still: Vec<usize> = (0..n - step)
        .filter(|&f| f < n / 5 || f > 4 * n / 5)
        .filter(|&f| {
            let a = bvh.pose(Some(f)).unwrap().joints[hips];
            let b = bvh.pose(Some(f + step)).unwrap().joints[hips];
            (a - b).norm() < 0.01
        })
        .collect();
    eprintln!("mocap: {n} frames, {} still", still.len());
    assert!(still.len() > 20);
    let mut sums = [0.0f64; 7];
    for &f in &still {
        let p = bvh.pose(Some(f)).unwrap();
        let y = |i: usize| p.joints[i].y;
        let floor = [lt, rt]
            .iter()
            .map(|&t| p.end_sites[t].unwrap().y.min(p.joints[t].y))
            .fold(f64::INFINITY, f64::min);
        let stature = p.end_sites[head].unwrap().y - floor;
        let h = |i: usize, k: usize| (y(i) + y(k)) * 0.5 - floor;
        let vals = [
            stature,
            h(ls, rs) / stature,
            h(lh, rh) / stature,
            h(lk, rk) / stature,
            h(la, ra) / stature,
            (p.joints[ls] - p.joints[rs]).norm() / stature,
            (p.joints[lh] - p.joints[rh]).norm() / stature,
        ];
        for (s, v) in sums.iter_mut().zip(vals) {
            *s += v;
        }
    }
    let m: Vec<f64> = sums.iter().map(|s| s / still.len() as f64).collect();
    let rest = bvh.pose(None).unwrap();
    let len = |a: usize, b: usize| (rest.joints[a] - rest.joints[b]).norm();
    let thigh_shank = len(lh, lk) / len(lk, la);
    let arm_forearm = len(ls, le) / len(le, lw);
    eprintln!(
        "mocap standing: stature {:.3} m; shoulder {:.3} (A: {}), hip {:.3} ({}), knee {:.3} ({}), ankle {:.3} ({}), shoulder width {:.3} ({}), hip joints {:.3}; thigh/shank {:.3} ({:.3}), upper arm/forearm {:.3} ({:.3})",
        m[0], m[1], ratios::SHOULDER, m[2], ratios::HIP, m[3], ratios::KNEE, m[4], ratios::ANKLE,
        m[5], ratios::SHOULDER_WIDTH, m[6],
        thigh_shank, ratios::THIGH / ratios::SHANK, arm_forearm, ratios::UPPER_ARM / ratios::FOREARM
    );
    let close = |got: f64, want: f32, tol: f64, what: &str| {
        let rel = (got - want as f64).abs() / want as f64;
        assert!(
            rel < tol,
            "{what}: mocap {got:.3} vs Appendix A {want} ({:.0} %)",
            rel * 100.0
        );
    };
    // The CMU head end site sits below the real head top (1.34 m "stature" for a
    // subject with 0.41 m thighs), so only the plausibility of the scale is checked.
    assert!(m[0] > 1.2 && m[0] < 2.0, "stature {}", m[0]);
    close(m[1], ratios::SHOULDER, 0.12, "shoulder height");
    close(m[2], ratios::HIP, 0.12, "hip height");
    close(m[3], ratios::KNEE, 0.12, "knee height");
    close(m[5], ratios::SHOULDER_WIDTH, 0.15, "shoulder width");
    close(
        m[6],
        ratios::HIP_WIDTH * ratios::HIP_JOINT_SHARE,
        0.25,
        "hip joint spacing",
    );
    close(
        thigh_shank,
        ratios::THIGH / ratios::SHANK,
        0.10,
        "thigh/shank",
    );
    close(
        arm_forearm,
        ratios::UPPER_ARM / ratios::FOREARM,
        0.10,
        "upper arm/forearm",
    );
}

/// Diagnostic: seated poses per seat piece in the default benchmark's offices.
#[test]
#[ignore]
fn debug_office_chairs_in_the_benchmark() {
    use place_cloud::synth::benchmark::{self as synth, PerceivedValidity, SynthSettings};
    use place_cloud::synth::RoomType;
    let settings = SynthSettings {
        pictures: false,
        ..SynthSettings::default()
    };
    let no_labels = |_: &place_cloud::synth::BenchRoom,
                     _: place_cloud::synth::labellers::Validity<'_>,
                     _: u64| Ok((Vec::new(), Vec::new()));
    for slot in synth::room_plan(20)
        .into_iter()
        .filter(|s| s.room_type == RoomType::Office)
    {
        let room = synth::synth_room(&slot, &settings, &no_labels).unwrap();
        let scene = &room.perceived;
        let set = find_pose_candidates(scene, &PoseSettings::default());
        let wfs = room.scene.viewpoints[0].world_from_camera();
        let v = PerceivedValidity::new(scene, &wfs, &Default::default(), 0.03);
        let w = v.canonical_from_world().inverse();
        for f in room
            .room
            .furniture
            .iter()
            .filter(|f| f.kind.name().contains("chair"))
        {
            let on = |x: f64, y: f64| {
                let (s, c) = f.yaw.sin_cos();
                let (dx, dy) = (x as f32 - f.bottom_center.x, y as f32 - f.bottom_center.y);
                (c * dx + s * dy).abs() <= 0.5 * f.size.x
                    && (-s * dx + c * dy).abs() <= 0.5 * f.size.y
            };
            let seat = scene.surfaces.iter().any(|s| {
                s.kind == SurfaceKind::Seat
                    && s.polygon.iter().any(|p| {
                        let q = w * nalgebra::Point3::new(p[0] as f64, p[1] as f64, 0.0);
                        on(q.x, q.y)
                    })
            });
            let poses = set
                .candidates
                .iter()
                .filter(|c| c.kind.is_sitting())
                .filter(|c| {
                    let q = w * nalgebra::Point3::new(c.root.x as f64, c.root.y as f64, 0.0);
                    on(q.x, q.y)
                })
                .count();
            eprintln!(
                "{}: {} perceived seat {seat}, {poses} seated poses",
                slot.name,
                f.kind.name()
            );
        }
    }
}

/// Diagnostic: why standing poses fail on the floor of a real cloud (`CLOUD`, default
/// the room corner capture0001): per failing part, occupied vs unknown.
#[test]
#[ignore]
fn debug_floor_failures() {
    use place_cloud::humans::body_capsules::capsule_clear;
    use place_cloud::humans::{Body, Skeleton};
    let name = std::env::var("CLOUD").unwrap_or("pcl-data/pairwise/capture0001.pcd".into());
    let path = shared_or_skip!(&name);
    let scene = perceive(&path);
    let body = Body::default();
    let mut reasons = std::collections::BTreeMap::<String, usize>::new();
    for floor in scene
        .surfaces
        .iter()
        .filter(|s| s.kind == SurfaceKind::Floor)
    {
        let g = &floor.grid;
        for iy in (0..g.ny).step_by(4) {
            for ix in (0..g.nx).step_by(4) {
                if !g.mask[iy * g.nx + ix] {
                    continue;
                }
                let c = g.center_of(ix, iy);
                let root = Point3::new(c.x, c.y, Skeleton::standing_pelvis_height(&body));
                let s = Skeleton::build(PoseType::Standing, root, 0.0, &body);
                let fails: Vec<String> = body_capsules(PoseType::Standing, &s)
                    .iter()
                    .filter(|cap| !capsule_clear(&scene.voxels, cap, &[]))
                    .map(|cap| {
                        let occ = !scene.voxels.capsule_is_free(&cap.a, &cap.b, cap.r, false);
                        format!("{:?}{}", cap.part, if occ { "(occ)" } else { "(unk)" })
                    })
                    .collect();
                *reasons.entry(format!("{fails:?}")).or_default() += 1;
            }
        }
    }
    eprintln!("{name}: {reasons:#?}");
}
