"""Four robots with goals in a suite room (issue 34, section 5): MultiRobotEnv(task=...) runs four
robots on a room of two starts when the starts are sampled, each robot with its own episodes;
too few starts are refused saying what to set; rlnn.train trains them with one shared network;
and the experiment runs end to end on tiny budgets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rlnn

pytest.importorskip("pettingzoo")
from pettingzoo.test import parallel_api_test  # noqa: E402

from rlnn.envs.multi_robot import MultiRobotEnv  # noqa: E402

ROOM = "nav-000"
#: Sampled starts (the room lists two) and goals, with short episodes so that a few hundred steps
#: end many of them.
TASK = {"kind": "goal", "max_steps": 60, "start": {"sample": True}, "goal": {"sample": True, "min_distance": 0.5, "max_distance": 1.5}}


def test_four_robots_with_sampled_starts_pass_pettingzoos_parallel_api_test_in_a_suite_room() -> None:
    parallel_api_test(MultiRobotEnv(map=ROOM, robots=4, task=TASK, max_steps=300), num_cycles=300)


def test_four_robots_in_a_suite_room_each_run_their_own_episodes_apart_and_inside_the_room() -> None:
    env = MultiRobotEnv(map=ROOM, robots=4, task=TASK, seed=0, max_steps=400)
    obs, infos = env.reset(seed=5)
    assert env.agents == [f"robot_{k}" for k in range(4)]
    radius = env.core.robot_radius
    room = env.core.map
    rng = np.random.default_rng(0)
    ends: dict[str, list[str]] = {a: [] for a in env.agents}
    for _ in range(400):
        poses = env.core.pose
        assert ((poses[:, 0] > radius) & (poses[:, 0] < room.width - radius)).all(), poses
        assert ((poses[:, 1] > radius) & (poses[:, 1] < room.height - radius)).all(), poses
        # No two robots ever overlap: a move into another is a collision, made by neither.
        gaps = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
        assert (gaps[~np.eye(4, dtype=bool)] >= 2 * radius - 1e-4).all(), gaps
        actions = {a: int(rng.choice([0, 0, 0, 1, 2, 3, 4])) for a in env.agents}
        obs, _, terms, truncs, infos = env.step(actions)
        if not env.agents:
            break
        for a, info in infos.items():
            if info["episode_end"] is not None:
                ends[a].append(info["episode_end"])
    # Every robot ended episodes of its own, at its own times, in more than one way overall.
    assert all(len(e) >= 3 for e in ends.values()), ends
    assert len({tuple(e) for e in ends.values()}) > 1, ends
    assert {"reached", "collided", "timed_out"} & {x for e in ends.values() for x in e} >= {"reached", "timed_out"}


def test_four_robots_on_two_listed_starts_are_refused_saying_to_sample_the_starts() -> None:
    with pytest.raises(ValueError) as e:
        MultiRobotEnv(map=ROOM, robots=4, task={"kind": "goal", "goal": {"sample": True}})
    message = str(e.value)
    assert "has 2 starts" in message and "task.start.sample = true" in message and "\n" not in message


def test_rlnn_train_trains_four_robots_with_goals_and_one_shared_network(tmp_path: Path) -> None:
    config = {"map": ROOM, "epochs": 2, "steps_per_epoch": 150, "env": {"robots": 4}, "task": TASK}
    run = rlnn.train(config, seed=1, out=tmp_path / "run", progress=False)
    assert run.config["env"]["robots"] == 4 and run.robots is not None
    header = (tmp_path / "run" / "robots.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["epoch", "robot", "collisions", "robot_collisions"]
    assert header[-7:] == ["episodes", "successes", "success_rate", "timeouts", "collision_ends", "mean_steps_to_goal", "spl"]
    rows = np.genfromtxt(tmp_path / "run" / "robots.csv", delimiter=",", names=True)
    metrics = np.genfromtxt(tmp_path / "run" / "metrics.csv", delimiter=",", names=True)
    for epoch in (1, 2):
        mine = rows[rows["epoch"] == epoch]
        assert sorted(mine["robot"]) == [0, 1, 2, 3]
        total = metrics[metrics["epoch"] == epoch]
        for column in ("episodes", "successes", "timeouts", "collision_ends", "robot_collisions"):
            assert mine[column].sum() == total[column].sum(), column


def test_the_multi_goal_experiment_runs_end_to_end(tmp_path: Path) -> None:
    from rlnn.experiments import multi_goal

    out = tmp_path / "mg"
    argv = ["--seeds", "2", "--epochs", "2", "--steps-per-epoch", "100", "--episodes", "2", "--out", str(out), "--quiet"]
    assert multi_goal.main(argv) == 0
    summary = (out / "summary.md").read_text()
    for room in multi_goal.ROOMS:
        for row in ("1 robot", "4 robots, one shared network", "1 robot, 4x the steps"):
            for driving in (1, 4):
                assert f"| {room} | {row} | {driving} |" in summary, summary
    run = rlnn.Run.load(out / "runs" / "robots-4-201")
    assert rlnn.Run.load(out / "runs" / "robots-1-x4-201").config["steps_per_epoch"] == 4 * 100
    assert run.config["env"]["robots"] == 4 and run.config["task"]["start"]["sample"] is True
    # Each robot's greedy episodes are counted: 2 per robot per room.
    greedy = multi_goal.evaluate(run, multi_goal.ROOMS[0], 2, 4)
    assert greedy["episodes"] == 4 * 2 and sum(greedy[k] for k in multi_goal.OUTCOMES[1:]) == greedy["episodes"]
    assert multi_goal.evaluate(run, multi_goal.ROOMS[0], 2, 4) == greedy, "the greedy episodes are seeded"
    alone = multi_goal.evaluate(run, multi_goal.ROOMS[0], 3, 1)
    assert alone["episodes"] == 3 and alone["robot_collisions"] == 0, "a robot alone meets no robot"
    # A second call reuses the finished runs instead of training them again.
    before = (out / "runs" / "robots-4-200" / "metrics.csv").stat().st_mtime_ns
    assert multi_goal.main(argv) == 0
    assert (out / "runs" / "robots-4-200" / "metrics.csv").stat().st_mtime_ns == before
