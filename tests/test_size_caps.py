"""Sizes are capped before they are allocated (issue 31, items 5 and 6), from Python: each
request past a core cap raises a ``ValueError`` subclass in one line naming the key, the value
and the cap, in a subprocess held to 2 GB of address space, where building what it asks for
would abort the interpreter."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import rlnn
from rlnn import _rlnn

LIMIT = 2_000_000_000


def _refusal_under_2gb(body: str) -> str:
    """Run ``body`` in a fresh interpreter with RLIMIT_AS at 2 GB; it must raise a ValueError,
    whose class and message the child prints. Returns ``"Class: message"``."""
    script = "\n".join(
        [
            "import resource",
            f"resource.setrlimit(resource.RLIMIT_AS, ({LIMIT}, {LIMIT}))",
            "import rlnn",
            "try:",
            textwrap.indent(body, "    "),
            "except ValueError as e:",
            "    print(f'{type(e).__name__}: {e}')",
            "else:",
            "    print('no error')",
        ]
    )
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"the interpreter died ({r.returncode}): {r.stderr[-2000:]}"
    line = r.stdout.strip()
    assert line != "no error" and "\n" not in line, line
    return line


def _crowd(path: Path, side: int, starts: int) -> Path:
    per_row = side // 2
    text = f'name = "crowd"\n[arena]\nwidth = {side}.0\nheight = {side}.0\n'
    for k in range(starts):
        text += f"[[starts]]\nx = {1 + 2 * (k % per_row)}.0\ny = {1 + 2 * (k // per_row)}.0\ntheta = 0.0\n"
    path.write_text(text)
    return path


@pytest.mark.parametrize("count", [10**11, 2**64 - 1])
def test_expand_sweep_of_a_huge_seed_count_raises_config_error_not_an_abort(count: int) -> None:
    line = _refusal_under_2gb(f'rlnn.expand_sweep({{"seeds": {count}}})')
    assert line.startswith("ConfigError: ") and "seeds" in line
    assert str(count) in line and str(_rlnn.MAX_SEEDS) in line


def test_compare_of_a_huge_seed_count_raises_argument_error_before_writing(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    line = _refusal_under_2gb(f"rlnn.compare(out={str(out)!r}, seeds=10**11, progress=False)")
    assert line.startswith("ArgumentError: ") and "seeds" in line
    assert "100000000000" in line and str(_rlnn.MAX_SEEDS) in line
    assert not out.exists()


def test_compare_of_an_endless_seed_iterable_is_refused_at_the_cap(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    line = _refusal_under_2gb(f"import itertools\nrlnn.compare(out={str(out)!r}, seeds=itertools.count(), progress=False)")
    assert line.startswith("ArgumentError: ") and str(_rlnn.MAX_SEEDS) in line
    assert not out.exists()


def test_ten_thousand_robots_in_a_200_m_arena_are_refused_by_the_env(tmp_path: Path) -> None:
    crowd = _crowd(tmp_path / "crowd.toml", 200, 10_000)
    line = _refusal_under_2gb(f"from rlnn.envs import MultiRobotEnv\nMultiRobotEnv(map={str(crowd)!r}, robots=10_000)")
    assert line.startswith("ConfigError: ") and "robots" in line and "10000" in line and "1000," in line


def test_a_hundred_robots_in_a_1000_m_arena_are_refused_by_train(tmp_path: Path) -> None:
    crowd = _crowd(tmp_path / "crowd.toml", 1000, 100)
    out = tmp_path / "run"
    line = _refusal_under_2gb(f"rlnn.train(map={str(crowd)!r}, robots=100, epochs=1, out={str(out)!r}, progress=False)")
    assert line.startswith("ConfigError: ") and "env.robots" in line and "100 robots" in line
    assert str(1 << 26) in line


def test_a_seed_count_at_the_cap_expands_to_that_many_trials() -> None:
    assert len(rlnn.expand_sweep({"seeds": _rlnn.MAX_SEEDS})) == _rlnn.MAX_SEEDS
