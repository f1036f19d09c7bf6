#!/usr/bin/env bash
# Speed of the main job end to end (SPEC 7; issue 4's targets: office1.pcd with 7
# objects under 3 s, a 1M-point scan with 10 objects under 5 s). Runs the release binary
# ROUNDS times on each scan and prints the median wall time and the median of each stage
# from arrangement.json's timings_ms; then a batch's scans per second with one and
# two scans at a time.
#
#     scripts/bench_main_job.sh [ROUNDS]      (default 5; needs ../shared)
#
# The 1M-point scan is scripts/cloudgen.py's seeded room (floor, walls, a table, a box),
# the same cloud as the Open3D comparisons; building it needs numpy, installed into
# .venv when missing.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
rounds="${1:-5}"
if ! .venv/bin/python -c "import numpy" 2>/dev/null; then
    python3 -m venv .venv
    .venv/bin/pip install --quiet numpy
fi
cargo build --release --quiet
bin="$root/target/release/place-cloud"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
office="$root/../shared/clouds/pcl/office1.pcd"
[ -f "$office" ] || { echo "needs ../shared/clouds/pcl/office1.pcd" >&2; exit 2; }
room="$work/room_1m.ply"
.venv/bin/python -c "
import sys; sys.path.insert(0, 'scripts'); import cloudgen
pts, cols = cloudgen.room(1_000_000, 0); cloudgen.write_ply('$room', pts, cols)"

run() { # name scan objects
    python3 - "$bin" "$2" "$3" "$rounds" "$work/$1" "$1" <<'PY'
import json, statistics, subprocess, sys, time
binary, scan, objects, rounds, out, name = sys.argv[1:7]
walls, stages = [], {}
for r in range(int(rounds)):
    t = time.perf_counter()
    subprocess.run([binary, scan, "--objects", objects, "--out", out], check=True,
                   stdout=subprocess.DEVNULL)
    walls.append(time.perf_counter() - t)
    a = json.load(open(f"{out}/arrangement.json"))
    for k, v in a["timings_ms"].items():
        stages.setdefault(k, []).append(v)
placed = sum(o["placed"] for o in a["objects"])
print(f"{name}: median {statistics.median(walls):.2f} s over {rounds} runs "
      f"(min {min(walls):.2f}, max {max(walls):.2f}); {placed}/{len(a['objects'])} placed; "
      f"{a['pose_candidates']} candidate poses")
print("  stages (median ms): " + ", ".join(f"{k} {statistics.median(v):.0f}" for k, v in stages.items()))
PY
}
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg); $(nproc) CPUs"
run office1_7 "$office" monitor,keyboard,mouse,laptop,book,desk_light,shoe
run room1m_10 "$room" monitor,keyboard,mouse,laptop,book,desk_light,shoe,dishware,cushion,remote
# Batch throughput: six generated rooms, one and two scans at a time (the ratio is
# what to quote: the Gibbs chains already use both cores inside one scan).
"$bin" synth --rooms 6 --no-pictures --out "$work/rooms" >/dev/null
for jobs in 1 2; do
    t0=$(date +%s.%N)
    "$bin" batch "$work/rooms" --objects laptop,mouse,book:2,shoe --out "$work/batch" \
        --jobs "$jobs" --force >/dev/null
    t1=$(date +%s.%N)
    python3 -c "print(f'batch of 6 rooms, --jobs $jobs: {($t1-$t0):.2f} s, {6/($t1-$t0):.2f} scans/s')"
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
