#!/usr/bin/env bash
# Retrains the models embedded in the binary, reproducibly: generates the default
# 20-room benchmark (seed 0) and learns the dp model (Eq. 4) and the fmm model (Eq. 5)
# on all of it with seed 0.
#   scripts/train_default_model.sh [BENCH_DIR]      (default: target/benchmark)
# Writes src/model/default_model.json, src/model/default_fmm_model.json and
# src/model/default_calibration.json; rebuild
# afterwards. Two runs give byte-identical files.
set -euo pipefail
cd "$(dirname "$0")/.."
bench="${1:-target/benchmark}"
cargo build --release --quiet
if [ ! -f "$bench/index.json" ]; then
    ./target/release/place-cloud synth --out "$bench" --seed 0 --rooms 20 --no-pictures
fi
./target/release/place-cloud train "$bench" --method dp --seed 0 --out src/model/default_model.json
./target/release/place-cloud train "$bench" --method fmm --seed 0 --out src/model/default_fmm_model.json
# The embedded model's calibration: its scores of the same benchmark's labelled
# placements, from which each placement's plausibility is a percentile.
cargo build --release --quiet
./target/release/place-cloud calibrate "$bench" --out src/model/default_calibration.json
