#!/usr/bin/env bash
# Every test: the Rust workspace (cargo test) and the Python package (pytest).
# On a fresh machine it first sets up .venv with the package built from this checkout.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/dev-setup.sh

echo "== cargo test (workspace default members: rlnn-core, rlnn-cli)"
cargo test --workspace --exclude rlnn-py --quiet

# Two workers: the Ray and mypy tests mostly wait, and the rest spread over the cores.
echo "== pytest"
.venv/bin/python -m pytest -q -n 2 tests
