"""Command lines from the experiments' ``Args`` dataclasses: one ``--flag`` per field, whose help is
the field's docstring and its default."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import sys
import textwrap
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")


@dataclass
class Common:
    """The settings every experiment has; they come last on its command line."""

    workers: int = 0
    """Runs trained at once (threads; the core releases the GIL); 0: one per CPU core."""
    quiet: bool = False
    """No progress output."""


def field_docs(cls: type) -> dict[str, str]:
    """Each field's docstring: the string that follows the field in the body of the class or of the
    base that declares it (Python keeps no such strings at run time, so they are read from the
    source). Empty without the source."""
    docs: dict[str, str] = {}
    for base in reversed(cls.__mro__):
        if base is not object:
            docs.update(_own_field_docs(base))
    return docs


def _own_field_docs(cls: type) -> dict[str, str]:
    """The docstrings of the fields declared in ``cls``'s own body."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError):
        return {}
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    docs = {}
    for node, after in zip(body, body[1:]):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            docs[node.target.id] = " ".join(after.value.value.split())
    return docs


def parse(
    cls: type[T], argv: list[str] | None, prog: str, description: str, at_least_one: Iterable[str] = ()
) -> tuple[T, argparse.ArgumentParser]:
    """An instance of the dataclass ``cls`` from ``argv``: a ``--flag`` per field (``store_true``
    for booleans), the field's default as the flag's, ``Common``'s fields last. The fields named in
    ``at_least_one`` must be at least 1. Returns the parser too, for further checks' ``error``."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    docs = field_docs(cls)
    common = {f.name for f in dataclasses.fields(Common)}
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    for f in [f for f in fields if f.name not in common] + [f for f in fields if f.name in common]:
        flag = "--" + f.name.replace("_", "-")
        # argparse %-formats help texts: a literal % in a docstring is doubled.
        doc = docs.get(f.name, "").replace("%", "%%")
        default = "off" if f.default is False else "none" if f.default is None else f.default
        help = f"{doc} (default: {default})".strip()
        if f.type in ("bool", bool):
            parser.add_argument(flag, action="store_true", help=help)
        else:
            kind: Any = int if f.type in ("int", int) else str
            parser.add_argument(flag, type=kind, default=f.default, help=help)
    args = cls(**vars(parser.parse_args(argv)))
    checked = list(at_least_one)
    if any(getattr(args, name) < 1 for name in checked):
        flags = ["--" + name.replace("_", "-") for name in checked]
        listed = flags[0] if len(flags) == 1 else ", ".join(flags[:-1]) + " and " + flags[-1]
        parser.error(f"{listed} must be at least 1")
    return args, parser


def trained(train: Callable[[Any, Path], R], args: Any) -> tuple[Path, R, float]:
    """``train(args, out)`` into the output folder ``args.out``, made first: the folder, the
    result and the seconds it took."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    result = train(args, out)
    return out, result, time.monotonic() - started


def finish(out: Path, written: list[Path], summary: str, quiet: bool) -> int:
    """Writes ``summary.md`` beside the ``written`` files, then (unless ``quiet``) names them all on
    stderr and prints the summary. The experiment's exit code."""
    (out / "summary.md").write_text(summary)
    written = [*written, out / "summary.md"]
    if not quiet:
        print(f"wrote {', '.join(str(p) for p in written)}", file=sys.stderr)
        print(summary)
    return 0
