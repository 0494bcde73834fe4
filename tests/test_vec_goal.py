"""Goal tasks on n worlds and on several robots (issue 33, section 5): rlnn.VecEnv(task=...) and
the vector entry point of rlnn/PointGoal-v0 step as single goal envs do, bit for bit; in
MultiRobotEnv(task=...) every robot has its own goal, entries and progress, and PettingZoo's
API test passes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import rlnn
from rlnn.envs import POINT_GOAL_CONTINUOUS_ID, POINT_GOAL_ID, PointGoalEnv, PointGoalVectorEnv

# Goals near the start and short episodes, so a few hundred random steps reach some goals and
# time out some episodes: both ends of an episode are exercised.
NEAR = {"kind": "goal", "max_steps": 40, "goal": {"sample": True, "min_distance": 0.4, "max_distance": 1.0}}
CONTINUOUS = {"actions": {"kind": "continuous", "mode": "unicycle"}}


def corridor(tmp_path, goal_x: float = 3.0) -> str:
    """A free corridor with the start at (1, 2) facing +x and one listed goal straight ahead."""
    path = tmp_path / "corridor.toml"
    path.write_text(
        'name = "corridor"\n[arena]\nwidth = 6.0\nheight = 4.0\n[start]\nx = 1.0\ny = 2.0\ntheta = 0.0\n'
        f"[[goals]]\nx = {goal_x}\ny = 2.0\n"
    )
    return str(path)


def random_actions(config: dict | None, steps: int, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if config is not None:
        # Mostly forward, turning at random: goals 0.4-1 m away are reached now and then.
        return np.stack([rng.uniform(0.3, 1.0, (steps, n)), rng.uniform(-1, 1, (steps, n))], axis=-1).astype(np.float32)
    return rng.choice([0, 0, 0, 1, 2, 3, 4], (steps, n)).astype(np.int64)


@pytest.mark.parametrize("config", [None, CONTINUOUS], ids=["discrete", "continuous"])
def test_a_goal_vec_env_of_4_worlds_steps_the_same_bits_as_4_single_goal_envs(config: dict | None) -> None:
    n, seed = 4, 21
    actions = random_actions(config, 300, n, seed)
    vec = rlnn.VecEnv(n, config=config, seed=seed, task=NEAR)
    singles = [rlnn.Env(config=config, seed=seed + i, task=NEAR) for i in range(n)]
    assert vec.task == "goal" and vec.observation_size == 11
    assert vec.observation_layout == singles[0].observation_layout
    assert np.array_equal(vec.observations, np.stack([e.observation for e in singles]))
    assert np.array_equal(vec.goals, np.array([e.goal for e in singles], dtype=np.float32))
    ended = np.zeros(n, dtype=bool)
    successes = timeouts = 0
    for t in range(actions.shape[0]):
        obs, rewards, collided, info = vec.step(actions[t], reset=ended.copy())
        for i, env in enumerate(singles):
            if ended[i]:  # the next-step autoreset: a new episode, reward 0
                expected_obs, reward, hit = env.reset(), 0.0, False
                single = {"terminated": False, "truncated": False, "is_success": False, "goal_distance": env.goal_distance}
            else:
                expected_obs, reward, hit, single = env.step(actions[t, i])
            assert np.array_equal(obs[i], expected_obs), f"world {i} at step {t}"
            assert rewards[i] == np.float32(reward) and collided[i] == hit
            for key in ("terminated", "truncated", "is_success"):
                assert info[key][i] == single[key], (key, i, t)
            assert info["goal_distance"][i] == np.float32(single["goal_distance"])
            assert tuple(info["goal"][i]) == env.goal
        successes += int(info["is_success"].sum())
        timeouts += int(info["truncated"].sum())
        ended = info["terminated"] | info["truncated"]
    assert successes > 0 and timeouts > 0, (successes, timeouts)


def test_a_wander_vec_env_reports_no_goal_keys() -> None:
    vec = rlnn.VecEnv(2)
    assert vec.task == "wander" and vec.goals is None and vec.goal_distances is None
    info = vec.step(np.zeros(2, dtype=np.int64))[3]
    assert not {"truncated", "is_success", "goal_distance", "goal"} & set(info)


def test_is_success_turns_true_when_every_world_drives_onto_its_listed_goal(tmp_path) -> None:
    vec = rlnn.VecEnv(3, map=corridor(tmp_path), task={"kind": "goal"})
    assert np.allclose(vec.goal_distances, 2.0)
    for step in range(1, 100):
        _, rewards, _, info = vec.step(np.zeros(3, dtype=np.int64))  # FORWARD, straight at it
        if info["is_success"].any():
            break
    # 1.7 m to the 0.3 m radius at 5 cm a step: the 34th step, or the 35th by rounding.
    assert step in (34, 35) and info["is_success"].all() and info["terminated"].all()
    assert (info["goal_distance"] <= 0.3).all() and (rewards > 1.0).all()
    _, rewards, _, info = vec.step(np.zeros(3, dtype=np.int64), reset=info["terminated"])
    assert not info["is_success"].any() and (rewards == 0).all() and np.allclose(info["goal_distance"], 2.0)


@pytest.mark.parametrize("env_id", [POINT_GOAL_ID, POINT_GOAL_CONTINUOUS_ID])
def test_make_vec_of_point_goal_is_the_native_vector_env_and_matches_a_sync_vector_env(env_id: str) -> None:
    n, seed = 4, 5
    native = gym.make_vec(env_id, num_envs=n, task=NEAR)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", task=NEAR)
    assert isinstance(native.unwrapped, PointGoalVectorEnv) and isinstance(sync, gym.vector.SyncVectorEnv)
    assert native.single_action_space == sync.single_action_space
    assert native.single_observation_space == sync.single_observation_space
    assert native.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    continuous = env_id == POINT_GOAL_CONTINUOUS_ID
    actions = random_actions(CONTINUOUS if continuous else None, 300, n, seed)
    a_obs, a_info = native.reset(seed=seed)
    b_obs, b_info = sync.reset(seed=seed)
    assert np.array_equal(a_obs, b_obs)
    assert np.array_equal(a_info["goal"], b_info["goal"])
    ended = 0
    for t in range(actions.shape[0]):
        a = native.step(actions[t])
        b = sync.step(actions[t])
        for x, y in zip(a[:4], b[:4]):
            assert np.array_equal(x, y), t
        assert native.observation_space.contains(a[0])
        for key in ("is_success", "goal_distance", "goal", "collided", "pose", "steps"):
            assert np.array_equal(a[4][key], b[4][key]), (key, t)
            assert np.array_equal(a[4][f"_{key}"], b[4][f"_{key}"]), (key, t)
        ended += int((a[2] | a[3]).sum())
        assert a[4]["is_success"].dtype == np.bool_
    assert ended > 0
    assert a[4]["goal_distance"].dtype == b[4]["goal_distance"].dtype
    native.close()
    sync.close()


def test_same_step_autoreset_keeps_the_ended_episodes_last_observation_and_goal(tmp_path) -> None:
    envs = PointGoalVectorEnv(2, map=corridor(tmp_path, goal_x=1.5), task={"goal": {"sample": False}}, autoreset_mode=AutoresetMode.SAME_STEP)
    envs.reset(seed=0)
    for _ in range(20):
        obs, _, term, _, info = envs.step(np.zeros(2, dtype=np.int64))
        if term.any():
            break
    assert term.all() and info["final_info"]["is_success"].all()
    assert (info["final_info"]["goal_distance"] <= 0.3).all()
    assert np.allclose(info["goal_distance"], 0.5) and (info["steps"] == 0).all()
    assert not info["is_success"].any()
    assert info["final_obs"][0][-3] == pytest.approx(info["final_info"]["goal_distance"][0] / 10.0, abs=1e-6)


def test_a_continuous_action_to_a_discrete_goal_vec_env_and_nan_actions_raise_naming_them() -> None:
    discrete = PointGoalVectorEnv(2)
    discrete.reset(seed=0)
    with pytest.raises((TypeError, ValueError), match="action"):
        discrete.step(np.full((2, 2), 0.5, dtype=np.float32))
    continuous = gym.make_vec(POINT_GOAL_CONTINUOUS_ID, num_envs=2)
    continuous.reset(seed=0)
    with pytest.raises(rlnn.ArgumentError, match=r"^world 1's continuous action \[NaN, 0\]: forward is NaN"):
        continuous.step(np.array([[0.5, 0.0], [np.nan, 0.0]], dtype=np.float32))
    with pytest.raises(rlnn.ArgumentError, match="render_mode must be None or 'rgb_array', got 'human'"):
        PointGoalVectorEnv(2, render_mode="human")


# --- several robots, each with its own goal --------------------------------------------------

pettingzoo = pytest.importorskip("pettingzoo")
from pettingzoo.test import parallel_api_test  # noqa: E402

from rlnn.envs.multi_robot import MultiRobotEnv  # noqa: E402

SAMPLED = {"kind": "goal", "goal": {"sample": True}}


def goal_entries(obs: np.ndarray, pose: np.ndarray, goal: np.ndarray, max_distance: float = 10.0) -> None:
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    bearing = np.arctan2(dy, dx) - pose[2]
    expected = [min(np.hypot(dx, dy) / max_distance, 1.0), np.sin(bearing), np.cos(bearing)]
    np.testing.assert_allclose(obs[-3:], expected, atol=1e-5)


@pytest.mark.parametrize("config", [None, CONTINUOUS], ids=["discrete", "continuous"])
def test_the_goal_multi_robot_env_passes_pettingzoos_parallel_api_test(config: dict | None) -> None:
    # Near goals and short episodes: robots reach goals and time out during the test.
    parallel_api_test(MultiRobotEnv(robots=4, config=config, task=NEAR, max_steps=300), num_cycles=300)


def test_every_robot_has_its_own_goal_and_its_goal_entries_are_its_own() -> None:
    env = MultiRobotEnv(robots=4, task=SAMPLED, seed=0)
    obs, infos = env.reset(seed=3)
    goals = env.core.goal
    assert goals.shape == (4, 2) and len({tuple(g) for g in goals}) == 4, goals
    for k, a in enumerate(env.agents):
        assert obs[a].shape == (11,) and env.observation_space(a).shape == (11,)
        assert np.array_equal(infos[a]["goal"], goals[k])
        goal_entries(obs[a], env.core.pose[k], goals[k])
    obs, _, _, _, infos = env.step({a: 0 for a in env.agents})
    for k, a in enumerate(env.agents):
        goal_entries(obs[a], infos[a]["pose"], infos[a]["goal"])
        assert infos[a]["goal_distance"] == pytest.approx(float(np.hypot(*(infos[a]["goal"] - infos[a]["pose"][:2]))), abs=1e-5)


def test_each_robots_reward_is_its_own_progress_towards_its_own_goal() -> None:
    env = MultiRobotEnv(robots=3, task=SAMPLED, seed=0)
    env.reset(seed=1)
    before = env.core.goal_distance.copy()
    _, rewards, _, _, infos = env.step({a: 0 for a in env.agents})
    for k, a in enumerate(env.agents):
        if infos[a]["collided"]:
            continue
        progress = before[k] - infos[a]["goal_distance"]
        # task.reward: 5 per metre of progress, -0.01 a step.
        assert rewards[a] == pytest.approx(5.0 * progress - 0.01, abs=1e-5)
    assert len({round(r, 6) for r in rewards.values()}) > 1, "robots with different goals progress differently"


def test_a_robot_placed_at_its_goal_succeeds_and_begins_a_new_goal_while_the_others_go_on() -> None:
    env = MultiRobotEnv(robots=3, task=SAMPLED, seed=0)
    env.reset(seed=2)
    goals = env.core.goal.copy()
    gx, gy = goals[1]
    assert env.core.set_pose(1, float(gx), float(gy), 0.0), "the sampled goal is free space"
    obs, rewards, terms, truncs, infos = env.step({a: 3 for a in env.agents})  # turn in place
    assert infos["robot_1"]["is_success"] and infos["robot_1"]["episode_end"] == "reached"
    assert rewards["robot_1"] > 0.9, "the reach reward"
    assert not infos["robot_0"]["is_success"] and infos["robot_0"]["episode_end"] is None
    # PettingZoo: nobody leaves; robot 1 drives on towards a new goal from its start.
    assert env.agents == ["robot_0", "robot_1", "robot_2"] and not any(terms.values()) and not any(truncs.values())
    assert np.array_equal(infos["robot_1"]["goal"], goals[1]) and infos["robot_1"]["goal_distance"] <= 0.3
    assert not np.array_equal(env.core.goal[1], goals[1]) and np.array_equal(env.core.goal[[0, 2]], goals[[0, 2]])
    goal_entries(obs["robot_1"], env.core.pose[1], env.core.goal[1])
    goal_entries(infos["robot_1"]["final_observation"], infos["robot_1"]["pose"], goals[1])
    assert "final_observation" not in infos["robot_0"]


def test_a_timed_out_robot_begins_its_next_episode() -> None:
    env = MultiRobotEnv(robots=2, task={**SAMPLED, "max_steps": 5}, seed=0)
    env.reset(seed=0)
    for t in range(1, 6):
        _, _, terms, truncs, infos = env.step({a: 4 for a in env.agents})  # spinning never arrives
    assert [infos[a]["episode_end"] for a in env.agents] == ["timed_out", "timed_out"]
    assert not any(terms.values()) and not any(truncs.values()) and env.agents
    _, _, _, _, infos = env.step({a: 4 for a in env.agents})
    assert [infos[a]["episode_end"] for a in env.agents] == [None, None]


def test_the_goal_multi_robot_env_repeats_its_episodes_for_a_seed() -> None:
    def run() -> list[np.ndarray]:
        env = MultiRobotEnv(robots=3, task=NEAR, seed=0)
        obs, _ = env.reset(seed=9)
        rng = np.random.default_rng(0)
        out = [np.stack(list(obs.values()))]
        for _ in range(120):
            obs, _, _, _, _ = env.step({a: int(rng.integers(0, 5)) for a in env.agents})
            out.append(np.stack(list(obs.values())))
        return out

    for x, y in zip(run(), run()):
        assert np.array_equal(x, y)


def test_nan_and_wrong_kind_actions_to_the_goal_multi_robot_env_raise_naming_the_agent() -> None:
    env = MultiRobotEnv(robots=2, task=SAMPLED, config=CONTINUOUS, seed=0)
    env.reset(seed=0)
    with pytest.raises(rlnn.ArgumentError, match="robot_1's action.*NaN"):
        env.step({"robot_0": np.array([0.5, 0.0]), "robot_1": np.array([np.nan, 0.0])})
    discrete = MultiRobotEnv(robots=2, task=SAMPLED, seed=0)
    discrete.reset(seed=0)
    with pytest.raises(TypeError, match="robot_0's action"):
        discrete.step({"robot_0": np.array([0.5, 0.0], dtype=np.float32), "robot_1": 0})


def test_a_wander_multi_robot_env_has_no_goal_infos() -> None:
    env = MultiRobotEnv(robots=2, seed=0)
    _, infos = env.reset(seed=0)
    assert infos == {"robot_0": {}, "robot_1": {}} and env.core.goal is None
    _, _, _, _, infos = env.step({a: 0 for a in env.agents})
    assert "is_success" not in infos["robot_0"]
