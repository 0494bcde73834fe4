#!/usr/bin/env bash
# Every test: the Rust workspace (cargo test) and the Python package (pytest).
# On a fresh machine it first sets up .venv with the package built from this checkout.
set -euo pipefail
cd "$(dirname "$0")/.."

# The Rust tests build while dev-setup downloads and installs the Python side (pip waits on the
# network, cargo on the cores); the extension's build then waits for cargo's lock. The examples
# are compiled into the tests (tests/examples.rs), so their own binaries are not built.
rust_tests=(cargo test --workspace --exclude rlnn-py --lib --bins --tests --quiet)
echo "== cargo test --no-run (workspace default members: rlnn-core, rlnn-cli), in the background"
"${rust_tests[@]}" --no-run &
build=$!
bash scripts/dev-setup.sh
wait "$build"

echo "== cargo test"
"${rust_tests[@]}"

# Two workers: the Ray and mypy tests mostly wait, and the rest spread over the cores.
echo "== pytest"
.venv/bin/python -m pytest -q -n 2 tests
