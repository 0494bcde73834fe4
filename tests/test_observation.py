"""A sense of motion from Python: `[env.observation]` (history, deltas) in env settings, the
observation layout of `Env`, `Swarm` and `VecEnv`, the Gymnasium spaces that follow its length
and bounds, a training run whose network takes every entry, and bad keys as typed errors."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlnn
from rlnn.envs import ENV_ID

MOTION = {"observation": {"history": 2, "deltas": True}}


def test_the_layout_names_each_entry_with_its_source_angle_unit_and_scale() -> None:
    env = rlnn.Env("paper", config=MOTION, seed=0)
    layout = env.observation_layout
    assert len(layout) == env.observation_size == env.reset(seed=0).shape[0] == 24
    assert [e["name"] for e in layout[:2]] == ["ir0", "ir1"]
    assert [e["name"] for e in layout[8:10]] == ["ir0_prev1", "ir1_prev1"]
    assert [e["name"] for e in layout[16:18]] == ["d_ir0", "d_ir1"]
    assert [e["source"] for e in layout[::8]] == ["sensor", "history", "delta"]
    assert [e["age"] for e in layout[::8]] == [0, 1, 0]
    assert [e["angle_deg"] for e in layout[:8]] == env.sensor_angles_deg
    assert all(e["unit"] == "m" and "/ 0.8 m" in e["scale"] for e in layout)
    assert [(e["low"], e["high"]) for e in layout[::8]] == [(0.0, 1.0), (0.0, 1.0), (-1.0, 1.0)]
    # The paper's layout is its eight readings; a Swarm and a VecEnv give the same one.
    assert [e["name"] for e in rlnn.Env().observation_layout] == [f"ir{k}" for k in range(8)]
    assert rlnn.Swarm("swarm", 2, config=MOTION).observation_layout == layout
    assert rlnn.VecEnv(2, "paper", config=MOTION).observation_layout == layout


def test_older_readings_follow_the_newest_and_start_as_the_first() -> None:
    env = rlnn.Env("warehouse", config={"observation": {"history": 3}}, seed=1)
    first = env.reset(seed=1)
    np.testing.assert_array_equal(first, np.tile(first[:8], 3))
    seen = [first[:8].copy()]
    for _ in range(30):
        obs, _, collided, _ = env.step(0)
        if collided:
            # Back at the start: the history starts again from the start's reading.
            np.testing.assert_array_equal(obs, np.tile(obs[:8], 3))
            seen = [obs[:8].copy()]
            continue
        seen.insert(0, obs[:8].copy())
        expected = [seen[min(age, len(seen) - 1)] for age in range(3)]
        np.testing.assert_array_equal(obs, np.concatenate(expected))


def test_the_gymnasium_spaces_follow_the_length_and_bounds_and_check_env_passes() -> None:
    env = gym.make(ENV_ID, config=MOTION)
    space = env.observation_space
    assert isinstance(space, gym.spaces.Box) and space.shape == (24,) and space.dtype == np.float32
    np.testing.assert_array_equal(space.low, [0.0] * 16 + [-1.0] * 8)
    np.testing.assert_array_equal(space.high, np.ones(24))
    obs, _ = env.reset(seed=0)
    assert space.contains(obs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for mode in ("continuing", "episodic"):
            check_env(gym.make(ENV_ID, mode=mode, config=MOTION).unwrapped)
    vec = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", config=MOTION)
    assert vec.single_observation_space == space
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (3, 24)
    obs, *_ = vec.step(np.zeros(3, dtype=np.int64))
    assert obs.shape == (3, 24) and vec.observation_space.contains(obs)
    core = rlnn.VecEnv(4, "paper", config=MOTION)
    assert core.observation_size == 24 and core.reset().shape == (4, 24)
    # The paper's space is unchanged.
    assert gym.make(ENV_ID).observation_space == gym.spaces.Box(0, 1, (8,), np.float32)


def test_a_run_with_a_history_trains_a_network_over_every_entry() -> None:
    config = {"epochs": 1, "steps_per_epoch": 100, "env": {"observation": {"history": 2}}}
    run = rlnn.train(config, progress=False)
    assert run.model.shape == (16, 16, 5)
    assert run.config["rlnn"]["network"]["inputs"] == 16
    assert run.config["env"]["observation"] == {"history": 2, "deltas": False}
    with pytest.raises(rlnn.ConfigError, match=r"rlnn\.network\.inputs.*observation's length, 16") as caught:
        rlnn.train({**config, "rlnn": {"network": {"inputs": 8}}}, progress=False)
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("history", [0, 33, 1000])
def test_a_bad_history_raises_a_config_error_naming_the_key(history: int) -> None:
    with pytest.raises(rlnn.ConfigError, match=r"env\.observation\.history") as caught:
        rlnn.Env(config={"observation": {"history": history}})
    assert "\n" not in str(caught.value)


def test_an_unknown_observation_key_raises_a_parse_error() -> None:
    with pytest.raises(rlnn.ParseError, match="histroy"):
        rlnn.Env(config={"observation": {"histroy": 2}})


LAST_ACTION = {"observation": {"last_action": True}}
GOAL = {"kind": "goal", "goal": {"sample": True}, "start": {"sample": True}}


def test_the_last_action_ends_the_observation_one_hot_and_is_zero_after_a_reset() -> None:
    env = rlnn.Env("nav-002", config=LAST_ACTION, task=GOAL)
    layout = env.observation_layout
    assert len(layout) == env.observation_size == 8 + 3 + 5
    assert [e["name"] for e in layout[-5:]] == [
        "last_forward", "last_right_forward", "last_left_forward", "last_right_rotation", "last_left_rotation",
    ]
    assert {e["source"] for e in layout[-5:]} == {"action"}
    assert [e["source"] for e in layout[8:11]] == ["goal"] * 3
    assert np.all(env.reset(seed=3)[-5:] == 0.0)
    for a in (4, 0, 3):
        obs = env.step(a)[0]
        assert obs[-5:].tolist() == [1.0 if i == a else 0.0 for i in range(5)]
    assert np.all(env.reset(seed=4)[-5:] == 0.0)


def test_the_point_goal_envs_spaces_count_the_last_action_and_check_env_passes() -> None:
    from rlnn.envs import POINT_GOAL_CONTINUOUS_ID, POINT_GOAL_ID

    for env_id, extra, low in ((POINT_GOAL_ID, 5, 0.0), (POINT_GOAL_CONTINUOUS_ID, 2, -1.0)):
        env = gym.make(env_id, map="nav-002", config=LAST_ACTION)
        assert env.observation_space.shape == (8 + 3 + extra,)
        assert env.observation_space.low[-1] == low
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_env(env.unwrapped, skip_render_check=True)
        env.close()
