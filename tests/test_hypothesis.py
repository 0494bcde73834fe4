"""Property tests of the Python surface: `Env` and `VecEnv` driven with arbitrary action arrays,
seeds and config dicts either raise a documented exception or give valid output, and never crash.

A documented exception is `rlnn.RlnnError` (its `ValueError` subclasses for bad values) or
`TypeError` (a value of the wrong type), with a one-line message; an `rlnn.RlnnError` saying
"internal error" is a caught Rust panic, so it counts as a failure. A refused call changes nothing:
the env's step count and pose stay as they were.

The suite runs a few dozen examples per property; set RLNN_HYPOTHESIS_EXAMPLES for a big run:

    RLNN_HYPOTHESIS_EXAMPLES=10000 .venv/bin/python -m pytest -q tests/test_hypothesis.py
"""

from __future__ import annotations

import copy
import math
import os
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import rlnn

EXAMPLES = int(os.environ.get("RLNN_HYPOTHESIS_EXAMPLES", "40"))
SETTINGS = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
DOCUMENTED = (rlnn.RlnnError, TypeError)

ENV_DEFAULTS: dict[str, Any] = rlnn.Env().config
RUN_DEFAULTS: dict[str, Any] = rlnn.resolve_config()


def check_refusal(error: BaseException) -> None:
    """A refusal must be documented, say what is wrong on one line, and not be a caught panic."""
    assert isinstance(error, DOCUMENTED), f"undocumented {type(error).__name__}: {error}"
    message = str(error)
    assert message.strip(), f"{type(error).__name__} without a message"
    assert "\n" not in message.strip(), f"multi-line message: {message!r}"
    assert "internal error" not in message, f"a Rust panic: {message}"


def check_obs(obs: Any, shape: tuple[int, ...]) -> None:
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs.shape == shape
    assert np.all(np.isfinite(obs)) and np.all((obs >= 0) & (obs <= 1)), obs


# --- values ----------------------------------------------------------------------------------------

# Scalars that break parsers: non-finite, beyond f32 and i64/u64, negative, zero, wrong types.
JUNK_NUMBERS = st.sampled_from(
    [math.nan, math.inf, -math.inf, 1e39, -1e39, 1e-45, -0.0, 0, -1, 2**31, 2**63, 2**64 - 1, 2**64, 2**100, -(2**70)]
)
SCALARS = st.one_of(
    JUNK_NUMBERS,
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-10, 10),
    st.integers(-(2**70), 2**70),
    st.integers(0, 70),
    st.booleans(),
    st.none(),
    st.text(max_size=8),
    st.sampled_from([np.float32("nan"), np.float64(np.inf), np.int64(-5), np.uint64(2**64 - 1), np.array(0.5)]),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(st.lists(inner, max_size=6), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=8,
)


def leaf_paths(tree: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every path to a value in a nested dict (tables and leaves)."""
    paths = []
    for key, value in tree.items():
        paths.append((*prefix, key))
        if isinstance(value, dict):
            paths.extend(leaf_paths(value, (*prefix, key)))
    return paths


@st.composite
def mutated(draw: st.DrawFn, defaults: dict[str, Any]) -> dict[str, Any]:
    """The defaults with 1 to 4 edits: a value replaced (with a valid-looking number or junk), a key
    deleted, or a made-up key added; sometimes only a fragment of the tree is kept."""
    config = copy.deepcopy(defaults)
    paths = leaf_paths(config)
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(paths))
        parent = config
        for key in path[:-1]:
            parent = parent.get(key) if isinstance(parent.get(key), dict) else {}
        edit = draw(st.sampled_from(["replace", "replace", "replace", "scale", "delete", "add"]))
        old = parent.get(path[-1])
        if edit == "replace":
            parent[path[-1]] = draw(VALUES)
        elif edit == "scale" and isinstance(old, (int, float)) and not isinstance(old, bool):
            parent[path[-1]] = old * draw(st.sampled_from([-1, 0, 0.5, 2, 10, 1e6]))
        elif edit == "delete":
            parent.pop(path[-1], None)
        else:
            parent[draw(st.text(min_size=1, max_size=6))] = draw(VALUES)
    if draw(st.booleans()):  # a dict of a few tables only: the rest takes the defaults
        keys = draw(st.lists(st.sampled_from(sorted(config)), max_size=3, unique=True))
        config = {k: config[k] for k in keys}
    return config


ENV_CONFIGS = st.one_of(st.none(), mutated(ENV_DEFAULTS), st.dictionaries(st.text(max_size=8), VALUES, max_size=3))
RUN_CONFIGS = st.one_of(mutated(RUN_DEFAULTS), st.dictionaries(st.text(max_size=8), VALUES, max_size=3))
SEEDS = st.one_of(st.none(), st.integers(0, 2**64 - 1), SCALARS)

# Action arrays of any dtype (including floats, bools, objects-free numpy kinds, either byte
# order), any shape (0-d, empty, too long, 2-d), sometimes a non-contiguous view; and lists.
DTYPES = st.one_of(
    hnp.integer_dtypes(endianness="="),
    hnp.unsigned_integer_dtypes(endianness="="),
    hnp.integer_dtypes(endianness=">"),
    hnp.floating_dtypes(),
    hnp.boolean_dtypes(),
    hnp.complex_number_dtypes(),
    st.sampled_from([np.dtype(np.int64), np.dtype(np.int32)]),  # the accepted ones, often
)


@st.composite
def action_arrays(draw: st.DrawFn, n: int) -> Any:
    kind = draw(st.sampled_from(["valid", "valid", "any", "view", "list", "scalar"]))
    if kind == "valid":  # the right dtype and shape; values mostly in range
        dtype = draw(st.sampled_from([np.int64, np.int32]))
        values = st.one_of(st.integers(0, 4), st.integers(-(2**31), 2**31 - 1))
        return np.array(draw(st.lists(values, min_size=n, max_size=n)), dtype=dtype)
    if kind == "scalar":
        return draw(SCALARS)
    if kind == "list":
        return draw(st.lists(st.integers(-2, 6), max_size=n + 2))
    shape = draw(st.one_of(st.just((n,)), hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=n + 2)))
    array = draw(hnp.arrays(draw(DTYPES), shape))
    if kind == "view" and array.ndim >= 1:
        array = np.repeat(array, 2, axis=0)[::2]  # the same values, non-contiguous
    return array


SCALAR_ACTIONS = st.one_of(
    st.integers(-2, 6),
    st.integers(-(2**80), 2**80),
    SCALARS,
    st.builds(lambda v, t: t(v), st.integers(0, 4), st.sampled_from([np.int8, np.uint8, np.int64, np.uint64, np.float32])),
    hnp.arrays(DTYPES, hnp.array_shapes(min_dims=0, max_dims=1, max_side=2)),
)


# --- properties ------------------------------------------------------------------------------------


def make(factory: Any, *args: Any, **kwargs: Any) -> Any:
    """The object, or None after checking that the refusal is documented."""
    name = getattr(factory, "__name__", "call")
    try:
        made = factory(*args, **kwargs)
    except BaseException as error:  # noqa: BLE001 -- judged by check_refusal
        check_refusal(error)
        event(f"{name}: refused with {type(error).__name__}")
        return None
    event(f"{name}: accepted")
    return made


@SETTINGS
@given(config=ENV_CONFIGS, seed=SEEDS, actions=st.lists(SCALAR_ACTIONS, min_size=1, max_size=12), data=st.data())
def test_env_with_arbitrary_configs_seeds_and_actions(config: Any, seed: Any, actions: list[Any], data: st.DataObject) -> None:
    env = make(rlnn.Env, map="paper", config=config, seed=seed)
    if env is None:
        return
    size = env.observation_size
    check_obs(env.observation, (size,))
    for action in actions:
        if data.draw(st.integers(0, 9)) == 0:
            before = (env.steps, env.pose)
            obs = make(env.reset, seed=data.draw(SEEDS))
            if obs is None:
                assert (env.steps, env.pose) == before, "a refused reset changed the env"
            else:
                check_obs(obs, (size,))
                assert env.steps == 0
            continue
        before = (env.steps, env.pose)
        try:
            obs, reward, collided, info = env.step(action)
        except BaseException as error:  # noqa: BLE001
            check_refusal(error)
            assert (env.steps, env.pose) == before, "a refused step changed the env"
            event(f"Env.step: refused with {type(error).__name__}")
            continue
        event("Env.step: stepped")
        check_obs(obs, (size,))
        assert isinstance(reward, float) and math.isfinite(reward)
        assert isinstance(collided, bool) and set(info) >= {"pose", "steps", "terminated", "collision_pose"}
        assert all(math.isfinite(v) for v in info["pose"])


@SETTINGS
@given(n=st.integers(1, 6), config=ENV_CONFIGS, seed=SEEDS, data=st.data())
def test_vec_env_with_arbitrary_configs_seeds_and_action_arrays(n: int, config: Any, seed: Any, data: st.DataObject) -> None:
    vec = make(rlnn.VecEnv, n, map="corridor", config=config, seed=seed)
    if vec is None:
        return
    size = vec.observation_size
    check_obs(vec.observations, (n, size))
    for _ in range(data.draw(st.integers(1, 8))):
        before = (vec.steps.copy(), vec.poses.copy())
        reset = data.draw(st.one_of(st.none(), hnp.arrays(st.sampled_from([np.bool_, np.int64]), st.sampled_from([(n,), (n + 1,)]))))
        if data.draw(st.integers(0, 5)) == 0:
            obs = make(vec.reset, seed=data.draw(st.one_of(SEEDS, st.lists(SEEDS, min_size=n, max_size=n))), mask=reset)
            if obs is None:
                assert np.array_equal(vec.steps, before[0]) and np.array_equal(vec.poses, before[1])
            else:
                check_obs(obs, (n, size))
            continue
        actions = data.draw(action_arrays(n))
        try:
            obs, rewards, collided, infos = vec.step(actions, reset=reset)
        except BaseException as error:  # noqa: BLE001
            check_refusal(error)
            assert np.array_equal(vec.steps, before[0]), "a refused step changed the worlds"
            assert np.array_equal(vec.poses, before[1]), "a refused step moved a robot"
            event(f"VecEnv.step: refused with {type(error).__name__}")
            continue
        event("VecEnv.step: stepped")
        check_obs(obs, (n, size))
        assert rewards.dtype == np.float32 and rewards.shape == (n,) and np.all(np.isfinite(rewards))
        assert collided.dtype == np.bool_ and collided.shape == (n,)
        assert infos["pose"].shape == (n, 3) and np.all(np.isfinite(infos["pose"]))
        assert infos["steps"].dtype == np.uint64 and infos["terminated"].shape == (n,)


@SETTINGS
@given(config=RUN_CONFIGS, overrides=st.dictionaries(st.sampled_from(["epochs", "steps_per_epoch", "seed", "checkpoint_every"]), SCALARS, max_size=2))
def test_run_configs_validate_or_are_refused(config: Any, overrides: dict[str, Any]) -> None:
    # Validation only (resolve_config does what train does before its first step): running
    # arbitrary valid configs would take arbitrary time. What validates must round-trip.
    resolved = make(rlnn.resolve_config, config, **overrides)
    if resolved is not None:
        assert rlnn.resolve_config(resolved) == resolved


@pytest.mark.parametrize("n", [1, 5])
def test_a_refused_call_leaves_the_vec_env_usable(n: int) -> None:
    # The properties above check this on random input; here it is on one fixed sequence.
    vec = rlnn.VecEnv(n, seed=0)
    for bad in (np.zeros(n, np.float64), np.zeros(n + 1, np.int64), np.full(n, 7, np.int64)):
        with pytest.raises(rlnn.ArgumentError):
            vec.step(bad)
    obs, *_ = vec.step(np.zeros(n, np.int64))
    check_obs(obs, (n, 8))
    assert vec.steps.tolist() == [1] * n


# --- huge counts and multi-robot actions (issue 31) -------------------------------------------------

COUNTS = st.one_of(st.integers(1, 12), st.integers(rlnn._rlnn.MAX_SEEDS + 1, 2**64 - 1), JUNK_NUMBERS, SCALARS)


@SETTINGS
@given(seeds=COUNTS, samples=COUNTS)
def test_sweep_counts_expand_to_their_product_or_are_refused_before_allocating(seeds: Any, samples: Any) -> None:
    # A huge count used to be expanded before it was checked, aborting the interpreter.
    spec = {"seeds": seeds, "samples": samples, "params": {"rlnn.gamma": {"uniform": [0.5, 0.9]}}, "base": {"epochs": 1}}
    trials = make(rlnn.expand_sweep, spec)
    if trials is not None:
        # None is a key left out: one seed (the base config's), one draw.
        assert len(trials) == (1 if seeds is None else int(seeds)) * (1 if samples is None else int(samples))


def _action_index(action: Any) -> int | None:
    """The action ``Env.step`` takes ``action`` for, or None if it must refuse it."""
    if isinstance(action, np.ndarray):
        if action.ndim != 0 or action.dtype.kind not in "iu":
            return None
        action = action[()]
    if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
        return None
    return int(action) if 0 <= int(action) <= 4 else None


@SETTINGS
@given(actions=st.lists(SCALAR_ACTIONS, min_size=3, max_size=3), extra=st.one_of(st.none(), st.text(max_size=8), st.integers()))
def test_multi_robot_actions_step_as_env_takes_them_or_are_refused_naming_the_agent(actions: list[Any], extra: Any) -> None:
    pytest.importorskip("pettingzoo")
    from rlnn.envs import MultiRobotEnv

    env = MultiRobotEnv(robots=3, seed=0)
    env.reset(seed=0)
    step = {f"robot_{k}": a for k, a in enumerate(actions)}
    unknown = extra is not None and extra not in step
    if unknown:
        step[extra] = 0
    expected = [_action_index(a) for a in actions]
    try:
        env.step(step)
    except BaseException as error:  # noqa: BLE001 -- judged by check_refusal
        check_refusal(error)
        assert env.core.steps == 0
        if unknown:
            assert "not an agent" in str(error) and repr(extra) in str(error)
        else:
            bad = next(k for k, i in enumerate(expected) if i is None)
            assert f"robot_{bad}'s action" in str(error), str(error)
        event(f"MultiRobotEnv.step: refused with {type(error).__name__}")
        return
    assert not unknown and None not in expected, (actions, extra)
    assert env.core.steps == 1
    event("MultiRobotEnv.step: accepted")
