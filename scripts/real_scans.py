#!/usr/bin/env python3
"""The real-scan acceptance set (issue 12): runs the main job on every scan of
scripts/real_scans/manifest.txt with each method, then checks every placed object

- physically valid, by a check independent of the placer's: the scan is read with
  Open3D, moved into the canonical frame by the run's own `canonical_from_sensor`,
  and the box must hold no scan points (xy shrunk 1 cm, from 2 cm above its bottom)
  and rest on points (|dz| <= 3 cm) under at least half of its footprint's cells;
- semantically correct by scripts/real_scans/labels.json (height band and kind of
  the supporting surface's `furniture`; an object a label gives no place is correct only
  unplaced). A scan relabelled after its first labels (`relabelled`, with the reason)
  keeps them as `first_labels`; the totals also score every method by those.

Prints per scan and in total, writes scripts/results/real_scans.md.

    .venv/bin/python scripts/real_scans.py [--methods human,dp,dp+obj,height] [--seed 0]
"""
import argparse, json, os, shlex, subprocess, sys, tempfile, time
import numpy as np
import open3d as o3d

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SET = os.path.join(ROOT, "scripts", "real_scans")
BIN = os.environ.get("PLACE_CLOUD_BIN", os.path.join(ROOT, "target", "release", "place-cloud"))
DESK = {"monitor", "keyboard", "mouse", "laptop", "pen", "phone", "dishware", "book"}


def manifest():
    base = SET
    for line in open(os.path.join(SET, "manifest.txt")):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        words = shlex.split(line)
        path = os.path.normpath(os.path.join(base, words[0]))
        flags, k = [], 1
        while k < len(words):
            w = words[k]
            if w in ("--intrinsics", "--color", "--sizes", "--existing") and k + 1 < len(words):
                flags += [w, os.path.normpath(os.path.join(base, words[k + 1]))]
                k += 2
            else:
                flags.append(w)
                k += 1
        yield path, flags


def read_points(path, flags, report):
    """The scan's points in its own frame, metres, read by Open3D."""
    if path.endswith(".png"):
        intr = flags[flags.index("--intrinsics") + 1]
        depth = o3d.io.read_image(path)
        if intr.endswith(".xml"):
            w, h = np.asarray(depth).shape[1], np.asarray(depth).shape[0]
            cam = o3d.camera.PinholeCameraIntrinsic(w, h, 525.0, 525.0, 320.0, 240.0)
        else:
            cam = o3d.io.read_pinhole_camera_intrinsic(intr)
        pc = o3d.geometry.PointCloud.create_from_depth_image(
            depth, cam, depth_scale=1000.0, depth_trunc=10.0)
    else:
        pc = o3d.io.read_point_cloud(path, remove_nan_points=True, remove_infinite_points=True)
    p = np.asarray(pc.points)
    return p * report["scan"].get("units_scale", 1.0)


def canonical(points, report):
    m = np.array(report["canonical_from_sensor"], float).reshape(4, 4)
    return points @ m[:3, :3].T + m[:3, 3]


def valid(obj, pts, spacing):
    x, y, z = obj["position"]
    w, d, h = obj["size"]
    c, s = np.cos(obj["yaw"]), np.sin(obj["yaw"])
    rel = pts[:, :2] - [x, y]
    lx = rel[:, 0] * c + rel[:, 1] * s
    ly = -rel[:, 0] * s + rel[:, 1] * c
    dz = pts[:, 2] - z
    inside = (abs(lx) < w / 2 - 0.01) & (abs(ly) < d / 2 - 0.01) & (dz > 0.02) & (dz < h)
    n_inside = int(inside.sum())
    under = (abs(lx) < w / 2) & (abs(ly) < d / 2) & (abs(dz) <= 0.03)
    cell = max(0.04, spacing)
    nx, ny = max(1, int(np.ceil(w / cell))), max(1, int(np.ceil(d / cell)))
    ix = np.clip(((lx[under] + w / 2) / cell).astype(int), 0, nx - 1)
    iy = np.clip(((ly[under] + d / 2) / cell).astype(int), 0, ny - 1)
    support = len(set(zip(ix.tolist(), iy.tolist()))) / (nx * ny)
    ok = n_inside <= 5 and support >= 0.5
    why = [] if ok else [f"{n_inside} points inside" if n_inside > 5 else "", f"support {support:.0%}" if support < 0.5 else ""]
    return ok, ", ".join(w for w in why if w)


def listed_names(flags, objs):
    """The name each output object was asked for (`mug` for the category `dishware`):
    the `--objects` list in order, a `name:N` entry standing for N objects."""
    if "--objects" not in flags:
        return [o["category"] for o in objs]
    names = []
    for w in flags[flags.index("--objects") + 1].split(","):
        n, _, k = w.partition(":")
        names += [n] * (int(k) if k.isdigit() else 1)
    return names if len(names) == len(objs) else [o["category"] for o in objs]


def correct(obj, report, label, name=None):
    # The labels name what a surface is (bed, sofa, cabinet_top...): perception's
    # `furniture`, which refines the height class `kind` (older outputs have only that).
    kinds = {s["id"]: s.get("furniture", s["kind"]) for s in report["surfaces"]}
    bands = label.get(obj["category"], label.get(name))
    if bands is None:
        return None, "no label"
    if not obj["placed"]:
        return (len(bands) == 0), "unplaced" + ("" if bands else " (correct: no place here)")
    if not bands:
        return False, "a person gives it no place in this scan"
    z, kind = obj["position"][2], kinds.get(obj["surface"], "?")
    for b in bands:
        lo, hi = b["z"]
        if lo <= z <= hi and kind in b.get("kinds", [kind]) and kind not in b.get("exclude_kinds", []):
            return True, f"{kind} {z:.2f} m"
    return False, f"{kind} {z:.2f} m, outside its bands"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--methods", default="human,dp,dp+obj,fmm,height")
    ap.add_argument("--seed", default="0")
    ap.add_argument("--train", help="labelled benchmark for the baselines and dp+obj (default: synth 20 rooms into a cache)")
    ap.add_argument("--out", default=os.path.join(ROOT, "scripts", "results", "real_scans.md"))
    a = ap.parse_args()
    labels = json.load(open(os.path.join(SET, "labels.json")))["scans"]
    train = a.train or os.path.join(ROOT, "target", "real-scans-bench")
    if not os.path.exists(os.path.join(train, "index.json")):
        subprocess.run([BIN, "synth", "--out", train, "--no-pictures"], check=True)
    methods = a.methods.split(",")
    rows, offenders, totals = [], [], {m: [0, 0, 0, 0, 0, 0, 0] for m in methods}
    relabelled = [(n, s["relabelled"]) for n, s in labels.items() if "relabelled" in s]
    for path, flags in manifest():
        name = os.path.basename(path)
        label = labels[name]["categories"]
        first = labels[name].get("first_labels", {}).get("categories", label)
        pts = None
        for m in methods:
            cmd = [BIN, path, *flags, "--method", m, "--seed", a.seed, "--json"]
            if m not in ("dp", "fmm", "human"):
                cmd += ["--train", train]
            t = time.time()
            r = subprocess.run(cmd, capture_output=True, text=True)
            secs = time.time() - t
            if r.returncode != 0:
                rows.append((name, m, f"exit {r.returncode}", "", "", "", r.stderr.strip().splitlines()[-1:] ))
                totals[m][5] += 1
                offenders.append((name, m, "run", r.stderr.strip()[-300:]))
                continue
            rep = json.loads(r.stdout)
            if pts is None:
                raw = read_points(path, flags, rep)
                pts = canonical(raw, rep)
                spacing = 0.02
            objs = rep["objects"]
            n_placed = sum(o["placed"] for o in objs)
            n_valid = n_ok = n_first = 0
            for o, asked in zip(objs, listed_names(flags, objs)):
                if o["placed"]:
                    ok, why = valid(o, pts, spacing)
                    n_valid += ok
                    if not ok:
                        offenders.append((name, m, f"{o['category']} invalid", why))
                    if o["category"] in DESK and o["position"][2] < 0.05:
                        offenders.append((name, m, f"{o['category']} on the floor", f"surface {o['surface']}"))
                c, why = correct(o, rep, label, asked)
                n_ok += bool(c)
                n_first += bool(correct(o, rep, first, asked)[0])
                if c is False:
                    offenders.append((name, m, f"{o['category']} wrong", why))
            rows.append((name, m, f"{n_placed}/{len(objs)}", f"{n_valid}/{n_placed}", f"{n_ok}/{len(objs)}", f"{secs:.1f}", ""))
            t = totals[m]
            t[0] += len(objs); t[1] += n_placed; t[2] += n_valid; t[3] += n_ok; t[4] += secs; t[6] += n_first
    lines = ["# Real-scan acceptance set", "",
             f"`scripts/real_scans.py --methods {a.methods} --seed {a.seed}`: every scan of "
             "`scripts/real_scans/manifest.txt`, labels in `scripts/real_scans/labels.json`. "
             "Valid: no scan points in the box, points under half its footprint (independent "
             "of the placer, Open3D reads the scan). Correct: placed within a labelled band, or "
             "unplaced where the labels give no place. Correct by the first labels: the same, "
             "scoring relabelled scans by the labels they had before (see below).", "",
             "## Totals", "", "| method | placed | valid (of placed) | correct (of all) | correct by the first labels | failed runs | s |", "|---|---|---|---|---|---|---|"]
    for m in methods:
        t = totals[m]
        lines.append(f"| {m} | {t[1]}/{t[0]} | {t[2]}/{t[1]} ({100*t[2]/max(t[1],1):.0f} %) | {t[3]}/{t[0]} ({100*t[3]/max(t[0],1):.0f} %) | {t[6]}/{t[0]} ({100*t[6]/max(t[0],1):.0f} %) | {t[5]} | {t[4]:.0f} |")
    if relabelled:
        lines += ["", "Relabelled scans:", ""] + [f"- {n}: {why}" for n, why in relabelled]
    lines += ["", "## Per scan", "", "| scan | method | placed | valid | correct | s | error |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| " + " | ".join(str(x) if not isinstance(x, list) else " ".join(x) for x in r) + " |")
    lines += ["", "## Offenders, by method", ""]
    for m in methods:
        mine = [o for o in offenders if o[1] == m]
        lines += [f"### {m} ({len(mine)})", ""]
        lines += [f"- {o[0]}: {o[2]}: {o[3]}" for o in mine] + [""]
    text = "\n".join(lines) + "\n"
    print(text)
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    tmp = a.out + ".tmp"
    open(tmp, "w").write(text)
    os.replace(tmp, a.out)


if __name__ == "__main__":
    sys.exit(main())
