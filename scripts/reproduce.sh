#!/usr/bin/env bash
# The main job: reproduce the paper's Figures 7 and 8 (RLNN vs tabular Q-learning on the
# built-in `paper` map, 500 epochs x 1000 steps, 20 report seeds) into results/paper/.
# On a fresh machine it first sets up .venv with the package built from this checkout.
# Extra arguments go to `python -m rlnn.experiments.paper` (e.g. --seeds 2 --epochs 100).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/dev-setup.sh
.venv/bin/python -m rlnn.experiments.paper "$@"
