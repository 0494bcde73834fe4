"""The benchmark suite still runs: `bench/run.py --quick` end to end, timing asserted nowhere.

The benches measure the `rlnn` CLI of this checkout, as the other tests find it (`cli_binary`:
the build in the profile RLNN_CARGO_PROFILE names, `ci` under scripts/test.sh), passed with
`--rlnn`, so that they run wherever the suite does."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from test_train import cli_binary

ROOT = Path(__file__).resolve().parent.parent


def bench(script: str, *args: str, timeout: float = 120, rlnn: bool = True) -> subprocess.CompletedProcess[str]:
    """``bench/<script>`` run with ``args`` (and, with ``rlnn``, ``--rlnn`` naming the suite's own
    build rather than a release build made, or found stale, from inside the tests)."""
    command = [sys.executable, str(ROOT / "bench" / script), *args]
    if rlnn:
        command += ["--rlnn", str(cli_binary())]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


def test_bench_quick_writes_the_table(tmp_path: Path) -> None:
    out = tmp_path / "BENCHMARKS.md"
    r = bench("run.py", "--quick", "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    text = out.read_text()
    assert "<!-- bench:peers:start -->" in text and "<!-- bench:peers:end -->" in text
    assert "| system | env steps/s | x NumPy env | how |" in text
    for system in ("rlnn bench env", "rlnn.Env.step", "256 worlds", "disable_env_checker", "NumPy env", "rlnn train", "180-beam 5 m LiDAR"):
        assert system in text, system
    assert "| system | env steps/s |" in r.stdout
    # Every speed README quotes, each beside its peer, and the one-ray comparison's section.
    figures = r.stdout.split("README figures, this run:")[1]
    for figure in ("criterion", "`rlnn bench env`", "`rlnn.Env.step`", "64 worlds", "the paper run", "one ray per sensor", "180-beam 5 m LiDAR"):
        assert figure in figures, figure
    assert "x the NumPy env" in figures and "x the lean NumPy env" in figures, figures
    assert text.count("<!-- bench:lean:start -->") == 1
    for fig in ("step_vs_obstacles", "train_vs_hidden", "train_vs_batch", "time_vs_epochs"):
        assert (tmp_path / "figures" / f"bench_{fig}.png").stat().st_size > 0


def _has_sb3() -> bool:
    import importlib.util

    return all(importlib.util.find_spec(m) is not None for m in ("torch", "stable_baselines3"))


def test_learning_comparison_quick(tmp_path: Path) -> None:
    out = tmp_path / "BENCHMARKS.md"
    out.write_text("# Benchmarks\n\nkept as it was\n")
    r = bench("learning.py", "--quick", "--out", str(out), timeout=300, rlnn=False)
    assert r.returncode == 0, r.stderr[-2000:]
    text = out.read_text()
    if not _has_sb3():
        assert "not installed" in r.stdout
        assert text == "# Benchmarks\n\nkept as it was\n"
        return
    assert text.startswith("# Benchmarks\n\nkept as it was\n")
    assert text.count("<!-- bench:learning:start -->") == 1 and "<!-- bench:learning:end -->" in text
    for learner in ("RLNN (`rlnn train`, defaults)", "SB3 DQN, epsilon-greedy", "SB3 DQN, rlnn's Boltzmann rule"):
        assert f"| {learner} |" in text, learner
    assert (tmp_path / "figures" / "bench_learning_seeds.png").stat().st_size > 0


def test_learning_comparison_refuses_partial_epochs() -> None:
    r = bench("learning.py", "--steps", "1500", timeout=60, rlnn=False)
    assert r.returncode == 2
    assert "multiple of 1000" in r.stderr


def test_lean_numpy_env_agrees_with_rlnn_and_writes_its_section(tmp_path: Path) -> None:
    out = tmp_path / "BENCHMARKS.md"
    out.write_text("# Benchmarks\n\nkept as it was\n")
    r = bench("lean_numpy_env.py", "--steps", "200", "--repeats", "1", "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    text = out.read_text()
    assert text.startswith("# Benchmarks\n\nkept as it was\n")
    assert text.count("<!-- bench:lean:start -->") == 1 and "<!-- bench:lean:end -->" in text
    # The peer is only a fair one if it steps the same scene: readings within f32 error, and
    # not one collision where rlnn has none or the other way round.
    assert "and they disagree on 0 of its" in text, text
    worst = float(text.split("differ by at most ")[1].split(" ")[0])
    assert worst < 1e-3
    # Run again: the section is replaced, not appended.
    assert bench("lean_numpy_env.py", "--steps", "200", "--repeats", "1", "--out", str(out)).returncode == 0
    assert out.read_text().count("<!-- bench:lean:start -->") == 1


def test_grid_step_benchmark_quick() -> None:
    """bench/grid_step.py on small office grids: a row per size, each a valid map that steps."""
    r = bench("grid_step.py", "--sizes", "100", "300", "--steps", "2000")
    assert r.returncode == 0, r.stderr
    rows = [line for line in r.stdout.splitlines() if line.startswith("| office")]
    assert len(rows) == 2 and "100 x 100" in rows[0] and "300 x 300" in rows[1], r.stdout


def test_mover_step_benchmark_quick() -> None:
    """bench/mover_step.py on small worlds: a row per mover count and one for the warehouse."""
    r = bench("mover_step.py", "--movers", "0", "12", "--steps", "2000")
    assert r.returncode == 0, r.stderr
    rows = [line for line in r.stdout.splitlines() if line.startswith("| lattice") or line.startswith("| `warehouse`")]
    assert len(rows) == 3 and "12 movers" in rows[1], r.stdout
