#!/usr/bin/env bash
# Regenerates the committed clouds in clouds/ from their seed (deterministic: the same
# seed gives the same bytes): a fused five-view scan of a generated office
# (office_small.ply) and one organised 320x240 view of it (office_view_*), each with a
# .scene.json of the generator's ground truth. Usage: scripts/make_clouds.sh [--seed S]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo run --release --quiet -- make-clouds clouds "$@"
