#!/usr/bin/env bash
# Set up the Python side: .venv with the rlnn package built from this checkout (maturin develop).
# Idempotent: when .venv exists, its packages are installed and the built extension is newer than
# every Rust and pyproject source and was built the same way, it only checks and returns.
#
#   scripts/dev-setup.sh                          everything for development and test.sh: the
#                                                 package's dependencies, the test, multi and
#                                                 docs extras, ray[tune]; rlnn's crates built
#                                                 with debug assertions, as the tests are
#   scripts/dev-setup.sh --main                   only what the main job needs (reproduce.sh),
#                                                 built without them (they slow training)
#   FORCE=1 scripts/dev-setup.sh                  rebuild the extension whatever its age
#   RLNN_CARGO_PROFILE=release scripts/...        build in another Cargo profile (default: ci,
#                                                 whose dependencies both builds share: Cargo.toml)
#   RLNN_TIMINGS=FILE scripts/dev-setup.sh        append "setup SECONDS" and "build SECONDS" to FILE
#
# Installs go through uv (pip puts it into the venv first), which takes seconds where pip takes
# about a minute for the main job's packages; where uv cannot be installed, pip does them.
set -euo pipefail
cd "$(dirname "$0")/.."

mode=all
case "${1:-}" in
    "") ;;
    --main) mode=main ;;
    *) echo "usage: scripts/dev-setup.sh [--main]" >&2; exit 2 ;;
esac

start=$EPOCHREALTIME
PYTHON="${PYTHON:-python3}"
VENV=.venv
if [ ! -x "$VENV/bin/python" ]; then
    echo "== creating $VENV ($("$PYTHON" --version))"
    "$PYTHON" -m venv "$VENV"
fi
py="$VENV/bin/python"

if [ ! -x "$VENV/bin/uv" ]; then
    "$py" -m pip install --quiet uv 2>/dev/null || echo "== uv did not install; installing with pip"
fi
install() {
    if [ -x "$VENV/bin/uv" ]; then
        "$VENV/bin/uv" pip install --quiet --python "$py" "$@"
    else
        "$py" -m pip install --quiet "$@"
    fi
}

# The requirements of the package and of the extras named, read from pyproject.toml so that the
# lists live in one place.
requirements() {
    "$py" - "$@" <<'EOF'
import sys
import tomllib

project = tomllib.load(open("pyproject.toml", "rb"))["project"]
extras = project["optional-dependencies"]
print("\n".join(project["dependencies"] + [r for e in sys.argv[1:] for r in extras[e]]))
EOF
}

# The main job imports numpy, gymnasium, matplotlib and scipy (the package's dependencies);
# maturin builds it. The test extra, pettingzoo (multi) and the docs tools are for test.sh.
if [ "$mode" = main ]; then
    mapfile -t need < <(requirements)
    check='import maturin, numpy, gymnasium, matplotlib, scipy'
else
    mapfile -t need < <(requirements test multi docs)
    check='import maturin, numpy, gymnasium, matplotlib, scipy, pytest, xdist, hypothesis, mypy, pandas, pettingzoo, onnxruntime, tensorboard, mkdocs, material, mkdocstrings_handlers.python'
fi
need+=("maturin>=1.9.4,<2")
# pip is slow even when everything is there, so it runs only when an import fails; uv checks
# in milliseconds, so it always runs (and catches a version that no longer fits).
missing=0
"$py" -c "$check" 2>/dev/null || missing=1
if [ "$missing" = 1 ]; then echo "== installing ${need[*]}"; fi
if [ -x "$VENV/bin/uv" ]; then
    install "${need[@]}"
elif [ "$missing" = 1 ]; then
    "$py" -m pip install --quiet --upgrade pip
    install "${need[@]}"
fi

# Ray Tune, for sweeps on Ray (the rlnn[ray] extra) and their tests. Optional: where it cannot
# be installed (no wheel for this Python or platform), those tests skip.
if [ "$mode" = all ] && ! "$py" -c 'import ray.tune' 2>/dev/null; then
    echo "== installing ray[tune] (the rlnn[ray] extra)"
    mapfile -t ray < <(requirements ray)
    install "${ray[@]}" || echo "== ray[tune] did not install; the Ray sweep tests will skip"
fi
setup_done=$EPOCHREALTIME

# The extension: rebuilt when any Rust source, Cargo manifest or pyproject.toml is newer, or when
# it was built another way (the stamp file records how).
profile="${RLNN_CARGO_PROFILE:-ci}"
settings=()
features=()
if [ "$mode" = main ]; then
    # The profile's settings for rlnn's own crates, from the environment; the dependencies keep
    # theirs (Cargo.toml), so test.sh reuses their build. No line tables either: the job never
    # reads them, and they change no instruction.
    var="CARGO_PROFILE_$(echo "$profile" | tr 'a-z-' 'A-Z_')"
    settings=("${var}_DEBUG_ASSERTIONS=false" "${var}_OVERFLOW_CHECKS=false" "${var}_DEBUG=false")
    build="$profile, without debug assertions"
else
    # The CLI's clap derives on rlnn-core's config enums: the main job has no use for them (nor
    # for clap's build), but test.sh's extension shares its rlnn-core with the CLI it tests.
    features=(--features rlnn-core/clap)
    build="$profile"
fi
# The extension is built for CPython's stable ABI (_rlnn.abi3.so). A per-version build left by an
# older checkout (_rlnn.cpython-3XX-*.so) would be imported first, so it goes.
rm -f python/rlnn/_rlnn.cpython-*.so
stamp="$VENV/.rlnn-cargo-profile"
ext=$(ls python/rlnn/_rlnn*.so 2>/dev/null | head -n 1 || true)
stale=1
if [ -n "$ext" ] && [ -z "${FORCE:-}" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$build" ] \
    && "$py" -c 'import rlnn' 2>/dev/null; then
    newer=$(find crates maps Cargo.toml Cargo.lock pyproject.toml -newer "$ext" \( -name '*.rs' -o -name '*.toml' -o -name 'Cargo.lock' \) -print -quit)
    [ -z "$newer" ] && stale=0
fi
if [ "$stale" = 1 ]; then
    echo "== maturin develop --profile $profile ($build)"
    uv_flag=()
    [ -x "$VENV/bin/uv" ] && uv_flag=(--uv)
    # maturin develop needs the venv active (or VIRTUAL_ENV set) to know where to install.
    env "${settings[@]}" VIRTUAL_ENV="$PWD/$VENV" PATH="$PWD/$VENV/bin:$PATH" \
        "$VENV/bin/maturin" develop --profile "$profile" "${features[@]}" "${uv_flag[@]}"
    echo "$build" > "$stamp"
else
    echo "== rlnn is built ($build) and up to date ($ext)"
fi

if [ -n "${RLNN_TIMINGS:-}" ]; then
    awk -v a="$start" -v b="$setup_done" -v c="$EPOCHREALTIME" \
        'BEGIN { printf "setup %.1f\nbuild %.1f\n", b - a, c - b }' >> "$RLNN_TIMINGS"
fi
