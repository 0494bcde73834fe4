"""Moving obstacles from Python (issue 15): their poses through the Env, the Gymnasium env's info
and frames, the same trajectories as the CLI's for the same seed, and one-line errors for bad motion."""

from __future__ import annotations

import subprocess

import gymnasium as gym
import numpy as np
import pytest

import rlnn
from test_train import cli_binary
from rlnn.envs import ObstacleAvoidanceEnv

MOVERS = """name = "movers"
[arena]
width = 6.0
height = 6.0
[start]
x = 1.0
y = 1.0
[[obstacles]]
shape = "box"
center = [4.0, 4.0]
half_extents = [0.3, 0.2]
[[obstacles]]
shape = "circle"
center = [2.0, 3.0]
radius = 0.3
[obstacles.motion]
kind = "waypoints"
points = [[2.0, 3.0], [5.0, 3.0]]
speed = 0.5
mode = "pingpong"
[[obstacles]]
shape = "circle"
center = [3.0, 5.0]
radius = 0.2
[obstacles.motion]
kind = "random_walk"
speed = 0.6
"""


@pytest.fixture
def map_file(tmp_path):
    path = tmp_path / "movers.toml"
    path.write_text(MOVERS)
    return path


def test_env_reports_where_the_movers_are(map_file):
    env = rlnn.Env(str(map_file), seed=4)
    assert env.mover_indices == [1, 2]
    origins = env.mover_origins
    assert origins.dtype == np.float32 and origins.shape == (2, 2)
    np.testing.assert_array_equal(origins, [[2.0, 3.0], [3.0, 5.0]])
    np.testing.assert_array_equal(env.mover_positions(), origins)
    for _ in range(10):
        _, _, _, info = env.step(3)
    # 10 steps of 0.1 s at 0.5 m/s along +x.
    np.testing.assert_allclose(info["mover_positions"][0], [2.5, 3.0], atol=1e-5)
    np.testing.assert_array_equal(info["mover_positions"], env.mover_positions())
    env.reset()
    np.testing.assert_array_equal(env.mover_positions(), origins)
    assert "mover_positions" not in rlnn.Env("paper").step(0)[3]
    assert rlnn.Env("paper").mover_positions().shape == (0, 2)


def test_the_same_seed_gives_the_same_trajectories_and_another_seed_does_not(map_file):
    def walk(seed):
        env = rlnn.Env(str(map_file), seed=seed)
        return np.array([env.step(k % 5)[3]["mover_positions"] for k in range(200)])

    a = walk(7)
    np.testing.assert_array_equal(a, walk(7))
    assert not np.array_equal(a[:, 1], walk(8)[:, 1])
    # The waypoint mover does not depend on the seed.
    np.testing.assert_array_equal(a[:, 0], walk(8)[:, 0])


def test_gymnasium_env_draws_the_movers_where_they_are(map_file):
    env = ObstacleAvoidanceEnv(map=str(map_file), render_mode="rgb_array")
    _, info = env.reset(seed=1)
    assert info["mover_positions"].shape == (2, 2)
    first = env.render()
    for _ in range(20):
        env.step(3)
    later = env.render()
    # The robot only turned: what changed in the frame is the movers'.
    assert first.shape == later.shape and (first != later).any(axis=2).sum() > 50
    env.close()
    from gymnasium.utils.env_checker import check_env

    check_env(ObstacleAvoidanceEnv(map=str(map_file)), skip_render_check=True)


def test_vec_env_reports_each_worlds_movers(map_file):
    vec = rlnn.VecEnv(2, str(map_file), seed=3)
    np.testing.assert_array_equal(vec.mover_origins, [[2.0, 3.0], [3.0, 5.0]])
    vec.step(np.array([3, 3]))
    assert vec.mover_positions(1).shape == (2, 2)
    with pytest.raises(rlnn.ArgumentError, match="out of range"):
        vec.mover_positions(2)


def test_training_among_movers_is_the_same_from_python_and_the_cli(map_file, tmp_path):
    cli_out = tmp_path / "cli"
    subprocess.run(
        [str(cli_binary()), "train", "--map", str(map_file), "--epochs", "2", "--steps-per-epoch", "200",
         "--seed", "5", "--out", str(cli_out), "--quiet"],
        check=True,
    )
    py_out = tmp_path / "py"
    rlnn.train(map=str(map_file), epochs=2, steps_per_epoch=200, seed=5, out=py_out, progress=False)
    for name in ("metrics.csv", "trajectories.csv", "model.safetensors"):
        assert (cli_out / name).read_bytes() == (py_out / name).read_bytes(), name


def test_a_bad_motion_raises_map_error_naming_the_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(MOVERS.replace("speed = 0.6", "speed = 9.0"))
    with pytest.raises(rlnn.MapError, match=r"obstacles\[2\]\.motion\.speed: must be a speed above 0 and at most 5 m/s"):
        rlnn.Env(str(path))
    path.write_text(MOVERS.replace('kind = "random_walk"', 'kind = "teleport"'))
    # A key the schema does not know is a parse error, as for every other table of a map.
    with pytest.raises(rlnn.ParseError, match="unknown variant `teleport`, expected one of `waypoints`"):
        rlnn.Map.load(str(path))


def test_the_built_in_worlds_of_issue_15_move():
    assert {"warehouse", "office"} <= set(rlnn.builtin_maps())
    warehouse = rlnn.Env("warehouse", seed=0)
    assert len(warehouse.mover_indices) == 6
    kinds = sorted(rlnn.Map.builtin("warehouse").obstacles[i]["motion"]["kind"] for i in warehouse.mover_indices)
    assert kinds == ["bounce", "bounce", "random_walk", "random_walk", "waypoints", "waypoints"]
    # The office's walls come from its embedded grid image: far more boxes than its 2 movers.
    office = rlnn.Map.builtin("office")
    assert office.width == 12.0 and office.height == 8.0 and len(office.obstacles) > 20
    assert rlnn.Env("office").mover_indices == [0, 1]
