"""Greedy evaluation by episodes: `rlnn.evaluate_episodes` (the run's network, in Rust),
`rlnn.evaluate_policy` (any callable driving `rlnn.Env`) and `rlnn eval --episodes` give the
same episodes, each seeded on its own; bad plans are refused with a clear error."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rlnn
from rlnn.evaluation import summarize
from test_train import cli_binary

ROOMS = ["nav-002", "nav-011"]


@pytest.fixture(scope="module")
def goal_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("eval") / "run"
    config: dict[str, Any] = {
        "task": {"kind": "goal", "max_steps": 60, "goal": {"sample": True}, "start": {"sample": True}},
        "env": {"sensors": {"noise_std": 0.02}},
        "rlnn": {"network": {"inputs": 11}},
        "epoch_maps": ROOMS,
    }
    rlnn.train(config, epochs=2, steps_per_epoch=300, seed=4, out=out, progress=False)
    return out


def test_the_runs_network_in_rust_and_a_python_policy_meet_the_same_episodes(goal_run: Path) -> None:
    net = rlnn.QNetwork.load(goal_run / "model.safetensors")
    config = str(goal_run / "config.toml")
    for room in ROOMS:
        rust = rlnn.evaluate_episodes(goal_run, map=room, episodes=6, seed=3)
        python = rlnn.evaluate_policy(net.act, map=room, config=config, episodes=6, seed=3)
        assert python == rust
        assert [r["seed"] for r in rust] == list(range(3, 9))
        assert {r["outcome"] for r in rust} <= {"reached", "collided", "timeout"}
        assert all(r["spl"] == 0.0 for r in rust if r["outcome"] != "reached")


def test_a_list_of_maps_gives_one_list_of_episodes_per_map(goal_run: Path) -> None:
    each = rlnn.evaluate_episodes(goal_run, map=ROOMS, episodes=4)
    assert each == [rlnn.evaluate_episodes(goal_run, map=room, episodes=4) for room in ROOMS]
    # An episode is its seed's alone: a longer plan begins with the shorter one.
    assert rlnn.evaluate_episodes(goal_run, map=ROOMS[0], episodes=6)[:4] == each[0]


def test_a_policy_that_only_turns_times_out_every_episode(goal_run: Path) -> None:
    config = str(goal_run / "config.toml")
    turn = 4  # LEFT ROTATION: never moves, never collides
    records = rlnn.evaluate_policy(lambda obs: turn, map=ROOMS[0], config=config, episodes=3)
    assert [r["outcome"] for r in records] == ["timeout"] * 3
    assert all(r["steps"] == 60 and r["travelled"] == 0.0 for r in records)
    s = summarize(records)
    assert s["success_rate"] == 0.0 and s["timeouts"] == 1.0 and np.isnan(s["steps_to_goal"])


def test_the_cli_prints_the_same_episodes_and_their_summary(goal_run: Path) -> None:
    out = subprocess.run(
        [str(cli_binary()), "eval", "--model", str(goal_run), "--map", ROOMS[1], "--episodes", "5", "--seed", "2", "--json"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    printed = json.loads(out)
    records = rlnn.evaluate_episodes(goal_run, map=ROOMS[1], episodes=5, seed=2)
    assert as_f32(printed["episodes"]) == as_f32(records)
    mine = summarize(records)
    assert printed["summary"]["episodes"] == 5
    assert printed["summary"]["success_rate"] == pytest.approx(mine["success_rate"])
    assert printed["summary"]["spl"] == pytest.approx(mine["spl"], abs=1e-6)


def as_f32(value: Any) -> Any:
    """`value` with every float rounded to float32: the CLI's JSON prints a float32 in full,
    Python's dicts hold its shortest form."""
    if isinstance(value, dict):
        return {k: as_f32(v) for k, v in value.items()}
    if isinstance(value, list):
        return [as_f32(v) for v in value]
    return np.float32(value) if isinstance(value, float) else value


def test_bad_plans_are_refused_naming_what_to_change(goal_run: Path, tmp_path: Path) -> None:
    with pytest.raises(rlnn.ArgumentError, match="episodes"):
        rlnn.evaluate_episodes(goal_run, map=ROOMS[0], episodes=0)
    with pytest.raises(rlnn.ArgumentError, match="episodes"):
        rlnn.evaluate_policy(lambda o: 0, map=ROOMS[0], config=str(goal_run / "config.toml"), episodes=0)
    with pytest.raises(rlnn.ArgumentError, match="callable"):
        rlnn.evaluate_policy(3, map=ROOMS[0], episodes=1)  # type: ignore[arg-type]
    with pytest.raises(rlnn.ArgumentError, match="goal task"):
        rlnn.evaluate_policy(lambda o: 0, map="paper", episodes=1)
    wander = tmp_path / "wander"
    rlnn.train({}, epochs=1, steps_per_epoch=50, seed=1, out=wander, progress=False)
    with pytest.raises(rlnn.ArgumentError, match="goal task"):
        rlnn.evaluate_episodes(wander, episodes=2)
    proc = subprocess.run(
        [str(cli_binary()), "eval", "--model", str(wander), "--episodes", "2"], capture_output=True, text=True
    )
    assert proc.returncode == 2 and "goal task" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_the_env_shows_its_episode_under_a_goal_task_and_none_under_wander() -> None:
    env = rlnn.Env(map="nav-002", task={"kind": "goal", "goal": {"sample": True}})
    env.reset(seed=1)
    episode = env.episode
    assert episode is not None and episode["steps"] == 0 and episode["travelled"] == 0.0
    assert as_f32(episode["goal"]) == as_f32(list(env.goal))
    assert episode["shortest"] >= env.goal_distance - 1e-5
    assert rlnn.Env().episode is None
