"""rlnn.compare: both learners over seeds on the core's sweep engine, each run the same as
rlnn.train's, one compare.csv, progress from every run, a rerun keeping finished runs, bad
arguments refused before anything is written, the removed ``lanes`` warned about; and the sweep
options from one table each (the core's for both backends, rlnn._ray's for Ray)."""

from __future__ import annotations

import csv
import inspect
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rlnn
from conftest import interrupt_after_first_report
from rlnn import _ray, _rlnn

BUDGET: dict[str, Any] = {"epochs": 3, "steps_per_epoch": 100}


def test_each_run_is_the_run_rlnn_train_gives(tmp_path: Path) -> None:
    seen: list[tuple[str, str, int, int]] = []

    def progress(r: dict[str, Any]) -> None:
        seen.append((r["trial"], r["algo"], r["seed"], r["epoch"]))

    runs = rlnn.compare(out=tmp_path / "cmp", seeds=[0, 1], progress=progress, workers=2, **BUDGET)
    assert [(r.config["algo"], r.config["seed"]) for r in runs] == [("rlnn", 0), ("rlnn", 1), ("tabular", 0), ("tabular", 1)]
    assert sorted(seen) == sorted((f"{a}-seed{s}", a, s, e) for a in ("rlnn", "tabular") for s in (0, 1) for e in (1, 2, 3))
    alone = rlnn.train(algo="tabular", seed=1, out=tmp_path / "alone", progress=False, **BUDGET)
    mine = runs[3]
    assert mine.dir == tmp_path / "cmp" / "tabular-seed1"
    assert mine.config == alone.config and mine.summary.keys() == alone.summary.keys()
    for column, values in alone.metrics.items():
        assert mine.metrics[column].dtype == values.dtype
        np.testing.assert_array_equal(mine.metrics[column], values)
    assert mine.wall_seconds.shape == (3,) and mine.wall_seconds.dtype == np.float64
    for name in ("metrics.csv", "model.safetensors", "trajectories.csv", "config.toml"):
        assert (tmp_path / "cmp" / "tabular-seed1" / name).read_bytes() == (tmp_path / "alone" / name).read_bytes(), name
    with open(tmp_path / "cmp" / "compare.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 * 3
    assert [int(r["collisions"]) for r in rows[9:]] == list(alone.metrics["collisions"])


def test_a_rerun_keeps_finished_runs_and_overwrite_trains_again(tmp_path: Path) -> None:
    first = rlnn.compare(out=tmp_path, algos=["tabular"], seeds=1, progress=False, **BUDGET)
    stamp = (tmp_path / "tabular-seed0" / "summary.json").stat().st_mtime_ns
    epochs: list[int] = []
    again = rlnn.compare(out=tmp_path, algos=["tabular"], seeds=1, progress=lambda r: epochs.append(r["epoch"]), **BUDGET)
    assert epochs == [] and (tmp_path / "tabular-seed0" / "summary.json").stat().st_mtime_ns == stamp
    np.testing.assert_array_equal(again[0].metrics["reward"], first[0].metrics["reward"])
    fresh = rlnn.compare(out=tmp_path, algos=["tabular"], seeds=1, overwrite=True, progress=lambda r: epochs.append(r["epoch"]), **BUDGET)
    assert epochs == [1, 2, 3]
    np.testing.assert_array_equal(fresh[0].metrics["reward"], first[0].metrics["reward"])
    with pytest.raises(rlnn.ArgumentError, match="tabular-seed0 already holds a run of another config"):
        rlnn.compare(out=tmp_path, algos=["tabular"], seeds=1, epochs=4, steps_per_epoch=100, progress=False)


def test_a_raising_callback_stops_every_run_and_propagates(tmp_path: Path) -> None:
    def fail(r: dict[str, Any]) -> None:
        raise RuntimeError(f"stop at {r['trial']}")

    with pytest.raises(RuntimeError, match="stop at"):
        rlnn.compare(out=tmp_path, seeds=2, progress=fail, **BUDGET)
    assert not (tmp_path / "compare.csv").read_text().strip().count("\n")


@pytest.mark.parametrize(
    ("kwargs", "error", "needle"),
    [
        ({"seeds": 0}, rlnn.ArgumentError, "seeds"),
        ({"seeds": [1, -1]}, rlnn.ArgumentError, "seeds must hold ints >= 0"),
        ({"seeds": [2, 2]}, rlnn.ArgumentError, "seeds list 2 twice"),
        ({"algos": ["dqn"]}, rlnn.ArgumentError, "algos"),
        ({"algos": []}, rlnn.ArgumentError, "at least one of algos"),
        ({"workers": 0}, rlnn.ArgumentError, "workers"),
        ({"epochs": 0}, rlnn.ConfigError, "epochs"),
        ({"map": "nowhere"}, rlnn.MapError, "nowhere"),
    ],
)
def test_bad_arguments_are_refused_before_anything_is_written(tmp_path: Path, kwargs: dict[str, Any], error: type, needle: str) -> None:
    args = {**BUDGET, "seeds": 1, **kwargs}
    with pytest.raises(error, match=needle):
        rlnn.compare(out=tmp_path / "never", progress=False, **args)
    assert not (tmp_path / "never").exists()


def test_lanes_is_accepted_with_one_warning_and_every_run_trains_alone(tmp_path: Path) -> None:
    plain = rlnn.compare(out=tmp_path / "plain", seeds=2, progress=False, **BUDGET)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        runs = rlnn.compare(out=tmp_path / "lanes", seeds=2, lanes=4, progress=False, **BUDGET)
    assert [str(w.message) for w in caught] == [_rlnn.LANES_REMOVED]
    assert caught[0].category is UserWarning and caught[0].filename == __file__
    for mine, theirs in zip(runs, plain, strict=True):
        for name in ("metrics.csv", "model.safetensors"):
            assert (mine.dir / name).read_bytes() == (theirs.dir / name).read_bytes(), (mine.dir, name)
    assert (tmp_path / "lanes" / "compare.csv").read_bytes() == (tmp_path / "plain" / "compare.csv").read_bytes()


def test_the_sweep_options_come_from_one_table_each() -> None:
    shared = [o["flag"] for o in _rlnn.SWEEP_OPTIONS]
    assert shared == ["workers", "tensorboard", "max-trials"]
    ray_flags = [o.flag for o in _ray.RAY_OPTIONS]
    assert ray_flags == ["address", "scheduler", "metric", "mode", "storage", "report-every"]
    assert not set(shared) & set(ray_flags)
    # rlnn.sweep takes each as a keyword, and `python -m rlnn sweep` as a flag.
    keywords = set(inspect.signature(rlnn.sweep).parameters)
    assert {o["keyword"] for o in _rlnn.SWEEP_OPTIONS} | {o.keyword for o in _ray.RAY_OPTIONS} <= keywords
    help_text = subprocess.run([sys.executable, "-m", "rlnn", "sweep", "--help"], capture_output=True, text=True, timeout=60).stdout
    for flag in shared + ray_flags:
        assert f"--{flag}" in help_text, flag
    for option in _ray.RAY_OPTIONS:
        assert " ".join(option.help.split()[:4]) in " ".join(help_text.split()), option.flag
        for word in option.choices:
            assert word in help_text
        if option.requires is not None:
            assert option.requires in ray_flags
    assert "--lanes" not in help_text, "the removed flag is accepted but not offered"
    proc = subprocess.run([sys.executable, "-m", "rlnn", "sweep", "s.toml", "--out", "o", "--mode", "min"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "--mode needs --scheduler" in proc.stderr, proc.stderr
    proc = subprocess.run([sys.executable, "-m", "rlnn", "sweep", "s.toml", "--out", "o", "--nope"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "--nope" in proc.stderr, proc.stderr


def test_sweep_reads_the_table_columns_and_tune_reads_its_metrics_from_the_core() -> None:
    from rlnn import sweeps

    assert sweeps.FIXED_COLUMNS is _rlnn.SWEEP_COLUMNS
    assert sweeps.TABLE_METRICS is _rlnn.TABLE_METRICS
    assert set(sweeps.FIGURE_METRICS) <= set(_rlnn.TABLE_METRICS)
    assert _rlnn.SWEEP_COLUMNS == ["trial", "name", "status", "algo", "map", "seed"]
    source = (Path(sweeps.__file__).parent / "_tune.py").read_text()
    assert "REPORTED: list[str] = _rlnn.TUNE_METRICS" in source
    for name in ("FIXED_COLUMNS", "TABLE_METRICS", "REPORTED"):
        assert f"{name} = [" not in source + Path(sweeps.__file__).read_text(), name


def test_ctrl_c_stops_every_run_at_an_epoch_boundary_after_its_checkpoint(tmp_path: Path) -> None:
    """A real SIGINT to a process comparing with the runs on the core's threads."""
    out = tmp_path / "cmp"
    call = f"rlnn.compare(out={str(out)!r}, algos=['tabular'], seeds=2, workers=2, epochs=100000, steps_per_epoch=200, checkpoint_every=0, progress=report)"
    first, rest = interrupt_after_first_report('r["trial"], r["epoch"]', call, "comparison")
    assert first.split()[1] == "1"  # an epoch was done: training was under way
    assert "interrupted: comparison interrupted with 2 of 2 runs unfinished" in rest, rest
    for seed in (0, 1):
        run = out / f"tabular-seed{seed}"
        assert (run / "checkpoint.bin").exists() and not (run / "summary.json").exists()
        assert len((run / "metrics.csv").read_text().splitlines()) >= 2
