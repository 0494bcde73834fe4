"""Frames drawn in Rust (rlnn.FrameRenderer) as the envs' rgb_array frames, GIFs of them
(rlnn.write_gif), and `rlnn render` writing a GIF of a trained run."""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

import rlnn
from rlnn.envs import ObstacleAvoidanceEnv
from rlnn.envs.rendering import Renderer
from test_train import cli_binary

ORANGE = (0xFF, 0x7F, 0x0E)


def robot_pixel(env: ObstacleAvoidanceEnv, frame: np.ndarray) -> tuple[int, ...]:
    """The frame's pixel half a radius behind the robot's centre (inside its body, off its
    heading line), for the paper map (8 m and 0.1 m walls across the frame)."""
    x, y, theta = env.unwrapped.core.pose
    r = env.unwrapped.core.robot_radius
    px, py = x - 0.5 * r * np.cos(theta), y - 0.5 * r * np.sin(theta)
    scale = frame.shape[1] / 8.2
    return tuple(int(v) for v in frame[int((8.1 - py) * scale), int((px + 0.1) * scale)])


def test_rgb_array_frames_are_uint8_and_follow_the_robot() -> None:
    env = ObstacleAvoidanceEnv(render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first is not None and first.dtype == np.uint8 and first.shape == (480, 480, 3)
    assert robot_pixel(env, first) == ORANGE
    for _ in range(15):
        env.step(0)  # FORWARD
    later = env.render()
    assert later is not None and robot_pixel(env, later) == ORANGE
    assert (first != later).any(axis=2).sum() > 200
    # Drawing the same state again gives the same bytes.
    again = env.render()
    assert again is not None
    np.testing.assert_array_equal(later, again)
    env.close()


def test_the_env_frames_are_the_rust_renderers_frames() -> None:
    env = rlnn.Env(seed=0)
    sensors = env.config["sensors"]
    direct = rlnn.FrameRenderer(env.map, env.robot_radius, sensors["angles_deg"], sensors["range"])
    wrapped = Renderer(env.map, env.robot_radius, sensors["angles_deg"], sensors["range"])
    trail = [(1.0, 1.0), (1.2, 1.1), (float("nan"), float("nan")), (2.0, 2.0), (2.1, 2.3)]
    wrapped.draw(env.pose, env.sensor_distances(), trail)
    frame = direct.draw([env.pose], [env.sensor_distances()], [trail])
    assert (direct.width, direct.height) == (480, 480)
    np.testing.assert_array_equal(wrapped.rgb(), frame)


def test_frame_renderer_refuses_what_does_not_fit() -> None:
    env = rlnn.Env(seed=0)
    renderer = rlnn.FrameRenderer("paper", env.robot_radius, [0.0, 90.0], 0.8)
    with pytest.raises(rlnn.ArgumentError, match="expected 2 sensor distances"):
        renderer.draw([env.pose], [[0.8]])
    with pytest.raises(rlnn.ArgumentError, match="one row of distances per pose"):
        renderer.draw([env.pose], [])
    with pytest.raises(rlnn.ArgumentError, match="4096"):
        rlnn.FrameRenderer("paper", 0.25, [0.0], 0.8, width=10_000)


def test_write_gif_writes_every_frame(tmp_path: Path) -> None:
    env = ObstacleAvoidanceEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frames = []
    for _ in range(6):
        env.step(2)
        frame = env.render()
        assert frame is not None
        frames.append(frame)
    path = rlnn.write_gif(tmp_path / "run.gif", frames, fps=10)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames == 6 and gif.size == (480, 480)
        assert gif.convert("RGB").getpixel((240, 2)) == (0x55, 0x55, 0x55)  # the top wall
    with pytest.raises(rlnn.ArgumentError, match="one size"):
        rlnn.write_gif(tmp_path / "bad.gif", [frames[0], frames[0][:100]])
    assert not (tmp_path / "bad.gif").exists()
    env.close()


def test_rlnn_render_writes_a_gif_of_a_trained_run(tmp_path: Path, tiny_config: dict[str, Any]) -> None:
    run = tmp_path / "run"
    rlnn.train(tiny_config, out=run, progress=False)
    gif = tmp_path / "run.gif"
    proc = subprocess.run(
        [str(cli_binary()), "render", "--model", str(run), "--out", str(gif), "--steps", "30"],
        capture_output=True, text=True,
    )
    assert proc.returncode == 0, proc.stderr
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.n_frames == 15 and image.size == (480, 480)


GOAL = (0x00, 0x99, 0x66)
PATH = (0xCC, 0x99, 0xFF)


def world_pixel(frame: np.ndarray, map: rlnn.Map, x: float, y: float) -> tuple[int, ...]:
    """The frame's pixel at world point (x, y)."""
    t = map.wall_thickness
    scale = frame.shape[1] / (map.width + 2 * t)
    return tuple(int(v) for v in frame[int((map.height + t - y) * scale), int((x + t) * scale)])


def near_path(frame: np.ndarray) -> int:
    """How many pixels are the path's colour, or within a few units of it."""
    return int((np.abs(frame.astype(int) - PATH).sum(axis=2) <= 12).sum())


def test_point_goal_frames_show_the_goal_and_the_path_and_a_wander_frame_neither() -> None:
    env = rlnn.envs.PointGoalEnv(render_mode="rgb_array")
    env.reset(seed=3)
    frame = env.render()
    assert frame is not None and frame.dtype == np.uint8
    core = env.core
    assert core.goal is not None and core.goal_radius == pytest.approx(0.3)
    assert world_pixel(frame, core.map, *core.goal) == GOAL
    assert near_path(frame) > 30
    # A new episode shows its own goal.
    for _ in range(400):
        _, _, terminated, truncated, _ = env.step(3)
        if terminated or truncated:
            break
    assert truncated, "turning in place runs out of steps"
    env.reset()
    again = env.render()
    assert again is not None and world_pixel(again, core.map, *core.goal) == GOAL
    env.close()

    wander = ObstacleAvoidanceEnv(render_mode="rgb_array")
    wander.reset(seed=3)
    for _ in range(20):
        wander.step(0)
    plain = wander.render()
    assert plain is not None
    assert not (plain == GOAL).all(axis=2).any()
    assert near_path(plain) == 0


def test_point_goal_vector_frames_show_each_worlds_goal_as_the_single_env_draws_it() -> None:
    task = {"kind": "goal", "goal": {"sample": True}, "start": {"sample": True}}
    vec = rlnn.envs.PointGoalVectorEnv(3, task=task, render_mode="rgb_array")
    singles = [rlnn.envs.PointGoalEnv(task=task, render_mode="rgb_array") for _ in range(3)]
    vec.reset(seed=5)
    for i, single in enumerate(singles):
        single.reset(seed=5 + i)
    actions = np.random.default_rng(0).integers(0, 5, (6, 3))
    ended = False
    for t in range(len(actions) + 1):
        frames = vec.render()
        assert frames is not None and len(frames) == 3
        goals = vec.core.goals
        assert goals is not None and vec.core.goal_radius == pytest.approx(0.3)
        for i, single in enumerate(singles):
            assert world_pixel(frames[i], vec.core.map, *goals[i]) == GOAL, f"world {i}, step {t}"
            assert np.array_equal(frames[i], single.render()), f"world {i}, step {t}"
        assert sum(near_path(f) for f in frames) > 30
        if t == len(actions) or ended:
            break
        vec.step(actions[t])
        # Compared up to the first episode's end: the vector env resets an ended world on the
        # next step, the single env when told to.
        ended = any([any(single.step(int(actions[t, i]))[2:4]) for i, single in enumerate(singles)])
    wander = rlnn.envs.ObstacleAvoidanceVectorEnv(2, render_mode="rgb_array")
    wander.reset(seed=5)
    plain = wander.render()
    assert plain is not None and wander.core.goal_radius is None
    assert all(not (f == GOAL).all(axis=2).any() and near_path(f) == 0 for f in plain)


def test_a_lidar_env_draws_its_beams_faint() -> None:
    config = {"sensors": {"kind": "lidar", "beams": 180}}
    env = ObstacleAvoidanceEnv(config=config, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame is not None
    # No beam pixel is the IR rays' full red: each beam is a faint line.
    red = (0xD6, 0x26, 0x29)
    assert not (frame == red).all(axis=2).any()
    reddish = (frame[..., 0].astype(int) - frame[..., 1] > 20) & (frame[..., 1] > 120)
    assert reddish.sum() > 100, "the beams that see walls are drawn"


def test_multi_robot_frames_show_every_robots_goal_as_the_single_env_does_and_a_wander_frame_none() -> None:
    from rlnn.envs import MultiRobotEnv

    task = {"kind": "goal", "goal": {"sample": True}, "start": {"sample": True}}
    env = MultiRobotEnv(map="paper", robots=3, task=task, render_mode="rgb_array", seed=2)
    env.reset(seed=2)
    frame = env.render()
    assert frame is not None and frame.dtype == np.uint8
    core = env.core
    assert core.goal is not None and core.goal_radius == pytest.approx(0.3)
    for gx, gy in core.goal:
        assert world_pixel(frame, core.map, gx, gy) == GOAL
    assert near_path(frame) > 30
    wander = MultiRobotEnv(map="swarm", robots=3, render_mode="rgb_array", seed=2)
    wander.reset(seed=2)
    plain = wander.render()
    assert plain is not None and wander.core.goal_radius is None
    assert not (plain == GOAL).all(axis=2).any() and near_path(plain) == 0
