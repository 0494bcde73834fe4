"""The abi3 wheel: `maturin build` gives one cp310-abi3 manylinux wheel, which installs into a fresh
venv on a machine with no Rust and trains exactly as this checkout's build does.

The wheel is RLNN_WHEEL when set (a CI step may build it); otherwise the test builds it with
maturin in the profile RLNN_CARGO_PROFILE names, which reuses the extension's build when
scripts/dev-setup.sh has just made it in that profile.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rlnn

REPO = Path(__file__).resolve().parents[1]

#: What the fresh venv runs: the installed package's location, an env, a VecEnv and a tiny
#: training, as JSON on stdout.
SCRIPT = """
import json, sys
import numpy as np
import rlnn
env = rlnn.Env("paper", seed=5)
obs = env.reset(seed=5)
steps = [env.step(a % 5) for a in range(20)]
vec = rlnn.VecEnv(4, "paper", seed=5)
vec_obs, vec_rewards, vec_collided = vec.step(np.array([0, 1, 2, 3]))[:3]
run = rlnn.train(json.loads(sys.argv[1]), progress=False)
print(json.dumps({
    "package": rlnn.__file__,
    "extension": rlnn._rlnn.__file__,
    "env_reward": sum(float(s[1]) for s in steps),
    "vec_obs": np.asarray(vec_obs).tolist(),
    "reward": [float(r) for r in run.metrics["reward"]],
    "collisions": [int(c) for c in run.metrics["collisions"]],
}))
"""

TINY = {"epochs": 2, "steps_per_epoch": 150, "seed": 11}


def build_wheel(out: Path) -> Path:
    maturin = shutil.which("maturin") or str(Path(sys.executable).with_name("maturin"))
    if shutil.which("cargo") is None or not Path(maturin).exists():
        pytest.skip("neither RLNN_WHEEL nor cargo and maturin to build the wheel with")
    profile = os.environ.get("RLNN_CARGO_PROFILE", "release")
    # rlnn-core's clap feature, as scripts/dev-setup.sh builds the extension for the tests, so that
    # this build reuses that one's rlnn-core.
    proc = subprocess.run(
        [maturin, "build", "--profile", profile, "--features", "rlnn-core/clap", "--out", str(out), "--interpreter", sys.executable],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        pytest.fail(f"maturin build failed:\n{proc.stderr[-3000:]}")
    wheels = sorted(out.glob("rlnn-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def without_rust(path: str) -> str:
    """PATH minus every folder holding cargo or rustc."""
    keep = [d for d in path.split(os.pathsep) if d and not any((Path(d) / t).exists() for t in ("cargo", "rustc"))]
    return os.pathsep.join(keep)


def test_the_abi3_wheel_installs_without_rust_and_trains_as_the_checkout(tmp_path: Path) -> None:
    wheel = Path(os.environ["RLNN_WHEEL"]) if os.environ.get("RLNN_WHEEL") else build_wheel(tmp_path / "wheels")
    # One wheel for every CPython from 3.10 up, on any glibc Linux new enough (PEP 600 tag).
    assert re.fullmatch(r"rlnn-[\d.]+-cp310-abi3-manylinux_\d+_\d+_x86_64(\.manylinux\w+)*\.whl", wheel.name), wheel.name

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    env = {"HOME": os.environ.get("HOME", str(tmp_path)), "PATH": without_rust(os.environ["PATH"])}
    assert shutil.which("cargo", path=env["PATH"]) is None
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "--quiet", "--no-compile", "--disable-pip-version-check", str(wheel)],
        env=env,
        capture_output=True,
        text=True,
    )
    assert install.returncode == 0, install.stderr[-3000:]

    # Run outside the checkout, so that only the installed package can be imported.
    proc = subprocess.run(
        [str(python), "-c", SCRIPT, json.dumps(TINY)], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    got: dict[str, Any] = json.loads(proc.stdout)
    site = venv.resolve()
    assert Path(got["package"]).resolve().is_relative_to(site)
    assert Path(got["extension"]).name.endswith(".abi3.so")

    # The same numbers as this checkout's build (determinism across builds of one source): the
    # same env steps, VecEnv step and training as SCRIPT, here.
    one = rlnn.Env("paper", seed=5)
    one.reset(seed=5)
    assert got["env_reward"] == sum(float(one.step(a % 5)[1]) for a in range(20))
    vec = rlnn.VecEnv(4, "paper", seed=5)
    vec_obs = np.asarray(vec.step(np.array([0, 1, 2, 3]))[0])
    assert vec_obs.shape == (4, 8)
    assert got["vec_obs"] == vec_obs.tolist()
    run = rlnn.train(dict(TINY), progress=False)
    assert got["reward"] == [float(r) for r in run.metrics["reward"]]
    assert got["collisions"] == [int(c) for c in run.metrics["collisions"]]
