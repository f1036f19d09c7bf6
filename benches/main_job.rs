//! The main job end to end on real scans (issue 12's speed targets): read, perceive,
//! find candidates, place with the default method (`human`, seed 0) and write every
//! output, as `place-cloud SCAN --objects LIST --out DIR` does.
//! - `office1_7`: ../shared/clouds/pcl/office1.pcd with its 7 acceptance-set objects
//!   (target: under 3 s);
//! - `noisy_room_1m_10`: ../shared/fixtures/noisy_room_1m.ply (1M points) with 10
//!   objects (target: under 5 s).
//!
//! A scan missing from ../shared is skipped with a message.

use criterion::{criterion_group, criterion_main, Criterion};
use place_cloud::cloud::ScanSource;
use place_cloud::job::{prepare_scan, write_outputs, FittedMethod, OutputSettings, ScanSettings};
use place_cloud::objects::parse_object_list;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

const CASES: [(&str, &str, &str); 2] = [
    (
        "office1_7",
        "clouds/pcl/office1.pcd",
        "monitor,keyboard,mouse,book,mug,phone,shoe",
    ),
    (
        "noisy_room_1m_10",
        "fixtures/noisy_room_1m.ply",
        "monitor,keyboard,mouse,laptop,book,mug,phone,shoe,desk_light,plant",
    ),
];

fn main_job(c: &mut Criterion) {
    let shared = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared");
    let method = FittedMethod::fit(place_cloud::placement::Method::Human, None, &[], 0).unwrap();
    let settings = ScanSettings::default();
    let out = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("main_job");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(20));
    for (name, file, objects) in CASES {
        let path = shared.join(file);
        if !path.is_file() {
            eprintln!("main_job: {} missing, {name} skipped", path.display());
            continue;
        }
        let scan = ScanSource::File(path);
        let request = parse_object_list(objects).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| {
                let prepared =
                    prepare_scan(&scan, &request, None, &settings, &place_cloud::Silent).unwrap();
                let result = prepared.arrange(&method, 0, "embedded").unwrap();
                write_outputs(
                    &out.path().join(name),
                    &prepared,
                    &result,
                    &OutputSettings::default(),
                )
                .unwrap();
                black_box(result.report.objects.len())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, main_job);
criterion_main!(benches);
