"""QNetwork.to_onnx and `rlnn export --onnx`: the exported graph, run in onnxruntime, gives the
network's own Q-values."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

import rlnn
from test_train import cli_binary

ort = pytest.importorskip("onnxruntime")


def run_onnx(path: Path, obs: np.ndarray) -> np.ndarray:
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    (inp,), (out,) = session.get_inputs(), session.get_outputs()
    assert (inp.name, inp.shape, inp.type) == ("obs", ["batch", 8], "tensor(float)")
    assert (out.name, out.shape, out.type) == ("q", ["batch", 5], "tensor(float)")
    (q,) = session.run(["q"], {"obs": obs})
    return np.asarray(q)


def test_the_exported_network_matches_predict(tmp_path: Path) -> None:
    run = rlnn.train(epochs=2, steps_per_epoch=200, seed=3, progress=False)
    assert isinstance(run.model, rlnn.QNetwork)
    path = tmp_path / "q.onnx"
    run.model.to_onnx(path)
    rng = np.random.default_rng(0)
    for batch in (1, 7, 256):
        obs = rng.random((batch, 8), dtype=np.float32)
        np.testing.assert_allclose(run_onnx(path, obs), run.model.predict(obs), rtol=0, atol=1e-5)


def test_the_cli_exports_a_run_and_refuses_a_table_in_one_line(tmp_path: Path) -> None:
    nets, table = tmp_path / "rlnn", tmp_path / "tabular"
    for algo, out in (("rlnn", nets), ("tabular", table)):
        subprocess.run(
            [str(cli_binary()), "train", "--algo", algo, "--epochs", "1", "--steps-per-epoch", "100", "--out", str(out), "--quiet"],
            check=True,
        )
    onnx = tmp_path / "run.onnx"
    subprocess.run([str(cli_binary()), "export", "--model", str(nets), "--onnx", str(onnx)], check=True, capture_output=True)
    model = rlnn.QNetwork.load(nets)
    obs = np.random.default_rng(1).random((5, 8), dtype=np.float32)
    np.testing.assert_allclose(run_onnx(onnx, obs), model.predict(obs), rtol=0, atol=1e-5)
    refused = subprocess.run(
        [str(cli_binary()), "export", "--model", str(table), "--onnx", str(tmp_path / "t.onnx")], capture_output=True, text=True
    )
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1, refused.stderr
    assert "Q-table" in refused.stderr and "model.safetensors" in refused.stderr
    assert not (tmp_path / "t.onnx").exists()
    with pytest.raises(ValueError, match="model.safetensors"):
        rlnn.QTable.load(table).to_onnx(tmp_path / "t.onnx")
