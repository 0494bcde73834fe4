"""rlnn.Run holds every column of its run's metrics.csv and robots.csv by the same names and in
the same order: a goal task's episode columns, a curriculum's tier, and none of them for wander."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import rlnn

GOAL_COLUMNS = ["episodes", "successes", "success_rate", "timeouts", "collision_ends", "mean_steps_to_goal", "spl"]
GOAL = {"kind": "goal", "max_steps": 40, "goal": {"sample": True}, "start": {"sample": True}}


def read_table(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open() as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def assert_columns_are_the_files(columns: dict[str, npt.NDArray[Any]], path: Path) -> None:
    """Every column of the CSV file at ``path``, in its order, is the array of that name,
    value for value (the file prints each float in its shortest round-trip form, so parsing it
    in the array's own dtype gives the exact value back)."""
    header, rows = read_table(path)
    assert list(columns) == header
    for i, name in enumerate(header):
        column = columns[name]
        assert isinstance(column, np.ndarray), name
        assert len(column) == len(rows), name
        written = np.array([r[i] for r in rows], dtype=column.dtype)
        assert np.array_equal(column, written), name


def test_a_goal_runs_metrics_hold_its_episode_columns_as_the_csv_has_them(tmp_path: Path) -> None:
    config = {"epochs": 3, "steps_per_epoch": 150, "task": GOAL}
    run = rlnn.train(config, seed=2, out=tmp_path / "run", progress=False)
    assert list(run.metrics)[-7:] == GOAL_COLUMNS and "tier" not in run.metrics
    assert run.metrics["episodes"].dtype == np.int64 and run.metrics["spl"].dtype == np.float32
    # 150 steps of episodes of at most 40 end at least three of them each epoch.
    assert (run.metrics["episodes"] >= 3).all(), run.metrics["episodes"]
    ends = run.metrics["successes"] + run.metrics["timeouts"] + run.metrics["collision_ends"]
    assert np.array_equal(ends, run.metrics["episodes"])
    assert_columns_are_the_files(run.metrics, tmp_path / "run" / "metrics.csv")
    loaded = rlnn.Run.load(tmp_path / "run")
    assert list(loaded.metrics) == list(run.metrics)
    for name, column in run.metrics.items():
        assert np.array_equal(loaded.metrics[name], column), name


def test_a_wander_run_has_no_goal_columns_and_no_tier(tmp_path: Path) -> None:
    run = rlnn.train({"epochs": 2, "steps_per_epoch": 100}, seed=0, out=tmp_path / "run", progress=False)
    assert not set(GOAL_COLUMNS + ["tier"]) & set(run.metrics)
    assert_columns_are_the_files(run.metrics, tmp_path / "run" / "metrics.csv")
    assert not set(GOAL_COLUMNS) & set(rlnn.Run.load(tmp_path / "run").metrics)


def test_a_curriculum_runs_metrics_end_with_the_tier_each_epoch_trained_on(tmp_path: Path) -> None:
    # One suite room of each tier, and a curriculum that moves up after any epoch an episode
    # ended in: the tiers climb easy, medium, hard.
    config = {
        "epochs": 4,
        "steps_per_epoch": 120,
        "epoch_maps": ["nav-004", "nav-001", "nav-000"],
        "task": {**GOAL, "curriculum": "tiers", "tiers": {"window": 1, "threshold": 0.0}},
    }
    run = rlnn.train(config, seed=1, out=tmp_path / "run", progress=False)
    tier = run.metrics["tier"]
    assert list(run.metrics)[-1] == "tier" and list(run.metrics)[-8:-1] == GOAL_COLUMNS
    assert tier.dtype.kind == "U" and list(tier) == ["easy", "medium", "hard", "hard"]
    assert_columns_are_the_files(run.metrics, tmp_path / "run" / "metrics.csv")
    assert list(rlnn.Run.load(tmp_path / "run").metrics["tier"]) == list(tier)


def test_each_robot_of_a_goal_run_has_its_own_episode_columns_as_robots_csv_has_them(tmp_path: Path) -> None:
    config = {"map": "nav-000", "epochs": 2, "steps_per_epoch": 100, "env": {"robots": 3}, "task": GOAL}
    run = rlnn.train(config, seed=4, out=tmp_path / "run", progress=False)
    assert run.robots is not None and list(run.robots)[-7:] == GOAL_COLUMNS
    assert_columns_are_the_files(run.robots, tmp_path / "run" / "robots.csv")
    assert_columns_are_the_files(run.metrics, tmp_path / "run" / "metrics.csv")
    # The epoch's row sums its robots' episodes.
    for k, epoch in enumerate(run.metrics["epoch"]):
        mine = run.robots["epoch"] == epoch
        assert run.robots["episodes"][mine].sum() == run.metrics["episodes"][k]
    loaded = rlnn.Run.load(tmp_path / "run").robots
    assert loaded is not None and list(loaded) == list(run.robots)
