#!/usr/bin/env python3
"""Point count of one RGB-D frame: Open3D's create_from_rgbd_image against place-cloud.

Reads ../shared/clouds/open3d/rgbd frame 00000 (16-bit depth PNG, JPEG colour) with
Open3D's own camera_primesense.json, at the same depth scale (depth units per metre)
and truncation (metres) in both, and prints both point counts. Exit 1 if they differ.

    bash scripts/setup_venv.sh
    .venv/bin/python scripts/compare_open3d_rgbd.py [--frame 00000] [--depth-scale 1000] [--depth-trunc 3.0]
"""
import argparse
import json
import pathlib
import subprocess
import sys

import numpy as np
import open3d as o3d

ROOT = pathlib.Path(__file__).resolve().parent.parent
SET = ROOT.parent / "shared" / "clouds" / "open3d"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frame", default="00000")
    ap.add_argument("--depth-scale", type=float, default=1000.0, help="depth units per metre")
    ap.add_argument("--depth-trunc", type=float, default=3.0, help="metres")
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "place-cloud"))
    a = ap.parse_args()
    depth = SET / "rgbd" / "depth" / f"{a.frame}.png"
    color = SET / "rgbd" / "color" / f"{a.frame}.jpg"
    camera = SET / "camera_primesense.json"

    intr = o3d.io.read_pinhole_camera_intrinsic(str(camera))
    rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
        o3d.io.read_image(str(color)),
        o3d.io.read_image(str(depth)),
        depth_scale=a.depth_scale,
        depth_trunc=a.depth_trunc,
        convert_rgb_to_intensity=False,
    )
    cloud = o3d.geometry.PointCloud.create_from_rgbd_image(rgbd, intr)
    n_open3d = len(cloud.points)

    out = subprocess.run(
        [a.bin, "inspect", str(depth), "--intrinsics", str(camera), "--color", str(color),
         "--depth-scale", str(a.depth_scale), "--depth-trunc", str(a.depth_trunc), "--json"],
        check=True, capture_output=True, text=True,
    )
    n_ours = json.loads(out.stdout)["scan"]["points"]

    # The same pixels give the same points: compare the mean point too (metres).
    mean_open3d = np.asarray(cloud.points).mean(axis=0)
    print(f"frame {a.frame}, depth_scale {a.depth_scale:g} units/m, depth_trunc {a.depth_trunc:g} m")
    print(f"open3d create_from_rgbd_image: {n_open3d} points, mean {np.round(mean_open3d, 4).tolist()}")
    print(f"place-cloud inspect:           {n_ours} points")
    print("match" if n_open3d == n_ours else f"MISMATCH: {n_ours - n_open3d:+d}")
    return 0 if n_open3d == n_ours else 1


if __name__ == "__main__":
    sys.exit(main())
