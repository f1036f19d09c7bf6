"""Checks an output folder's PLYs with Open3D: arrangement_objects.ply reads as a
triangle mesh whose boxes match arrangement.json, and arrangement.ply reads as a point
cloud with one point per vertex.

    .venv/bin/python scripts/check_open3d_mesh.py OUT_DIR

Exits 1 with a message on the first mismatch. No pytest needed.
"""

import json
import struct
import sys
from pathlib import Path

import numpy as np
import open3d as o3d


def face_ids(path):
    """The per-face object_id of a place-cloud mesh PLY (binary little-endian)."""
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    nv = int(next(l for l in header if l.startswith("element vertex")).split()[-1])
    nf = int(next(l for l in header if l.startswith("element face")).split()[-1])
    body = data[end + nv * 15:]
    return [struct.unpack_from("<i", body, f * 17 + 13)[0] for f in range(nf)]


def fail(msg):
    print(f"check_open3d_mesh: {msg}", file=sys.stderr)
    sys.exit(1)


def main():
    out = Path(sys.argv[1])
    report = json.loads((out / "arrangement.json").read_text())
    mesh = o3d.io.read_triangle_mesh(str(out / "arrangement_objects.ply"))
    tris = np.asarray(mesh.triangles)
    verts = np.asarray(mesh.vertices)
    if len(tris) == 0:
        fail("read_triangle_mesh found no faces")
    ids = np.array(face_ids(out / "arrangement_objects.ply"))
    if len(ids) != len(tris):
        fail(f"{len(ids)} object ids for {len(tris)} faces")
    checked = 0
    for k, obj in enumerate(report["objects"], start=1):
        if not obj["placed"]:
            continue
        sel = tris[ids == k]
        if len(sel) != 12:
            fail(f"object {k} ({obj['category']}) has {len(sel)} faces, not 12")
        pts = verts[np.unique(sel)]
        # the box in its own frame: shift to the bottom centre, turn by -yaw
        c, s = np.cos(obj["yaw"]), np.sin(obj["yaw"])
        local = (pts - np.array(obj["position"])) @ np.array(
            [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        lo, hi = local.min(axis=0), local.max(axis=0)
        want = np.array(obj["size"])
        if np.abs((hi - lo) - want).max() > 1e-3:
            fail(f"object {k}: box extent {hi - lo} vs size {want}")
        if np.abs(lo + np.array([want[0] / 2, want[1] / 2, 0.0])).max() > 1e-3:
            fail(f"object {k}: box not at its bottom centre ({lo})")
        # Open3D's own box of the mesh part agrees on the volume
        box = o3d.geometry.AxisAlignedBoundingBox.create_from_points(
            o3d.utility.Vector3dVector(local))
        if abs(box.volume() - np.prod(want)) > 1e-6 + 1e-3 * np.prod(want):
            fail(f"object {k}: volume {box.volume()} vs {np.prod(want)}")
        checked += 1
    cloud = o3d.io.read_point_cloud(str(out / "arrangement.ply"))
    if len(cloud.points) < report["scan"]["points"]:
        fail(f"arrangement.ply: {len(cloud.points)} points, fewer than the scan's")
    print(f"ok: {len(tris)} faces, {checked} boxes match arrangement.json (1 mm), "
          f"{len(cloud.points)} points in arrangement.ply")


if __name__ == "__main__":
    main()
