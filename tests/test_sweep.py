"""rlnn.sweep on the local backend (no Ray needed): the spec expanded by the core, one run folder
per trial identical to a plain run of its config, the combined table, resumption without redoing
finished trials, bad specs refused before any trial starts, the figure, ``python -m rlnn sweep``."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path
from typing import Any

import pytest

import rlnn
from rlnn import _rlnn

#: 2 hidden sizes x 2 seeds, 3 epochs x 100 steps: four trials in well under a second (the spec
#: the Rust suites run too).
TINY_TOML = (Path(__file__).resolve().parents[1] / "crates" / "rlnn-core" / "tests" / "fixtures" / "tiny_sweep.toml").read_text()
TINY: dict[str, Any] = tomllib.loads(TINY_TOML)


def trial_files(out: Path, name: str) -> bytes:
    return (out / name / "metrics.csv").read_bytes()


def test_a_dict_and_a_toml_file_expand_to_the_same_trials(tmp_path: Path) -> None:
    (tmp_path / "s.toml").write_text(TINY_TOML)
    from_dict = rlnn.expand_sweep(TINY)
    from_file = rlnn.expand_sweep(tmp_path / "s.toml")
    assert [t["name"] for t in from_dict] == [t["name"] for t in from_file]
    assert [(t["params"]["rlnn.network.hidden"], t["seed"]) for t in from_dict] == [(8, 0), (8, 1), (16, 0), (16, 1)]
    t = from_dict[2]
    assert t["config"]["rlnn"]["network"]["hidden"] == 16 and t["config"]["epochs"] == 3
    assert t["name"].startswith("trial-0002-") and t["algo"] == "rlnn" and t["map"] == "paper"


def test_distributions_draw_the_same_values_every_time() -> None:
    spec = {
        "samples": 5,
        "sample_seed": 1,
        "params": {
            "rlnn.optimizer.learning_rate": {"log_uniform": [1e-3, 1e-1]},
            "rlnn.network.hidden": {"choice": [8, 16, 32]},
            "exploration.decay": {"uniform": [0.9, 0.99]},
        },
    }
    first = rlnn.expand_sweep(spec)
    assert [t["params"] for t in first] == [t["params"] for t in rlnn.expand_sweep(spec)]
    lrs = [t["params"]["rlnn.optimizer.learning_rate"] for t in first]
    assert all(1e-3 <= lr < 1e-1 for lr in lrs) and len(set(lrs)) == 5


def test_a_local_sweep_writes_a_run_folder_per_trial_and_the_table(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    result = rlnn.sweep(TINY, out, workers=2, progress=False)
    assert (result.trials, result.ran, result.skipped, result.complete) == (4, 4, 0, True)
    assert result.table == out / "sweep.csv" and result.figure == out / "sweep.png" and result.figure.exists()
    rows = result.rows()
    assert [r["name"] for r in rows] == [t["name"] for t in rlnn.expand_sweep(TINY)]
    assert list(rows[0])[:7] == ["trial", "name", "status", "algo", "map", "seed", "rlnn.network.hidden"]
    assert all(r["status"] == "done" and r["epochs"] == "3" for r in rows)
    # Each trial is exactly the plain run of its config.
    trial = rlnn.expand_sweep(TINY)[3]
    plain = rlnn.train(trial["config"], out=tmp_path / "plain", progress=False)
    assert plain.config == trial["config"]
    assert trial_files(out, trial["name"]) == (tmp_path / "plain" / "metrics.csv").read_bytes()
    assert float(rows[3]["final_reward"]) == pytest.approx(float(plain.metrics["reward"][-1]))
    run = rlnn.Run.load(out / trial["name"])
    assert run.epochs == 3
    if result.parquet is not None:
        pd = pytest.importorskip("pandas")
        assert pd.read_parquet(result.parquet).shape == pd.read_csv(result.table).shape


def test_an_interrupted_sweep_resumes_without_redoing_finished_trials(tmp_path: Path) -> None:
    whole = rlnn.sweep(TINY, tmp_path / "whole", plot=False, progress=False)
    part = tmp_path / "part"
    first = rlnn.sweep(TINY, part, max_trials=2, workers=1, plot=False, progress=False)
    assert (first.ran, first.complete) == (2, False)
    done = {p.parent.name: p.stat().st_mtime_ns for p in part.glob("*/summary.json")}
    assert len(done) == 2
    events: list[dict[str, Any]] = []
    report = _rlnn.sweep_local(TINY, part, callback=events.append)
    assert (report["ran"], report["skipped"], report["complete"]) == (2, 2, True)
    assert sorted(e["name"] for e in events if not e["ran"]) == sorted(done)
    assert {p.parent.name: p.stat().st_mtime_ns for p in part.glob("*/summary.json") if p.parent.name in done} == done
    assert (part / "sweep.csv").read_bytes() == whole.table.read_bytes()
    for t in rlnn.expand_sweep(TINY):
        assert trial_files(part, t["name"]) == trial_files(whole.dir, t["name"])
    again = rlnn.sweep(TINY, part, plot=False, progress=False)
    assert (again.ran, again.skipped) == (0, 4)


def test_a_trial_stopped_by_its_callback_is_recorded_and_not_rerun(tmp_path: Path) -> None:
    trial = rlnn.expand_sweep(TINY)[0]
    seen: list[int] = []

    def stop_after_two(metrics: dict[str, Any]) -> bool:
        seen.append(metrics["epoch"])
        assert metrics["trial"] == trial["name"] and "reward" in metrics
        return metrics["epoch"] < 2

    result = _rlnn.run_trial(trial, tmp_path, callback=stop_after_two, stop_reason="a test")
    assert result == {"status": "stopped", "ran": True, "resumed": False, "epoch": 2, "message": "a test"}
    assert seen == [1, 2]
    assert rlnn.expand_sweep(TINY, tmp_path)[0]["status"] == "stopped"
    assert _rlnn.run_trial(trial, tmp_path)["ran"] is False
    table = rlnn.sweep(TINY, tmp_path, plot=False, progress=False).rows()
    assert (table[0]["status"], table[0]["epochs"]) == ("stopped", "2")


def test_a_raising_trial_callback_propagates(tmp_path: Path) -> None:
    trial = rlnn.expand_sweep(TINY)[0]

    def boom(metrics: dict[str, Any]) -> None:
        raise RuntimeError("no more")

    with pytest.raises(RuntimeError, match="no more"):
        _rlnn.run_trial(trial, tmp_path, callback=boom)
    # Not finished: the checkpoint stands and a rerun continues it.
    assert rlnn.expand_sweep(TINY, tmp_path)[0]["status"] is None
    assert _rlnn.run_trial(trial, tmp_path)["resumed"] is True


def test_a_trial_dict_that_does_not_match_its_name_is_refused(tmp_path: Path) -> None:
    a, b = rlnn.expand_sweep(TINY)[:2]
    forged = {**a, "config_toml": b["config_toml"]}
    with pytest.raises(rlnn.ArgumentError, match="does not match its config"):
        _rlnn.run_trial(forged, tmp_path)


BAD_SPECS = [
    ({"params": {"rlnn.network.hiden": [8]}}, "params.rlnn.network.hiden", "did you mean `rlnn.network.hidden`"),
    ({"params": {"rlnn.gamma": []}}, "params.rlnn.gamma", "empty list"),
    ({"params": {"rlnn.network.hidden": [8, "big"]}}, "params.rlnn.network.hidden", "does not fit"),
    ({"params": {"rlnn.optimizer.learning_rate": {"log_uniform": [0.0, 0.1]}}}, "params.rlnn.optimizer.learning_rate", "low > 0"),
    ({"params": {"rlnn.optimizer.learning_rate": {"uniform": [0.1, 0.01]}}}, "params.rlnn.optimizer.learning_rate", "low < high"),
    ({"params": {"rlnn.optimizer.learning_rate": [0.1, -1.0]}}, "params.rlnn.optimizer.learning_rate", "> 0"),
    ({"seeds": []}, "seeds", "empty list"),
    ({"samples": "two"}, "samples", "integer"),
    ({"sampels": 2}, "sampels", "did you mean `samples`"),
    ({"base": {"epochs": 0}}, "base.epochs", "at least 1"),
]


@pytest.mark.parametrize(("spec", "key", "needle"), BAD_SPECS, ids=[k for _, k, _ in BAD_SPECS])
def test_a_bad_spec_fails_naming_the_key_before_any_trial(tmp_path: Path, spec: dict[str, Any], key: str, needle: str) -> None:
    out = tmp_path / "never"
    with pytest.raises(rlnn.ConfigError) as info:
        rlnn.sweep(spec, out, progress=False)
    message = str(info.value)
    assert key in message and needle in message, message
    assert isinstance(info.value, ValueError)
    assert not out.exists()


def test_bad_arguments_are_refused(tmp_path: Path) -> None:
    with pytest.raises(rlnn.ArgumentError, match="backend"):
        rlnn.sweep(TINY, tmp_path, backend="slurm", progress=False)  # type: ignore[arg-type]
    with pytest.raises(rlnn.ArgumentError, match="Ray option"):
        rlnn.sweep(TINY, tmp_path, address="head:6379", progress=False)
    with pytest.raises(rlnn.ArgumentError, match="workers"):
        rlnn.sweep(TINY, tmp_path, workers=0, progress=False)
    with pytest.raises(rlnn.ArgumentError, match="spec must be"):
        rlnn.expand_sweep(3)  # type: ignore[arg-type]
    with pytest.raises(rlnn.MissingFileError):
        rlnn.expand_sweep(tmp_path / "missing.toml")


def python_m_rlnn(*args: str | os.PathLike[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rlnn", *map(str, args)], capture_output=True, text=True, timeout=120)


def test_python_m_rlnn_sweep_runs_plots_and_refuses_bad_specs_in_one_line(tmp_path: Path) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text(TINY_TOML)
    out = tmp_path / "out"
    proc = python_m_rlnn("sweep", spec, "--out", out, "--no-plot", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert (out / "sweep.csv").exists() and not (out / "sweep.png").exists()
    proc = python_m_rlnn("sweep", "--plot", out)
    assert proc.returncode == 0, proc.stderr
    assert (out / "sweep.png").stat().st_size > 0
    spec.write_text(TINY_TOML.replace("rlnn.network.hidden", "rlnn.network.hiden"))
    proc = python_m_rlnn("sweep", spec, "--out", tmp_path / "bad")
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "params.rlnn.network.hiden" in proc.stderr, proc.stderr
    assert not (tmp_path / "bad").exists()
    assert python_m_rlnn("nothing").returncode == 2


def test_lanes_in_a_spec_or_as_a_keyword_warns_once_and_changes_no_result(tmp_path: Path) -> None:
    plain = rlnn.sweep(TINY, tmp_path / "plain", plot=False, progress=False)
    (tmp_path / "lanes.toml").write_text(f"lanes = 2\n{TINY_TOML}")
    cases: dict[str, tuple[Any, dict[str, Any]]] = {
        "keyword": (TINY, {"lanes": 2}),
        "dict": ({**TINY, "lanes": 2}, {}),
        "file": (tmp_path / "lanes.toml", {}),
        "both": ({**TINY, "lanes": 4}, {"lanes": 4}),
    }
    for name, (spec, kwargs) in cases.items():
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = rlnn.sweep(spec, tmp_path / name, plot=False, progress=False, **kwargs)
        assert [(w.category, str(w.message)) for w in caught] == [(UserWarning, _rlnn.LANES_REMOVED)], name
        assert caught[0].filename == __file__, "the warning points at the caller"
        assert result.table.read_bytes() == plain.table.read_bytes(), name
        for t in rlnn.expand_sweep(TINY):
            for file in ("metrics.csv", "model.safetensors"):
                assert (result.dir / t["name"] / file).read_bytes() == (plain.dir / t["name"] / file).read_bytes(), (name, file)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert len(rlnn.expand_sweep({**TINY, "lanes": 2})) == 4
    assert [str(w.message) for w in caught] == [_rlnn.LANES_REMOVED]


def test_python_m_rlnn_sweep_notes_lanes_once_and_lists_trials_as_rlnn_does(tmp_path: Path) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text(f"lanes = 2\n{TINY_TOML}")
    proc = python_m_rlnn("sweep", spec, "--out", tmp_path / "out", "--lanes", "3", "--no-plot", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == [f"note: {_rlnn.LANES_REMOVED}"], proc.stderr
    listed = python_m_rlnn("sweep", spec, "--dry-run")
    assert listed.returncode == 0, listed.stderr
    lines = listed.stdout.splitlines()
    assert [line.split()[0] for line in lines] == [t["name"] for t in rlnn.expand_sweep(TINY)]
    assert "rlnn.network.hidden=16" in lines[2] and lines[1].endswith("algo=rlnn map=paper seed=1"), lines


def test_the_example_spec_expands() -> None:
    spec = Path(__file__).resolve().parents[1] / "sweeps" / "lr_hidden.toml"
    trials = rlnn.expand_sweep(spec)
    assert len(trials) >= 4
    assert {"rlnn.optimizer.learning_rate", "rlnn.network.hidden"} <= set(trials[0]["params"])
