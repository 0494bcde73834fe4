"""Command lines from the experiments' ``Args`` dataclasses: one ``--flag`` per field, whose help is
the field's docstring and its default."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import textwrap
from typing import Any, TypeVar

T = TypeVar("T")


def field_docs(cls: type) -> dict[str, str]:
    """Each field's docstring: the string that follows the field in the class body (Python keeps
    no such strings at run time, so they are read from the source). Empty without the source."""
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


def parse(cls: type[T], argv: list[str] | None, prog: str, description: str) -> tuple[T, argparse.ArgumentParser]:
    """An instance of the dataclass ``cls`` from ``argv``: a ``--flag`` per field (``store_true``
    for booleans), the field's default as the flag's. Returns the parser too, for its ``error``."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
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
    return cls(**vars(parser.parse_args(argv))), parser
