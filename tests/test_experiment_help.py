"""Every experiment's ``--help``, run as a user runs it: each option says what it does (its
``Args`` field's docstring) and its default."""

from __future__ import annotations

import dataclasses
import importlib
import os
import pkgutil
import subprocess
import sys

import pytest

import rlnn.experiments
from rlnn.experiments import _args

#: The experiments: the modules of rlnn.experiments with a ``main`` (the rest are helpers).
EXPERIMENTS = [
    m.name
    for m in pkgutil.iter_modules(rlnn.experiments.__path__)
    if hasattr(importlib.import_module(f"rlnn.experiments.{m.name}"), "main")
]


def help_text(module: str) -> str:
    # A wide terminal, so that argparse wraps no help text; whitespace is folded all the same.
    env = {**os.environ, "COLUMNS": "1000"}
    proc = subprocess.run([sys.executable, "-m", f"rlnn.experiments.{module}", "--help"], capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return " ".join(proc.stdout.split())


def test_the_experiments_are_found() -> None:
    assert {"paper", "fidelity", "multi", "generalise", "dynamic"} <= set(EXPERIMENTS)


@pytest.mark.parametrize("module", [m for m in EXPERIMENTS if hasattr(importlib.import_module(f"rlnn.experiments.{m}"), "Args")])
def test_help_shows_each_fields_docstring_and_default(module: str) -> None:
    args = importlib.import_module(f"rlnn.experiments.{module}").Args
    docs = _args.field_docs(args)
    fields = dataclasses.fields(args)
    assert {f.name for f in fields} == set(docs), "every field of Args has a docstring"
    text = help_text(module)
    for f in fields:
        default = "off" if f.default is False else "none" if f.default is None else f.default
        line = f"--{f.name.replace('_', '-')}"
        assert f"{docs[f.name]} (default: {default})" in text, f"{module} {line}: {text}"


def test_fidelitys_help_shows_each_options_default() -> None:
    text = help_text("fidelity")
    assert "--out OUT output folder (default: results/fidelity)" in text
    assert "--no-run only summarise what the folders hold (default: False)" in text


def test_field_docs_reads_the_string_after_each_field() -> None:
    @dataclasses.dataclass
    class Example:
        plain: int = 1
        """One line."""
        folded: str = "x"
        """Two
        lines with 5% in them."""
        undocumented: int = 0

    assert _args.field_docs(Example) == {"plain": "One line.", "folded": "Two lines with 5% in them."}


def test_a_percent_sign_in_a_docstring_prints_as_itself(capsys: pytest.CaptureFixture[str]) -> None:
    @dataclasses.dataclass
    class Example:
        share: int = 5
        """A share in %."""

    with pytest.raises(SystemExit):
        _args.parse(Example, ["--help"], "prog", "An example.")
    assert "A share in %. (default: 5)" in " ".join(capsys.readouterr().out.split())
