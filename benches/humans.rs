//! Candidate human poses (SPEC 3.7, P0): `find_pose_candidates` on office1.pcd (a
//! Kinect view, when ../shared is present) and on the seeded 1M-point room of
//! benches/synth_room.rs, perceived once; counts per type are printed first.

#[path = "synth_room.rs"]
mod synth_room;

use criterion::{criterion_group, criterion_main, Criterion};
use place_cloud::cloud::{read_scan, ScanSource};
use place_cloud::humans::{find_pose_candidates, PoseSettings, PoseType};
use place_cloud::{Perception, PerceptionConfig, Scene};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn report(name: &str, scene: &Scene) {
    let set = find_pose_candidates(scene, &PoseSettings::default());
    let n = set.type_counts();
    eprintln!(
        "{name}: {} points, {} surfaces, {} pose candidates ({})",
        scene.cloud.len(),
        scene.surfaces.len(),
        set.candidates.len(),
        PoseType::ALL
            .iter()
            .map(|k| format!("{} {}", k.name(), n[k.index()]))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

fn poses(c: &mut Criterion) {
    let perception = Perception::new(&PerceptionConfig::default()).unwrap();
    let mut scenes: Vec<(&str, Scene)> = Vec::new();
    let office = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/clouds/pcl/office1.pcd");
    if office.exists() {
        let raw = read_scan(&ScanSource::File(office)).unwrap();
        scenes.push(("office1", perception.run(&raw).unwrap()));
    } else {
        eprintln!("office1.pcd absent (../shared): benching the 1M room only");
    }
    let room = synth_room::room(1_000_000, 0);
    scenes.push(("room_1M", perception.run(&room).unwrap()));

    let mut g = c.benchmark_group("pose_candidates");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    for (name, scene) in &scenes {
        report(name, scene);
        g.bench_function(*name, |b| {
            b.iter(|| find_pose_candidates(black_box(scene), &PoseSettings::default()))
        });
    }
    g.finish();
}

criterion_group!(benches, poses);
criterion_main!(benches);
