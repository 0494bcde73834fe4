"""Several Python threads at once: `VecEnv.step` and `rlnn.train` release the GIL, so calls from
threads really overlap; they must give bit-identical results to the same calls made in turn,
and the calls of threads sharing one `VecEnv` take turns: none fails, none is lost, and a read
never sees a step half-done."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import rlnn

THREADS = 4


def in_threads(work: Callable[[int], Any], n: int = THREADS) -> list[Any]:
    """`work(k)` for k in 0..n, each in its own thread, started together; results in k order.
    An exception in a thread is raised here."""
    barrier = threading.Barrier(n)
    results: list[Any] = [None] * n
    errors: list[BaseException] = []

    def run(k: int) -> None:
        try:
            barrier.wait()
            results[k] = work(k)
        except BaseException as e:  # noqa: BLE001 -- re-raised below
            errors.append(e)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return results


def rollout(k: int, steps: int = 150, worlds: int = 48) -> dict[str, np.ndarray]:
    """World k's trajectory: its own VecEnv (noisy sensors, so the seed matters), its own actions.
    48 worlds is above the size at which a VecEnv splits its worlds over cores."""
    vec = rlnn.VecEnv(worlds, map="paper", config={"sensors": {"noise_std": 0.05}}, seed=1000 * k)
    actions = np.random.default_rng(k).integers(0, 5, size=(steps, worlds), dtype=np.int64)
    obs, rewards, collided, poses = [], [], [], []
    for t in range(steps):
        o, r, c, info = vec.step(actions[t], reset=(actions[t] == 4) if t % 50 == 49 else None)
        obs.append(o)
        rewards.append(r)
        collided.append(c)
        poses.append(info["pose"])
    return {"obs": np.stack(obs), "rewards": np.stack(rewards), "collided": np.stack(collided), "poses": np.stack(poses)}


def test_vec_envs_stepped_from_threads_equal_the_same_calls_in_turn() -> None:
    in_turn = [rollout(k) for k in range(THREADS)]
    at_once = in_threads(rollout)
    for k in range(THREADS):
        for key in in_turn[k]:
            assert np.array_equal(in_turn[k][key], at_once[k][key]), f"thread {k}: {key}"
    assert not np.array_equal(in_turn[0]["obs"], in_turn[1]["obs"]), "the seeds differ, so the runs must"


def small_run(k: int) -> dict[str, Any]:
    run = rlnn.train(epochs=3, steps_per_epoch=150, seed=k, checkpoint_every=0, progress=False)
    return {
        "metrics": {key: np.asarray(v) for key, v in run.metrics.items()},
        "weights": [np.asarray(w) for w in (run.model.w1, run.model.b1, run.model.w2, run.model.b2)],
    }


def test_train_from_threads_equals_the_same_runs_in_turn() -> None:
    in_turn = [small_run(k) for k in range(THREADS)]
    at_once = in_threads(small_run)
    for k in range(THREADS):
        for key, column in in_turn[k]["metrics"].items():
            assert np.array_equal(column, at_once[k]["metrics"][key]), f"run {k}: {key}"
        for a, b in zip(in_turn[k]["weights"], at_once[k]["weights"]):
            assert np.array_equal(a, b), f"run {k}: weights"


def test_train_into_folders_from_threads_writes_identical_files(tmp_path: Any) -> None:
    def into(root: str) -> Callable[[int], None]:
        def run(k: int) -> None:
            rlnn.train(epochs=2, steps_per_epoch=100, seed=k, out=tmp_path / root / str(k), progress=False)

        return run

    for k in range(THREADS):
        into("in_turn")(k)
    in_threads(into("at_once"))
    for k in range(THREADS):
        # Not checkpoint.bin or timing.csv: they hold wall times, which differ between any two runs.
        for name in ("metrics.csv", "model.safetensors", "trajectories.csv", "config.toml"):
            a = (tmp_path / "in_turn" / str(k) / name).read_bytes()
            b = (tmp_path / "at_once" / str(k) / name).read_bytes()
            assert a == b, f"run {k}: {name}"


def test_single_envs_stepped_from_threads_equal_the_same_calls_in_turn() -> None:
    def walk(k: int) -> np.ndarray:
        env = rlnn.Env(config={"sensors": {"noise_std": 0.05}}, seed=k)
        actions = np.random.default_rng(k).integers(0, 5, 2000)
        return np.stack([env.step(int(a))[0] for a in actions])

    in_turn = [walk(k) for k in range(THREADS)]
    for k, obs in enumerate(in_threads(walk)):
        assert np.array_equal(obs, in_turn[k])


def test_threads_sharing_one_vec_env_take_turns_and_every_step_is_applied_once() -> None:
    # The GIL is released while a VecEnv steps, so a second thread's call comes while the first
    # runs: it waits for it (this raised "Already borrowed" before), then runs.
    vec = rlnn.VecEnv(256, seed=0)
    actions = np.zeros(256, dtype=np.int64)

    def hammer(k: int) -> int:
        for _ in range(100):
            vec.step(actions)
            vec.observations  # a read while another thread steps
        return 100

    stepped = sum(in_threads(hammer))
    assert vec.steps.tolist() == [stepped] * 256, "each step was applied once, to every world"
    obs, *_ = vec.step(actions)
    assert obs.shape == (256, 8) and np.all(np.isfinite(obs))


def test_reading_properties_while_another_thread_steps_sees_whole_steps() -> None:
    STEPS = 2000
    # One thread steps; another reads every property meanwhile. A read gives the readings of the
    # last finished step, so it sees every world at the same step count, and never raises.
    vec = rlnn.VecEnv(64, seed=3, config={"sensors": {"noise_std": 0.05}})
    actions = np.random.default_rng(0).integers(0, 5, size=(STEPS, 64), dtype=np.int64)
    stepping = threading.Event()
    reads: list[int] = []

    def stepper() -> None:
        stepping.set()
        for a in actions:
            vec.step(a)

    def reader() -> None:
        stepping.wait()
        while True:
            done = not thread.is_alive()
            steps = vec.steps
            assert len(set(steps.tolist())) == 1, f"a read saw worlds at different steps: {set(steps.tolist())}"
            assert vec.observations.shape == (64, 8) and vec.poses.shape == (64, 3)
            assert vec.num_envs == 64 and vec.observation_size == 8 and vec.config["sensors"]["noise_std"] == pytest.approx(0.05)
            reads.append(int(steps[0]))
            if done:
                break

    thread = threading.Thread(target=stepper)
    errors: list[BaseException] = []

    def guarded_reader() -> None:
        try:
            reader()
        except BaseException as e:  # noqa: BLE001 -- re-raised below
            errors.append(e)

    reading = threading.Thread(target=guarded_reader)
    thread.start()
    reading.start()
    thread.join()
    reading.join()
    if errors:
        raise errors[0]
    assert reads == sorted(reads), "reads go forward with the steps"
    assert any(0 < r < STEPS for r in reads), "some reads came while the stepping went on"
    assert vec.steps.tolist() == [STEPS] * 64
    # The same steps with no reader give the same observations: reading changes nothing.
    alone = rlnn.VecEnv(64, seed=3, config={"sensors": {"noise_std": 0.05}})
    for a in actions:
        alone.step(a)
    assert np.array_equal(alone.observations, vec.observations)


def test_a_lock_makes_a_shared_vec_env_safe() -> None:
    vec = rlnn.VecEnv(16, seed=0)
    lock = threading.Lock()

    def stepper(k: int) -> None:
        for _ in range(100):
            with lock:
                vec.step(np.full(16, k % 5, dtype=np.int64))

    in_threads(stepper)
    assert vec.steps.tolist() == [THREADS * 100] * 16


@pytest.mark.parametrize("n", [2, 8])
def test_maps_and_models_are_shareable_read_only(n: int) -> None:
    m = rlnn.load_map("corridor")
    net = rlnn.train(epochs=1, steps_per_epoch=50, progress=False).model
    obs = rlnn.Env(map=m).observation

    def use(k: int) -> tuple[Any, ...]:
        return tuple(rlnn.Env(map=m, seed=k).observation), tuple(net.predict(obs)), m.to_toml()

    results = in_threads(use, n)
    assert all(r == results[0] for r in results)
