//! The main job's cost in the number of objects (issue 14, "linear in objects"):
//! `place-cloud clouds/office_small.ply --objects <list> --out DIR` with 10, 30, 100
//! and 200 objects, the list cycling through the 19 categories in catalogue order.
//! Each iteration reads and perceives the scan, finds the candidates, places the
//! objects with the default method, `human` (seed 0), and writes every output, as the
//! binary does.
//! Throughput is declared in objects, so criterion reports the time per object.
//! Set `OBJECTS_SCALING_COUNTS=10,30` to bench only some counts.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use place_cloud::cloud::ScanSource;
use place_cloud::job::{prepare_scan, write_outputs, FittedMethod, OutputSettings, ScanSettings};
use place_cloud::objects::{parse_object_list, Category};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

const COUNTS: [usize; 4] = [10, 30, 100, 200];

/// `n` objects: the 19 categories in catalogue order, over and over.
fn object_list(n: usize) -> String {
    (0..n)
        .map(|k| Category::ALL[k % Category::ALL.len()].name())
        .collect::<Vec<_>>()
        .join(",")
}

fn objects_scaling(c: &mut Criterion) {
    let scan =
        ScanSource::File(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("clouds/office_small.ply"));
    let counts: Vec<usize> = match std::env::var("OBJECTS_SCALING_COUNTS") {
        Ok(v) => v
            .split(',')
            .map(|s| s.trim().parse().expect("a count"))
            .collect(),
        Err(_) => COUNTS.to_vec(),
    };
    let method = FittedMethod::fit(place_cloud::placement::Method::Human, None, &[], 0).unwrap();
    let settings = ScanSettings::default();
    let out = tempfile::tempdir().unwrap();

    let mut g = c.benchmark_group("objects_scaling_office_small");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(10));
    for n in counts {
        let request = parse_object_list(&object_list(n)).unwrap();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &request, |b, request| {
            b.iter(|| {
                let prepared =
                    prepare_scan(&scan, request, None, &settings, &place_cloud::Silent).unwrap();
                let result = prepared.arrange(&method, 0, "embedded").unwrap();
                let dir = out.path().join(n.to_string());
                write_outputs(&dir, &prepared, &result, &OutputSettings::default()).unwrap();
                black_box(result.report.objects.len())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, objects_scaling);
criterion_main!(benches);
