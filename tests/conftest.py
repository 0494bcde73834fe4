"""Shared fixtures: tiny configs that train in well under a second."""

from __future__ import annotations

import select
import signal
import subprocess
import sys
import textwrap
import time
from typing import Any

import pytest


@pytest.fixture
def tiny_config() -> dict[str, Any]:
    """A run of 3 epochs x 100 steps on the paper map (seconds, not minutes)."""
    return {"epochs": 3, "steps_per_epoch": 100, "seed": 7, "checkpoint_every": 1}


@pytest.fixture
def noisy_env_config() -> dict[str, Any]:
    """Env settings with sensor noise, so that seeds change observations."""
    return {"sensors": {"noise_std": 0.05}}


def interrupt_after_first_report(report: str, call: str, what: str) -> tuple[str, str]:
    """Run ``call`` in a child Python whose progress callback prints ``report`` (of ``r``), send it
    a real SIGINT once the first report is out, and return that first line and the rest of its
    output. The child must exit 3, having printed ``interrupted: <the error>``."""
    script = textwrap.dedent(
        f"""
        import signal, sys, rlnn
        # A child of a background job starts with SIGINT ignored, and Python then installs no
        # handler of its own: put back the one Ctrl-C reaches.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        def report(r):
            # One write per report: the runs' threads call this at once, and print's separate
            # writes of each value could interleave into one line.
            values = ({report},)
            sys.stdout.write(" ".join(str(v) for v in values) + "\\n")
            sys.stdout.flush()
        try:
            {call}
        except KeyboardInterrupt as e:
            print("interrupted:", e, flush=True)
            sys.exit(3)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        assert ready, f"the {what} printed nothing in 60 s"
        first = proc.stdout.readline()
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=60)
        assert proc.returncode == 3, rest
    finally:
        if proc.poll() is None:
            proc.kill()
    return first, rest
