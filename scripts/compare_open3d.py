#!/usr/bin/env python3
"""Speed: Open3D vs place-cloud on the same 1M-point cloud, in one run.

Times Open3D's read_point_cloud, voxel_down_sample(0.02), estimate_normals(KNN 20)
and segment_plane(0.02, 3, 1000, probability=1.0: exactly 1000 iterations, each
scored on every point) and place-cloud's same operations (benches/ops.rs) on
the same binary PLY file. The two are interleaved round by round, so a busy machine
slows both alike; each figure is the median over rounds. Prints a table of the ratios
(Open3D time / place-cloud time). RANSAC is reported twice against the same Open3D
call: place-cloud's default mode (1000 hypotheses scored on a 16k-point subset, 8
finalists on all points) and its equal-work mode (score_subset 0: every hypothesis on
every point).

    scripts/setup_venv.sh
    .venv/bin/python scripts/compare_open3d.py [--points 1000000] [--rounds 5] [--cloud FILE]
        [--baseline OPS_BINARY]

`--baseline` also runs another build of the `ops` bench binary (for example one built
from an earlier commit) in the same interleaved rounds and prints its ratios too, so a
before/after comparison sees the same machine load.
"""

import argparse
import os
import statistics
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cloudgen  # noqa: E402

import open3d as o3d  # noqa: E402

TARGETS = {"read": 2.0, "voxel": 5.0, "normals": 2.0, "ransac": 3.0, "ransac_full": 3.0}


CPU = {}  # op -> CPU seconds (all threads) of Open3D's last timed call


def timed(f, op=None):
    c, t = time.process_time(), time.perf_counter()
    r = f()
    wall = time.perf_counter() - t
    if op:
        CPU[op] = time.process_time() - c
    return wall, r


def open3d_round(path, voxel, k):
    t = {}
    t["read"], pc = timed(lambda: o3d.io.read_point_cloud(path), "read")
    t["voxel"], v = timed(lambda: pc.voxel_down_sample(voxel), "voxel")
    fresh = o3d.geometry.PointCloud(pc.points)  # no normals: estimate from scratch
    t["normals"], _ = timed(lambda: fresh.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(k)), "normals")
    try:  # probability=1 disables early termination: exactly 1000 iterations
        seg = lambda: pc.segment_plane(0.02, 3, 1000, probability=1.0)  # noqa: E731
        seg()
    except TypeError:
        seg = lambda: pc.segment_plane(0.02, 3, 1000)  # noqa: E731
    t["ransac"], (plane, inl) = timed(seg, "ransac")
    # The same Open3D call is the reference for both place-cloud modes.
    t["ransac_full"], CPU["ransac_full"] = t["ransac"], CPU["ransac"]
    return t, {"voxels": len(v.points), "plane": list(plane), "inliers": len(inl), "points": len(pc.points)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--cloud", help="a PLY to use instead of the generated room")
    ap.add_argument("--voxel", type=float, default=0.02)
    ap.add_argument("--k", type=int, default=20)
    ap.add_argument("--baseline", help="another ops bench binary to time in the same rounds")
    a = ap.parse_args()

    binary = cloudgen.ops_binary()
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        path = a.cloud
        if path is None:
            path = os.path.join(tmp, "room.ply")
            pts, cols = cloudgen.room(a.points, seed=0)
            cloudgen.write_ply(path, pts, cols)
        o3d_t = {k: [] for k in TARGETS}
        pc_t = {k: [] for k in TARGETS}
        o3d_c = {k: [] for k in TARGETS}
        pc_c = {k: [] for k in TARGETS}
        base_t = {k: [] for k in TARGETS}
        base_c = {k: [] for k in TARGETS}
        ops = ["read", "voxel", "normals", "ransac", "ransac_full"]
        extra = ["--voxel", str(a.voxel), "--k", str(a.k)]
        for r in range(a.rounds):
            t, o3d_res = open3d_round(path, a.voxel, a.k)
            for k in TARGETS:
                o3d_t[k].append(t[k])
                o3d_c[k].append(CPU[k])
            rep = cloudgen.run_ops(binary, path, ops, extra=extra)
            runs = [(rep, pc_t, pc_c)]
            if a.baseline:
                runs.append((cloudgen.run_ops(a.baseline, path, ops, extra=extra), base_t, base_c))
            for res, tt, cc in runs:
                for k in TARGETS:
                    if "seconds" in res.get(k, {}):
                        tt[k].append(res[k]["seconds"])
                        if res[k].get("cpu_seconds") is not None:
                            cc[k].append(res[k]["cpu_seconds"])
            print(f"round {r + 1}/{a.rounds}: " + ", ".join(
                f"{k} {o3d_t[k][-1]:.3f}/{pc_t[k][-1] if pc_t[k] else float('nan'):.3f}" for k in TARGETS),
                file=sys.stderr, flush=True)

    print(f"cloud: {a.cloud or f'generated room, {a.points} points (seed 0)'}; "
          f"{o3d_res['points']} points; open3d {o3d.__version__}; "
          f"{os.cpu_count()} CPUs, place-cloud threads {rep['threads']}; "
          f"load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end; "
          f"median of {a.rounds} interleaved rounds")
    print("wall = elapsed seconds (what a user waits); cpu = CPU seconds over all threads "
          "(robust to a busy machine); ratio = Open3D / place-cloud")
    print(f"{'operation':<34}{'Open3D s':>10}{'place-cloud s':>15}{'ratio':>8}{'target':>8}"
          f"{'O3D cpu':>10}{'pc cpu':>9}{'cpu ratio':>11}")
    names = {"read": "read_point_cloud (binary PLY)", "voxel": f"voxel_down_sample({a.voxel})",
             "normals": f"estimate_normals(KNN {a.k})", "ransac": "segment_plane(0.02, 3, 1000) subset",
             "ransac_full": "segment_plane ... equal work"}
    def table(tt, cc):
        for k, target in TARGETS.items():
            o = statistics.median(o3d_t[k])
            if tt[k]:
                p = statistics.median(tt[k])
                ratio = o / p
                flag = "ok  " if ratio >= target else "MISS"
                oc = statistics.median(o3d_c[k])
                cpu = ""
                if cc[k]:
                    pcc = statistics.median(cc[k])
                    cpu = f"{oc:>10.3f}{pcc:>9.3f}{oc / max(pcc, 1e-9):>10.1f}x"
                print(f"{names[k]:<34}{o:>10.4f}{p:>15.4f}{ratio:>7.1f}x{target:>6.0f}x {flag}{cpu}")
            else:
                print(f"{names[k]:<34}{o:>10.4f}{'n/a':>15}{'':>8}{target:>6.0f}x ({rep.get(k)})")
        # Per-round ratios (round r of Open3D against round r of place-cloud).
        for k in ("voxel", "normals"):
            if len(tt[k]) == len(o3d_t[k]) and tt[k]:
                w = [o / p for o, p in zip(o3d_t[k], tt[k])]
                line = f"  per-round {k}: wall {min(w):.1f}-{max(w):.1f}x"
                if len(cc[k]) == len(o3d_c[k]) and cc[k]:
                    c = [o / max(p, 1e-9) for o, p in zip(o3d_c[k], cc[k])]
                    line += f", cpu {min(c):.1f}-{max(c):.1f}x"
                print(line)

    table(pc_t, pc_c)
    if a.baseline:
        print(f"baseline {a.baseline}, same rounds:")
        table(base_t, base_c)
    print(f"voxels: Open3D {o3d_res['voxels']}, place-cloud {rep['voxel']['voxels']}")
    if "normal" in rep.get("ransac", {}):
        n1 = np.array(o3d_res["plane"][:3])
        n2 = np.array(rep["ransac"]["normal"])
        ang = np.degrees(np.arccos(min(1.0, abs(float(n1 @ n2)))))
        print(f"plane: Open3D {np.round(o3d_res['plane'], 4).tolist()} ({o3d_res['inliers']} inliers), "
              f"place-cloud normal {np.round(n2, 4).tolist()} offset {rep['ransac']['offset']:.4f} "
              f"({rep['ransac']['inliers']} inliers); angle {ang:.3f} deg")


if __name__ == "__main__":
    main()
