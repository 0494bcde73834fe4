"""TensorBoard event files from `rlnn train --tensorboard DIR`, `rlnn.train(tensorboard=DIR)`, and
each trial of `rlnn sweep --tensorboard DIR` / `rlnn.sweep(tensorboard=DIR)` (in DIR/<trial name>/),
read back with TensorBoard's own EventAccumulator. (The Ray backend's: tests/test_sweep_ray.py.)"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import rlnn
from test_sweep import TINY, TINY_TOML
from test_train import cli_binary

event_accumulator = pytest.importorskip("tensorboard.backend.event_processing.event_accumulator")
# The accumulator of TensorBoard's Python load path (`--load_fast=false`); it keeps the first
# SessionLog START of a run and takes any later one as a restart.
plugin_event_accumulator = pytest.importorskip("tensorboard.backend.event_processing.plugin_event_accumulator")
tensor_util = pytest.importorskip("tensorboard.util.tensor_util")

TAGS = {
    "rlnn/collisions": "collisions",
    "rlnn/reward": "reward",
    "rlnn/coverage": "coverage",
    "rlnn/td_loss": "mean_td_loss",
    "rlnn/temperature": "temperature",
}


def assert_scalars_match(folder: Path, run: rlnn.Run) -> None:
    acc = event_accumulator.EventAccumulator(str(folder))
    acc.Reload()
    assert sorted(acc.Tags()["scalars"]) == sorted(TAGS)
    for tag, column in TAGS.items():
        events = acc.Scalars(tag)
        assert [e.step for e in events] == list(run.metrics["epoch"]), tag
        expected = np.asarray(run.metrics[column], dtype=np.float32)
        assert np.array_equal(np.array([e.value for e in events], dtype=np.float32), expected), tag


def plugin_scalars(folder: Path, tag: str) -> list[tuple[int, float]]:
    acc = plugin_event_accumulator.EventAccumulator(str(folder))
    acc.Reload()
    return [(e.step, float(tensor_util.make_ndarray(e.tensor_proto))) for e in acc.Tensors(tag)]


def test_a_run_resumed_from_an_older_checkpoint_shows_each_epoch_once(tmp_path: Path) -> None:
    """What a crash leaves behind: event files reaching past the run's checkpoint. The second
    resume below trains epochs 3 and 4 again from the epoch-2 checkpoint; TensorBoard must show
    each epoch once, with both accumulators."""
    out, copy, tb = tmp_path / "run", tmp_path / "copy", tmp_path / "tb"

    def stop_at_epoch_2(m: dict) -> None:
        if m["epoch"] == 2:
            raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        rlnn.train(epochs=4, steps_per_epoch=150, seed=2, checkpoint_every=2, out=out, tensorboard=tb, progress=stop_at_epoch_2)
    shutil.copytree(out, copy)  # the checkpoint of epoch 2
    rlnn.resume(out, tensorboard=tb, progress=False)  # epochs 3 and 4
    resumed = rlnn.resume(copy, tensorboard=tb, progress=False)  # epochs 3 and 4 again
    assert list(resumed.metrics["epoch"]) == [1, 2, 3, 4]
    assert len(list(tb.iterdir())) == 3, "each session writes a file of its own"
    assert_scalars_match(tb, resumed)
    expected = [(int(e), float(np.float32(v))) for e, v in zip(resumed.metrics["epoch"], resumed.metrics["reward"])]
    assert plugin_scalars(tb, "rlnn/reward") == expected


def test_python_training_writes_one_scalar_per_metric_per_epoch(tmp_path: Path) -> None:
    run = rlnn.train(epochs=3, steps_per_epoch=150, seed=2, tensorboard=tmp_path / "tb", progress=False)
    assert_scalars_match(tmp_path / "tb", run)


def test_the_cli_writes_them_too_and_a_resume_adds_its_epochs(tmp_path: Path) -> None:
    out, tb = tmp_path / "run", tmp_path / "tb"
    subprocess.run(
        [str(cli_binary()), "train", "--epochs", "3", "--steps-per-epoch", "150", "--seed", "2", "--out", str(out),
         "--tensorboard", str(tb), "--quiet"],
        check=True,
    )
    assert_scalars_match(tb, rlnn.Run.load(out))
    refused = subprocess.run(
        [str(cli_binary()), "train", "--epochs", "1", "--tensorboard", str(out / "metrics.csv"), "--quiet", "--out", str(tmp_path / "x")],
        capture_output=True, text=True,
    )
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1, refused.stderr
    assert not (tmp_path / "x").exists(), "refused before any training"


def assert_each_trial_has_its_events(sweep: Path, events: Path) -> None:
    names = [t["name"] for t in rlnn.expand_sweep(TINY)]
    assert sorted(p.name for p in events.iterdir()) == sorted(names)
    for name in names:
        assert_scalars_match(events / name, rlnn.Run.load(sweep / name))


def test_each_trial_of_a_local_sweep_writes_its_own_events_and_no_result_changes(tmp_path: Path) -> None:
    plain = rlnn.sweep(TINY, tmp_path / "plain", workers=1, plot=False, progress=False)
    watched = rlnn.sweep(TINY, tmp_path / "sweep", workers=1, tensorboard=tmp_path / "tb", plot=False, progress=False)
    assert_each_trial_has_its_events(tmp_path / "sweep", tmp_path / "tb")
    assert watched.table.read_bytes() == plain.table.read_bytes()


def test_the_cli_sweep_writes_them_too(tmp_path: Path) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text(TINY_TOML)
    subprocess.run(
        [str(cli_binary()), "sweep", str(spec), "--out", str(tmp_path / "sweep"), "--tensorboard", str(tmp_path / "tb"), "--quiet"],
        check=True,
    )
    assert_each_trial_has_its_events(tmp_path / "sweep", tmp_path / "tb")


def test_a_resume_without_tensorboard_keeps_writing_to_the_folder_the_run_was_given(tmp_path: Path) -> None:
    """The run folder pins its event folder, so ``rlnn.resume(out)`` (what a Ctrl-C message says
    to run) writes the remaining epochs' events without being told where again."""
    out, tb = tmp_path / "run", tmp_path / "tb"

    def stop_at_epoch_2(m: dict) -> None:
        if m["epoch"] == 2:
            raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        rlnn.train(epochs=4, steps_per_epoch=150, seed=2, checkpoint_every=2, out=out, tensorboard=tb, progress=stop_at_epoch_2)
    resumed = rlnn.resume(out, progress=False)
    assert len(list(tb.iterdir())) == 2, "the resume wrote a file of its own"
    assert_scalars_match(tb, resumed)
