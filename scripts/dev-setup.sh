#!/usr/bin/env bash
# Set up the Python side for development: .venv with maturin and the test extra, and the rlnn
# package built from this checkout (`maturin develop --profile release -E test`). Idempotent: when
# .venv exists, its tools are installed and the built extension is newer than every Rust and
# pyproject source and was built in the same profile, it only checks and returns.
#
#   scripts/dev-setup.sh                          set up or refresh
#   FORCE=1 scripts/dev-setup.sh                  rebuild the extension whatever its age
#   RLNN_CARGO_PROFILE=ci scripts/dev-setup.sh    build it in another Cargo profile (test.sh does)
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
VENV=.venv
if [ ! -x "$VENV/bin/python" ]; then
    echo "== creating $VENV ($("$PYTHON" --version))"
    "$PYTHON" -m venv "$VENV"
fi
py="$VENV/bin/python"

# Build tools and test dependencies: install only what is missing (pip is slow even when
# everything is there).
need=()
"$py" -c 'import maturin' 2>/dev/null || need+=("maturin>=1.9.4,<2")
"$py" -c 'import pytest, xdist, hypothesis, mypy, pandas, numpy, gymnasium, matplotlib, scipy, pettingzoo, onnxruntime, tensorboard' 2>/dev/null || need+=(pytest pytest-xdist hypothesis mypy pandas numpy "gymnasium>=1.0" matplotlib scipy "pettingzoo>=1.24" onnxruntime tensorboard)
if [ ${#need[@]} -gt 0 ]; then
    echo "== installing ${need[*]}"
    "$py" -m pip install --quiet --upgrade pip
    "$py" -m pip install --quiet "${need[@]}"
fi

# Ray Tune, for sweeps on Ray (the rlnn[ray] extra) and their tests. Optional: where it cannot
# be installed (no wheel for this Python or platform), those tests skip.
if ! "$py" -c 'import ray.tune' 2>/dev/null; then
    echo "== installing ray[tune] (the rlnn[ray] extra)"
    "$py" -m pip install --quiet "ray[tune]>=2.9" || echo "== ray[tune] did not install; the Ray sweep tests will skip"
fi

# The extension: rebuilt when any Rust source, Cargo manifest or pyproject.toml is newer, or when
# it was built in another profile (the stamp file records which).
profile="${RLNN_CARGO_PROFILE:-release}"
# The extension is built for CPython's stable ABI (_rlnn.abi3.so). A per-version build left by an
# older checkout (_rlnn.cpython-3XX-*.so) would be imported first, so it goes.
rm -f python/rlnn/_rlnn.cpython-*.so
stamp="$VENV/.rlnn-cargo-profile"
ext=$(ls python/rlnn/_rlnn*.so 2>/dev/null | head -n 1 || true)
stale=1
if [ -n "$ext" ] && [ -z "${FORCE:-}" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$profile" ] \
    && "$py" -c 'import rlnn' 2>/dev/null; then
    newer=$(find crates maps Cargo.toml Cargo.lock pyproject.toml -newer "$ext" \( -name '*.rs' -o -name '*.toml' -o -name 'Cargo.lock' \) -print -quit)
    [ -z "$newer" ] && stale=0
fi
if [ "$stale" = 1 ]; then
    echo "== maturin develop --profile $profile -E test"
    uv_flag=()
    command -v uv >/dev/null 2>&1 && uv_flag=(--uv)
    # maturin develop needs the venv active (or VIRTUAL_ENV set) to know where to install.
    VIRTUAL_ENV="$PWD/$VENV" PATH="$PWD/$VENV/bin:$PATH" \
        "$VENV/bin/maturin" develop --profile "$profile" -E test "${uv_flag[@]}"
    echo "$profile" > "$stamp"
else
    echo "== rlnn is built ($profile) and up to date ($ext)"
fi
