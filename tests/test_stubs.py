"""The type stubs match the native module (mypy.stubtest), the package type-checks, and every
public name has a docstring."""

from __future__ import annotations

import inspect
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import rlnn

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "python" / "rlnn"


def run_mypy(*args: str) -> subprocess.CompletedProcess[str]:
    pytest.importorskip("mypy", reason="mypy is not installed (pip install 'rlnn[test]')")
    return subprocess.run([sys.executable, "-m", *args], cwd=REPO, capture_output=True, text=True)


def test_stubtest_native_module() -> None:
    proc = run_mypy("mypy.stubtest", "rlnn._rlnn")
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_package_type_checks_strictly() -> None:
    files = [str(PACKAGE / "__init__.py"), str(PACKAGE / "training.py"), str(PACKAGE / "sweeps.py"), str(PACKAGE / "_ray.py"), str(PACKAGE / "_tune.py"), str(PACKAGE / "__main__.py"), str(PACKAGE / "envs"), str(PACKAGE / "experiments")]
    cache = Path(tempfile.gettempdir()) / "rlnn-mypy-cache"  # outside the tree; reruns are fast
    proc = run_mypy("mypy", "--strict", "--cache-dir", str(cache), *files)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_py_typed_ships() -> None:
    assert (Path(rlnn.__file__).parent / "py.typed").exists()
    assert (Path(rlnn.__file__).parent / "_rlnn.pyi").exists()


def public_members(obj: object) -> list[tuple[str, object]]:
    return [(n, m) for n, m in vars(obj).items() if not n.startswith("_") and (callable(m) or isinstance(m, property) or inspect.isdatadescriptor(m))]


@pytest.mark.parametrize("name", [n for n in rlnn.__all__ if n != "__version__"])
def test_every_public_name_has_a_docstring(name: str) -> None:
    obj = getattr(rlnn, name)
    assert inspect.getdoc(obj), f"rlnn.{name} has no docstring"
    if inspect.isclass(obj) and not issubclass(obj, BaseException):
        for member, value in public_members(obj):
            assert inspect.getdoc(value), f"rlnn.{name}.{member} has no docstring"


@pytest.mark.parametrize("cls", [rlnn.envs.ObstacleAvoidanceEnv, rlnn.envs.ObstacleAvoidanceVectorEnv])
def test_env_classes_document_their_methods(cls: type) -> None:
    for member, value in public_members(cls):
        assert inspect.getdoc(value), f"{cls.__name__}.{member} has no docstring"


def test_env_docstring_has_gymnasium_sections() -> None:
    doc = inspect.getdoc(rlnn.envs.ObstacleAvoidanceEnv) or ""
    sections = ["Description", "Action Space", "Observation Space", "Rewards", "Starting State", "Episode End", "Arguments", "Version History"]
    positions = [doc.find(f"## {s}") for s in sections]
    assert all(p >= 0 for p in positions), dict(zip(sections, positions))
    assert positions == sorted(positions)
