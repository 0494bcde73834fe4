#!/usr/bin/env bash
# The main job: reproduce the paper's Figures 7 and 8 (RLNN vs tabular Q-learning on the
# built-in `paper` map, 500 epochs x 1000 steps, 20 report seeds) into results/paper/.
# On a fresh machine it first sets up .venv with only what the job needs and the package built
# from this checkout (scripts/dev-setup.sh --main), and at the end says how long each part took.
# Extra arguments go to `python -m rlnn.experiments.paper` (e.g. --seeds 2 --epochs 100).
set -euo pipefail
cd "$(dirname "$0")/.."
# A fresh venv holds no bytecode (uv does not compile it) and some machines set
# PYTHONDONTWRITEBYTECODE, so that every process would compile each module it imports afresh
# (ray.tune alone takes seconds, which starved the Ray cluster tests' node workers): let the
# first import write the cache.
unset PYTHONDONTWRITEBYTECODE

timings=$(mktemp)
trap 'rm -f "$timings"' EXIT
RLNN_TIMINGS="$timings" bash scripts/dev-setup.sh --main
start=$EPOCHREALTIME
.venv/bin/python -m rlnn.experiments.paper "$@"
echo "job $(awk -v a="$start" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }')" >> "$timings"
awk '{ t[$1] = $2; total += $2 } END {
    printf "== took %.0f s: setup %.0f s, build %.0f s, job %.0f s\n", total, t["setup"], t["build"], t["job"] }' "$timings" >&2
