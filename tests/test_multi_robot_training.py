"""rlnn.train(robots=N): several robots learning in one world, bit-identical to `rlnn train --robots N`."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

import rlnn
from test_train import cli_binary

SETTINGS = dict(map="swarm", epochs=2, steps_per_epoch=80, seed=5)


@pytest.mark.parametrize("learners", ["shared", "independent"])
def test_bit_identical_to_the_cli(tmp_path: Path, learners: str) -> None:
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    subprocess.run(
        [str(cli_binary()), "train", "--map", "swarm", "--robots", "3", "--learners", learners,
         "--epochs", "2", "--steps-per-epoch", "80", "--seed", "5", "--out", str(cli_out), "--quiet"],
        check=True,
        cwd=tmp_path,
    )
    run = rlnn.train(robots=3, learners=learners, out=py_out, progress=False, **SETTINGS)  # type: ignore[arg-type]
    for name in ("metrics.csv", "robots.csv", "trajectories.csv", "model.safetensors", "config.toml"):
        assert (cli_out / name).read_bytes() == (py_out / name).read_bytes(), (
            f"{name} differs between the CLI and rlnn.train; if rlnn-core changed since the "
            "extension was built, rebuild it (scripts/dev-setup.sh) and run again"
        )
    loaded = rlnn.Run.load(cli_out)
    assert run.robots is not None and loaded.robots is not None
    for k, column in run.robots.items():
        assert np.array_equal(column, loaded.robots[k]), k
    for k, column in run.metrics.items():
        assert np.array_equal(column, loaded.metrics[k]), k


def test_the_run_sums_its_robots() -> None:
    run = rlnn.train(robots=4, progress=False, **SETTINGS)  # type: ignore[arg-type]
    robots = run.robots
    assert robots is not None
    assert list(robots) == [
        "epoch", "robot", "collisions", "robot_collisions", "reward", "mean_td_loss",
        "forward_share", "longest_free_steps", "coverage", "steps",
    ]
    assert np.array_equal(robots["robot"], np.tile(np.arange(4), 2))
    for e in (1, 2):
        rows = robots["epoch"] == e
        i = e - 1
        assert run.metrics["collisions"][i] == robots["collisions"][rows].sum()
        assert run.metrics["robot_collisions"][i] == robots["robot_collisions"][rows].sum()
        assert run.metrics["steps"][i] == 4 * 80
    assert run.config["env"]["robots"] == 4
    # One robot: no per-robot table, and the metrics as ever.
    one = rlnn.train(map="swarm", epochs=1, steps_per_epoch=20, progress=False)
    assert one.robots is None and "robot_collisions" not in one.metrics


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (dict(map="swarm", robots=0), "env.robots: must be at least 1"),
        (dict(map="swarm", robots=9), "has 8 starts"),
        (dict(robots=2), "has 1 start,"),
        (dict(map="swarm", robots=2, learners="each"), "learners"),
    ],
)
def test_bad_robot_settings_raise_a_value_error(kwargs: dict[str, object], needle: str) -> None:
    with pytest.raises(ValueError, match=needle):
        rlnn.train(epochs=1, steps_per_epoch=10, progress=False, **kwargs)  # type: ignore[arg-type]
