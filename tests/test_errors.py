"""Every error case raises the documented exception, with a message naming the problem, and
nothing takes the interpreter down."""

from __future__ import annotations

import errno
import re
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

import rlnn
from rlnn import _rlnn

VALUE_ERRORS = [rlnn.ParseError, rlnn.MapError, rlnn.ConfigError, rlnn.ArgumentError, rlnn.FileFormatError]


@pytest.mark.parametrize("cls", VALUE_ERRORS)
def test_value_errors_are_rlnn_and_value_errors(cls: type) -> None:
    assert issubclass(cls, rlnn.RlnnError) and issubclass(cls, ValueError)
    assert cls.__module__ == "rlnn" and cls.__doc__


def test_file_error_classes() -> None:
    assert issubclass(rlnn.FileError, rlnn.RlnnError) and issubclass(rlnn.FileError, OSError)
    assert issubclass(rlnn.MissingFileError, rlnn.FileError) and issubclass(rlnn.MissingFileError, FileNotFoundError)
    assert issubclass(rlnn.DivergedError, rlnn.RlnnError) and not issubclass(rlnn.DivergedError, ValueError)


# --- ParseError: not TOML, or not the schema ----------------------------------------------------


def test_config_file_with_bad_toml(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("epochs = = 3\n")
    with pytest.raises(rlnn.ParseError, match="bad.toml"):
        rlnn.train(path, progress=False)


def test_config_dict_with_unknown_key() -> None:
    with pytest.raises(rlnn.ParseError, match="epoch_count"):
        rlnn.train({"epoch_count": 3}, progress=False)


def test_env_config_dict_with_unknown_key() -> None:
    with pytest.raises(rlnn.ParseError, match="sensor"):
        rlnn.Env(config={"sensor": {}})


def test_env_config_dict_with_wrong_type() -> None:
    with pytest.raises(rlnn.ParseError, match=r"env config dict: reward\.forward: invalid type"):
        rlnn.Env(config={"reward": {"forward": "a lot"}})


@pytest.mark.parametrize(
    ("config", "key"),
    [
        ({"rlnn": {"gamma": "x"}}, "rlnn.gamma"),
        ({"rlnn": {"optimizer": {"learning_rate": [1]}}}, "rlnn.optimizer.learning_rate"),
        ({"env": {"sensors": {"beam_rays": -1}}}, "env.sensors.beam_rays"),
        ({"trajectories": {"longest_of_epochs": [1, "2"]}}, "trajectories.longest_of_epochs[1]"),
        ({"epochs": 1.5}, "epochs"),
    ],
)
def test_a_config_dict_value_of_the_wrong_type_names_its_dotted_key(config: dict, key: str) -> None:
    # As a TOML file's error names its line: the key is what a user of a nested dict needs.
    with pytest.raises(rlnn.ParseError, match=f"config dict: {re.escape(key)}: invalid "):
        rlnn.resolve_config(config)


def test_map_file_with_bad_toml(tmp_path: Path) -> None:
    path = tmp_path / "m.toml"
    path.write_text("name = 'x'\n[arena\n")
    with pytest.raises(rlnn.ParseError, match="m.toml"):
        rlnn.load_map(path)


# --- MapError ---------------------------------------------------------------------------------


def test_unknown_map_name_lists_the_builtins() -> None:
    with pytest.raises(rlnn.MapError, match="unknown map `nowhere`.*paper"):
        rlnn.Env(map="nowhere")


def test_obstacle_on_the_start_pose_names_the_obstacle(tmp_path: Path) -> None:
    path = tmp_path / "m.toml"
    path.write_text(
        'name = "x"\n[arena]\nwidth = 4.0\nheight = 4.0\n[start]\nx = 1.0\ny = 1.0\n'
        '[[obstacles]]\nshape = "circle"\ncenter = [1.1, 1.0]\nradius = 0.3\n'
    )
    with pytest.raises(rlnn.MapError, match=r"obstacles\[0\] \(circle\).*start"):
        rlnn.Env(map=path)


def test_map_dict_that_is_impossible() -> None:
    m = rlnn.load_map("empty").to_dict()
    m["arena"]["width"] = -1.0
    with pytest.raises(rlnn.MapError, match="width"):
        rlnn.Map.from_dict(m)


# --- ConfigError --------------------------------------------------------------------------------


def test_zero_epochs() -> None:
    with pytest.raises(rlnn.ConfigError, match="epochs"):
        rlnn.train(epochs=0, progress=False)


def test_bad_env_value_names_the_key() -> None:
    with pytest.raises(rlnn.ConfigError, match=r"env\.sensors\.range"):
        rlnn.Env(config={"sensors": {"range": -1.0}})


def test_unknown_algo() -> None:
    with pytest.raises(rlnn.ConfigError, match="algo"):
        rlnn.train(algo="sarsa", progress=False)  # type: ignore[arg-type]


def test_non_finite_config_value() -> None:
    with pytest.raises(rlnn.ConfigError, match="forward"):
        rlnn.Env(config={"reward": {"forward": float("nan")}})


# --- ArgumentError: actions, arrays, folders ------------------------------------------------------


@pytest.mark.parametrize("action", [5, -1, 2**40])
def test_out_of_range_action(action: int) -> None:
    with pytest.raises(rlnn.ArgumentError, match=f"action {action} is out of range"):
        rlnn.Env().step(action)


def test_non_integer_action_is_a_type_error() -> None:
    with pytest.raises(TypeError):
        rlnn.Env().step(1.5)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("obs", "problem"),
    [
        (np.zeros(8, dtype=np.float64), "float64"),
        (np.zeros(7, dtype=np.float32), r"\(7,\)"),
        (np.zeros((2, 2, 8), dtype=np.float32), r"\(2, 2, 8\)"),
        (np.zeros((8, 2), dtype=np.float32).T, "C-contiguous"),
        ([0.5] * 8, "list"),
    ],
)
def test_predict_checks_dtype_shape_and_layout(obs: object, problem: str) -> None:
    net = rlnn.train(epochs=1, steps_per_epoch=20, progress=False).model
    with pytest.raises(rlnn.ArgumentError, match=problem):
        net.predict(obs)


@pytest.mark.parametrize(
    ("call", "problem"),
    [
        (lambda: rlnn.generate_map(-1), "seed must be an integer in 0..2\\*\\*64, got -1"),
        (lambda: rlnn.generate_map(2**64), "seed must be an integer in 0..2\\*\\*64, got 18446744073709551616"),
        (lambda: rlnn.generate_map(0, obstacles=-3), "obstacles must be a non-negative integer, got -3"),
        (lambda: rlnn.evaluate("no-such-run", steps=-1), "steps must be a non-negative integer, got -1"),
        (lambda: rlnn.evaluate("no-such-run", seed=-5), "seed must be an integer in 0..2\\*\\*64, got -5"),
    ],
)
def test_experiment_helpers_name_an_out_of_range_int(call: Callable[[], object], problem: str) -> None:
    # Checked before anything runs (the run folder is not even looked at): PyO3's own
    # extraction raised OverflowError, naming neither the argument nor its range.
    with pytest.raises(rlnn.ArgumentError, match=problem):
        call()


def test_experiment_helpers_take_numpy_ints_and_refuse_floats() -> None:
    assert len(rlnn.generate_map(np.int64(3), obstacles=np.int32(5)).obstacles) == 5
    with pytest.raises(TypeError, match="obstacles must be an int, got 2.5"):
        rlnn.generate_map(0, obstacles=2.5)  # type: ignore[arg-type]


def test_qnetwork_from_mismatched_arrays() -> None:
    f = np.float32
    with pytest.raises(rlnn.ArgumentError, match="w2"):
        rlnn.QNetwork(np.zeros((4, 8), f), np.zeros(4, f), np.zeros((5, 3), f), np.zeros(5, f))
    with pytest.raises(rlnn.ArgumentError, match="b1"):
        rlnn.QNetwork(np.zeros((4, 8), f), np.zeros(3, f), np.zeros((5, 4), f), np.zeros(5, f))
    with pytest.raises(rlnn.ArgumentError, match="non-finite"):
        rlnn.QNetwork(np.full((4, 8), np.inf, f), np.zeros(4, f), np.zeros((5, 4), f), np.zeros(5, f))


def test_output_folder_that_holds_a_run(tmp_path: Path) -> None:
    rlnn.train(epochs=1, steps_per_epoch=10, out=tmp_path, progress=False)
    with pytest.raises(rlnn.ArgumentError, match="already holds a run"):
        rlnn.train(epochs=1, steps_per_epoch=10, out=tmp_path, progress=False)
    rlnn.train(epochs=1, steps_per_epoch=10, out=tmp_path, overwrite=True, progress=False)


def test_negative_seed() -> None:
    with pytest.raises(rlnn.ArgumentError, match="seed"):
        rlnn.Env(seed=-1)


def test_bad_render_mode() -> None:
    with pytest.raises(rlnn.ArgumentError, match="render_mode"):
        rlnn.envs.ObstacleAvoidanceEnv(render_mode="ascii")


@pytest.mark.parametrize("action", [2**70, np.uint64(2**63), np.int64(-(2**63))])
def test_huge_actions_are_out_of_range_not_overflow(action: object) -> None:
    with pytest.raises(rlnn.ArgumentError, match="is out of range"):
        rlnn.Env().step(action)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "action",
    [True, np.bool_(False), 1.7, np.float64(1.0), np.float32(2), "1", None, np.array([1]), [1]],
    ids=["bool", "np.bool", "float", "np.float64", "np.float32", "str", "None", "1-d array", "list"],
)
def test_non_integer_actions_name_the_action(action: object) -> None:
    with pytest.raises(TypeError, match="action must be an int"):
        rlnn.Env().step(action)  # type: ignore[arg-type]


def test_numpy_integer_and_0d_actions_are_accepted() -> None:
    expected = rlnn.Env().step(2)
    for action in (np.int8(2), np.uint16(2), np.int64(2), np.array(2)):
        obs, reward, _, info = rlnn.Env().step(action)  # type: ignore[arg-type]
        assert np.array_equal(obs, expected[0]) and reward == expected[1] and info["pose"] == expected[3]["pose"]


@pytest.mark.parametrize(
    "actions",
    [
        np.zeros(3, dtype=np.bool_),
        np.zeros(3, dtype=np.uint8),
        np.zeros(3, dtype=np.int16),
        np.zeros(3, dtype=np.uint64),
        np.zeros(3, dtype=">i8"),
        np.zeros(3, dtype=object),
        np.zeros(3, dtype=np.float32),
        np.array(1),
        np.zeros(0, dtype=np.int64),
        None,
    ],
    ids=["bool", "uint8", "int16", "uint64", "big-endian", "object", "float32", "0-d", "empty", "None"],
)
def test_vec_env_action_dtypes_and_shapes(actions: object) -> None:
    with pytest.raises(rlnn.ArgumentError, match=r"actions must be an int64 or int32 array of shape \(3,\), got"):
        rlnn.VecEnv(3).step(actions)  # type: ignore[arg-type]


def test_vec_env_out_of_range_actions_and_masks() -> None:
    vec = rlnn.VecEnv(3)
    with pytest.raises(rlnn.ArgumentError, match=r"actions\[2\] = -1"):
        vec.step(np.array([0, 4, -1]))
    with pytest.raises(rlnn.ArgumentError, match=r"actions\[0\] = 9223372036854775807"):
        vec.step(np.array([2**63 - 1, 0, 0]))
    with pytest.raises(rlnn.ArgumentError, match="mask must be a bool array"):
        vec.reset(mask=np.ones(3, dtype=np.int64))
    with pytest.raises(rlnn.ArgumentError, match="reset must be a bool array"):
        vec.step(np.zeros(3, dtype=np.int64), reset=np.ones(2, dtype=np.bool_))
    assert vec.steps.tolist() == [0, 0, 0], "nothing stepped by a refused call"


@pytest.mark.parametrize("n", [-1, 65_537, 10**12, 2**100])
def test_vec_env_world_count_is_bounded(n: int) -> None:
    # 10**12 worlds used to be attempted, and the kernel killed the interpreter for want of memory.
    with pytest.raises(rlnn.ArgumentError, match="at least 1 world and at most 65536"):
        rlnn.VecEnv(n)


def test_vec_env_world_count_and_index_types() -> None:
    with pytest.raises(TypeError, match="n must be an int"):
        rlnn.VecEnv(2.0)  # type: ignore[arg-type]
    vec = rlnn.VecEnv(3)
    for index in (-1, 3, 2**80):
        with pytest.raises(rlnn.ArgumentError, match=f"world index {index} is out of range 0..3"):
            vec.sensor_distances(index)


@pytest.mark.parametrize("seed", [-1, 2**64, 2**200])
def test_seeds_out_of_range(seed: int) -> None:
    with pytest.raises(rlnn.ArgumentError, match="seed must be an integer in 0..2\\*\\*64"):
        rlnn.Env(seed=seed)
    with pytest.raises(rlnn.ArgumentError, match="seed must be an integer in 0..2\\*\\*64"):
        rlnn.Env().reset(seed=seed)
    with pytest.raises(rlnn.ArgumentError, match="seed must be an integer in 0..2\\*\\*64"):
        rlnn.VecEnv(2, seed=seed)
    with pytest.raises(rlnn.ArgumentError, match="seed must be an integer in 0..2\\*\\*64"):
        rlnn.VecEnv(2).reset(seed=[0, seed])


@pytest.mark.parametrize("seed", [1.5, True, "3"])
def test_seeds_of_the_wrong_type(seed: object) -> None:
    with pytest.raises(TypeError, match="seed must be an int"):
        rlnn.Env(seed=seed)  # type: ignore[arg-type]


@pytest.mark.parametrize("key", ["epochs", "steps_per_epoch", "seed", "checkpoint_every"])
@pytest.mark.parametrize("value", [-1, 2**64, 2**100])
def test_train_count_overrides_out_of_range_name_the_key(key: str, value: int) -> None:
    with pytest.raises(rlnn.ConfigError, match=f"{key}: must be a whole number"):
        rlnn.train(progress=False, **{key: value})


def test_train_count_overrides_of_the_wrong_type() -> None:
    with pytest.raises(TypeError, match="epochs must be an int, got 1.5"):
        rlnn.train(epochs=1.5, progress=False)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="epochs must be an int, got inf"):
        rlnn.train(epochs=float("inf"), progress=False)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("config", "key"),
    [
        ({"rlnn": {"gamma": float("inf")}}, "rlnn.gamma"),
        ({"rlnn": {"optimizer": {"learning_rate": float("nan")}}}, "rlnn.optimizer.learning_rate"),
        ({"rlnn": {"optimizer": {"max_grad_norm": -float("inf")}}}, "rlnn.optimizer.max_grad_norm"),
        ({"env": {"sensors": {"range": np.float32("nan")}}}, "sensors.range"),
        ({"env": {"sensors": {"range": 1e39}}}, "env.sensors.range"),  # overflows f32 to inf
        ({"env": {"reward": {"collision": np.array(-np.inf)}}}, "reward.collision"),
    ],
    ids=["inf gamma", "nan lr", "-inf clip", "np.float32 nan", "1e39", "0-d array -inf"],
)
def test_non_finite_values_in_train_config_dicts(config: dict, key: str) -> None:
    with pytest.raises(rlnn.ConfigError, match=key.replace(".", r"\.")):
        rlnn.train(config, epochs=1, steps_per_epoch=10, progress=False)


def test_config_dict_with_a_non_string_key() -> None:
    with pytest.raises(TypeError, match="config: keys must be strings, got 1"):
        rlnn.Env(config={1: 2})  # type: ignore[dict-item]
    with pytest.raises(TypeError, match=r"sensors: keys must be strings, got \(1, 2\)"):
        rlnn.Env(config={"sensors": {(1, 2): 0.5}})


# --- order of calls: step before reset, a closed env ----------------------------------------------


def test_native_env_is_built_reset_so_step_may_come_first(noisy_env_config: dict) -> None:
    # rlnn.Env has no "not reset" state: the constructor resets (with its seed), so a first step
    # without reset() is the same as one after reset(seed=...).
    first = rlnn.Env(config=noisy_env_config, seed=5).step(0)
    env = rlnn.Env(config=noisy_env_config, seed=99)
    env.reset(seed=5)
    again = env.step(0)
    assert np.array_equal(first[0], again[0]) and first[3]["pose"] == again[3]["pose"]
    vec = rlnn.VecEnv(2, config=noisy_env_config, seed=5)
    assert np.array_equal(vec.step(np.zeros(2, dtype=np.int64))[0][0], first[0])


def test_native_envs_have_no_close() -> None:
    # They hold only memory, freed when the last reference goes (tests/test_memory.py).
    assert not hasattr(rlnn.Env(), "close") and not hasattr(rlnn.VecEnv(1), "close")


def test_gym_env_step_before_reset_and_after_close() -> None:
    import gymnasium as gym
    from gymnasium.error import ClosedEnvironmentError, ResetNeeded

    from rlnn.envs import ObstacleAvoidanceEnv, ObstacleAvoidanceVectorEnv

    for env in (ObstacleAvoidanceEnv(), gym.make("rlnn/ObstacleAvoidance-v0")):
        with pytest.raises(ResetNeeded, match="before calling env.reset"):
            env.step(0)
        env.reset(seed=0)
        env.step(0)
        env.close()
        env.close()  # twice is allowed (gymnasium's check_env asks it)
        with pytest.raises(ClosedEnvironmentError, match="closed"):
            env.step(0)
        with pytest.raises(ClosedEnvironmentError, match="closed"):
            env.reset()
    vec = ObstacleAvoidanceVectorEnv(2)
    with pytest.raises(ResetNeeded):
        vec.step(np.zeros(2, dtype=np.int64))
    vec.reset(seed=0)
    vec.close()
    with pytest.raises(ClosedEnvironmentError):
        vec.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(ClosedEnvironmentError):
        vec.reset()


@pytest.mark.parametrize("action", [1.7, np.float64(0.0), True, np.array([1])])
def test_gym_env_refuses_non_integer_actions(action: object) -> None:
    # It used to call int(action), so 1.7 quietly became action 1.
    from rlnn.envs import ObstacleAvoidanceEnv

    env = ObstacleAvoidanceEnv()
    env.reset(seed=0)
    with pytest.raises(TypeError, match="action must be an int"):
        env.step(action)  # type: ignore[arg-type]
    assert env.core.steps == 0
    assert env.step(np.int64(2))[1] == pytest.approx(0.02) and env.step(np.array(0))[1] == pytest.approx(0.02)


def test_gym_vector_env_refuses_float_actions() -> None:
    from rlnn.envs import ObstacleAvoidanceVectorEnv

    vec = ObstacleAvoidanceVectorEnv(2)
    vec.reset(seed=0)
    with pytest.raises(rlnn.ArgumentError, match="got a float64 array"):
        vec.step(np.array([1.5, 0.0]))


# --- files ----------------------------------------------------------------------------------------


def test_missing_config_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.toml"
    with pytest.raises(FileNotFoundError) as info:
        rlnn.train(missing, progress=False)
    assert isinstance(info.value, rlnn.MissingFileError)
    assert info.value.errno == errno.ENOENT and info.value.filename == str(missing)
    assert "nope.toml" in str(info.value)


def test_missing_map_and_model_files(tmp_path: Path) -> None:
    with pytest.raises(rlnn.MissingFileError, match="absent.toml"):
        rlnn.load_map(tmp_path / "absent.toml")
    with pytest.raises(rlnn.MissingFileError, match="absent.safetensors"):
        rlnn.QNetwork.load(tmp_path / "absent.safetensors")
    with pytest.raises(FileNotFoundError):
        rlnn.Run.load(tmp_path / "no-run")


def test_unreadable_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(rlnn.FileError) as info:
        rlnn.Env(config=tmp_path)  # a folder, not a file
    assert isinstance(info.value, OSError) and not isinstance(info.value, FileNotFoundError)
    assert str(tmp_path) in str(info.value)


def test_corrupt_model_file(tmp_path: Path) -> None:
    path = tmp_path / "model.safetensors"
    path.write_bytes(b"definitely not safetensors")
    with pytest.raises(rlnn.FileFormatError, match="model.safetensors"):
        rlnn.QNetwork.load(path)


# --- training -------------------------------------------------------------------------------------


def test_divergence() -> None:
    config = {"rlnn": {"optimizer": {"learning_rate": 1e30, "max_grad_norm": 0}}}  # 0: no clipping
    with pytest.raises(rlnn.DivergedError, match="diverged at epoch"):
        rlnn.train(config, epochs=3, steps_per_epoch=200, progress=False)


def test_keyboard_interrupt_from_the_callback() -> None:
    def interrupt(report: dict) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt, match="after epoch 1"):
        rlnn.train(epochs=3, steps_per_epoch=10, progress=interrupt)


# --- panics ---------------------------------------------------------------------------------------


def test_panic_becomes_rlnn_error() -> None:
    with pytest.raises(rlnn.RlnnError, match="internal error.*boom"):
        _rlnn._panic_for_test("boom")
    with pytest.raises(rlnn.RlnnError, match="internal error.*detached boom"):
        _rlnn._panic_detached_for_test("detached boom")
    assert rlnn.Env().step(0)[0].shape == (8,)  # and the interpreter goes on
