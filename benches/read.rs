//! Reading speed: a 1M-point binary PLY (generated from a fixed seed into a temp dir),
//! as place-cloud writes it (float xyz, uchar rgb) and as Open3D writes it (double xyz,
//! float normals, uchar rgb). Parsing only: the file is in the page cache after the
//! first read. SPEC 7 target: at least 2x faster than Open3D's read_point_cloud
//! (0.11 s for 1M points), i.e. about 30 ms or less. The `_1thread` variants run the
//! same read inside a one-thread rayon pool, for the parallel speed-up in one run.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use place_cloud::cloud::{read_pcd, read_ply, read_ply_bytes, write_ply, PlyEncoding, PointCloud};
use place_cloud::math::Point3;
use rand::Rng;
use std::io::Write;
use std::path::Path;

const N: usize = 1_000_000;

fn random_cloud() -> PointCloud {
    let mut rng = place_cloud::rng::stream(7, "bench-read", 0);
    let points = (0..N)
        .map(|_| {
            Point3::new(
                rng.random_range(0.0..6.0),
                rng.random_range(0.0..4.0),
                rng.random_range(0.0..2.5),
            )
        })
        .collect();
    let mut c = PointCloud::from_points(points);
    c.colors = Some((0..N).map(|_| rng.random::<[u8; 3]>()).collect());
    c
}

/// The layout Open3D's write_point_cloud uses: double x y z, double nx ny nz, uchar rgb.
fn write_open3d_style(path: &Path, c: &PointCloud) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    write!(
        f,
        "ply\nformat binary_little_endian 1.0\ncomment Created by Open3D\nelement vertex {}\n\
         property double x\nproperty double y\nproperty double z\n\
         property double nx\nproperty double ny\nproperty double nz\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n",
        c.len()
    )
    .unwrap();
    for (p, col) in c.points.iter().zip(c.colors.as_ref().unwrap()) {
        for v in [p.x, p.y, p.z, 0.0, 0.0, 1.0] {
            f.write_all(&(v as f64).to_le_bytes()).unwrap();
        }
        f.write_all(col).unwrap();
    }
}

/// A PCL-style binary PCD: x y z + packed float rgb, unorganised.
fn write_pcd_binary(path: &Path, c: &PointCloud) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    write!(
        f,
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\n\
         TYPE F F F F\nCOUNT 1 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA binary\n",
        n = c.len()
    )
    .unwrap();
    for (p, col) in c.points.iter().zip(c.colors.as_ref().unwrap()) {
        for v in [p.x, p.y, p.z] {
            f.write_all(&v.to_le_bytes()).unwrap();
        }
        let rgb = (col[0] as u32) << 16 | (col[1] as u32) << 8 | col[2] as u32;
        f.write_all(&rgb.to_le_bytes()).unwrap();
    }
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let cloud = random_cloud();
    let ours = dir.path().join("ours.ply");
    write_ply(&ours, &cloud, PlyEncoding::BinaryLittleEndian).unwrap();
    let o3d = dir.path().join("open3d.ply");
    write_open3d_style(&o3d, &cloud);

    let mut g = c.benchmark_group("read_ply_1M");
    g.sample_size(20);
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("file_float_xyz_rgb", |b| {
        b.iter(|| read_ply(&ours).unwrap())
    });
    g.bench_function("file_open3d_double_xyz_normals_rgb", |b| {
        b.iter(|| read_ply(&o3d).unwrap())
    });
    // The same on one thread, in the same run: the speed-up of the parallel decode.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    g.bench_function("file_open3d_double_xyz_normals_rgb_1thread", |b| {
        b.iter(|| one.install(|| read_ply(&o3d).unwrap()))
    });
    let bytes = std::fs::read(&o3d).unwrap();
    g.bench_function("bytes_open3d_double_xyz_normals_rgb", |b| {
        b.iter(|| read_ply_bytes(&bytes, &o3d).unwrap())
    });
    let pcd = dir.path().join("pcl.pcd");
    write_pcd_binary(&pcd, &cloud);
    g.bench_function("file_pcd_binary_xyz_rgb", |b| {
        b.iter(|| read_pcd(&pcd).unwrap())
    });
    g.bench_function("file_pcd_binary_xyz_rgb_1thread", |b| {
        b.iter(|| one.install(|| read_pcd(&pcd).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
