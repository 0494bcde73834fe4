"""A curriculum picks training epochs' rooms from epoch_maps, so the envs, which step one map,
refuse a task that asks for one (rlnn.ConfigError naming task.curriculum) instead of ignoring
it; a training config file's [task] may keep its curriculum."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest

import rlnn
from rlnn.envs import POINT_GOAL_ID, MultiRobotEnv

CURRICULUM = {"kind": "goal", "goal": {"sample": True}, "start": {"sample": True}, "curriculum": "tiers"}

BUILDERS: dict[str, Callable[[dict[str, Any]], object]] = {
    "Env": lambda task: rlnn.Env("nav-000", task=task),
    "VecEnv": lambda task: rlnn.VecEnv(2, "nav-000", task=task),
    "Swarm": lambda task: rlnn.Swarm("nav-000", robots=2, task=task),
    "PointGoal-v0": lambda task: gym.make(POINT_GOAL_ID, map="nav-000", task=task),
    "PointGoal-v0 vector": lambda task: gym.make_vec(POINT_GOAL_ID, num_envs=2, vectorization_mode="vector_entry_point", map="nav-000", task=task),
    "MultiRobotEnv": lambda task: MultiRobotEnv(map="nav-000", robots=2, task=task),
}


@pytest.mark.parametrize("name", list(BUILDERS))
def test_an_env_refuses_a_task_with_a_curriculum_naming_the_key_and_where_it_applies(name: str) -> None:
    with pytest.raises(rlnn.ConfigError) as err:
        BUILDERS[name](CURRICULUM)
    message = str(err.value)
    assert "task.curriculum: is \"tiers\"" in message and "\n" not in message, message
    assert "epoch_maps" in message and "rlnn.train" in message, message


@pytest.mark.parametrize("name", list(BUILDERS))
def test_the_same_task_without_its_curriculum_builds_the_env(name: str) -> None:
    task = {k: v for k, v in CURRICULUM.items() if k != "curriculum"}
    assert BUILDERS[name](task) is not None
    assert BUILDERS[name]({**task, "curriculum": "none"}) is not None


def test_a_curriculum_runs_config_file_still_builds_the_env_its_policy_is_evaluated_in(tmp_path: Path) -> None:
    config = {
        "epochs": 1,
        "steps_per_epoch": 60,
        "epoch_maps": ["nav-000", "nav-001"],
        "task": {**CURRICULUM, "max_steps": 30},
    }
    run = rlnn.train(config, seed=0, out=tmp_path / "run", progress=False)
    assert run.config["task"]["curriculum"] == "tiers"
    env = rlnn.Env("nav-000", config=str(tmp_path / "run" / "config.toml"))
    assert env.task == "goal" and env.goal is not None
