"""The 2D LiDAR from Python: `rlnn.Env` takes it as env settings, the Gymnasium envs' spaces
follow its beam count, frames draw its beams, and its bad keys raise typed errors."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlnn
from rlnn.envs import ENV_ID, ObstacleAvoidanceEnv

LIDAR = {"sensors": {"kind": "lidar", "beams": 180, "fov_deg": 360.0, "range_m": 5.0}}


def test_an_env_with_a_lidar_observes_one_reading_per_beam() -> None:
    env = rlnn.Env("paper", config=LIDAR, seed=0)
    obs = env.reset(seed=0)
    assert obs.shape == (180,) and obs.dtype == np.float32
    assert env.observation_size == 180
    assert np.all((obs >= 0.0) & (obs <= 1.0))
    # Within 5 m of the paper map's start most beams meet a wall or an obstacle.
    assert np.mean(obs < 1.0) > 0.5
    angles = env.sensor_angles_deg
    assert len(angles) == 180 and angles[0] == pytest.approx(-179.0) and angles[-1] == pytest.approx(179.0)
    assert env.sensor_reach == pytest.approx(5.0 - env.robot_radius)
    sensors = env.config["sensors"]
    assert sensors["kind"] == "lidar" and sensors["beams"] == 180 and "angles_deg" not in sensors
    obs, _, _, _ = env.step(0)
    assert obs.shape == (180,)


def test_the_default_env_config_has_no_lidar_keys() -> None:
    sensors = rlnn.Env().config["sensors"]
    assert "kind" not in sensors and "beams" not in sensors
    assert len(sensors["angles_deg"]) == 8


def test_seeded_dropout_repeats_and_another_seed_differs() -> None:
    config = {"sensors": {"kind": "lidar", "beams": 32, "range_m": 10.0, "dropout": 0.3, "noise_std": 0.01}}

    def scans(seed: int) -> np.ndarray:
        env = rlnn.Env("empty", config=config, seed=seed)
        out = [env.reset(seed=seed).copy()]
        for _ in range(20):
            out.append(env.step(4)[0].copy())
        return np.stack(out)

    a = scans(3)
    np.testing.assert_array_equal(a, scans(3))
    assert not np.array_equal(a, scans(4))
    # In the 5 m room every wall is in range: a 1.0 is a dropped beam.
    assert 0.2 < float(np.mean(a == 1.0)) < 0.4


def test_the_gymnasium_envs_spaces_follow_the_beam_count_and_check_env_passes() -> None:
    config = {"sensors": {"kind": "lidar", "beams": 24, "fov_deg": 270.0, "range_m": 3.5}}
    env = gym.make(ENV_ID, config=config, render_mode="rgb_array")
    assert env.observation_space == gym.spaces.Box(0, 1, (24,), np.float32)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (24,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(ENV_ID, config=config, render_mode="rgb_array").unwrapped, skip_render_check=False)
    frame = env.render()
    assert frame is not None and frame.ndim == 3 and frame.dtype == np.uint8
    vec = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", config=config)
    assert vec.single_observation_space == gym.spaces.Box(0, 1, (24,), np.float32)
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (3, 24)


def test_a_frame_draws_the_lidars_beams() -> None:
    env = ObstacleAvoidanceEnv(map="empty", config={"sensors": {"kind": "lidar", "beams": 90, "range_m": 1.0}}, render_mode="rgb_array")
    env.reset(seed=0)
    lidar = env.render()
    ir = ObstacleAvoidanceEnv(map="empty", render_mode="rgb_array")
    ir.reset(seed=0)
    plain = ir.render()
    assert lidar is not None and plain is not None and lidar.shape == plain.shape
    # 90 beams drawn out to 1 m cover more of the floor than 8 IR cones of 0.8 m past the body.
    white = np.all(lidar == 255, axis=2).sum()
    assert white < np.all(plain == 255, axis=2).sum()


@pytest.mark.parametrize(
    ("sensors", "key"),
    [
        ({"beams": 0}, "env.sensors.beams"),
        ({"beams": 100000}, "env.sensors.beams"),
        ({"fov_deg": 0.0}, "env.sensors.fov_deg"),
        ({"fov_deg": float("nan")}, "sensors.fov_deg"),  # refused as the dict is read
        ({"fov_deg": 361.0}, "env.sensors.fov_deg"),
        ({"range_m": 0.0}, "env.sensors.range_m"),
        ({"range_m": -2.0}, "env.sensors.range_m"),
        ({"dropout": 1.5}, "env.sensors.dropout"),
    ],
)
def test_bad_lidar_values_raise_a_config_error_naming_the_key(sensors: dict[str, float], key: str) -> None:
    with pytest.raises(rlnn.ConfigError, match=key.replace(".", r"\.")) as caught:
        rlnn.Env(config={"sensors": {"kind": "lidar", **sensors}})
    assert "\n" not in str(caught.value)


def test_keys_of_the_other_sensor_kind_raise_a_parse_error_naming_them() -> None:
    with pytest.raises(rlnn.ParseError, match=r"`angles_deg` is the IR sensors' key"):
        rlnn.Env(config={"sensors": {"kind": "lidar", "angles_deg": [0.0]}})
    with pytest.raises(rlnn.ParseError, match=r"`beams` is a LiDAR's key"):
        rlnn.Env(config={"sensors": {"beams": 16}})
