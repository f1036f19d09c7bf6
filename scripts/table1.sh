#!/usr/bin/env bash
# Reproduces scripts/results/table1.{csv,md} (issue 3): generates the default
# 20-room benchmark (seed 0) and cross-validates every method on it.
#   scripts/table1.sh [BENCH_DIR]      (default: target/benchmark; ~1 min + ~3 min)
set -euo pipefail
cd "$(dirname "$0")/.."
bench="${1:-target/benchmark}"
cargo build --release --quiet
rm -rf "$bench"
./target/release/place-cloud synth --out "$bench" --seed 0 --rooms 20
./target/release/place-cloud eval "$bench" --folds 5 --scenario both --methods all \
    --seed 0 --out scripts/results
