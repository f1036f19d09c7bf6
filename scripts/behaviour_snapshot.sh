#!/usr/bin/env bash
# Writes everything a refactor must leave unchanged (issue 15) into OUT, from the binary
# BIN: Table 1 (synth + eval), the main job on office_small and office1, the pictures,
# inspect JSON, a batch, and a rating export. Compare two snapshots with
#   scripts/behaviour_snapshot.sh --compare OLD NEW
# which ignores only timings (timings_ms, wall_ms, place_ms, fit_ms, load times, a batch
# summary's *_ms columns), the snapshot's own output paths and the export id.
# ~6 min (Table 1's eval is ~4 of them).
#   scripts/behaviour_snapshot.sh BIN OUT [--quick]   (--quick: no Table 1)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
shared="${PLACE_CLOUD_SHARED_DIR:-$root/../shared}"

strip() { # drop the fields that may differ run to run
    case "$1" in
    *.json) python3 - "$1" <<'PY'
import json, sys
def walk(v):
    if isinstance(v, dict):
        return {k: walk(x) for k, x in v.items() if k not in ("timings_ms", "export_id", "wall_ms", "out", "place_ms", "fit_ms", "room_load_ms", "load_wall_ms", "load_ms", "benchmark")}
    if isinstance(v, list):
        return [walk(x) for x in v]
    return v
print(json.dumps(walk(json.load(open(sys.argv[1]))), sort_keys=True, indent=1))
PY
    ;;
    */summary.csv) cut -d, -f1-5 "$1" ;; # the rest are timings
    *) cat "$1" ;;
    esac
}

if [ "${1:-}" = --compare ]; then
    old="$2" new="$3" bad=0 n=0
    while IFS= read -r rel; do
        top="${rel#./}"; top="${top%%/*}"
        # A --quick snapshot has no Table 1: skip what it did not make.
        if [ ! -e "$new/$top" ] && [ -e "$new/office_small" ]; then continue; fi
        n=$((n + 1))
        if [ ! -e "$new/$rel" ]; then echo "missing in $new: $rel"; bad=1; continue; fi
        if ! cmp -s "$old/$rel" "$new/$rel"; then
            if ! diff -q <(strip "$old/$rel" | sed -E 's/export [0-9a-f]{8,}//g') \
                <(strip "$new/$rel" | sed -E 's/export [0-9a-f]{8,}//g') >/dev/null; then
                echo "differs: $rel"; bad=1
            fi
        fi
    done < <(cd "$old" && find . -type f ! -name '*.log' | sort)
    extra=$(comm -13 <(cd "$old" && find . -type f ! -name '*.log' | sort) <(cd "$new" && find . -type f ! -name '*.log' | sort))
    [ -n "$extra" ] && { echo "only in $new:"; echo "$extra"; bad=1; }
    echo "$n files compared; $([ $bad = 0 ] && echo identical || echo DIFFERENT)"
    exit $bad
fi

bin="$(realpath "$1")" out="$2" quick="${3:-}"
rm -rf "$out"; mkdir -p "$out"
cd "$root"
run() { "$bin" "$@" >>"$out/run.log" 2>&1; }
run clouds/office_small.ply --objects laptop,mouse,book:3,shoe --out "$out/office_small" --seed 0
run inspect clouds/office_small.ply --json >"$out/inspect_office_small.json"
if [ -d "$shared/clouds" ]; then
    o1="$shared/clouds/pcl/office1.pcd"
    run "$o1" --objects monitor,keyboard,mouse,book:2,cup --out "$out/office1" --seed 0
    run "$o1" --objects monitor,keyboard,mouse,book:2,cup --method dp --out "$out/office1_dp" --seed 1
    "$bin" inspect "$o1" --json >"$out/inspect_office1.json" 2>>"$out/run.log"
    printf '%s --objects laptop,mouse,shoe\n%s --objects mug,book\n' "$o1" "$root/clouds/office_small.ply" >"$out/manifest.txt"
    run batch "$out/manifest.txt" --out "$out/batch" --seed 0
    run rate export --manifest "$out/manifest.txt" --methods human,dp,fmm --seed 0 --out "$out/sheets"
fi
if [ "$quick" != --quick ]; then
    run synth --out "$out/bench" --seed 0 --rooms 20
    run eval "$out/bench" --folds 5 --scenario both --methods all --seed 0 --out "$out/res"
    run rate export --manifest "$out/manifest.txt" --methods height,obj,dp+obj --train "$out/bench" --seed 0 --out "$out/sheets_trained"
fi
rm -f "$out/manifest.txt"
echo "snapshot in $out ($(find "$out" -type f | wc -l) files)"
