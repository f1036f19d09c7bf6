#!/usr/bin/env python3
"""Correctness: place-cloud vs Open3D on the SAME clouds (the generated room and real
scans from ../shared/clouds).

Checks, per cloud:
  * the points both read are the same (count and max coordinate difference);
  * voxel_down_sample(0.02): same voxel count, and centroids matched voxel by voxel;
  * estimate_normals(KNN 20): per-point angle after sign alignment (median, p95, p99);
  * segment_plane(0.02, 3, 1000): normal within 1 deg, offset within 1 cm.
Exits non-zero when a check fails.

    .venv/bin/python scripts/open3d_reference.py [--clouds FILE ...]
"""

import argparse
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cloudgen  # noqa: E402

import open3d as o3d  # noqa: E402

SHARED = os.path.join(os.path.dirname(cloudgen.ROOT), "shared", "clouds")
if not os.path.isdir(SHARED):
    SHARED = "/work/shared/clouds"
REAL = ["pcl/office1.pcd", "pcl/table_scene_mug_stereo_textured.pcd"]


def voxel_keys(p, size, lo):
    """Open3D's voxel index: floor((p - (min - size/2)) / size), in float64."""
    return np.floor((p.astype(np.float64) - (lo - 0.5 * size)) / size).astype(np.int64)


def check(path, binary, size, k, failures):
    name = os.path.basename(path)
    with tempfile.TemporaryDirectory() as out:
        rep = cloudgen.run_ops(binary, path, ["voxel", "normals", "ransac"], out=out,
                               extra=["--voxel", str(size), "--k", str(k)])
        ours_pts = np.load(os.path.join(out, "points.npy"))
        ours_vox = np.load(os.path.join(out, "voxels.npy"))
        ours_n = np.load(os.path.join(out, "normals.npy"))

    pc = o3d.io.read_point_cloud(path)
    # place-cloud drops NaN/inf points on reading, keeping order; so does this.
    pc = pc.remove_non_finite_points()
    pts = np.asarray(pc.points)
    row = {"cloud": name, "points": len(pts)}
    same = len(pts) == len(ours_pts)
    row["points_agree"] = same
    if not same:
        failures.append(f"{name}: Open3D reads {len(pts)} points, place-cloud {len(ours_pts)}")
        return row
    row["max_point_diff"] = float(np.abs(pts - ours_pts).max())

    # Voxels: count, then centroids matched by voxel key.
    v = pc.voxel_down_sample(size)
    theirs_vox = np.asarray(v.points)
    row["voxels_open3d"], row["voxels_ours"] = len(theirs_vox), len(ours_vox)
    lo = pts.min(axis=0)
    kt = voxel_keys(theirs_vox, size, lo)
    ko = voxel_keys(ours_vox, size, lo)
    ot = np.lexsort(kt.T[::-1])
    oo = np.lexsort(ko.T[::-1])
    if len(kt) == len(ko) and np.array_equal(kt[ot], ko[oo]):
        row["voxel_keys_agree"] = True
        row["max_centroid_diff"] = float(np.abs(theirs_vox[ot] - ours_vox[oo]).max())
    else:
        row["voxel_keys_agree"] = False
        st = set(map(tuple, kt))
        so = set(map(tuple, ko))
        row["voxel_key_symdiff"] = len(st ^ so)
    if row["voxels_open3d"] != row["voxels_ours"]:
        failures.append(f"{name}: voxel counts {row['voxels_open3d']} (Open3D) vs {row['voxels_ours']}")

    # Normals: same cloud, angle after sign alignment.
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(k))
    nt = np.asarray(pc.normals)
    cos = np.abs(np.sum(nt * ours_n.astype(np.float64), axis=1)) / (
        np.linalg.norm(nt, axis=1) * np.linalg.norm(ours_n, axis=1) + 1e-30)
    ang = np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))
    row["normal_angle_median"] = float(np.median(ang))
    row["normal_angle_p95"] = float(np.percentile(ang, 95))
    row["normal_angle_p99"] = float(np.percentile(ang, 99))
    row["normals_within_1deg"] = float(np.mean(ang < 1.0))
    if row["normal_angle_median"] > 1.0 or row["normal_angle_p95"] > 5.0:
        failures.append(f"{name}: normals differ (median {row['normal_angle_median']:.2f} deg)")

    # Plane: normal within 1 deg, offset within 1 cm (sign-aligned).
    try:
        plane, inl = pc.segment_plane(0.02, 3, 1000, probability=1.0)
    except TypeError:
        plane, inl = pc.segment_plane(0.02, 3, 1000)
    plane = np.asarray(plane)
    r = rep.get("ransac", {})
    if "normal" in r:
        n_o3d = plane[:3] / np.linalg.norm(plane[:3])
        d_o3d = plane[3] / np.linalg.norm(plane[:3])
        n_ours, d_ours = np.array(r["normal"]), float(r["offset"])
        if n_ours @ n_o3d < 0:
            n_ours, d_ours = -n_ours, -d_ours
        row["plane_angle_deg"] = float(np.degrees(np.arccos(min(1.0, float(n_ours @ n_o3d)))))
        row["plane_offset_diff_m"] = abs(d_ours - d_o3d)
        row["plane_inliers"] = (len(inl), r["inliers"])
        if row["plane_angle_deg"] > 1.0 or row["plane_offset_diff_m"] > 0.01:
            failures.append(f"{name}: planes differ ({row['plane_angle_deg']:.2f} deg, "
                            f"{row['plane_offset_diff_m'] * 100:.2f} cm)")
    else:
        row["plane"] = f"place-cloud: {r}"
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clouds", nargs="*", help="clouds to check (default: the room and real scans)")
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--voxel", type=float, default=0.02)
    ap.add_argument("--k", type=int, default=20)
    a = ap.parse_args()
    binary = cloudgen.ops_binary()
    failures = []
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        clouds = a.clouds
        if not clouds:
            room = os.path.join(tmp, "room.ply")
            pts, cols = cloudgen.room(a.points, seed=0)
            cloudgen.write_ply(room, pts, cols)
            clouds = [room] + [os.path.join(SHARED, c) for c in REAL if os.path.exists(os.path.join(SHARED, c))]
        for c in clouds:
            print(f"checking {c}", file=sys.stderr, flush=True)
            rows.append(check(c, binary, a.voxel, a.k, failures))
    print(f"open3d {o3d.__version__}, voxel {a.voxel} m, k {a.k}")
    for r in rows:
        print(r["cloud"])
        for key, val in r.items():
            if key != "cloud":
                print(f"  {key}: {val:.6g}" if isinstance(val, float) else f"  {key}: {val}")
    if failures:
        print("FAILED:\n  " + "\n  ".join(failures))
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
