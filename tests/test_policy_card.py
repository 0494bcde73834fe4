"""The policy card beside an exported ONNX file: a robot's runtime that knows only the card (its
JSON) and the ONNX file turns raw distances and a goal into the observation the env gives, bit
for bit in the readings, and its network picks what QNetwork.predict picks."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rlnn
from test_train import cli_binary

ort = pytest.importorskip("onnxruntime")

F32 = np.float32


class CardRuntime:
    """A robot's side: the observation rebuilt from the card alone, and the ONNX network."""

    def __init__(self, onnx: Path, card: dict[str, Any]) -> None:
        self.card = card
        self.session = ort.InferenceSession(str(onnx), providers=["CPUExecutionProvider"])
        self.readings: list[np.ndarray] = []  # newest first, as many as the history holds

    def reading(self, distances: np.ndarray) -> np.ndarray:
        s = self.card["sensors"]
        assert s["response"] == "linear" and s["reading"] == "float32: x = min(max(d / range_m, 0), 1); r = x"
        return np.minimum(np.maximum(distances.astype(F32) / F32(s["range_m"]), F32(0)), F32(1))

    def sense(self, distances: np.ndarray, start: bool) -> None:
        """A fresh scan: after a start every older slot is this reading (the history recipe)."""
        r = self.reading(distances)
        depth = self.card["observation"]["history"] + 1  # one more, for the deltas' last reading
        self.readings = [r] * depth if start else [r, *self.readings[: depth - 1]]
        self.started = start

    def observation(self, goal_distance: float, goal_bearing: float) -> np.ndarray:
        obs = self.card["observation"]
        out = np.zeros(obs["size"], dtype=F32)
        m = F32(obs.get("goal_max_distance_m", 1.0))
        g, b = F32(goal_distance), F32(goal_bearing)
        goal = {"goal_distance": min(g / m, F32(1)), "goal_sin": np.sin(b), "goal_cos": np.cos(b)}
        for e in obs["entries"]:
            k = e.get("reading")
            if e["source"] == "sensor":
                out[e["index"]] = self.readings[0][k]
            elif e["source"] == "history":
                out[e["index"]] = self.readings[e["age"]][k]
            elif e["source"] == "delta":
                out[e["index"]] = F32(0) if self.started else self.readings[0][k] - self.readings[1][k]
            else:
                out[e["index"]] = goal[e["name"]]
        return out

    def q(self, obs: np.ndarray) -> np.ndarray:
        (q,) = self.session.run([self.card["network"]["output"]], {self.card["network"]["input"]: obs[None, :]})
        return np.asarray(q)[0]


def goal_seen(env: rlnn.Env) -> tuple[float, float]:
    """The goal's distance and bearing from the robot, in float32 as the card's goal recipe says
    rlnn computes them (what a runtime's localisation would give)."""
    assert env.goal is not None
    (gx, gy), (x, y, theta) = env.goal, env.pose
    dx, dy = F32(gx) - F32(x), F32(gy) - F32(y)
    return float(np.hypot(dx, dy)), float(np.arctan2(dy, dx) - F32(theta))


def drive_and_match(run_dir: Path, onnx: Path, card: dict[str, Any], steps: int) -> int:
    """Drive the env greedily by the card's runtime; every observation must match the env's.
    Returns the steps compared."""
    model = rlnn.QNetwork.load(run_dir)
    env = rlnn.Env(card_map(run_dir), config=run_dir / "config.toml", seed=0)
    runtime = CardRuntime(onnx, card)
    sensors = card["observation"]["entries"][: card["sensors"]["readings"] * card["observation"]["history"]]
    sensor_part = len(sensors) + (card["sensors"]["readings"] if card["observation"]["deltas"] else 0)
    start, compared = True, 0
    for _ in range(steps):
        runtime.sense(env.sensor_distances(), start)
        rebuilt = runtime.observation(*goal_seen(env))
        truth = env.observation
        # Readings, older readings and deltas: the same bits; the goal's sin and cos come from
        # numpy's float32 sin and cos, which may round the last bit apart from libm's.
        np.testing.assert_array_equal(rebuilt[:sensor_part], truth[:sensor_part])
        np.testing.assert_array_max_ulp(rebuilt[sensor_part:], truth[sensor_part:], maxulp=2)
        q = runtime.q(rebuilt)
        np.testing.assert_allclose(q, model.predict(truth), rtol=0, atol=1e-5)
        compared += 1
        action = int(np.argmax(q))
        _, _, collided, info = env.step(action)
        start = bool(collided or info.get("terminated") or info.get("truncated"))
        if start:
            env.reset()
    return compared


def card_map(run_dir: Path) -> str:
    return str(rlnn.Run.load(run_dir).config["map"])


def train_goal_run(out: Path, observation: dict[str, Any] | None = None) -> Path:
    config: dict[str, Any] = {"task": {"kind": "goal", "goal": {"sample": True}}}
    if observation is not None:
        config["env"] = {"observation": observation}
    rlnn.train(config, epochs=1, steps_per_epoch=300, seed=4, out=out, progress=False)
    return out


def test_a_goal_runs_card_rebuilds_the_envs_observation_and_its_onnx_network_matches_predict(tmp_path: Path) -> None:
    run = train_goal_run(tmp_path / "run")
    onnx, card_path = rlnn.export_onnx(run, tmp_path / "q.onnx")
    assert card_path == str(tmp_path / "q.onnx.json")
    card = json.loads(Path(card_path).read_text())
    names = [e["name"] for e in card["observation"]["entries"]]
    assert names[-3:] == ["goal_distance", "goal_sin", "goal_cos"]
    assert [a["name"] for a in card["actions"]] == rlnn.Env.action_names()
    assert drive_and_match(run, Path(onnx), card, steps=200) == 200


def test_a_history_and_deltas_runs_card_rebuilds_the_stacked_readings_and_their_deltas(tmp_path: Path) -> None:
    run = train_goal_run(tmp_path / "run", {"history": 3, "deltas": True})
    onnx, card_path = rlnn.export_onnx(run, tmp_path / "q.onnx")
    assert card_path is not None
    card = json.loads(Path(card_path).read_text())
    assert card["observation"]["size"] == 8 * 3 + 8 + 3
    assert drive_and_match(run, Path(onnx), card, steps=200) == 200


def test_the_cli_and_export_onnx_write_the_same_card_and_a_bare_model_gets_none(tmp_path: Path) -> None:
    run = train_goal_run(tmp_path / "run")
    _, card_path = rlnn.export_onnx(run, tmp_path / "py.onnx")
    cli = tmp_path / "cli.onnx"
    said = subprocess.run([str(cli_binary()), "export", "--model", str(run), "--onnx", str(cli)], check=True, capture_output=True, text=True)
    assert str(cli) in said.stdout and f"{cli}.json" in said.stdout
    assert card_path is not None
    assert Path(f"{cli}.json").read_bytes() == Path(card_path).read_bytes()
    bare = tmp_path / "bare.safetensors"
    bare.write_bytes((run / "model.safetensors").read_bytes())
    assert rlnn.export_onnx(bare, tmp_path / "bare.onnx") == (str(tmp_path / "bare.onnx"), None)
    with pytest.raises(ValueError, match="summary.json is a run's own file"):
        rlnn.export_onnx(run, run / "summary")
    assert not (run / "summary").exists()


def test_a_runs_qnetwork_to_onnx_writes_the_card_and_network_rlnn_export_writes(tmp_path: Path) -> None:
    config: dict[str, Any] = {"task": {"kind": "goal", "goal": {"sample": True}}, "env": {"observation": {"history": 2}}}
    trained = rlnn.train(config, epochs=1, steps_per_epoch=200, seed=5, out=tmp_path / "run", progress=False)
    run = tmp_path / "run"
    cli = tmp_path / "cli.onnx"
    subprocess.run([str(cli_binary()), "export", "--model", str(run), "--onnx", str(cli)], check=True, capture_output=True)
    networks = {
        "train": trained.model,
        "Run.load": rlnn.Run.load(run).model,
        "QNetwork.load(run)": rlnn.QNetwork.load(run),
        "QNetwork.load(model.safetensors)": rlnn.QNetwork.load(run / "model.safetensors"),
    }
    for name, net in networks.items():
        assert isinstance(net, rlnn.QNetwork), name
        out = tmp_path / f"{name}.onnx"
        assert net.to_onnx(out) is None
        assert out.read_bytes() == cli.read_bytes(), name
        assert Path(f"{out}.json").read_bytes() == Path(f"{cli}.json").read_bytes(), name
    card = json.loads(Path(f"{cli}.json").read_text())
    assert card["observation"]["size"] == 8 * 2 + 3 == trained.model.shape[0]


def test_a_network_with_no_run_writes_its_onnx_file_and_no_card(tmp_path: Path) -> None:
    run = train_goal_run(tmp_path / "run")
    bare = tmp_path / "bare.safetensors"
    bare.write_bytes((run / "model.safetensors").read_bytes())
    loaded = rlnn.QNetwork.load(bare)
    built = rlnn.QNetwork(loaded.w1, loaded.b1, loaded.w2, loaded.b2)
    for name, net in {"bare file": loaded, "arrays": built}.items():
        out = tmp_path / f"{name}.onnx"
        net.to_onnx(out)
        assert out.stat().st_size > 0 and not Path(f"{out}.json").exists(), name


def test_to_onnx_refuses_a_card_that_would_replace_a_runs_own_file_before_writing_either(tmp_path: Path) -> None:
    run = train_goal_run(tmp_path / "run")
    model = rlnn.QNetwork.load(run)
    with pytest.raises(ValueError, match="summary.json is a run's own file"):
        model.to_onnx(run / "summary")
    assert not (run / "summary").exists()


def test_rlnn_export_help_gives_the_onnx_input_as_the_observations_length() -> None:
    said = subprocess.run([str(cli_binary()), "export", "--help"], check=True, capture_output=True, text=True).stdout
    assert "[batch, inputs]" in said and "observation's length" in said and "[batch, 8]" not in said
