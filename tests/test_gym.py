"""The Gymnasium surface: check_env in both modes, make / make_vec after a bare `import rlnn`,
the native vector env's autoreset modes, rendering."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import rlnn
from rlnn.envs import ENV_ID, ObstacleAvoidanceEnv, ObstacleAvoidanceVectorEnv


@pytest.mark.parametrize("mode", ["continuing", "episodic"])
def test_check_env_passes(mode: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker's warnings count as failures here
        check_env(gym.make(ENV_ID, mode=mode, render_mode="rgb_array").unwrapped, skip_render_check=False)
        check_env(gym.make(ENV_ID, mode=mode).unwrapped)
        check_env(ObstacleAvoidanceEnv(mode=mode), skip_render_check=True)


def test_make_after_import_rlnn() -> None:
    env = gym.make("rlnn/ObstacleAvoidance-v0")
    assert isinstance(env.unwrapped, ObstacleAvoidanceEnv)
    assert env.spec is not None and env.spec.max_episode_steps == 1000
    assert env.observation_space == gym.spaces.Box(0, 1, (8,), np.float32)
    assert env.action_space == gym.spaces.Discrete(5)


def test_continuing_mode_is_truncated_after_one_epoch() -> None:
    env = gym.make(ENV_ID, map="empty")
    env.reset(seed=0)
    collisions = 0
    for t in range(1, 1001):
        _, _, terminated, truncated, info = env.step(0)
        collisions += info["collided"]
        assert not terminated
        assert info["collisions"] == collisions
        assert truncated == (t == 1000)
    assert collisions > 0  # forward only: it hits the wall, goes back to start, again


def test_episodic_mode_terminates_on_collision() -> None:
    env = gym.make(ENV_ID, map="empty", mode="episodic")
    env.reset(seed=0)
    for _ in range(1000):
        _, reward, terminated, truncated, info = env.step(0)
        if terminated:
            assert info["collided"] and reward == pytest.approx(-1.0)
            break
    else:
        pytest.fail("never terminated")


def test_info_has_collided_pose_and_count() -> None:
    env = ObstacleAvoidanceEnv()
    _, info = env.reset(seed=1)
    assert info["collisions"] == 0 and info["steps"] == 0
    assert info["pose"].dtype == np.float32 and info["pose"].shape == (3,)
    _, _, _, _, info = env.step(0)
    assert set(info) >= {"collided", "pose", "steps", "collisions"}


def test_seeding_through_reset_and_np_random() -> None:
    config = {"sensors": {"noise_std": 0.05}}
    a, b = ObstacleAvoidanceEnv(config=config), ObstacleAvoidanceEnv(config=config)
    assert np.array_equal(a.reset(seed=3)[0], b.reset(seed=3)[0])
    assert not np.array_equal(a.reset(seed=3)[0], b.reset(seed=4)[0])


def test_reset_options_pose() -> None:
    env = ObstacleAvoidanceEnv(map="empty")
    _, info = env.reset(options={"pose": (2.0, 3.0, 0.5)})
    assert info["pose"] == pytest.approx([2.0, 3.0, 0.5])
    with pytest.raises(ValueError, match="does not fit"):
        env.reset(options={"pose": (0.0, 0.0, 0.0)})


def test_bad_mode_and_action_raise() -> None:
    with pytest.raises(ValueError, match="mode"):
        ObstacleAvoidanceEnv(mode="forever")  # type: ignore[arg-type]
    env = ObstacleAvoidanceEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="out of range"):
        env.step(9)


def test_rgb_array_render_draws_the_world() -> None:
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(20):
        env.step(2)
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.shape[1] == 480
    colours = np.unique(frame.reshape(-1, 3), axis=0)
    assert len(colours) > 5  # walls, obstacles, robot, rays, trail
    env.close()


def test_human_render_runs_headless(monkeypatch: pytest.MonkeyPatch) -> None:
    import matplotlib

    matplotlib.use("Agg", force=True)
    env = ObstacleAvoidanceEnv(render_mode="human")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Agg cannot show a window
        env.reset(seed=0)
        env.step(0)
        assert env.render() is None
    env.close()


# --- the native vector env --------------------------------------------------------------------


def test_make_vec_uses_the_native_vector_env() -> None:
    envs = gym.make_vec(ENV_ID, num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, ObstacleAvoidanceVectorEnv)
    assert envs.unwrapped.max_episode_steps == 1000
    obs, info = envs.reset(seed=0)
    assert obs.shape == (4, 8) and obs.dtype == np.float32
    obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
    assert rew.shape == (4,) and term.dtype == np.bool_ and trunc.dtype == np.bool_
    assert info["pose"].shape == (4, 3) and info["_pose"].all()
    envs.close()


def rollouts(envs: gym.vector.VectorEnv, actions: np.ndarray, seed: int):
    obs, _ = envs.reset(seed=seed)
    out = [obs]
    rewards, terms, truncs, final = [], [], [], []
    for a in actions:
        obs, r, te, tr, info = envs.step(a)
        out.append(obs)
        rewards.append(r)
        terms.append(te)
        truncs.append(tr)
        final.append([None if o is None else np.asarray(o) for o in info.get("final_obs", [None] * len(a))])
    return np.stack(out), np.stack(rewards), np.stack(terms), np.stack(truncs), final


@pytest.mark.parametrize("autoreset_mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("mode", ["continuing", "episodic"])
def test_native_vector_env_matches_sync_vector_env(autoreset_mode: AutoresetMode, mode: str) -> None:
    n, kwargs = 3, {"map": "corridor", "mode": mode, "config": {"sensors": {"noise_std": 0.05}}}
    actions = np.random.default_rng(0).integers(0, 5, (160, n))
    native = ObstacleAvoidanceVectorEnv(n, max_episode_steps=50, autoreset_mode=autoreset_mode, **kwargs)
    sync = gym.vector.SyncVectorEnv(
        [lambda: gym.wrappers.TimeLimit(ObstacleAvoidanceEnv(**kwargs), 50) for _ in range(n)],
        autoreset_mode=autoreset_mode,
    )
    a, b = rollouts(native, actions, 11), rollouts(sync, actions, 11)
    for x, y in zip(a[:4], b[:4]):
        assert np.array_equal(x, y)
    assert a[3].any(), "episodes of 50 steps must have been truncated"
    for fa, fb in zip(a[4], b[4]):
        for oa, ob in zip(fa, fb):
            assert (oa is None) == (ob is None)
            if oa is not None:
                assert np.array_equal(oa, ob)


def test_disabled_autoreset_needs_reset_mask() -> None:
    envs = ObstacleAvoidanceVectorEnv(2, map="empty", mode="episodic", autoreset_mode=AutoresetMode.DISABLED)
    envs.reset(seed=0)
    done = np.zeros(2, dtype=bool)
    for _ in range(400):
        _, _, term, trunc, _ = envs.step(np.zeros(2, dtype=np.int64))
        done = term | trunc
        if done.any():
            break
    assert done.any()
    _, info = envs.reset(options={"reset_mask": done})
    assert (info["steps"][done] == 0).all()


def test_vector_env_render_gives_one_frame_per_world() -> None:
    envs = ObstacleAvoidanceVectorEnv(2, render_mode="rgb_array")
    envs.reset(seed=0)
    frames = envs.render()
    assert frames is not None and len(frames) == 2 and frames[0].dtype == np.uint8


def test_vector_env_frames_match_the_single_envs_with_their_trails() -> None:
    # Straight ahead the robot meets the polygon in front of the start, goes back to the start and
    # meets it again: the trails hold a break; world i must draw as a single env seeded 7 + i.
    n, steps = 2, 150
    envs = ObstacleAvoidanceVectorEnv(n, render_mode="rgb_array")
    singles = [ObstacleAvoidanceEnv(render_mode="rgb_array") for _ in range(n)]
    envs.reset(seed=7)
    for i, env in enumerate(singles):
        env.reset(seed=7 + i)
    collisions = 0
    for t in range(steps):
        actions = np.array([2, 2 if t % 3 else 0])
        _, _, _, _, info = envs.step(actions)
        collisions += int(info["collided"].sum())
        for i, env in enumerate(singles):
            env.step(int(actions[i]))
    assert collisions > 0
    frames = envs.render()
    assert frames is not None
    blank = ObstacleAvoidanceVectorEnv(n, render_mode="rgb_array")
    blank.reset(seed=7)
    blank_frames = blank.render()
    assert blank_frames is not None
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(frames[i], env.render())
        # A drawn trail: the frame differs from a freshly reset world's beyond the robot's move.
        assert (frames[i] != blank_frames[i]).any(axis=2).sum() > 200


def test_registration_is_idempotent() -> None:
    rlnn.envs.register_envs()
    assert ENV_ID in gym.registry
