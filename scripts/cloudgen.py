"""Shared helpers for the Open3D scripts: a seeded room-like cloud, binary PLY/PCD
writers, and running place-cloud's `ops` bench binary."""

import json
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def room(n=1_000_000, seed=0):
    """A 5 x 4 x 2.6 m room: floor, four walls, a table top, a box; 3 mm noise and
    0.5 % stray points. Returns (points float32 n x 3, colours uint8 n x 3)."""
    rng = np.random.default_rng(seed)
    w, d, h = 5.0, 4.0, 2.6
    patches = [  # origin, u, v, colour
        ((0, 0, 0), (w, 0, 0), (0, d, 0), (140, 120, 100)),
        ((0, 0, 0), (w, 0, 0), (0, 0, h), (220, 220, 210)),
        ((0, d, 0), (w, 0, 0), (0, 0, h), (210, 220, 220)),
        ((0, 0, 0), (0, d, 0), (0, 0, h), (220, 210, 220)),
        ((w, 0, 0), (0, d, 0), (0, 0, h), (200, 200, 200)),
        ((1.5, 1.2, 0.75), (1.6, 0, 0), (0, 0.8, 0), (120, 80, 40)),
        ((3.8, 2.8, 0.4), (0.4, 0, 0), (0, 0.4, 0), (60, 90, 160)),
        ((3.8, 2.8, 0.0), (0.4, 0, 0), (0, 0, 0.4), (60, 90, 160)),
        ((3.8, 3.2, 0.0), (0.4, 0, 0), (0, 0, 0.4), (60, 90, 160)),
        ((3.8, 2.8, 0.0), (0, 0.4, 0), (0, 0, 0.4), (60, 90, 160)),
        ((4.2, 2.8, 0.0), (0, 0.4, 0), (0, 0, 0.4), (60, 90, 160)),
    ]
    o, u, v, c = (np.array([p[i] for p in patches], dtype=np.float64) for i in range(4))
    area = np.linalg.norm(np.cross(u, v), axis=1)
    stray = n // 200
    which = rng.choice(len(patches), size=n - stray, p=area / area.sum())
    ab = rng.random((n - stray, 2))
    pts = o[which] + ab[:, :1] * u[which] + ab[:, 1:] * v[which]
    pts += rng.normal(0.0, 0.003, pts.shape)
    strays = rng.random((stray, 3)) * np.array([w, d, h])
    pts = np.vstack([pts, strays]).astype(np.float32)
    cols = np.vstack([c[which], np.tile([255, 0, 0], (stray, 1))]).astype(np.uint8)
    # Scan-like order (by azimuth from the sensor), as a real sensor would deliver.
    az = np.arctan2(pts[:, 1] - 0.3, pts[:, 0] - 2.5)
    order = np.argsort(np.round(az * 300) * 10 + pts[:, 2], kind="stable")
    return pts[order], cols[order]


def write_ply(path, pts, cols):
    """Binary little-endian PLY with float xyz and uchar rgb."""
    n = len(pts)
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {n}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
    )
    rec = np.empty(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")])
    rec["x"], rec["y"], rec["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    rec["r"], rec["g"], rec["b"] = cols[:, 0], cols[:, 1], cols[:, 2]
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(rec.tobytes())


def ops_binary():
    """Builds (once) and returns the path of place-cloud's `ops` bench binary."""
    out = subprocess.run(
        ["cargo", "bench", "--bench", "ops", "--no-run", "--message-format=json"],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout
    for line in out.splitlines():
        try:
            msg = json.loads(line)
        except json.JSONDecodeError:
            continue
        if msg.get("reason") == "compiler-artifact" and msg.get("target", {}).get("name") == "ops" \
                and msg.get("executable"):
            return msg["executable"]
    sys.exit("could not find the ops bench binary")


def run_ops(binary, cloud, ops, repeat=1, out=None, extra=()):
    """Runs `ops` on a cloud file and returns its JSON report."""
    cmd = [binary, "--cloud", cloud, "--op", ",".join(ops), "--repeat", str(repeat), "--json", *extra]
    if out:
        cmd += ["--out", out]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"ops failed on {cloud}: {res.stderr.strip()[-500:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])
