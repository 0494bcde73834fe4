"""rlnn.train: the same runs as the CLI, Run's metrics, trajectories and model, Ctrl-C, resume."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rlnn
from conftest import interrupt_after_first_report

REPO = Path(__file__).resolve().parents[1]

TINY_TOML = """\
epochs = 3
steps_per_epoch = 100
checkpoint_every = 1

[trajectories]
longest_of_epochs = [1, 2]
full_epochs = [2]
"""


@lru_cache(maxsize=1)
def cli_binary() -> Path:
    """The `rlnn` binary of this checkout, built (or found up to date) by cargo.

    In the profile RLNN_CARGO_PROFILE names (release by default): scripts/test.sh sets `ci`, in
    which the Rust tests have already built this binary.
    """
    if shutil.which("cargo") is None:
        pytest.skip("cargo is not installed: cannot build the rlnn CLI to compare against")
    profile = os.environ.get("RLNN_CARGO_PROFILE", "release")
    proc = subprocess.run(
        ["cargo", "build", "--profile", profile, "-p", "rlnn-cli", "--message-format=json-render-diagnostics"],
        cwd=REPO,
        capture_output=True,
        text=True,
        env={**os.environ, "CARGO_BUILD_JOBS": os.environ.get("CARGO_BUILD_JOBS", "1")},
    )
    if proc.returncode != 0:
        pytest.fail(f"cargo build -p rlnn-cli failed:\n{proc.stderr[-3000:]}")
    for line in proc.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") and msg["target"]["name"] == "rlnn":
            return Path(msg["executable"])
    pytest.fail("cargo built rlnn-cli but reported no `rlnn` executable")


def test_train_returns_a_run(tiny_config: dict[str, Any]) -> None:
    run = rlnn.train(tiny_config, progress=False)
    assert run.epochs == 3 and run.dir is None
    assert list(run.metrics) == [
        "epoch", "collisions", "reward", "mean_td_loss", "temperature",
        "forward_share", "longest_free_steps", "coverage", "steps",
    ]
    assert run.metrics["epoch"].tolist() == [1, 2, 3]
    assert run.metrics["collisions"].dtype == np.int64
    assert run.metrics["reward"].dtype == np.float32
    assert (run.metrics["steps"] == 100).all()
    assert isinstance(run.model, rlnn.QNetwork) and run.model.shape == (8, 16, 5)
    assert run.config["seed"] == 7 and run.config["epochs"] == 3
    assert run.summary["epochs"] == 3 and len(run.wall_seconds) == 3


def test_keyword_overrides_win_over_the_config(tiny_config: dict[str, Any]) -> None:
    run = rlnn.train(tiny_config, epochs=2, seed=3, map="corridor", algo="tabular", progress=False)
    assert run.epochs == 2 and run.config["seed"] == 3 and run.config["map"] == "corridor"
    assert isinstance(run.model, rlnn.QTable)


def test_trajectories(tiny_config: dict[str, Any]) -> None:
    run = rlnn.train({**tiny_config, "trajectories": {"longest_of_epochs": [1], "full_epochs": [2]}}, progress=False)
    kinds = {(t.epoch, t.kind) for t in run.trajectories}
    assert {(1, "longest"), (2, "full")} <= kinds
    full = next(t for t in run.trajectories if t.kind == "full")
    assert len(full) >= 101 and full.x.dtype == np.float32 and full.collision.dtype == np.bool_
    assert full.step[0] == 0 and full.step[-1] == 100


def test_same_seed_same_metrics(tiny_config: dict[str, Any]) -> None:
    a, b = rlnn.train(tiny_config, progress=False), rlnn.train(tiny_config, progress=False)
    for k in a.metrics:
        assert np.array_equal(a.metrics[k], b.metrics[k])


def test_to_pandas(tiny_config: dict[str, Any]) -> None:
    pd = pytest.importorskip("pandas")
    df = rlnn.train(tiny_config, progress=False).to_pandas()
    assert isinstance(df, pd.DataFrame) and df.index.name == "epoch" and len(df) == 3
    assert "collisions" in df.columns


def test_progress_callback_sees_every_epoch(tiny_config: dict[str, Any]) -> None:
    seen: list[dict[str, Any]] = []
    rlnn.train(tiny_config, progress=seen.append)
    assert [r["epoch"] for r in seen] == [1, 2, 3] and all(r["epochs"] == 3 for r in seen)


def test_progress_prints_to_stderr(tiny_config: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> None:
    rlnn.train(tiny_config)
    assert "epoch 3/3" in capsys.readouterr().err


@pytest.mark.parametrize("algo", ["rlnn", "tabular"])
def test_bit_identical_to_the_cli(tmp_path: Path, algo: str) -> None:
    config = tmp_path / "tiny.toml"
    config.write_text(f'algo = "{algo}"\n' + TINY_TOML)
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    subprocess.run(
        [str(cli_binary()), "train", "--config", str(config), "--seed", "5", "--out", str(cli_out), "--overwrite", "--quiet"],
        check=True,
        cwd=tmp_path,
    )
    run = rlnn.train(config, seed=5, out=py_out, progress=False)
    for name in ("metrics.csv", "trajectories.csv", "model.safetensors", "config.toml"):
        assert (cli_out / name).read_bytes() == (py_out / name).read_bytes(), (
            f"{name} differs between the CLI and rlnn.train; if rlnn-core changed since the "
            "extension was built, rebuild it (scripts/dev-setup.sh) and run again"
        )
    # The in-memory columns hold the very values of the CLI's file.
    cli = rlnn.Run.load(cli_out)
    for k, column in run.metrics.items():
        assert column.dtype == cli.metrics[k].dtype and np.array_equal(column, cli.metrics[k]), k
    obs = rlnn.Env().observation
    assert np.array_equal(run.model.predict(obs), cli.model.predict(obs))


def test_run_folder_and_models(tmp_path: Path, tiny_config: dict[str, Any]) -> None:
    run = rlnn.train(tiny_config, out=tmp_path / "run", progress=False)
    assert run.dir == tmp_path / "run"
    for name in ("config.toml", "metrics.csv", "model.safetensors", "checkpoint.bin", "summary.json"):
        assert (run.dir / name).exists(), name
    net = rlnn.QNetwork.load(run.dir / "model.safetensors")
    assert isinstance(run.model, rlnn.QNetwork)
    for a, b in zip((net.w1, net.b1, net.w2, net.b2), (run.model.w1, run.model.b1, run.model.w2, run.model.b2)):
        assert a.dtype == np.float32 and np.array_equal(a, b)
    assert rlnn.QNetwork.load(run.dir).shape == net.shape  # the run folder works too
    loaded = rlnn.Run.load(run.dir)
    for k in run.metrics:
        assert np.array_equal(loaded.metrics[k], run.metrics[k])
    assert len(loaded.trajectories) == len(run.trajectories)


def test_qnetwork_predict_one_and_batch() -> None:
    run = rlnn.train(epochs=1, steps_per_epoch=50, progress=False)
    net = run.model
    assert isinstance(net, rlnn.QNetwork)
    obs = np.random.default_rng(0).random((6, 8), dtype=np.float32)
    q = net.predict(obs)
    assert q.shape == (6, 5) and q.dtype == np.float32
    assert np.array_equal(net.predict(obs[2]), q[2])
    # The documented formula: Q(x) = w2 @ sigmoid(w1 @ x + b1) + b2.
    h = 1 / (1 + np.exp(-(obs.astype(np.float64) @ net.w1.T + net.b1)))
    assert np.allclose(h @ net.w2.T + net.b2, q, atol=1e-5)
    assert net.act(obs[0]) == int(np.argmax(q[0]))
    assert net.act(obs).tolist() == np.argmax(q, axis=1).tolist()


def test_qnetwork_from_arrays_and_save(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    w1, b1 = rng.normal(size=(4, 8)).astype(np.float32), np.zeros(4, np.float32)
    w2, b2 = rng.normal(size=(5, 4)).astype(np.float32), np.ones(5, np.float32)
    net = rlnn.QNetwork(w1, b1, w2, b2)
    assert net.shape == (8, 4, 5)
    net.save(tmp_path / "m.safetensors")
    again = rlnn.QNetwork.load(tmp_path / "m.safetensors")
    assert np.array_equal(again.w1, w1) and np.array_equal(again.b2, b2)


def test_qtable_model(tmp_path: Path) -> None:
    run = rlnn.train(algo="tabular", epochs=2, steps_per_epoch=100, out=tmp_path / "t", progress=False)
    table = rlnn.QTable.load(tmp_path / "t" / "model.safetensors")
    assert table.q_table.shape == (3**8, 5) and table.inputs == 8
    obs = rlnn.Env().observation
    assert np.array_equal(table.predict(obs), table.q_table[table.state_index(obs)])
    assert isinstance(run.model, rlnn.QTable) and np.array_equal(run.model.q_table, table.q_table)
    with pytest.raises(rlnn.FileFormatError, match="QTable"):
        rlnn.QNetwork.load(tmp_path / "t" / "model.safetensors")


def test_exception_in_callback_stops_and_keeps_checkpoint(tmp_path: Path, tiny_config: dict[str, Any]) -> None:
    def stop_after_two(report: dict[str, Any]) -> None:
        if report["epoch"] == 2:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        rlnn.train({**tiny_config, "epochs": 5}, out=tmp_path / "r", progress=stop_after_two)
    assert (tmp_path / "r" / "checkpoint.bin").exists()
    assert len((tmp_path / "r" / "metrics.csv").read_text().splitlines()) == 1 + 2


def test_keyboard_interrupt_in_callback_then_resume_is_bit_identical(tmp_path: Path, tiny_config: dict[str, Any]) -> None:
    config = {**tiny_config, "epochs": 6}

    def ctrl_c_at_three(report: dict[str, Any]) -> None:
        if report["epoch"] == 3:
            signal.raise_signal(signal.SIGINT)

    # Under a background job SIGINT starts ignored, and Python installs no handler for it.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            rlnn.train(config, out=tmp_path / "r", progress=ctrl_c_at_three)
    finally:
        signal.signal(signal.SIGINT, previous)
    resumed = rlnn.resume(tmp_path / "r", progress=False)
    whole = rlnn.train(config, progress=False)
    assert resumed.epochs == 6
    for k in whole.metrics:
        assert np.array_equal(resumed.metrics[k], whole.metrics[k]), k


def test_ctrl_c_from_outside_stops_at_an_epoch_boundary(tmp_path: Path) -> None:
    """A real SIGINT to a process training with the GIL released."""
    out = tmp_path / "run"
    call = f"rlnn.train(epochs=100000, steps_per_epoch=200, out={str(out)!r}, checkpoint_every=0, progress=report)"
    first, rest = interrupt_after_first_report('r["epoch"]', call, "training process")
    assert first.strip() == "1"  # the first epoch was done: training was under way
    assert "interrupted: training interrupted after epoch" in rest and str(out) in rest
    epochs_done = len((out / "metrics.csv").read_text().splitlines()) - 1
    assert epochs_done >= 1 and (out / "checkpoint.bin").exists()


def test_an_empty_out_is_refused_as_the_cli_refuses_it_and_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(rlnn.ArgumentError, match="empty path"):
        rlnn.train(epochs=1, steps_per_epoch=20, out="", progress=False)
    assert list(tmp_path.iterdir()) == [], "nothing written in the working folder"
