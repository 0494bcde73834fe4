"""Several robots in one world (issue 16): rlnn.Swarm, and the PettingZoo env on it."""

from __future__ import annotations

import numpy as np
import pytest

import rlnn

pettingzoo = pytest.importorskip("pettingzoo")
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

from rlnn.envs import MultiRobotEnv  # noqa: E402


def test_the_env_passes_pettingzoos_parallel_api_test() -> None:
    parallel_api_test(MultiRobotEnv(robots=4, seed=0, max_steps=300), num_cycles=300)


def test_the_env_passes_pettingzoos_seed_test() -> None:
    parallel_seed_test(lambda: MultiRobotEnv(map="swarm", robots=3, max_steps=200), num_cycles=200)


def test_one_step_moves_every_robot_and_collisions_are_reported() -> None:
    env = MultiRobotEnv(robots=8, seed=1, max_steps=2000)
    obs, infos = env.reset(seed=1)
    assert sorted(obs) == [f"robot_{k}" for k in range(8)]
    assert all(o.shape == (8,) and o.dtype == np.float32 for o in obs.values())
    rng = np.random.default_rng(0)
    collisions = robot_collisions = 0
    for _ in range(1500):
        actions = {a: int(rng.integers(5)) for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        collisions += sum(i["collided"] for i in infos.values())
        robot_collisions += sum(i["robot_collision"] for i in infos.values())
        for a, i in infos.items():
            if i["collided"]:
                assert rewards[a] == pytest.approx(-1.0)
    assert robot_collisions > 0 and collisions > robot_collisions
    # No two robots ever overlap.
    poses = env.core.pose
    gaps = np.linalg.norm(poses[:, None, :2] - poses[None, :, :2], axis=-1) + np.eye(8) * 10
    assert gaps.min() >= 2 * env.core.robot_radius - 1e-5


def test_one_robot_equals_the_single_robot_env() -> None:
    swarm = rlnn.Swarm("warehouse", robots=1, seed=4)
    env = rlnn.Env("warehouse", seed=4)
    rng = np.random.default_rng(2)
    for _ in range(500):
        a = int(rng.integers(5))
        obs, reward, collided, _ = env.step(a)
        sobs, srewards, scollided, _ = swarm.step(np.array([a]))
        np.testing.assert_array_equal(sobs[0], obs)
        assert srewards[0] == pytest.approx(reward) and bool(scollided[0]) == collided


def test_a_robot_sees_another_at_the_right_distance() -> None:
    swarm = rlnn.Swarm("swarm", robots=2, config={"sensors": {"noise_std": 0.0, "beam_rays": 1}})
    turn = -np.radians(swarm.config["sensors"]["angles_deg"][0])  # sensor 0 along +x
    r = swarm.robot_radius
    assert swarm.set_pose(0, 2.0, 2.0, turn)
    assert swarm.set_pose(1, 2.0 + 2 * r + 0.3, 2.0, 0.0)
    assert swarm.sensor_distances(0)[0] == pytest.approx(0.3, abs=1e-4)


def test_frames_draw_every_robot() -> None:
    env = MultiRobotEnv(robots=4, seed=0, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame is not None and frame.ndim == 3 and frame.dtype == np.uint8
    one = MultiRobotEnv(robots=1, seed=0, render_mode="rgb_array")
    one.reset(seed=0)
    single = one.render()
    assert single is not None
    # Three more bodies, in colours of their own, change many pixels.
    assert (np.abs(frame.astype(int) - single.astype(int)).sum(axis=-1) > 0).sum() > 500
    env.close()
    one.close()


def test_bad_robot_counts_and_starts_are_refused_in_one_line(tmp_path) -> None:  # type: ignore[no-untyped-def]
    for robots in (0, 9):
        with pytest.raises(ValueError) as e:
            rlnn.Swarm("swarm", robots=robots)
        assert "robots" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ValueError):
        rlnn.Swarm("paper", robots=2)
    bad = tmp_path / "close.toml"
    bad.write_text('name = "close"\n[arena]\nwidth = 5.0\nheight = 5.0\n[[starts]]\nx = 1.0\ny = 1.0\ntheta = 0.0\n[[starts]]\nx = 1.2\ny = 1.0\ntheta = 0.0\n')
    with pytest.raises(ValueError) as e:
        rlnn.Swarm(str(bad), robots=2)
    assert "starts[1]" in str(e.value) and "\n" not in str(e.value)
    swarm = rlnn.Swarm("swarm", robots=2)
    with pytest.raises(ValueError):
        swarm.step(np.array([0]))
    with pytest.raises(ValueError):
        swarm.step(np.array([0, 7]))


def _stepped_env() -> MultiRobotEnv:
    env = MultiRobotEnv(robots=3, seed=0)
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(
    "action",
    [1.7, "1", True, np.bool_(True), np.float64(1.0), float("nan"), float("inf"), None, np.array([1])],
    ids=["float", "str", "bool", "np.bool", "np.float64", "nan", "inf", "None", "1-d array"],
)
def test_a_non_integer_action_is_a_type_error_naming_the_agent_and_steps_nothing(action: object) -> None:
    # They used to go through np.array(..., int64): 1.7, "1" and True ran as action 1, and NaN
    # or inf raised numpy's own errors naming no agent.
    env = _stepped_env()
    with pytest.raises(TypeError, match="robot_1's action must be an int"):
        env.step({"robot_0": 0, "robot_1": action, "robot_2": 0})
    assert env.core.steps == 0


@pytest.mark.parametrize("action", [5, -1, 2**70, np.uint64(2**63)], ids=["5", "-1", "2**70", "np.uint64 2**63"])
def test_an_out_of_range_action_is_an_argument_error_naming_the_agent(action: object) -> None:
    env = _stepped_env()
    with pytest.raises(rlnn.ArgumentError, match="robot_2's action .* is out of range") as e:
        env.step({"robot_0": 0, "robot_1": 0, "robot_2": action})
    assert isinstance(e.value, ValueError) and "\n" not in str(e.value)
    assert env.core.steps == 0


def test_numpy_integer_and_0d_actions_step_as_their_int() -> None:
    expected = _stepped_env().step({"robot_0": 2, "robot_1": 3, "robot_2": 4})
    got = _stepped_env().step({"robot_0": np.int8(2), "robot_1": np.uint16(3), "robot_2": np.array(4)})
    for a in ("robot_0", "robot_1", "robot_2"):
        assert np.array_equal(got[0][a], expected[0][a]) and got[1][a] == expected[1][a]


@pytest.mark.parametrize("name", ["robot_3", "robot_00", 0, "Robot_0"])
def test_an_unknown_agent_name_is_an_argument_error_naming_it(name: object) -> None:
    # Unknown names used to be ignored, so a typo'd agent silently kept no action of its own.
    env = _stepped_env()
    with pytest.raises(rlnn.ArgumentError, match="not an agent") as e:
        env.step({"robot_0": 0, "robot_1": 0, "robot_2": 0, name: 1})
    assert repr(name) in str(e.value)
    assert env.core.steps == 0


def test_actions_that_are_not_a_dict_are_an_argument_error() -> None:
    env = _stepped_env()
    with pytest.raises(rlnn.ArgumentError, match="actions must be a dict"):
        env.step([0, 0, 0])  # type: ignore[arg-type]
