//! Voxel down-sampling: one point per occupied voxel, at the centroid (SPEC 3.2).
//!
//! Voxels follow Open3D's `voxel_down_sample` convention, so counts agree exactly: the
//! grid origin is the cloud's minimum corner minus half a voxel, and a point `p` falls in
//! voxel `floor((p - origin) / size)`, computed in f64.

use crate::cloud::{Layout, PointCloud};
use crate::math::{Point3, Vector3};
use rayon::prelude::*;

mod voxel_buckets;

/// Integer voxel coordinates `(ix, iy, iz)` from the grid origin, each >= 0.
pub type VoxelKey = [i64; 3];

/// Points per parallel accumulation task (fixed, so output never depends on threads).
const TASK: usize = 1 << 16;

/// Centroid, mean colour, mean normal (renormalised) and majority label per occupied
/// voxel of side `size` metres.
///
/// The output is ordered by voxel key `(ix, iy, iz)` ascending, its layout is
/// `Unorganised`, and the sensor origin and provenance are kept. Label ties go to the
/// smallest label. A non-positive or non-finite `size` returns an unorganised copy.
/// Cost: O(n), parallel: packed keys, one counting + scatter pass into buckets by the
/// high key bits, and a per-bucket dense-table reduction (`voxel_buckets`); clouds with
/// labels, or whose keys need more than 28 bits, take an O(n) radix-sort path with the
/// same output.
pub fn voxel_downsample(cloud: &PointCloud, size: f32) -> PointCloud {
    let Some(grid) = Grid::new(&cloud.points, size) else {
        let mut out = cloud.clone();
        out.layout = Layout::Unorganised;
        return out;
    };
    // Attributes are rebuilt below: copy only the small fields.
    let mut out = PointCloud {
        points: Vec::new(),
        colors: None,
        normals: None,
        labels: None,
        layout: Layout::Unorganised,
        sensor_origin: cloud.sensor_origin,
        provenance: cloud.provenance.clone(),
    };
    // The bucketed path (no sort) when the keys fit its layout; labels (a majority
    // vote per voxel) take the sorting path.
    if cloud.labels.is_none() && grid.is_finite() {
        if let Some(layout) = voxel_buckets::KeyLayout::new(&grid, cloud.len()) {
            let acc = voxel_buckets::reduce(cloud, &grid, &layout);
            out.points = acc.points;
            out.colors = cloud.colors.as_ref().map(|_| acc.colors);
            out.normals = cloud.normals.as_ref().map(|_| acc.normals);
            return out;
        }
    }
    sorted_downsample(cloud, &grid, out)
}

/// The general path: points sorted by packed voxel key (radix or comparison sort),
/// then each run of equal keys reduced.
fn sorted_downsample(cloud: &PointCloud, grid: &Grid, mut out: PointCloud) -> PointCloud {
    let order = sorted_by_voxel(&cloud.points, grid);
    let runs = run_starts(&order.keys);

    // Accumulate each voxel's run; tasks cover whole runs so they never share a voxel.
    let tasks: Vec<(usize, usize)> = task_ranges(&runs, TASK);
    let parts: Vec<Accumulated> = tasks
        .par_iter()
        .map(|&(r0, r1)| accumulate(cloud, &order.indices, &runs, r0, r1))
        .collect();

    let m = runs.len() - 1;
    out.points = Vec::with_capacity(m);
    out.colors = cloud.colors.as_ref().map(|_| Vec::with_capacity(m));
    out.normals = cloud.normals.as_ref().map(|_| Vec::with_capacity(m));
    out.labels = cloud.labels.as_ref().map(|_| Vec::with_capacity(m));
    for part in parts {
        out.points.extend(part.points);
        if let Some(c) = &mut out.colors {
            c.extend(part.colors);
        }
        if let Some(n) = &mut out.normals {
            n.extend(part.normals);
        }
        if let Some(l) = &mut out.labels {
            l.extend(part.labels);
        }
    }
    out
}

/// The voxel key of every point for voxel side `size` (Open3D's convention), in point
/// order. Empty for an empty cloud or an invalid size.
pub fn voxel_keys(points: &[Point3], size: f32) -> Vec<VoxelKey> {
    match Grid::new(points, size) {
        Some(g) => points.iter().map(|p| g.key(p)).collect(),
        None => Vec::new(),
    }
}

/// The voxel grid: origin and size in f64, as Open3D computes them, and the largest key.
struct Grid {
    origin: [f64; 3],
    size: f64,
    max_key: VoxelKey,
}

impl Grid {
    fn new(points: &[Point3], size: f32) -> Option<Grid> {
        if points.is_empty() || !(size.is_finite() && size > 0.0) {
            return None;
        }
        let init = || ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        let (lo, hi) = points
            .par_iter()
            .with_min_len(4096)
            .fold(init, |(l, h), p| {
                (
                    [l[0].min(p.x), l[1].min(p.y), l[2].min(p.z)],
                    [h[0].max(p.x), h[1].max(p.y), h[2].max(p.z)],
                )
            })
            .reduce(init, |(l1, h1), (l2, h2)| {
                (
                    [l1[0].min(l2[0]), l1[1].min(l2[1]), l1[2].min(l2[2])],
                    [h1[0].max(h2[0]), h1[1].max(h2[1]), h1[2].max(h2[2])],
                )
            });
        // The decimal the caller wrote (0.02), not the f32 nearest to it, so voxel
        // boundaries match a f64 implementation given the same number.
        let size = size.to_string().parse::<f64>().unwrap_or(size as f64);
        let half = 0.5 * size;
        let mut g = Grid {
            origin: [
                lo[0] as f64 - half,
                lo[1] as f64 - half,
                lo[2] as f64 - half,
            ],
            size,
            max_key: [0; 3],
        };
        // floor is monotonic, so the key of the maximum corner bounds every key.
        g.max_key = g.key(&Point3::new(hi[0], hi[1], hi[2]));
        Some(g)
    }

    /// Whether the origin and the largest key come from finite coordinates.
    fn is_finite(&self) -> bool {
        self.origin.iter().all(|o| o.is_finite()) && self.max_key.iter().all(|&k| k >= 0)
    }

    /// The voxel of `p`. For points of the cloud `(p - origin) / size >= 0.5`, so
    /// truncation is floor (and avoids a libm call on baseline x86-64); others floor.
    #[inline]
    fn key(&self, p: &Point3) -> VoxelKey {
        let k = |v: f32, o: f64| {
            let x = (v as f64 - o) / self.size;
            if x >= 0.0 {
                x as i64
            } else {
                x.floor() as i64
            }
        };
        [
            k(p.x, self.origin[0]),
            k(p.y, self.origin[1]),
            k(p.z, self.origin[2]),
        ]
    }
}

/// Point indices sorted by voxel key, and a per-position key (equal within a voxel,
/// increasing along the order).
struct Sorted {
    keys: Vec<u64>,
    indices: Vec<u32>,
}

/// Sorts the points by voxel key: a packed u64 LSD radix sort when the key bits fit,
/// a general sort otherwise. Stable: points within a voxel stay in index order.
fn sorted_by_voxel(points: &[Point3], grid: &Grid) -> Sorted {
    let bits = |m: i64| 64 - (m.max(0) as u64).leading_zeros();
    let max = grid.max_key;
    let (bx, by, bz) = (bits(max[0]), bits(max[1]), bits(max[2]));
    let key_bits = bx + by + bz;
    let idx_bits = 64 - ((points.len() as u64).saturating_sub(1)).leading_zeros();
    let pack = |k: &VoxelKey| -> u128 {
        ((k[0].max(0) as u128) << (by + bz)) | ((k[1].max(0) as u128) << bz) | (k[2].max(0) as u128)
    };
    if key_bits + idx_bits <= 64 {
        let mut items: Vec<u64> = points
            .par_iter()
            .with_min_len(4096)
            .enumerate()
            .map(|(i, p)| ((pack(&grid.key(p)) as u64) << idx_bits) | i as u64)
            .collect();
        radix_sort_bits(&mut items, idx_bits, idx_bits + key_bits);
        let mask = if idx_bits == 0 {
            0
        } else {
            u64::MAX >> (64 - idx_bits)
        };
        let indices = items
            .par_iter()
            .with_min_len(4096)
            .map(|&x| (x & mask) as u32)
            .collect();
        let keys = items
            .par_iter()
            .with_min_len(4096)
            .map(|&x| x >> idx_bits)
            .collect();
        Sorted { keys, indices }
    } else {
        let keys: Vec<VoxelKey> = points.par_iter().map(|p| grid.key(p)).collect();
        let mut items: Vec<(u128, u32)> = if key_bits <= 128 {
            keys.par_iter()
                .enumerate()
                .map(|(i, k)| (pack(k), i as u32))
                .collect()
        } else {
            // Absurd extents relative to the size: fall back to lexicographic ranks.
            let mut uniq = keys.clone();
            uniq.par_sort_unstable();
            uniq.dedup();
            keys.par_iter()
                .enumerate()
                .map(|(i, k)| (uniq.binary_search(k).unwrap_or(0) as u128, i as u32))
                .collect()
        };
        items.par_sort_unstable();
        // Dense ranks of the keys, so they fit u64.
        let mut rank = 0u64;
        let keys = items
            .iter()
            .enumerate()
            .map(|(j, x)| {
                if j > 0 && x.0 != items[j - 1].0 {
                    rank += 1;
                }
                rank
            })
            .collect();
        Sorted {
            keys,
            indices: items.iter().map(|x| x.1).collect(),
        }
    }
}

/// LSD radix sort of `items` on bits `[lo, hi)`, stable, digits of at most 12 bits.
fn radix_sort_bits(items: &mut Vec<u64>, lo: u32, hi: u32) {
    if hi <= lo {
        return;
    }
    let passes = (hi - lo).div_ceil(12);
    let digit = (hi - lo).div_ceil(passes);
    let mut buf = vec![0u64; items.len()];
    let mut shift = lo;
    while shift < hi {
        let width = digit.min(hi - shift);
        let mask = (1u64 << width) - 1;
        let mut count = vec![0usize; 1 << width];
        for &x in items.iter() {
            count[((x >> shift) & mask) as usize] += 1;
        }
        let mut sum = 0;
        for c in count.iter_mut() {
            let t = *c;
            *c = sum;
            sum += t;
        }
        for &x in items.iter() {
            let d = ((x >> shift) & mask) as usize;
            buf[count[d]] = x;
            count[d] += 1;
        }
        std::mem::swap(items, &mut buf);
        shift += width;
    }
}

/// Start of every run of equal keys, plus `keys.len()` at the end.
fn run_starts(keys: &[u64]) -> Vec<usize> {
    let mut starts = Vec::with_capacity(keys.len() / 4 + 2);
    starts.push(0);
    for i in 1..keys.len() {
        if keys[i] != keys[i - 1] {
            starts.push(i);
        }
    }
    starts.push(keys.len());
    starts
}

/// Ranges of runs `[r0, r1)` covering about `task` points each.
fn task_ranges(runs: &[usize], task: usize) -> Vec<(usize, usize)> {
    let m = runs.len() - 1;
    let mut out = Vec::new();
    let mut r0 = 0;
    while r0 < m {
        let target = runs[r0] + task;
        let r1 = runs.partition_point(|&s| s < target).clamp(r0 + 1, m);
        out.push((r0, r1));
        r0 = r1;
    }
    out
}

/// The down-sampled attributes of a range of voxels.
#[derive(Default)]
struct Accumulated {
    points: Vec<Point3>,
    colors: Vec<[u8; 3]>,
    normals: Vec<Vector3>,
    labels: Vec<u32>,
}

fn accumulate(
    cloud: &PointCloud,
    order: &[u32],
    runs: &[usize],
    r0: usize,
    r1: usize,
) -> Accumulated {
    let mut acc = Accumulated {
        points: Vec::with_capacity(r1 - r0),
        ..Default::default()
    };
    let mut label_buf: Vec<u32> = Vec::new();
    for r in r0..r1 {
        let members = &order[runs[r]..runs[r + 1]];
        let count = members.len() as f64;
        let mut s = [0f64; 3];
        for &i in members {
            let p = &cloud.points[i as usize];
            s[0] += p.x as f64;
            s[1] += p.y as f64;
            s[2] += p.z as f64;
        }
        acc.points.push(Point3::new(
            (s[0] / count) as f32,
            (s[1] / count) as f32,
            (s[2] / count) as f32,
        ));
        if let Some(colors) = &cloud.colors {
            let mut c = [0u32; 3];
            for &i in members {
                let ci = colors[i as usize];
                c[0] += ci[0] as u32;
                c[1] += ci[1] as u32;
                c[2] += ci[2] as u32;
            }
            let n = members.len() as u32;
            acc.colors.push([
                ((c[0] + n / 2) / n) as u8,
                ((c[1] + n / 2) / n) as u8,
                ((c[2] + n / 2) / n) as u8,
            ]);
        }
        if let Some(normals) = &cloud.normals {
            let sum: Vector3 = members.iter().map(|&i| normals[i as usize]).sum();
            let len = sum.norm();
            acc.normals.push(if len > 1e-12 && len.is_finite() {
                sum / len
            } else {
                normals[members[0] as usize]
            });
        }
        if let Some(labels) = &cloud.labels {
            label_buf.clear();
            label_buf.extend(members.iter().map(|&i| labels[i as usize]));
            acc.labels.push(majority(&mut label_buf));
        }
    }
    acc
}

/// The most frequent value; ties go to the smallest.
fn majority(values: &mut [u32]) -> u32 {
    values.sort_unstable();
    let (mut best, mut best_n) = (values[0], 0);
    let mut i = 0;
    while i < values.len() {
        let mut j = i;
        while j < values.len() && values[j] == values[i] {
            j += 1;
        }
        if j - i > best_n {
            best = values[i];
            best_n = j - i;
        }
        i = j;
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The attribute-carrying cloud of `pts`: colours, normals (some cancelling) and,
    /// optionally, labels, all derived from the index.
    fn dressed(pts: Vec<Point3>, labels: bool) -> PointCloud {
        let n = pts.len();
        let mut c = PointCloud::from_points(pts);
        c.colors = Some(
            (0..n)
                .map(|i| [(i * 37) as u8, (i * 11) as u8, (i / 3) as u8])
                .collect(),
        );
        c.normals = Some(
            (0..n)
                .map(|i| match i % 4 {
                    0 => Vector3::z(),
                    1 => -Vector3::z(),
                    2 => Vector3::x(),
                    _ => Vector3::new(0.6, 0.0, 0.8),
                })
                .collect(),
        );
        if labels {
            c.labels = Some((0..n).map(|i| (i % 3) as u32).collect());
        }
        c
    }

    fn sorted_reference(cloud: &PointCloud, size: f32) -> PointCloud {
        let grid = Grid::new(&cloud.points, size).unwrap();
        let out = PointCloud {
            points: Vec::new(),
            colors: None,
            normals: None,
            labels: None,
            layout: Layout::Unorganised,
            sensor_origin: cloud.sensor_origin,
            provenance: cloud.provenance.clone(),
        };
        sorted_downsample(cloud, &grid, out)
    }

    fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
        /// The bucketed path gives exactly the sorting path's output (centroids, colours,
        /// normals bit for bit, same order), for clustered and spread clouds, any
        /// voxel size, and 1 or 3 threads.
        #[test]
        fn bucketed_equals_sorted(
            raw in proptest::collection::vec((-3.0f32..3.0, -3.0f32..3.0, -1.0f32..1.0), 1..3000),
            clustered in any::<bool>(),
            mm in 3u32..600,
        ) {
            let pts: Vec<Point3> = raw.iter().enumerate().map(|(i, &(x, y, z))| {
                if clustered {
                    // Few distinct voxels, many points each, and exact duplicates.
                    let s = (i % 7) as f32 * 0.01;
                    Point3::new((x * 0.05).round() * 0.01 + s, (y * 0.05).round() * 0.01, z * 0.02)
                } else {
                    Point3::new(x, y, z)
                }
            }).collect();
            let cloud = dressed(pts, false);
            let size = mm as f32 / 1000.0;
            let grid = Grid::new(&cloud.points, size).unwrap();
            prop_assume!(voxel_buckets::KeyLayout::new(&grid, cloud.len()).is_some());
            let want = sorted_reference(&cloud, size);
            let one = in_pool(1, || voxel_downsample(&cloud, size));
            let three = in_pool(3, || voxel_downsample(&cloud, size));
            prop_assert_eq!(&one.points, &want.points);
            prop_assert_eq!(&one.colors, &want.colors);
            prop_assert_eq!(&one.normals, &want.normals);
            prop_assert!(one.labels.is_none());
            prop_assert_eq!(&three.points, &one.points);
            prop_assert_eq!(&three.colors, &one.colors);
            prop_assert_eq!(&three.normals, &one.normals);
        }
    }

    /// Large enough for several chunks, tasks and buckets: both paths agree and the
    /// thread count does not matter; labelled clouds take the sorting path.
    #[test]
    fn bucketed_equals_sorted_on_a_large_cloud() {
        let pts: Vec<Point3> = (0..300_000u32)
            .map(|i| {
                let h = i.wrapping_mul(2_654_435_761);
                Point3::new(
                    (h % 4000) as f32 * 1e-3,
                    ((h >> 12) % 3000) as f32 * 1e-3,
                    (i % 997) as f32 * 2.5e-3,
                )
            })
            .collect();
        let cloud = dressed(pts, false);
        let grid = Grid::new(&cloud.points, 0.02).unwrap();
        assert!(voxel_buckets::KeyLayout::new(&grid, cloud.len()).is_some());
        let want = sorted_reference(&cloud, 0.02);
        let one = in_pool(1, || voxel_downsample(&cloud, 0.02));
        let four = in_pool(4, || voxel_downsample(&cloud, 0.02));
        assert!(want.len() > 50_000);
        assert_eq!(one.points, want.points);
        assert_eq!(one.colors, want.colors);
        assert_eq!(one.normals, want.normals);
        assert_eq!(four.points, one.points);
        assert_eq!(four.colors, one.colors);
        assert_eq!(four.normals, one.normals);
        let labelled = dressed(cloud.points.clone(), true);
        let l = voxel_downsample(&labelled, 0.02);
        assert_eq!(l.points, want.points);
        assert_eq!(l.labels.as_ref().map(Vec::len), Some(want.len()));
    }

    /// Keys too wide for the bucket layout (a stray point far away) use the sorting path.
    #[test]
    fn far_strays_take_the_sorting_path() {
        let mut pts: Vec<Point3> = (0..1000)
            .map(|i| Point3::new(i as f32 * 1e-3, 0.0, 0.0))
            .collect();
        pts.push(Point3::new(5000.0, -3000.0, 800.0));
        let cloud = dressed(pts, false);
        let grid = Grid::new(&cloud.points, 0.002).unwrap();
        assert!(voxel_buckets::KeyLayout::new(&grid, cloud.len()).is_none());
        let out = voxel_downsample(&cloud, 0.002);
        assert_eq!(out.len(), 502);
        assert_eq!(out.points, sorted_reference(&cloud, 0.002).points);
    }

    #[test]
    fn two_voxels_with_attributes() {
        let mut cloud = PointCloud::from_points(vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.004, 0.0, 0.0),
            Point3::new(0.002, 0.002, 0.0),
            Point3::new(1.0, 1.0, 1.0),
        ]);
        cloud.colors = Some(vec![[0, 0, 0], [30, 60, 90], [0, 0, 0], [255, 255, 255]]);
        cloud.labels = Some(vec![7, 3, 3, 9]);
        cloud.normals = Some(vec![Vector3::z(), Vector3::z(), Vector3::x(), Vector3::y()]);
        cloud.sensor_origin = Some(Point3::new(0.0, 0.0, 2.0));
        let out = voxel_downsample(&cloud, 0.01);
        assert_eq!(out.len(), 2);
        assert!((out.points[0] - Point3::new(0.002, 2.0 / 3.0 * 0.001, 0.0)).norm() < 1e-6);
        assert_eq!(out.colors.as_ref().unwrap()[0], [10, 20, 30]);
        assert_eq!(out.labels.as_ref().unwrap()[..], [3, 9]);
        let n0 = out.normals.as_ref().unwrap()[0];
        assert!((n0.norm() - 1.0).abs() < 1e-6 && n0.z > n0.x);
        assert_eq!(out.sensor_origin, cloud.sensor_origin);
        assert_eq!(out.layout, Layout::Unorganised);
    }

    #[test]
    fn invalid_sizes_return_a_copy() {
        let cloud = PointCloud::from_points(vec![Point3::origin(), Point3::new(0.001, 0.0, 0.0)]);
        for s in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert_eq!(voxel_downsample(&cloud, s).len(), 2);
        }
    }

    #[test]
    fn radix_sort_sorts() {
        let mut v: Vec<u64> = (0..5000u64)
            .map(|i| (i * 7919 % 5003) << 13 | (i & 0x1fff))
            .collect();
        let mut want = v.clone();
        want.sort();
        radix_sort_bits(&mut v, 0, 64);
        assert_eq!(v, want);
    }

    #[test]
    fn majority_prefers_smallest_on_ties() {
        assert_eq!(majority(&mut [5, 2, 5, 2]), 2);
        assert_eq!(majority(&mut [5, 2, 5]), 5);
    }
}
