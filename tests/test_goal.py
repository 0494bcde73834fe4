"""The goal task from Python: rlnn.Env(task=...), the registered rlnn/PointGoal-v0 (check_env,
is_success and the goal distance in info, seeding), and bad task keys as rlnn.ConfigError."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlnn
from rlnn.envs import POINT_GOAL_ID, PointGoalEnv

SAMPLED = {"kind": "goal", "goal": {"sample": True}}


def test_point_goal_passes_check_env_and_is_registered_beside_obstacle_avoidance() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker's warnings count as failures here
        check_env(gym.make(POINT_GOAL_ID).unwrapped, skip_render_check=True)
        check_env(PointGoalEnv(), skip_render_check=True)
    env = gym.make(POINT_GOAL_ID)
    assert isinstance(env.unwrapped, PointGoalEnv)
    assert "rlnn/ObstacleAvoidance-v0" in gym.registry
    assert env.action_space == gym.spaces.Discrete(5)
    space = env.observation_space
    assert isinstance(space, gym.spaces.Box) and space.shape == (11,)
    assert space.low[-2] == -1.0 and space.low[0] == 0.0 and space.high.max() == 1.0


def test_an_env_with_a_goal_task_observes_the_goal_and_reports_its_distance() -> None:
    env = rlnn.Env("paper", task=SAMPLED, seed=3)
    assert env.task == "goal" and env.observation_size == 11
    gx, gy = env.goal
    x, y, theta = env.pose
    distance = float(np.hypot(gx - x, gy - y))
    assert 1.0 - 1e-4 <= distance <= 5.0 + 1e-4
    assert env.goal_distance == pytest.approx(distance, abs=1e-5)
    obs = env.observation
    bearing = np.arctan2(gy - y, gx - x) - theta
    np.testing.assert_allclose(obs[-3:], [distance / 10.0, np.sin(bearing), np.cos(bearing)], atol=1e-5)
    _, _, _, info = env.step(0)
    assert info["is_success"] is False and info["truncated"] is False
    assert info["goal_distance"] == pytest.approx(env.goal_distance)
    wander = rlnn.Env("paper")
    assert wander.task == "wander" and wander.goal is None and wander.observation_size == 8
    assert "is_success" not in wander.step(0)[3]


def test_reaching_a_listed_goal_is_a_success_that_terminates_the_episode(tmp_path) -> None:
    path = tmp_path / "corridor.toml"
    path.write_text(
        'name = "corridor"\n[arena]\nwidth = 6.0\nheight = 4.0\n[start]\nx = 1.0\ny = 2.0\ntheta = 0.0\n'
        "[[goals]]\nx = 3.0\ny = 2.0\n"
    )
    env = gym.make(POINT_GOAL_ID, map=str(path), task={"goal": {"sample": False}})
    obs, info = env.reset(seed=0)
    assert info["goal_distance"] == pytest.approx(2.0)
    assert obs.dtype == np.float32
    for _ in range(100):
        obs, reward, terminated, truncated, info = env.step(0)
        if terminated:
            break
    assert terminated and not truncated and info["is_success"]
    assert info["goal_distance"] <= 0.3
    assert float(reward) > 1.0, "the reach reward on top of the step's progress"


def test_a_goal_episode_is_truncated_after_max_steps() -> None:
    env = gym.make(POINT_GOAL_ID, task={"kind": "goal", "max_steps": 7, "goal": {"sample": True}})
    env.reset(seed=1)
    for t in range(1, 8):
        _, _, terminated, truncated, info = env.step(4)  # turning in place never arrives
        assert not terminated
        assert truncated == (t == 7)
    assert info["is_success"] is False


def test_point_goal_draws_the_same_goals_for_the_same_seed() -> None:
    def goals(seed: int) -> list[tuple[float, float]]:
        env = gym.make(POINT_GOAL_ID, task={"goal": {"sample": True}, "start": {"sample": True}})
        out = []
        for k in range(5):
            _, info = env.reset(seed=seed if k == 0 else None)
            out.append(tuple(float(v) for v in info["goal"]))
        return out

    assert goals(11) == goals(11)
    assert goals(11) != goals(12)


@pytest.mark.parametrize(
    ("task", "key"),
    [
        ({"kind": "goal", "goal": {"sample": True, "radius": -1.0}}, "task.goal.radius"),
        ({"kind": "goal", "max_steps": 0, "goal": {"sample": True}}, "task.max_steps"),
        (
            {"kind": "goal", "goal": {"sample": True, "min_distance": 4.0, "max_distance": 2.0}},
            "task.goal.min_distance",
        ),
        ({"kind": "goal"}, "task.goal.sample"),  # paper lists no goals
    ],
)
def test_bad_task_keys_raise_config_error_naming_the_key(task: dict, key: str) -> None:
    with pytest.raises(rlnn.ConfigError, match=key.replace(".", r"\.")) as err:
        rlnn.Env("paper", task=task)
    assert "\n" not in str(err.value)


def test_sampled_goals_on_a_map_without_room_raise_config_error(tmp_path) -> None:
    path = tmp_path / "closet.toml"
    path.write_text('name = "closet"\n[arena]\nwidth = 0.9\nheight = 0.9\n[start]\nx = 0.45\ny = 0.45\n')
    with pytest.raises(rlnn.ConfigError, match=r"task\.goal\.sample.*closet"):
        rlnn.Env(str(path), task=SAMPLED)


def test_train_runs_a_goal_task_from_a_dict_and_its_metrics_hold_the_episode_columns(tmp_path) -> None:
    config = {
        "epochs": 2,
        "steps_per_epoch": 150,
        "task": {"kind": "goal", "max_steps": 50, "goal": {"sample": True}},
        "rlnn": {"network": {"inputs": 11}},
    }
    assert rlnn.resolve_config(config)["env"]["on_collision"] == "end-episode"
    rlnn.train(config, out=tmp_path / "run")
    header = (tmp_path / "run" / "metrics.csv").read_text().splitlines()[0]
    assert header.endswith(",episodes,successes,success_rate,timeouts,collision_ends,mean_steps_to_goal,spl")


def test_point_goal_continuous_passes_check_env_and_drives_by_forward_speed_and_turn_rate() -> None:
    from rlnn.envs import POINT_GOAL_CONTINUOUS_ID

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(POINT_GOAL_CONTINUOUS_ID).unwrapped, skip_render_check=True)
    env = gym.make(POINT_GOAL_CONTINUOUS_ID)
    assert isinstance(env.unwrapped, PointGoalEnv) and env.unwrapped.core.action_kind == "continuous"
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    assert env.observation_space.shape == (11,)
    obs, info = env.reset(seed=4)
    x0, y0, theta0 = info["pose"]
    # Full forward speed, no turn: the robot drives straight along its heading.
    obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    x1, y1, theta1 = info["pose"]
    assert not info["collided"]
    assert theta1 == pytest.approx(theta0, abs=1e-6)
    assert np.hypot(x1 - x0, y1 - y0) > 0.01
    # Along the heading: no sideways component.
    assert np.cos(theta0) * (y1 - y0) - np.sin(theta0) * (x1 - x0) == pytest.approx(0.0, abs=1e-5)
    assert "is_success" in info and "goal_distance" in info
    with pytest.raises(rlnn.ArgumentError):
        env.step(np.array([np.nan, 0.0], dtype=np.float32))
    # A config of the caller's keeps the continuous commands: a 16-beam LiDAR plus the goal.
    lidar = gym.make(POINT_GOAL_CONTINUOUS_ID, config={"sensors": {"kind": "lidar", "beams": 16}})
    assert lidar.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    assert lidar.observation_space.shape == (19,)


def test_point_goal_continuous_episodes_repeat_bit_for_bit_per_seed() -> None:
    from rlnn.envs import POINT_GOAL_CONTINUOUS_ID

    def run(seed: int) -> list[bytes]:
        env = gym.make(POINT_GOAL_CONTINUOUS_ID, actions={"kind": "continuous", "mode": "wheels"})
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        out = [obs.tobytes()]
        for _ in range(200):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            out.append(obs.tobytes() + np.float32(reward).tobytes())
            if terminated or truncated:
                obs, _ = env.reset()
                out.append(obs.tobytes())
        return out

    assert run(7) == run(7)
    assert run(7) != run(8)
