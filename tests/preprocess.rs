//! Preprocessing (SPEC 3.2) against brute-force oracles: KD-tree queries vs linear
//! scans, voxel down-sampling vs a HashMap reference, outlier removal vs a direct
//! computation, normals vs known surfaces; and on a real Kinect scan.

use crate::shared_or_skip;
use place_cloud::cloud::{
    self, voxel_keys, KdTree, NormalSettings, Orientation, OutlierSettings, PointCloud,
};
use place_cloud::math::{Point3, Vector3};
use proptest::prelude::*;
use rand::Rng as _;
use std::collections::HashMap;

fn d2(a: &Point3, b: &Point3) -> f32 {
    let (dx, dy, dz) = (a.x - b.x, a.y - b.y, a.z - b.z);
    dx * dx + dy * dy + dz * dz
}

/// Points on a coarse lattice (many exact ties and duplicates) or continuous.
fn cloud_strategy() -> impl Strategy<Value = Vec<Point3>> {
    prop_oneof![
        proptest::collection::vec((0i32..6, 0i32..6, 0i32..3), 1..300).prop_map(|v| v
            .into_iter()
            .map(|(x, y, z)| Point3::new(x as f32 * 0.1, y as f32 * 0.1, z as f32 * 0.1))
            .collect()),
        proptest::collection::vec((-2.0f32..2.0, -2.0f32..2.0, -1.0f32..1.0), 1..400).prop_map(
            |v| v
                .into_iter()
                .map(|(x, y, z)| Point3::new(x, y, z))
                .collect()
        ),
    ]
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1e-6)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// kNN returns exactly the k smallest distances; its index set is a valid answer
    /// under ties: every point strictly nearer than the k-th distance is in it.
    #[test]
    fn knn_matches_brute_force(pts in cloud_strategy(), q in (-2.5f32..2.5, -2.5f32..2.5, -1.5f32..1.5),
                               k in 1usize..40) {
        let q = Point3::new(q.0, q.1, q.2);
        let tree = KdTree::build(&pts);
        let got = tree.knn(&q, k);
        let mut all: Vec<f32> = pts.iter().map(|p| d2(p, &q)).collect();
        all.sort_by(f32::total_cmp);
        let kk = k.min(pts.len());
        prop_assert_eq!(got.len(), kk);
        let mut seen = std::collections::HashSet::new();
        for (j, &(i, d)) in got.iter().enumerate() {
            prop_assert!(seen.insert(i), "index {} twice", i);
            prop_assert!(close(d, d2(&pts[i], &q)), "reported distance of {} is wrong", i);
            prop_assert!(close(d, all[j]), "rank {} has {} but brute force {}", j, d, all[j]);
        }
        let kth = all[kk - 1];
        for (i, p) in pts.iter().enumerate() {
            if d2(p, &q) < kth * (1.0 - 1e-5) {
                prop_assert!(seen.contains(&i), "point {} nearer than the k-th is missing", i);
            }
        }
        let (ni, nd) = tree.nearest(&q).unwrap();
        prop_assert!(close(nd, all[0]) && close(d2(&pts[ni], &q), all[0]));
    }

    /// Radius queries return exactly the points within r (inclusive), away from
    /// the rounding band at the boundary.
    #[test]
    fn within_matches_brute_force(pts in cloud_strategy(), q in (-2.5f32..2.5, -2.5f32..2.5, -1.5f32..1.5),
                                  r in 0.0f32..1.5) {
        let q = Point3::new(q.0, q.1, q.2);
        let tree = KdTree::build(&pts);
        let got = tree.within(&q, r);
        let set: std::collections::HashSet<usize> = got.iter().map(|x| x.0).collect();
        prop_assert_eq!(set.len(), got.len());
        let r2 = r * r;
        for (i, p) in pts.iter().enumerate() {
            let d = d2(p, &q);
            if d < r2 * (1.0 - 1e-5) {
                prop_assert!(set.contains(&i), "point {} at d2 {} < {} missing", i, d, r2);
            } else if d > r2 * (1.0 + 1e-5) + 1e-12 {
                prop_assert!(!set.contains(&i), "point {} at d2 {} > {} returned", i, d, r2);
            }
        }
        prop_assert!(got.windows(2).all(|w| w[0].1 <= w[1].1), "not sorted");
    }

    /// knn_all rows equal single knn queries, and do not depend on the thread count.
    #[test]
    fn knn_all_matches_single_queries(pts in cloud_strategy(), k in 1usize..25) {
        let tree = KdTree::build(&pts);
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap()
            .install(|| tree.knn_all(k));
        let two = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap()
            .install(|| tree.knn_all(k));
        prop_assert_eq!(&one, &two);
        for (i, p) in pts.iter().enumerate() {
            let single = tree.knn(p, k);
            prop_assert_eq!(one.dist2_of(i), &single.iter().map(|x| x.1).collect::<Vec<_>>()[..]);
            // The point itself (or a duplicate of it) is its own nearest neighbour.
            prop_assert_eq!(one.dist2_of(i)[0], 0.0);
        }
    }

    /// Voxel down-sampling equals a plain HashMap implementation of Open3D's rule:
    /// same voxels, centroids within 1e-5 m, output sorted by voxel key.
    #[test]
    fn voxel_downsample_matches_hashmap(pts in cloud_strategy(), mm in 5u32..400) {
        let size = mm as f32 / 1000.0;
        let size64 = mm as f64 / 1000.0;
        let cloud = PointCloud::from_points(pts.clone());
        let out = cloud::voxel_downsample(&cloud, size);
        // Reference: origin = min - size/2, key = floor((p - origin) / size), in f64.
        let mut lo = [f64::INFINITY; 3];
        for p in &pts {
            lo = [lo[0].min(p.x as f64), lo[1].min(p.y as f64), lo[2].min(p.z as f64)];
        }
        let origin = lo.map(|v| v - 0.5 * size64);
        let mut map: HashMap<[i64; 3], ([f64; 3], usize)> = HashMap::new();
        for p in &pts {
            let c = [p.x as f64, p.y as f64, p.z as f64];
            let key = [0, 1, 2].map(|a| ((c[a] - origin[a]) / size64).floor() as i64);
            let e = map.entry(key).or_insert(([0.0; 3], 0));
            for (acc, v) in e.0.iter_mut().zip(c) { *acc += v; }
            e.1 += 1;
        }
        let mut want: Vec<([i64; 3], [f64; 3])> = map.into_iter()
            .map(|(k, (s, n))| (k, s.map(|v| v / n as f64))).collect();
        want.sort_by_key(|w| w.0);
        prop_assert_eq!(out.len(), want.len());
        for (p, (_, c)) in out.points.iter().zip(&want) {
            for a in 0..3 {
                prop_assert!((p[a] as f64 - c[a]).abs() < 1e-5, "centroid {:?} vs {:?}", p, c);
            }
        }
        // The public key function agrees with the reference.
        let keys = voxel_keys(&pts, size);
        for (p, k) in pts.iter().zip(&keys) {
            let c = [p.x as f64, p.y as f64, p.z as f64];
            prop_assert_eq!(*k, [0, 1, 2].map(|a| ((c[a] - origin[a]) / size64).floor() as i64));
        }
    }

    /// Outlier removal keeps exactly the points a direct O(n^2) computation keeps
    /// (away from the threshold), and is the identity on its own output's order.
    #[test]
    fn outliers_match_direct_statistic(pts in proptest::collection::vec(
            (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0), 25..200),
            k in 2usize..12, ratio in 0.5f32..3.0) {
        let pts: Vec<Point3> = pts.into_iter().map(|(x, y, z)| Point3::new(x, y, z)).collect();
        let mut cloud = PointCloud::from_points(pts.clone());
        cloud.labels = Some((0..pts.len() as u32).collect());
        let s = OutlierSettings { k, std_ratio: ratio, min_ratio: 0.0 };
        let out = cloud::remove_statistical_outliers(&cloud, &s);
        let mean_d: Vec<f64> = pts.iter().map(|p| {
            let mut d: Vec<f64> = pts.iter().map(|q| (d2(p, q) as f64).sqrt()).collect();
            d.sort_by(f64::total_cmp);
            d[..k].iter().sum::<f64>() / k as f64
        }).collect();
        let n = pts.len() as f64;
        let mu = mean_d.iter().sum::<f64>() / n;
        let sd = (mean_d.iter().map(|d| (d - mu).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let t = mu + ratio as f64 * sd;
        let kept: std::collections::HashSet<u32> = out.labels.as_ref().unwrap().iter().copied().collect();
        for (i, &d) in mean_d.iter().enumerate() {
            if (d - t).abs() > 1e-5 {
                prop_assert_eq!(kept.contains(&(i as u32)), d < t, "point {} d {} t {}", i, d, t);
            }
        }
        // Kept points keep their order and attributes.
        let labels = out.labels.as_ref().unwrap();
        prop_assert!(labels.windows(2).all(|w| w[0] < w[1]));
        for (p, &l) in out.points.iter().zip(labels) {
            prop_assert_eq!(*p, pts[l as usize]);
        }
    }

    /// Normals of a noisy plane in any orientation are within 3 degrees of the truth
    /// and face the viewpoint.
    #[test]
    fn normals_of_noisy_planes(theta in 0.0f32..std::f32::consts::PI, phi in 0.0f32..std::f32::consts::TAU,
                               seed in 0u64..1000) {
        let n = Vector3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
        let u = n.cross(&if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).normalize();
        let v = n.cross(&u);
        let mut rng = place_cloud::rng::stream(seed, "test-plane", 0);
        let pts: Vec<Point3> = (0..2000).map(|_| {
            let (a, b): (f32, f32) = (rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5));
            let e: f32 = rng.random_range(-0.001..0.001);
            Point3::from(u * a + v * b + n * e)
        }).collect();
        let view = Point3::from(n * 2.0 + u * 0.3);
        let mut cloud = PointCloud::from_points(pts);
        cloud::estimate_normals(&mut cloud, &NormalSettings::default(), Orientation::Toward(view));
        for (p, m) in cloud.points.iter().zip(cloud.normals.as_ref().unwrap()) {
            prop_assert!((m.norm() - 1.0).abs() < 1e-4);
            prop_assert!(m.dot(&n) > 3f32.to_radians().cos(), "normal {:?} vs {:?}", m, n);
            prop_assert!(m.dot(&(view - p)) >= 0.0);
        }
    }
}

/// Normals of a noisy sphere (r = 0.5 m, 1 mm noise, ~1 cm spacing) are radial within
/// 5 degrees at the 99th percentile, and all face the viewpoint at the centre.
#[test]
fn normals_of_a_noisy_sphere() {
    let mut rng = place_cloud::rng::stream(3, "test-sphere", 0);
    let pts: Vec<Point3> = (0..30_000)
        .map(|_| {
            let z: f32 = rng.random_range(-1.0..1.0);
            let a: f32 = rng.random_range(0.0..std::f32::consts::TAU);
            let s = (1.0 - z * z).sqrt();
            let r = 0.5 + rng.random_range(-0.001f32..0.001);
            Point3::new(r * s * a.cos(), r * s * a.sin(), r * z)
        })
        .collect();
    let mut cloud = PointCloud::from_points(pts);
    // Toward the centre, so every normal points inward.
    cloud::estimate_normals(
        &mut cloud,
        &NormalSettings::default(),
        Orientation::Toward(Point3::origin()),
    );
    let mut err: Vec<f32> = cloud
        .points
        .iter()
        .zip(cloud.normals.as_ref().unwrap())
        .map(|(p, n)| {
            (-p.coords.normalize())
                .dot(n)
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees()
        })
        .collect();
    err.sort_by(f32::total_cmp);
    let p99 = err[err.len() * 99 / 100];
    assert!(err[err.len() / 2] < 2.0, "median {}", err[err.len() / 2]);
    assert!(p99 < 5.0, "p99 {p99}");
    assert!(*err.last().unwrap() < 90.0, "a normal points outward");
}

/// Regression: results must not depend on the rayon pool size.
#[test]
fn preprocessing_is_thread_count_independent() {
    let mut rng = place_cloud::rng::stream(11, "test-threads", 0);
    let pts: Vec<Point3> = (0..150_000)
        .map(|_| {
            Point3::new(
                rng.random_range(0.0..3.0),
                rng.random_range(0.0..3.0),
                rng.random_range(0.0..0.05),
            )
        })
        .collect();
    let cloud = PointCloud::from_points(pts);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let v = cloud::voxel_downsample(&cloud, 0.02);
                let s = cloud::remove_statistical_outliers(&cloud, &OutlierSettings::default());
                let mut c = v.clone();
                cloud::estimate_normals(
                    &mut c,
                    &NormalSettings::default(),
                    Orientation::Along(Vector3::z()),
                );
                (v.points, s.points, c.normals.unwrap())
            })
    };
    assert!(run(1) == run(4));
}

/// office1.pcd (Kinect, 640x480): down-sampling, outlier removal and normals behave.
#[test]
fn office1_preprocessing() {
    let path = shared_or_skip!("pcl/office1.pcd");
    let raw = cloud::read_pcd(&path).unwrap();
    let v = cloud::voxel_downsample(&raw, 0.02);
    // Open3D's voxel_down_sample(0.02) gives the same count (scripts/RESULTS.md).
    assert!(
        v.len() > 10_000 && v.len() < raw.len() / 3,
        "{} of {}",
        v.len(),
        raw.len()
    );
    assert!(v.colors.is_some());
    let s = cloud::remove_statistical_outliers(&v, &OutlierSettings::default());
    let dropped = (v.len() - s.len()) as f64 / v.len() as f64;
    assert!(dropped > 0.001 && dropped < 0.08, "dropped {dropped}");
    let origin = raw.sensor_origin.unwrap_or(Point3::origin());
    let mut n = s.clone();
    cloud::estimate_normals(
        &mut n,
        &NormalSettings::default(),
        Orientation::Toward(origin),
    );
    let normals = n.normals.as_ref().unwrap();
    assert!(n
        .points
        .iter()
        .zip(normals)
        .all(|(p, m)| m.dot(&(origin - p)) >= 0.0));
    // The floor and walls dominate: many normals are near one of a few directions;
    // at least 30 % agree with the most common within 10 degrees.
    let dirs: Vec<Vector3> = normals.iter().step_by(50).copied().collect();
    let best = dirs
        .iter()
        .map(|d| {
            normals
                .iter()
                .filter(|m| m.dot(d) > 10f32.to_radians().cos())
                .count()
        })
        .max()
        .unwrap();
    assert!(
        best as f64 > 0.3 * normals.len() as f64,
        "largest direction cluster {best}"
    );
}
