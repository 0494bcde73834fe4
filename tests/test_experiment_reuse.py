"""An experiment takes back a finished run only when it was trained with the config it would
train now: a rerun after a change of settings trains afresh instead of reporting old runs."""

from __future__ import annotations

from pathlib import Path

import rlnn
from rlnn.experiments import _runs

CONFIG = {"epochs": 2, "steps_per_epoch": 50, "checkpoint_every": 0}


def test_a_finished_run_is_taken_back_only_under_the_config_it_was_trained_with(tmp_path: Path) -> None:
    folder = tmp_path / "run"
    assert not _runs.finished_as(folder, CONFIG, seed=3)
    rlnn.train(CONFIG, seed=3, out=folder, progress=False)
    assert _runs.finished_as(folder, CONFIG, seed=3)
    assert not _runs.finished_as(folder, CONFIG, seed=4)
    assert not _runs.finished_as(folder, {**CONFIG, "exploration": {"initial": 2.0}}, seed=3)
    assert not _runs.finished_as(folder, {**CONFIG, "env": {"observation": {"last_action": True}}}, seed=3)


def test_an_unfinished_or_unreadable_run_is_not_taken_back(tmp_path: Path) -> None:
    folder = tmp_path / "run"
    rlnn.train(CONFIG, seed=3, out=folder, progress=False)
    (folder / "config.toml").write_text("epochs = [\n")
    assert not _runs.finished_as(folder, CONFIG, seed=3)
    (folder / "summary.json").unlink()
    assert not _runs.finished_as(folder, CONFIG, seed=3)
