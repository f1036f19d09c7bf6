//! The fast path of voxel down-sampling: points are counted and scattered into
//! buckets by the high bits of their packed voxel key (a parallel one-digit MSD radix
//! pass), and each bucket is reduced with a small dense table indexed by the low key
//! bits, read back in key order from an occupancy bitmap. No hashing, no comparison
//! sort, one pass over the points per stage.
//!
//! The output is identical to the sorting path in the parent module: voxels in packed
//! key order, members of a voxel summed in point-index order (the scatter is stable).

use super::{Accumulated, Grid};
use crate::cloud::PointCloud;
use crate::math::{Point3, Vector3};
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// Low key bits resolved by the per-bucket dense table (4096 slots, 16 KB).
const LOCAL_BITS: u32 = 12;
/// Most high key bits used for buckets (65,536 buckets).
const BUCKET_BITS: u32 = 16;
/// Points per chunk of the counting and scatter passes (fixed: output independent of
/// the thread count).
const CHUNK: usize = 1 << 16;
/// Points per reduction task, whole buckets (fixed, as `CHUNK`).
const TASK: usize = 1 << 16;

/// The bit layout of a packed voxel key `(ix << (by + bz)) | (iy << bz) | iz`.
pub(super) struct KeyLayout {
    /// Bits of `iy` and `iz`.
    by: u32,
    bz: u32,
    /// Low bits resolved within a bucket, and the bucket bits above them.
    local: u32,
    bucket: u32,
}

impl KeyLayout {
    /// The layout for `grid`, or `None` when the keys need more than
    /// `LOCAL_BITS + BUCKET_BITS` bits (then the sorting path is used).
    pub(super) fn new(grid: &Grid, n: usize) -> Option<KeyLayout> {
        let bits = |m: i64| 64 - (m.max(0) as u64).leading_zeros();
        let [mx, my, mz] = grid.max_key;
        let (bx, by, bz) = (bits(mx), bits(my), bits(mz));
        let key_bits = bx + by + bz;
        if key_bits > LOCAL_BITS + BUCKET_BITS || n > u32::MAX as usize {
            return None;
        }
        let local = key_bits.min(LOCAL_BITS);
        Some(KeyLayout {
            by,
            bz,
            local,
            bucket: key_bits - local,
        })
    }
}

/// Down-samples `cloud` (no labels) on `grid`: centroid, mean colour and mean normal
/// per voxel, in packed key order.
pub(super) fn reduce(cloud: &PointCloud, grid: &Grid, layout: &KeyLayout) -> Accumulated {
    let n = cloud.points.len();
    let nb = 1usize << layout.bucket;
    let shift = layout.local;

    // 1. Packed key of every point, and a bucket histogram per chunk.
    let mut keys: Vec<u32> = Vec::with_capacity(n);
    let hists: Vec<Vec<u32>> = keys.spare_capacity_mut()[..n]
        .par_chunks_mut(CHUNK)
        .zip(cloud.points.par_chunks(CHUNK))
        .map(|(out, pts)| {
            packed_keys(pts, grid, layout, out);
            let mut h = vec![0u32; nb];
            for k in out.iter() {
                // SAFETY: `packed_keys` wrote every entry.
                h[(unsafe { k.assume_init() } >> shift) as usize] += 1;
            }
            h
        })
        .collect();
    // SAFETY: all n entries were written above.
    unsafe { keys.set_len(n) };

    // 2. Where each chunk's points of each bucket go: buckets in order, chunks in
    // order within a bucket (so the scatter is stable).
    let mut starts = vec![0usize; nb + 1];
    let mut offsets: Vec<Vec<usize>> = vec![vec![0; nb]; hists.len()];
    let mut pos = 0usize;
    for b in 0..nb {
        starts[b] = pos;
        for (c, h) in hists.iter().enumerate() {
            offsets[c][b] = pos;
            pos += h[b] as usize;
        }
    }
    starts[nb] = pos;
    drop(hists);

    // 3. Scatter the points, with their local keys and indices, into the buckets.
    let mut items: Vec<Item> = Vec::with_capacity(n);
    {
        let sink = SendPtr(items.as_mut_ptr());
        let local_mask = (1u32 << shift) - 1;
        keys.par_chunks(CHUNK)
            .zip(cloud.points.par_chunks(CHUNK))
            .zip(offsets.par_iter_mut())
            .enumerate()
            .for_each(|(c, ((ks, pts), off))| {
                let sink = &sink;
                let first = c * CHUNK;
                for (j, (&k, p)) in ks.iter().zip(pts).enumerate() {
                    let slot = &mut off[(k >> shift) as usize];
                    // SAFETY: the offsets of all chunks and buckets partition 0..n, so
                    // every position is written exactly once, by one chunk.
                    unsafe {
                        sink.0.add(*slot).write(Item {
                            p: [p.x, p.y, p.z],
                            local: k & local_mask,
                            index: (first + j) as u32,
                        });
                    }
                    *slot += 1;
                }
            });
    }
    // SAFETY: every one of the n positions was written by the scatter.
    unsafe { items.set_len(n) };
    drop(keys);

    // 4. Reduce runs of whole buckets in parallel, each with a dense local table.
    let tasks = bucket_tasks(&starts, TASK);
    let parts: Vec<Accumulated> = tasks
        .par_iter()
        .map(|&(b0, b1)| reduce_buckets(cloud, &items, &starts, b0, b1, shift))
        .collect();
    let m: usize = parts.iter().map(|p| p.points.len()).sum();
    let mut out = Accumulated {
        points: Vec::with_capacity(m),
        colors: Vec::with_capacity(if cloud.colors.is_some() { m } else { 0 }),
        normals: Vec::with_capacity(if cloud.normals.is_some() { m } else { 0 }),
        labels: Vec::new(),
    };
    for p in parts {
        out.points.extend(p.points);
        out.colors.extend(p.colors);
        out.normals.extend(p.normals);
    }
    out
}

/// A point in its bucket: coordinates, low key bits, index in the cloud.
#[derive(Clone, Copy)]
struct Item {
    p: [f32; 3],
    local: u32,
    index: u32,
}

struct SendPtr<T>(*mut T);
unsafe impl<T> Sync for SendPtr<T> {}
unsafe impl<T> Send for SendPtr<T> {}

/// Packed keys of `pts` into `out` (same length).
fn packed_keys(pts: &[Point3], grid: &Grid, layout: &KeyLayout, out: &mut [MaybeUninit<u32>]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        unsafe { packed_keys_avx2(pts, grid, layout, out) };
        return;
    }
    packed_keys_plain(pts, grid, layout, out);
}

/// The same loop compiled for AVX2 (IEEE division and truncation: equal results).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn packed_keys_avx2(
    pts: &[Point3],
    grid: &Grid,
    layout: &KeyLayout,
    out: &mut [MaybeUninit<u32>],
) {
    packed_keys_plain(pts, grid, layout, out);
}

#[inline(always)]
fn packed_keys_plain(
    pts: &[Point3],
    grid: &Grid,
    layout: &KeyLayout,
    out: &mut [MaybeUninit<u32>],
) {
    let [ox, oy, oz] = grid.origin;
    let s = grid.size;
    let (sy, sz) = (layout.by + layout.bz, layout.bz);
    // (p - origin) / size >= 0.5 for every point of the cloud (the origin is half a
    // voxel below the minimum), so truncation is floor; `as` saturates NaN to 0 as the
    // sorting path does.
    let k = |v: f32, o: f64| ((v as f64 - o) / s) as u32;
    for (p, o) in pts.iter().zip(out.iter_mut()) {
        o.write((k(p.x, ox) << sy) | (k(p.y, oy) << sz) | k(p.z, oz));
    }
}

/// Ranges of buckets `[b0, b1)` holding about `task` points each.
fn bucket_tasks(starts: &[usize], task: usize) -> Vec<(usize, usize)> {
    let nb = starts.len() - 1;
    let mut out = Vec::new();
    let mut b0 = 0;
    while b0 < nb {
        let target = starts[b0] + task;
        let b1 = starts.partition_point(|&s| s < target).clamp(b0 + 1, nb);
        if starts[b1] > starts[b0] {
            out.push((b0, b1));
        }
        b0 = b1;
    }
    out
}

/// One voxel's running sums.
#[derive(Clone, Copy)]
struct Sums {
    p: [f64; 3],
    n: u32,
    c: [u32; 3],
    normal: Vector3,
}

fn reduce_buckets(
    cloud: &PointCloud,
    items: &[Item],
    starts: &[usize],
    b0: usize,
    b1: usize,
    local_bits: u32,
) -> Accumulated {
    let mut acc = Accumulated::default();
    let mut slot = vec![0u32; 1 << local_bits];
    let mut occupied = vec![0u64; (1usize << local_bits).div_ceil(64)];
    let mut sums: Vec<Sums> = Vec::new();
    let (colors, normals) = (cloud.colors.as_deref(), cloud.normals.as_deref());
    for b in b0..b1 {
        let members = &items[starts[b]..starts[b + 1]];
        if members.is_empty() {
            continue;
        }
        sums.clear();
        let (mut w_lo, mut w_hi) = (usize::MAX, 0);
        for it in members {
            let lk = it.local as usize;
            let i = it.index as usize;
            let (w, bit) = (lk / 64, 1u64 << (lk % 64));
            w_lo = w_lo.min(w);
            w_hi = w_hi.max(w);
            if occupied[w] & bit == 0 {
                occupied[w] |= bit;
                slot[lk] = sums.len() as u32;
                sums.push(Sums {
                    p: [0.0; 3],
                    n: 0,
                    c: [0; 3],
                    normal: Vector3::zeros(),
                });
            }
            let s = &mut sums[slot[lk] as usize];
            s.p[0] += it.p[0] as f64;
            s.p[1] += it.p[1] as f64;
            s.p[2] += it.p[2] as f64;
            s.n += 1;
            if let Some(c) = colors {
                let c = c[i];
                s.c[0] += c[0] as u32;
                s.c[1] += c[1] as u32;
                s.c[2] += c[2] as u32;
            }
            if let Some(nr) = normals {
                s.normal += nr[i];
            }
        }
        // Voxels in key order: the set bits of the occupancy map, ascending.
        for (w, word) in occupied.iter_mut().enumerate().take(w_hi + 1).skip(w_lo) {
            let mut bits = *word;
            *word = 0;
            while bits != 0 {
                let lk = w * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let s = &sums[slot[lk] as usize];
                let count = s.n as f64;
                acc.points.push(Point3::new(
                    (s.p[0] / count) as f32,
                    (s.p[1] / count) as f32,
                    (s.p[2] / count) as f32,
                ));
                if colors.is_some() {
                    let n = s.n;
                    acc.colors.push([
                        ((s.c[0] + n / 2) / n) as u8,
                        ((s.c[1] + n / 2) / n) as u8,
                        ((s.c[2] + n / 2) / n) as u8,
                    ]);
                }
                if let Some(nr) = normals {
                    let len = s.normal.norm();
                    acc.normals.push(if len > 1e-12 && len.is_finite() {
                        s.normal / len
                    } else {
                        // The first member in index order, as the sorting path.
                        nr[first_member(members, lk)]
                    });
                }
            }
        }
    }
    acc
}

/// The smallest point index of the bucket's members with local key `lk`.
fn first_member(members: &[Item], lk: usize) -> usize {
    members
        .iter()
        .find(|it| it.local as usize == lk)
        .map_or(0, |it| it.index as usize)
}
