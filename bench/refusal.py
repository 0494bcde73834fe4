"""How fast `rlnn train` refuses an output folder it cannot write: the refusal must come before
any training (crates/rlnn-cli/tests/output_folder.rs checks that it comes, with one line and
exit 2; this times it, which a test must not).

    .venv/bin/python bench/refusal.py [--runs 20]

Prints the median and the slowest wall time of ``rlnn train --quiet --out /proc/nope`` (the
default run, 500 epochs, would take seconds if it started).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

RLNN_BIN = Path(__file__).resolve().parent.parent / "target" / "release" / "rlnn"


def refusal_seconds(out: str) -> float:
    """Wall seconds of one refused ``rlnn train --out OUT``; an error if it was not refused."""
    started = time.perf_counter()
    p = subprocess.run([str(RLNN_BIN), "train", "--quiet", "--out", out], capture_output=True, text=True)
    wall = time.perf_counter() - started
    if p.returncode != 2:
        raise RuntimeError(f"rlnn train --out {out} exited {p.returncode}, not 2: {p.stderr.strip()}")
    return wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=20, help="refusals to time")
    a = ap.parse_args(argv)
    times = [refusal_seconds("/proc/nope") for _ in range(a.runs)]
    print(f"rlnn train --out /proc/nope refused in {1000 * statistics.median(times):.1f} ms (median of {a.runs}), slowest {1000 * max(times):.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
