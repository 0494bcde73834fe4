"""crates/workspace-hack keeps the features of shared dependencies equal across CI's three builds.

scripts/test.sh builds the Rust tests, the extension and the CLI in one profile so that they share
one build of each dependency; cargo shares a crate only when every build asks it for the same
features. When a new dependency turns on a feature that one build asks for and another does not,
this test names the crate and the feature to add to crates/workspace-hack/Cargo.toml.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# The three builds, as cargo tree selections: the tests' (with dev-dependencies), the extension's
# (with the feature maturin turns on, and rlnn-core's clap feature, as scripts/dev-setup.sh builds
# it for test.sh) and the CLI's.
EXTENSION = ["-p", "rlnn-py", "--features", "pyo3/extension-module", "--edges", "normal,build"]
BUILDS = {
    "cargo test": ["-p", "rlnn-core", "-p", "rlnn-cli", "--edges", "normal,build,dev"],
    "maturin develop": [*EXTENSION, "--features", "rlnn-core/clap"],
    "cargo build -p rlnn-cli": ["-p", "rlnn-cli", "--edges", "normal,build"],
}
LINE = re.compile(r"^(\S+) (v\S+)(?: \([^)]*\))? \[([^\]]*)\]")


def features(selection: list[str]) -> dict[tuple[str, str], frozenset[str]]:
    proc = subprocess.run(
        ["cargo", "tree", "--offline", "--prefix", "none", "--format", "{p} [{f}]", *selection],
        cwd=REPO, capture_output=True, text=True,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    found: dict[tuple[str, str], frozenset[str]] = {}
    for line in proc.stdout.splitlines():
        m = LINE.match(line)
        if m:
            found[(m[1], m[2])] = frozenset(f for f in m[3].split(",") if f)
    return found


@pytest.mark.skipif(shutil.which("cargo") is None, reason="needs cargo")
def test_the_three_builds_ask_shared_crates_for_the_same_features() -> None:
    builds = {name: features(selection) for name, selection in BUILDS.items()}
    assert all(len(b) > 50 for b in builds.values()), {k: len(v) for k, v in builds.items()}
    tests = builds.pop("cargo test")
    differences = [
        f"{name} {version}: `cargo test` asks for {sorted(tests[(name, version)] - other[(name, version)])}, "
        f"`{build}` for {sorted(other[(name, version)] - tests[(name, version)])}"
        for build, other in builds.items()
        for name, version in sorted(tests.keys() & other.keys())
        if tests[(name, version)] != other[(name, version)]
    ]
    assert not differences, "add these features to crates/workspace-hack/Cargo.toml:\n" + "\n".join(differences)


@pytest.mark.skipif(shutil.which("cargo") is None, reason="needs cargo")
def test_the_main_jobs_build_has_no_clap_and_shares_every_dependency_with_the_tests() -> None:
    # scripts/dev-setup.sh --main builds the extension without rlnn-core's clap feature: only
    # rlnn-core itself (rebuilt by test.sh anyway, with debug assertions) may differ.
    main = features(EXTENSION)
    tests = features(BUILDS["cargo test"])
    assert len(main) > 50, len(main)
    assert not [name for name, _ in main if name.startswith("clap")]
    differences = [
        f"{name} {version}: {sorted(main[(name, version)] ^ tests[(name, version)])}"
        for name, version in sorted(main.keys() & tests.keys())
        if name != "rlnn-core" and main[(name, version)] != tests[(name, version)]
    ]
    assert not differences, differences
