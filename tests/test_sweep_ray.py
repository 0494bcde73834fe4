"""rlnn.sweep on Ray (``backend="ray"``): a 4-trial sweep on a local Ray instance of 2 CPUs
matches the local backend trial for trial, byte for byte, also when Tune checkpoints every epoch
and resumes the core between epochs; an interrupted Ray sweep resumes without redoing finished
trials; trials a Tune scheduler stops are recorded and not rerun; ASHA runs; a bad spec fails
before any trial; ``rlnn sweep --backend ray --address ...`` hands over to Python, which joins a
running Ray cluster.

Skipped where Ray is not installed (``pip install 'rlnn[ray]'``). One Ray instance serves the
module; budgets are tiny (4 trials x 3 epochs x 100 steps)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'rlnn[ray]')")
tune = pytest.importorskip("ray.tune")

import rlnn  # noqa: E402

from test_sweep import TINY, TINY_TOML, trial_files  # noqa: E402
from test_train import cli_binary  # noqa: E402


@pytest.fixture(scope="module")
def local_reference(tmp_path_factory: pytest.TempPathFactory) -> rlnn.SweepResult:
    """The tiny sweep on the local backend, to compare the Ray runs against."""
    return rlnn.sweep(TINY, tmp_path_factory.mktemp("local"), plot=False, progress=False)


#: What a trial's folder holds of its results: the learning curve, the network and the path.
RUN_FILES = ("metrics.csv", "model.safetensors", "trajectories.csv")


def run_files(out: Path, name: str) -> dict[str, bytes]:
    return {f: (out / name / f).read_bytes() for f in RUN_FILES}


def assert_same_trials(out: Path, reference: rlnn.SweepResult, spec: dict[str, Any] = TINY) -> None:
    for t in rlnn.expand_sweep(spec):
        ours, theirs = run_files(out, t["name"]), run_files(reference.dir, t["name"])
        assert theirs["trajectories.csv"].count(b"\n") > 1, "the reference recorded no trajectory"
        for f in RUN_FILES:
            assert ours[f] == theirs[f], (t["name"], f)
    assert (out / "sweep.csv").read_bytes() == reference.table.read_bytes()


@pytest.fixture(scope="module")
def ray_instance() -> Iterator[None]:
    """One local Ray instance of 2 CPUs for the module's sweeps (which reuse it)."""
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_a_ray_sweep_matches_the_local_backend_trial_for_trial(
    tmp_path: Path, ray_instance: None, local_reference: rlnn.SweepResult
) -> None:
    sigint = signal.getsignal(signal.SIGINT)
    result = rlnn.sweep(TINY, tmp_path, backend="ray", plot=False, progress=False)
    assert (result.trials, result.ran, result.skipped, result.complete, result.backend) == (4, 4, 0, True, "ray")
    assert ray.is_initialized()  # the caller's instance is left running
    # Tune's own Ctrl-C handler is not left behind (it broke a later test's KeyboardInterrupt).
    assert signal.getsignal(signal.SIGINT) is sigint
    assert_same_trials(tmp_path, local_reference)
    # Each trial ran once, epoch by epoch: none failed and was retried by Tune (a trial whose
    # folder another actor emptied did, and still ended with the right bytes).
    records = sorted((tmp_path / "_tune").glob("*/*/result.json"))
    assert [[json.loads(line)["epoch"] for line in r.read_text().splitlines()] for r in records] == [[1, 2, 3]] * 4


def test_each_ray_trial_writes_its_own_event_files_and_no_result_changes(
    tmp_path: Path, ray_instance: None, local_reference: rlnn.SweepResult
) -> None:
    """The events reach DIR/<trial name>/ on the driver through the trials' Tune checkpoints."""
    pytest.importorskip("tensorboard")
    from test_tensorboard import assert_each_trial_has_its_events

    result = rlnn.sweep(TINY, tmp_path / "sweep", backend="ray", workers=1, tensorboard=tmp_path / "tb", plot=False, progress=False)
    assert result.complete
    assert_each_trial_has_its_events(tmp_path / "sweep", tmp_path / "tb")
    assert_same_trials(tmp_path / "sweep", local_reference)


#: Four seeds of one config, Tune checkpointing every epoch: every trial is stopped and resumed
#: between its epochs.
EVERY_EPOCH: dict[str, Any] = {
    "seeds": [0, 1, 2, 3],
    "base": {"epochs": 3, "steps_per_epoch": 100, "checkpoint_every": 1},
}


def test_trials_checkpointed_by_tune_every_epoch_end_bit_identical_to_the_local_backend(
    tmp_path: Path, tmp_path_factory: pytest.TempPathFactory, ray_instance: None
) -> None:
    reference = rlnn.sweep(EVERY_EPOCH, tmp_path_factory.mktemp("alone"), plot=False, progress=False)
    result = rlnn.sweep(EVERY_EPOCH, tmp_path, backend="ray", plot=False, progress=False)
    assert (result.ran, result.complete) == (4, True)
    for t in rlnn.expand_sweep(EVERY_EPOCH):
        assert run_files(tmp_path, t["name"]) == run_files(reference.dir, t["name"]), t["name"]
    assert (tmp_path / "sweep.csv").read_bytes() == reference.table.read_bytes()
    # Each Tune trial reported its three epochs once, with the metrics the core names.
    records = sorted((tmp_path / "_tune").glob("*/*/result.json"))
    rows = [[json.loads(line) for line in r.read_text().splitlines()] for r in records]
    assert [[row["epoch"] for row in r if "epoch" in row] for r in rows] == [[1, 2, 3]] * 4
    assert all(set(rlnn._rlnn.TUNE_METRICS) <= set(row) for r in rows for row in r if "epoch" in row)


def test_an_interrupted_ray_sweep_resumes_without_redoing_finished_trials(
    tmp_path: Path, ray_instance: None, local_reference: rlnn.SweepResult
) -> None:
    first = rlnn.sweep(TINY, tmp_path, backend="ray", max_trials=2, plot=False, progress=False)
    assert (first.ran, first.complete) == (2, False)
    done = {p.parent.name: p.stat().st_mtime_ns for p in tmp_path.glob("trial-*/summary.json")}
    assert len(done) == 2
    rest = rlnn.sweep(TINY, tmp_path, backend="ray", plot=False, progress=False)
    assert (rest.ran, rest.skipped, rest.complete) == (2, 2, True)
    assert {n: (tmp_path / n / "summary.json").stat().st_mtime_ns for n in done} == done
    assert_same_trials(tmp_path, local_reference)
    # Finished by one backend, skipped by the other.
    local = rlnn.sweep(TINY, tmp_path, plot=False, progress=False)
    assert (local.ran, local.skipped) == (0, 4)


def test_a_trial_half_done_in_the_sweep_folder_continues_on_ray_from_its_checkpoint(
    tmp_path: Path, ray_instance: None, local_reference: rlnn.SweepResult
) -> None:
    """The folder reaches the trial's node through the object store, not through the disk."""
    trial = rlnn.expand_sweep(TINY)[1]

    def stop_after_epoch_2(metrics: dict[str, Any]) -> bool:
        if metrics["epoch"] == 2:
            raise KeyboardInterrupt  # a resumable stop: the core writes its checkpoint first
        return True

    with pytest.raises(KeyboardInterrupt):
        rlnn._rlnn.run_trial(trial, tmp_path, callback=stop_after_epoch_2)
    assert (tmp_path / trial["name"] / "checkpoint.bin").exists()
    assert not (tmp_path / trial["name"] / "summary.json").exists()
    result = rlnn.sweep(TINY, tmp_path, backend="ray", plot=False, progress=False)
    assert (result.ran, result.complete) == (4, True)
    assert_same_trials(tmp_path, local_reference)
    # It went on from epoch 2: Tune's first result for it is epoch 3's.
    (record,) = (tmp_path / "_tune").glob("*/*_index=1_*/result.json")
    assert json.loads(record.read_text().splitlines()[0])["epoch"] == 3


def test_the_cli_hands_the_ray_backend_to_python_which_joins_a_running_cluster(
    tmp_path: Path, ray_instance: None, local_reference: rlnn.SweepResult
) -> None:
    """``rlnn sweep --backend ray --address ADDR``: the module's Ray instance stands in for a
    cluster started with ``ray start --head``."""
    spec = tmp_path / "s.toml"
    spec.write_text(TINY_TOML)
    out = tmp_path / "out"
    env = {**os.environ, "RLNN_PYTHON": sys.executable}
    address = ray.get_runtime_context().gcs_address
    proc = subprocess.run(
        [str(cli_binary()), "sweep", str(spec), "--out", str(out), "--backend", "ray", "--address", address, "--quiet"],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (out / "_tune").is_dir()  # it did go through Ray Tune
    assert_same_trials(out, local_reference)


def test_the_cli_hands_the_ray_backend_its_options_and_names_each_trial_as_it_ends(
    tmp_path: Path, ray_instance: None, local_reference: rlnn.SweepResult
) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text(TINY_TOML)
    out = tmp_path / "out"
    env = {**os.environ, "RLNN_PYTHON": sys.executable}
    address = ray.get_runtime_context().gcs_address
    args = ["sweep", str(spec), "--out", str(out), "--backend", "ray", "--address", address, "--report-every", "2", "--workers", "1"]
    proc = subprocess.run([str(cli_binary()), *args], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    names = [t["name"] for t in rlnn.expand_sweep(TINY)]
    lines = [line for line in proc.stderr.splitlines() if line.startswith("[")]
    assert lines == [f"[{k + 1}/4] {name} ended at epoch 3" for k, name in enumerate(names)], proc.stderr[-3000:]
    assert_same_trials(out, local_reference)


class StopOddTrialsAtEpoch2(tune.schedulers.FIFOScheduler):  # type: ignore[misc]
    """A scheduler that stops trials 1 and 3 after their second epoch: Tune's stop path, made
    deterministic."""

    def on_trial_result(self, tune_controller: Any, trial: Any, result: dict[str, Any]) -> str:
        if trial.config["index"] % 2 == 1 and result["epoch"] >= 2:
            return str(self.STOP)
        return str(self.CONTINUE)


def test_trials_a_tune_scheduler_stops_are_recorded_and_not_rerun(
    tmp_path: Path, ray_instance: None, local_reference: rlnn.SweepResult
) -> None:
    result = rlnn.sweep(TINY, tmp_path, backend="ray", scheduler=StopOddTrialsAtEpoch2(), plot=False, progress=False)
    assert result.complete
    rows = result.rows()
    assert [(r["status"], r["epochs"]) for r in rows] == [("done", "3"), ("stopped", "2"), ("done", "3"), ("stopped", "2")]
    for t in rlnn.expand_sweep(TINY):
        ours = trial_files(tmp_path, t["name"]).splitlines()
        theirs = trial_files(local_reference.dir, t["name"]).splitlines()
        assert ours == theirs[: len(ours)]  # a stopped trial is the full one, cut short
    again = rlnn.sweep(TINY, tmp_path, backend="ray", plot=False, progress=False)
    assert (again.ran, again.skipped) == (0, 4)


def test_asha_stops_or_finishes_every_trial(tmp_path: Path, ray_instance: None) -> None:
    spec = {**TINY, "seeds": [0, 1, 2], "base": {"epochs": 6, "steps_per_epoch": 200}}
    result = rlnn.sweep(spec, tmp_path, backend="ray", scheduler="asha", metric="reward", mode="max", plot=False, progress=False)
    assert result.complete and result.trials == 6
    for r in result.rows():
        assert (r["status"], r["epochs"]) == ("done", "6") or (r["status"] == "stopped" and int(r["epochs"]) < 6), r


def test_a_bad_spec_fails_on_ray_before_any_trial(tmp_path: Path, ray_instance: None) -> None:
    out = tmp_path / "never"
    with pytest.raises(rlnn.ConfigError, match=r"params\.rlnn\.network\.hidden.*does not fit"):
        rlnn.sweep({"params": {"rlnn.network.hidden": ["big"]}}, out, backend="ray", progress=False)
    assert not out.exists()
