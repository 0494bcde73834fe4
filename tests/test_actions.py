"""`[env.actions]` from Python: continuous pairs and custom lists through rlnn.Env, rlnn.VecEnv,
the Gymnasium envs (check_env passes) and MultiRobotEnv; NaN and infinity raise ArgumentError;
training refuses continuous actions naming env.actions.kind."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlnn
from rlnn.envs import ObstacleAvoidanceEnv, ObstacleAvoidanceVectorEnv

WHEELS = {"actions": {"kind": "continuous", "mode": "wheels"}}
UNICYCLE = {"actions": {"kind": "continuous", "mode": "unicycle"}}
THREE = {
    "actions": {
        "list": [
            {"name": "ahead", "left": 5.0, "right": 5.0},
            {"name": "left", "left": -2.5, "right": 2.5},
            {"name": "right", "left": 2.5, "right": -2.5, "reward": -0.5},
        ]
    }
}


def arc(pose: tuple[float, float, float], left: float, right: float) -> tuple[float, float, float]:
    """The pose after one 0.1 s step at wheel speeds (rad/s) of the paper's robot."""
    r, b, dt = 0.1, 0.35, 0.1
    v, w = (left + right) * r / 2, (right - left) * r / b
    x, y, t = pose
    if abs(w) < 1e-12:
        return x + v * dt * math.cos(t), y + v * dt * math.sin(t), t
    t1 = t + w * dt
    return x + v / w * (math.sin(t1) - math.sin(t)), y - v / w * (math.cos(t1) - math.cos(t)), t1


@pytest.mark.parametrize(
    ("config", "action", "wheels"),
    [
        (WHEELS, [0.2, 0.6], (1.0, 3.0)),
        (UNICYCLE, [0.5, 0.25], (1.25, 3.75)),
        (UNICYCLE, [1.0, 0.5], (5.0 / 3.0, 5.0)),
    ],
)
def test_a_continuous_step_moves_the_robot_along_the_analytic_arc(config: dict, action: list[float], wheels: tuple[float, float]) -> None:
    env = rlnn.Env(config=config)
    assert env.action_kind == "continuous" and env.num_actions == 0
    start = env.pose
    _, reward, collided, info = env.step(np.array(action, dtype=np.float32))
    assert not collided
    np.testing.assert_allclose(info["pose"], arc(start, *wheels), atol=1e-5)
    assert -0.01 <= reward <= 0.02


def test_continuous_actions_take_lists_and_float64_and_clip_out_of_range_values() -> None:
    a, b = rlnn.Env(config=WHEELS), rlnn.Env(config=WHEELS)
    wild = a.step([3.0, -7.0])
    clipped = b.step(np.array([1.0, -1.0], dtype=np.float64))
    assert wild[3]["pose"] == clipped[3]["pose"] and wild[1] == clipped[1]


@pytest.mark.parametrize("bad", [[math.nan, 0.0], [0.0, math.inf], np.array([-np.inf, 0.0], dtype=np.float32)])
def test_a_nan_or_infinite_action_raises_argument_error_naming_it_and_nothing_moves(bad: object) -> None:
    env = rlnn.Env(config=UNICYCLE)
    before = env.pose
    with pytest.raises(rlnn.ArgumentError, match=r"(forward|turn) is (NaN|inf|-inf)"):
        env.step(bad)
    assert env.pose == before and env.steps == 0


@pytest.mark.parametrize("bad", [1, [0.5], [0.1, 0.2, 0.3], "ab", np.zeros((2,), dtype=np.int64)])
def test_a_continuous_action_of_the_wrong_shape_or_type_is_refused(bad: object) -> None:
    with pytest.raises(rlnn.ArgumentError, match="action must be two numbers"):
        rlnn.Env(config=WHEELS).step(bad)


def test_a_custom_list_sets_the_actions_their_names_and_rewards() -> None:
    env = rlnn.Env(config=THREE)
    assert env.num_actions == 3 and env.action_kind == "discrete"
    assert env.action_labels == ["ahead", "left", "right"]
    assert env.step(2)[1] == pytest.approx(-0.5)
    assert env.step(1)[1] == pytest.approx(-0.01)
    assert env.step(0)[1] == pytest.approx(0.02)
    with pytest.raises(rlnn.ArgumentError, match=r"action 3 is out of range: actions are 0..=2 \(ahead, left, right\)"):
        env.step(3)
    gym_env = ObstacleAvoidanceEnv(config=THREE)
    assert gym_env.action_space == gym.spaces.Discrete(3)


def test_the_five_patterns_as_a_custom_list_step_as_the_default() -> None:
    names = rlnn.Env.action_names()
    speeds = [(5.0, 5.0), (5.0, 2.5), (2.5, 5.0), (2.5, -2.5), (-2.5, 2.5)]
    listed = {"actions": {"list": [{"name": n, "left": l, "right": r} for n, (l, r) in zip(names, speeds)]}}
    a, b = rlnn.Env(seed=3), rlnn.Env(config=listed, seed=3)
    rng = np.random.default_rng(0)
    for action in rng.integers(0, 5, 500):
        oa, ra, ca, ia = a.step(int(action))
        ob, rb, cb, ib = b.step(int(action))
        assert oa.tobytes() == ob.tobytes() and ra == rb and ca == cb and ia["pose"] == ib["pose"]


@pytest.mark.parametrize("config", [WHEELS, UNICYCLE])
def test_the_gymnasium_env_has_a_box_action_space_and_passes_check_env(config: dict) -> None:
    env = ObstacleAvoidanceEnv(config=config)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(ObstacleAvoidanceEnv(config=config), skip_render_check=True)
        check_env(gym.make("rlnn/ObstacleAvoidance-v0", config=config).unwrapped)


def test_the_continuous_gymnasium_env_is_deterministic_per_seed() -> None:
    def rollout(seed: int) -> list[bytes]:
        env = ObstacleAvoidanceEnv(config={**WHEELS, "sensors": {"noise_std": 0.05}})
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        out = [obs.tobytes()]
        for _ in range(200):
            obs, *_ = env.step(env.action_space.sample())
            out.append(obs.tobytes())
        return out

    assert rollout(4) == rollout(4)
    assert rollout(4) != rollout(5)


def test_a_vec_env_of_continuous_actions_equals_single_envs_and_checks_its_array() -> None:
    n = 3
    vec = rlnn.VecEnv(n, config=UNICYCLE, seed=7)
    assert vec.action_kind == "continuous"
    singles = [rlnn.Env(config=UNICYCLE, seed=7 + i) for i in range(n)]
    rng = np.random.default_rng(1)
    for _ in range(100):
        actions = rng.uniform(-1.2, 1.2, (n, 2)).astype(np.float32)
        obs, rewards, collided, _ = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, c, _ = env.step(actions[i])
            assert obs[i].tobytes() == o.tobytes() and rewards[i] == np.float32(r) and collided[i] == c
    before = vec.poses
    bad = np.zeros((n, 2), dtype=np.float32)
    bad[1, 0] = np.nan
    with pytest.raises(rlnn.ArgumentError, match="left is NaN|forward is NaN"):
        vec.step(bad)
    assert (vec.poses == before).all()
    for wrong in [np.zeros((n, 2), dtype=np.float64), np.zeros((n,), dtype=np.float32), np.zeros(n, dtype=np.int64)]:
        with pytest.raises(rlnn.ArgumentError, match=r"actions must be a float32 array of shape \(3, 2\)"):
            vec.step(wrong)


def test_the_gymnasium_vector_env_steps_continuous_actions_as_its_singles() -> None:
    vec = ObstacleAvoidanceVectorEnv(2, config=WHEELS)
    assert vec.single_action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    vec.reset(seed=2)
    single = ObstacleAvoidanceEnv(config=WHEELS)
    single.reset(seed=2)
    actions = np.array([[1.0, 0.5], [0.0, 1.0]])  # float64, as a user might give it
    obs, *_ = vec.step(actions)
    o, *_ = single.step(actions[0].astype(np.float32))
    assert obs[0].tobytes() == o.tobytes()


def test_multi_robot_env_takes_one_pair_per_robot() -> None:
    from rlnn.envs import MultiRobotEnv

    env = MultiRobotEnv(map="swarm", robots=2, config=WHEELS)
    assert env.action_space("robot_0") == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    env.reset(seed=0)
    env.step({"robot_0": np.array([1.0, 1.0], dtype=np.float32), "robot_1": [0.5, -0.5]})
    with pytest.raises(rlnn.ArgumentError, match="robot_1's action"):
        env.step({"robot_0": [1.0, 1.0], "robot_1": [math.nan, 0.0]})


def test_training_with_continuous_actions_is_refused_naming_env_actions_kind(tmp_path) -> None:
    out = tmp_path / "run"
    with pytest.raises(rlnn.ConfigError, match=r"env\.actions\.kind: is \"continuous\""):
        rlnn.train({"env": WHEELS}, epochs=1, out=out, progress=False)
    assert not out.exists()


def test_stable_baselines3s_checker_accepts_the_continuous_env() -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # SB3 warns of a Box it would not train well on
        sb3_checker.check_env(ObstacleAvoidanceEnv(config=UNICYCLE), warn=True, skip_render_check=True)


def test_multi_robot_env_with_continuous_actions_passes_pettingzoos_parallel_api_test() -> None:
    pettingzoo_test = pytest.importorskip("pettingzoo.test")
    from rlnn.envs import MultiRobotEnv

    pettingzoo_test.parallel_api_test(MultiRobotEnv(robots=3, config=UNICYCLE, seed=0, max_steps=200), num_cycles=200)
