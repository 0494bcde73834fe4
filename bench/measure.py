"""The measurements of bench/run.py: rlnn's env stepping from Python and from the CLI, training
wall time and memory, the criterion benches, and the NumPy peer's stepping (bench/numpy_env.py).
Each function measures one thing and returns the number; run.py orders them and report.py
writes them up."""

from __future__ import annotations

import json
import math
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

import gymnasium  # noqa: E402
import rlnn  # noqa: E402
from numpy_env import NumpyObstacleAvoidanceEnv  # noqa: E402

RLNN_BIN = ROOT / "target" / "release" / "rlnn"


#: Timed repeats of each stepping bench; the best is reported (the default run sets 3: on a
#: shared, oversubscribed machine a thread pool's worker can be descheduled for a whole call).
REPEATS = 1
SPREAD: dict[str, tuple[float, float]] = {}


def timed_rate(step: Callable[[int], None], n: int, per_call: int = 1, name: str = "") -> float:
    """Env steps/s of calling ``step(i)`` for i in range(n), best of REPEATS; ``per_call`` env
    steps per call. The worst and best rates go to SPREAD[name]."""
    step(0)  # warm up (first-call allocation, lazy imports)
    rates = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        for i in range(n):
            step(i)
        rates.append(n * per_call / (time.perf_counter() - t))
    if name:
        SPREAD[name] = (min(rates), max(rates))
    return max(rates)


def run_child_rss(cmd: list[str]) -> tuple[float, int, str]:
    """Run a child: (wall seconds, peak RSS in KiB, stdout). The RSS comes from /usr/bin/time,
    a small fresh process, because a child forked from this (large) Python process inherits
    its resident size into ru_maxrss; without /usr/bin/time the RSS is reported as 0."""
    with tempfile.TemporaryDirectory() as d:
        rss_file = Path(d) / "rss"
        timer = ["/usr/bin/time", "-f", "%M", "-o", str(rss_file)] if Path("/usr/bin/time").exists() else []
        t = time.perf_counter()
        p = subprocess.run(timer + cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()[-400:]}")
        rss = int(rss_file.read_text().split()[-1]) if timer else 0
        return wall, rss, p.stdout


def lattice_map(n: int) -> rlnn.Map:
    """n obstacles, discs (r 0.3) and boxes (0.5 m) alternating every 1.4 m: the paper map's
    density at any size (as the criterion bench's lattice maps)."""
    k = max(1, math.ceil(math.sqrt(n)))
    size = 1.4 * (k + 1)
    obstacles: list[dict[str, Any]] = []
    for idx in range(n):
        i, j = divmod(idx, k)
        c = [1.4 * (i + 1), 1.4 * (j + 1)]
        if idx % 2 == 0:
            obstacles.append({"shape": "circle", "center": c, "radius": 0.3})
        else:
            obstacles.append({"shape": "box", "center": c, "half_extents": [0.25, 0.25], "angle": 0.0})
    return rlnn.Map.from_dict(
        {
            "name": f"lattice{n}",
            "arena": {"width": size, "height": size, "wall_thickness": 0.1},
            "start": {"x": 0.7, "y": 0.7, "theta": 0.0},
            "obstacles": obstacles,
        }
    )


def numpy_map(m: rlnn.Map) -> dict[str, Any]:
    return {"width": m.width, "height": m.height, "start": m.start, "obstacles": m.obstacles}


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def version_of(mod: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(mod)
    except Exception:
        return None


# --- env stepping ---------------------------------------------------------------------------
def bench_env_py(n: int, actions: np.ndarray) -> float:
    env = rlnn.Env("paper", seed=0)
    acts = actions.tolist()
    return timed_rate(lambda i: env.step(acts[i]), n)


def bench_vecenv(worlds: int, calls: int, rng: np.random.Generator) -> float:
    v = rlnn.VecEnv(worlds, "paper", seed=0)
    acts = rng.integers(0, 5, size=(calls + 1, worlds), dtype=np.int64)
    return timed_rate(lambda i: v.step(acts[i]), calls, per_call=worlds, name=f"VecEnv {worlds}")


def episodes_rate(env: Any, n: int, actions: np.ndarray) -> float:
    """Env steps/s of a Gymnasium-style ``env`` under ``actions``, reset when an episode ends."""
    env.reset(seed=0)
    acts = actions.tolist()

    def step(i: int) -> None:
        _, _, term, trunc, _ = env.step(acts[i])
        if term or trunc:
            env.reset()

    return timed_rate(step, n)


def bench_gym(n: int, actions: np.ndarray, checker: bool) -> float:
    return episodes_rate(gymnasium.make("rlnn/ObstacleAvoidance-v0", disable_env_checker=not checker), n, actions)


def bench_numpy(n: int, actions: np.ndarray, map_dict: dict[str, Any] | None = None) -> float:
    return episodes_rate(NumpyObstacleAvoidanceEnv(map_dict), n, actions)


def bench_cli_env(steps: int, map_path: str = "paper", config: Path | None = None) -> float:
    """`rlnn bench env`'s steps/s on ``map_path``, with the env of ``config`` if given."""
    extra = [] if config is None else ["--config", str(config)]
    _, _, out = run_child_rss([str(RLNN_BIN), "bench", "env", "--json", "--steps", str(steps), "--map", map_path, *extra])
    return float(json.loads(out)["steps_per_s"])


def ensure_cli(quick: bool) -> str:
    """Build the CLI; fall back to an existing binary if the build fails (say so)."""
    if shutil.which("cargo"):
        r = subprocess.run(["cargo", "build", "--release", "-p", "rlnn-cli"], cwd=ROOT, capture_output=True, text=True)
        if r.returncode == 0:
            return "built now"
        if RLNN_BIN.exists():
            return "cargo build failed; used the existing target/release/rlnn"
        raise RuntimeError("cargo build --release -p rlnn-cli failed:\n" + r.stderr[-2000:])
    if RLNN_BIN.exists():
        return "no cargo; used the existing target/release/rlnn"
    raise RuntimeError("no cargo and no target/release/rlnn")


# --- training -------------------------------------------------------------------------------
def cli_train(tmp: Path, args: list[str]) -> tuple[float, int]:
    out = tmp / f"run{len(list(tmp.iterdir()))}"
    wall, rss, _ = run_child_rss([str(RLNN_BIN), "train", "--quiet", "--overwrite", "--out", str(out), *args])
    return wall, rss


def py_train_seconds(tmp: Path, config: dict[str, Any], epochs: int, steps: int) -> float:
    t = time.perf_counter()
    rlnn.train(config, epochs=epochs, steps_per_epoch=steps, checkpoint_every=0, progress=False)
    return time.perf_counter() - t


def bench_criterion(notes: list[str]) -> list[tuple[str, str]]:
    """The Rust criterion benches (env_step, train_step) at short measurement times: each
    bench's name and its median time as criterion prints it."""
    if not shutil.which("cargo"):
        notes.append("cargo not found: criterion benches not run.")
        return []
    out: list[tuple[str, str]] = []
    for bench in ("env_step", "train_step"):
        proc = subprocess.run(
            ["cargo", "bench", "-q", "-p", "rlnn-core", "--bench", bench, "--", "--warm-up-time", "1", "--measurement-time", "2"],
            cwd=ROOT, capture_output=True, text=True,
        )
        if proc.returncode != 0:
            notes.append(f"criterion bench {bench} failed: {proc.stderr.strip().splitlines()[-1:]}")
            continue
        # `name   time: [lo median hi]`, or a long name on its own line before its `time:` line.
        name = None
        for line in proc.stdout.splitlines():
            t = re.search(r"time:\s*\[\S+ \S+ (\S+ \S+) \S+ \S+\]", line)
            if t:
                label = line.split("time:")[0].strip() or name
                if label:
                    out.append((label, t.group(1)))
                name = None
            elif line and not line[0].isspace() and not line.startswith(("Benchmarking", "Found", "Gnuplot", "WARNING")):
                name = line.strip()
    return out


def vecenv_rss_per_world(n: int) -> float:
    """KiB per world: peak RSS of a child holding VecEnv(n) minus one holding VecEnv(1)."""
    code = "import sys, rlnn; v = rlnn.VecEnv(int(sys.argv[1]), 'paper', seed=0)"
    _, r1, _ = run_child_rss([sys.executable, "-c", code, "1"])
    _, rn, _ = run_child_rss([sys.executable, "-c", code, str(n)])
    return (rn - r1) / (n - 1)
