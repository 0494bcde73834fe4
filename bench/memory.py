"""Resident memory over long runs: does anything grow that should not?

Three measurements, each sampling resident memory (VmRSS from /proc) over time and reporting the
start, peak and end and the slope over the second half (after warm-up: the replay buffer fills,
allocators settle):

1. ``steps``: 10 million env steps in this process, through ``rlnn.VecEnv`` (64 worlds) and
   then ``rlnn.Env`` (one world, one Python call per step), random actions, RSS of this process.
2. ``train``: a 2,000-epoch ``rlnn train`` (the paper's 1,000 steps an epoch: 2 million steps
   with a batch-32 update after each) as a subprocess, its RSS polled every 0.25 s.
3. ``drop``: 10,000 each of ``Env``, ``VecEnv(4)``, ``QNetwork`` created and dropped in a loop
   (and 200 ``VecEnv(500)``), RSS of this process every 1,000: flat if every Python object
   releases its Rust memory.

Python rather than a Rust example because (1) and (3) are about the Python objects (the
bindings' allocations and reference counting are what could leak), and (2) needs only a
subprocess poller; the Rust env steps under (1) through the same core.

    .venv/bin/python bench/memory.py                 # all three, ~1.5 min on 2 cores
    .venv/bin/python bench/memory.py --only drop     # one of steps, train, drop
    .venv/bin/python bench/memory.py --json out.json

Linux only (/proc). The figures measured are in docs/RELIABILITY.md.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

import rlnn

REPO = Path(__file__).resolve().parents[1]


def rss_kib(pid: int | str = "self") -> int | None:
    """Resident set size in KiB, or None once the process is gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except (FileNotFoundError, ProcessLookupError):
        return None
    return None


@dataclass
class Trace:
    """RSS samples against a progress measure (steps, epochs, objects, seconds)."""

    name: str
    unit: str
    points: list[tuple[float, float]] = field(default_factory=list)  # (progress, MiB)

    def add(self, progress: float, kib: int) -> None:
        self.points.append((float(progress), kib / 1024))

    def summary(self) -> dict[str, float | str | int]:
        """Start, peak and end, and the drift: the median of the second half of the samples
        minus that of the first, over the progress between the halves' middles. Medians, because
        short spikes (a checkpoint being serialised) would tilt a least-squares slope."""
        x = np.array([p[0] for p in self.points])
        y = np.array([p[1] for p in self.points])
        first, second = x < x[-1] / 2, x >= x[-1] / 2
        drift = float(np.median(y[second]) - np.median(y[first])) if first.any() and second.any() else 0.0
        span = float(np.median(x[second]) - np.median(x[first])) if first.any() and second.any() else 0.0
        return {
            "name": self.name,
            "samples": len(self.points),
            "start_mib": round(float(y[0]), 1),
            "peak_mib": round(float(y.max()), 1),
            "end_mib": round(float(y[-1]), 1),
            "median_first_half_mib": round(float(np.median(y[first])), 2) if first.any() else float("nan"),
            "median_second_half_mib": round(float(np.median(y[second])), 2),
            "drift_mib": round(drift, 2),
            "slope": drift / span if span > 0 else 0.0,
            "slope_unit": f"MiB per {self.unit}",
        }


def measure_steps(total: int) -> list[Trace]:
    rng = np.random.default_rng(0)
    traces = []
    # VecEnv: 64 worlds a call.
    worlds = 64
    vec = rlnn.VecEnv(worlds, "paper", seed=0)
    actions = rng.integers(0, 5, size=(1024, worlds), dtype=np.int64)
    trace = Trace("VecEnv(64).step, 10M steps", "million steps")
    calls = total // worlds
    every = max(1, calls // 100)
    trace.add(0, rss_kib() or 0)
    started = time.perf_counter()
    for i in range(calls):
        vec.step(actions[i % 1024])
        if (i + 1) % every == 0:
            trace.add((i + 1) * worlds / 1e6, rss_kib() or 0)
    print(f"  VecEnv: {calls * worlds:,} steps in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    del vec
    traces.append(trace)
    # Env: one Python call per step.
    env = rlnn.Env("paper", seed=0)
    flat = [int(a) for a in rng.integers(0, 5, size=4096)]
    trace = Trace("Env.step, 10M steps", "million steps")
    every = max(1, total // 100)
    trace.add(0, rss_kib() or 0)
    started = time.perf_counter()
    step = env.step
    for i in range(total):
        step(flat[i & 4095])
        if (i + 1) % every == 0:
            trace.add((i + 1) / 1e6, rss_kib() or 0)
    print(f"  Env: {total:,} steps in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    traces.append(trace)
    return traces


def rlnn_binary() -> Path:
    path = REPO / "target" / "release" / "rlnn"
    if not path.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "rlnn-cli"], cwd=REPO, check=True)
    return path


def measure_train(epochs: int, out: Path) -> list[Trace]:
    args = [str(rlnn_binary()), "train", "--epochs", str(epochs), "--seed", "0", "--quiet", "--overwrite", "--out", str(out)]
    trace = Trace(f"rlnn train, {epochs} epochs x 1000 steps", "1000 epochs")
    started = time.perf_counter()
    proc = subprocess.Popen(args, stderr=subprocess.PIPE)
    metrics = out / "metrics.csv"
    while proc.poll() is None:
        kib = rss_kib(proc.pid)
        if kib:  # None once gone; 0 in the instant between fork and exec
            # Progress: epochs written so far (metrics.csv is rewritten at each checkpoint), so
            # the x axis is wall time scaled to epochs at the end.
            trace.add(time.perf_counter() - started, kib)
        time.sleep(0.25)
    wall = time.perf_counter() - started
    if proc.returncode != 0:
        raise SystemExit(f"rlnn train failed: {proc.stderr.read().decode() if proc.stderr else ''}")
    done = sum(1 for _ in metrics.open()) - 1
    scale = done / wall / 1000  # thousands of epochs per second
    trace.points = [(t * scale, m) for t, m in trace.points]
    print(f"  rlnn train: {done} epochs in {wall:.1f} s", file=sys.stderr)
    return [trace]


def measure_drop(count: int) -> list[Trace]:
    traces = []
    net = rlnn.train(epochs=1, steps_per_epoch=20, progress=False).model
    w1, b1, w2, b2 = (np.asarray(a) for a in (net.w1, net.b1, net.w2, net.b2))
    makers = {
        "Env": lambda: rlnn.Env("paper", seed=1),
        "VecEnv(4)": lambda: rlnn.VecEnv(4, "paper", seed=1),
        "QNetwork": lambda: rlnn.QNetwork(w1, b1, w2, b2),
    }
    for name, make in makers.items():
        trace = Trace(f"{name} created and dropped, {count:,} times", "1000 objects")
        gc.collect()
        trace.add(0, rss_kib() or 0)
        for i in range(count):
            obj = make()
            del obj
            if (i + 1) % 1000 == 0:
                trace.add((i + 1) / 1000, rss_kib() or 0)
        traces.append(trace)
    trace = Trace("VecEnv(500) created and dropped, 200 times", "1000 objects")
    trace.add(0, rss_kib() or 0)
    for i in range(200):
        big = rlnn.VecEnv(500, "paper", seed=i)
        big.step(np.zeros(500, dtype=np.int64))
        del big
        if (i + 1) % 10 == 0:
            trace.add((i + 1) / 1000, rss_kib() or 0)
    traces.append(trace)
    return traces


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=["steps", "train", "drop"], action="append")
    parser.add_argument("--steps", type=int, default=10_000_000, help="env steps for `steps`")
    parser.add_argument("--epochs", type=int, default=2000, help="epochs for `train`")
    parser.add_argument("--objects", type=int, default=10_000, help="objects per kind for `drop`")
    parser.add_argument("--out", type=Path, default=Path("/tmp/rlnn-memory-run"), help="run folder for `train`")
    parser.add_argument("--json", type=Path, help="write the summaries here too")
    args = parser.parse_args()
    which = args.only or ["steps", "train", "drop"]
    traces: list[Trace] = []
    for name in which:
        print(f"== {name}", file=sys.stderr)
        if name == "steps":
            traces += measure_steps(args.steps)
        elif name == "train":
            traces += measure_train(args.epochs, args.out)
        else:
            traces += measure_drop(args.objects)
    rows = [t.summary() for t in traces]
    print(f"\n{'measurement (MiB)':<46} {'samples':>7} {'start':>7} {'peak':>7} {'end':>7} {'median 1st/2nd half':>20} {'drift':>7}  slope")
    for r in rows:
        halves = f"{r['median_first_half_mib']:.1f} / {r['median_second_half_mib']:.1f}"
        print(
            f"{r['name']:<46} {r['samples']:>7} {r['start_mib']:>7.1f} {r['peak_mib']:>7.1f} {r['end_mib']:>7.1f}"
            f" {halves:>20} {r['drift_mib']:>+7.2f}  {r['slope']:+.3f} {r['slope_unit']}"
        )
    if args.json:
        args.json.write_text(json.dumps({"summaries": rows, "traces": [asdict(t) for t in traces]}, indent=1))


if __name__ == "__main__":
    main()
