#!/usr/bin/env bash
# Every test: the Rust workspace (cargo test) and the Python package (pytest).
# On a fresh machine it first sets up .venv with the package built from this checkout.
set -euo pipefail
cd "$(dirname "$0")/.."

# The Rust tests build while dev-setup downloads and installs the Python side (pip waits on the
# network, cargo on the cores); the extension's build then waits for cargo's lock. The examples
# are compiled into the tests (tests/examples.rs), so their own binaries are not built.
#
# Everything builds in the `ci` profile (Cargo.toml): the Rust tests, the extension and the CLI that
# the Python tests drive then share one build of each dependency (crates/workspace-hack keeps their
# features equal).
export RLNN_CARGO_PROFILE=ci
rust_tests=(cargo test --profile ci --workspace --exclude rlnn-py --exclude workspace-hack --lib --bins --tests --quiet)
echo "== cargo test --profile ci --no-run (rlnn-core, rlnn-cli), in the background"
"${rust_tests[@]}" --no-run &
build=$!
bash scripts/dev-setup.sh
wait "$build"

echo "== cargo test"
"${rust_tests[@]}"

# Two workers: the Ray and mypy tests mostly wait, and the rest spread over the cores.
echo "== pytest"
.venv/bin/python -m pytest -q -n 2 --durations=15 tests
