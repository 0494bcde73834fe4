#!/usr/bin/env bash
# Every test: the Rust workspace (cargo test), the Python package (pytest) and the documentation
# site (mkdocs build --strict, so that a broken reference or link fails). On a fresh machine it
# first sets up .venv with the package built from this checkout, and at the end says how long
# each part took.
set -euo pipefail
cd "$(dirname "$0")/.."
# A fresh venv holds no bytecode (uv does not compile it) and some machines set
# PYTHONDONTWRITEBYTECODE, so that every process would compile each module it imports afresh
# (ray.tune alone takes seconds, which starved the Ray cluster tests' node workers): let the
# first import write the cache.
unset PYTHONDONTWRITEBYTECODE

# The Rust tests build while dev-setup installs the Python side (the installs wait on the
# network, cargo on the cores); the extension's build then waits for cargo's lock. The examples
# are compiled into the tests (tests/examples.rs), so their own binaries are not built.
#
# Everything builds in the `ci` profile (Cargo.toml): the Rust tests, the extension and the CLI that
# the Python tests drive then share one build of each dependency (crates/workspace-hack keeps their
# features equal), and so does scripts/reproduce.sh's build, which this one reuses.
export RLNN_CARGO_PROFILE=ci
timings=$(mktemp)
trap 'rm -f "$timings"' EXIT
since() { awk -v a="$1" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }'; }
start=$EPOCHREALTIME
rust_tests=(cargo test --profile ci --workspace --exclude rlnn-py --exclude workspace-hack --lib --bins --tests --quiet)
echo "== cargo test --profile ci --no-run (rlnn-core, rlnn-cli), in the background"
"${rust_tests[@]}" --no-run &
build=$!
RLNN_TIMINGS="$timings" bash scripts/dev-setup.sh
wait "$build"
built=$(since "$start")

tests=$EPOCHREALTIME
echo "== cargo test"
"${rust_tests[@]}"

# Two workers: the Ray and mypy tests mostly wait, and the rest spread over the cores.
echo "== pytest"
.venv/bin/python -m pytest -q -n 2 --durations=15 tests
tests=$(since "$tests")

# The CLI page is made from the binary the tests built (scripts/docs_hooks.py).
docs=$EPOCHREALTIME
echo "== mkdocs build --strict"
NO_MKDOCS_2_WARNING=1 .venv/bin/mkdocs build --strict --quiet
docs=$(since "$docs")

awk -v built="$built" -v tests="$tests" -v docs="$docs" '{ t[$1] = $2 } END {
    printf "== took %.0f s: setup %.0f s, build %.0f s (with cargo building from the start, beside setup), tests %.0f s, docs %.0f s\n",
        built + tests + docs, t["setup"], built - t["setup"], tests, docs }' "$timings" >&2
