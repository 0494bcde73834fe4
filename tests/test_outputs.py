"""Every output is written whole or not at all, from Python too: `QNetwork.save`,
`QNetwork.to_onnx` and `write_gif` refuse a run's own files and targets that are not regular
files, and a refused or failed write leaves the old file (docs/RELIABILITY.md)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import rlnn


def temp_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".tmp-" in p.name)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("outputs") / "run"
    rlnn.train(epochs=1, steps_per_epoch=100, seed=3, out=out, progress=False)
    return out


def test_saving_a_network_over_a_runs_model_is_refused_and_the_model_is_intact(run_dir: Path) -> None:
    model = run_dir / "model.safetensors"
    before = model.read_bytes()
    net = rlnn.QNetwork.load(run_dir)
    with pytest.raises(rlnn.ArgumentError, match="model.safetensors is a run's own file"):
        net.save(model)
    with pytest.raises(rlnn.ArgumentError, match="metrics.csv is a run's own file"):
        net.to_onnx(run_dir / "metrics.csv")
    assert model.read_bytes() == before
    assert temp_files(run_dir) == []


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_an_onnx_target_that_is_a_fifo_or_folder_is_refused(run_dir: Path, tmp_path: Path) -> None:
    net = rlnn.QNetwork.load(run_dir)
    fifo = tmp_path / "pipe.onnx"
    os.mkfifo(fifo)
    folder = tmp_path / "folder.onnx"
    folder.mkdir()
    for target in (fifo, folder):
        with pytest.raises(rlnn.FileError, match="not a regular file"):
            net.to_onnx(target)
        with pytest.raises(rlnn.FileError, match="not a regular file"):
            net.save(target)
    assert fifo.is_fifo() and folder.is_dir()
    assert temp_files(tmp_path) == []


def test_a_refused_frame_leaves_the_old_gif(tmp_path: Path) -> None:
    gif = tmp_path / "old.gif"
    gif.write_bytes(b"the old file, to be kept")
    frame = np.zeros((32, 48, 3), np.uint8)
    with pytest.raises(rlnn.ArgumentError, match="one size"):
        rlnn.write_gif(gif, [frame, frame[:16]])
    with pytest.raises(rlnn.ArgumentError, match="frames per second"):
        rlnn.write_gif(gif, [frame], fps=0)
    assert gif.read_bytes() == b"the old file, to be kept"
    assert temp_files(tmp_path) == []
    # A good call replaces it whole.
    rlnn.write_gif(gif, [frame, frame])
    assert gif.read_bytes()[:6] == b"GIF89a" and gif.read_bytes()[-1:] == b";"
    assert temp_files(tmp_path) == []
