"""The Ray backend's own options, defined once: what ``rlnn.sweep(backend="ray", ...)`` takes as
keywords and ``python -m rlnn sweep --backend ray`` (which ``rlnn sweep --backend ray`` hands
over to) as flags. The options both backends take come from the core (``_rlnn.SWEEP_OPTIONS``);
the core knows only that a spec may run on Ray.

Importable without Ray: the backend itself, which needs it, is :mod:`rlnn._tune`.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

__all__ = ["RAY_OPTIONS", "RayOption", "RayOptions", "add_arguments", "given"]


@dataclass(frozen=True)
class RayOption:
    """One option of the Ray backend."""

    #: The flag without its dashes (``report-every``); the keyword has ``_`` for ``-``.
    flag: str
    #: What it does, for ``--help``.
    help: str
    #: The value it takes: any text, one of ``choices``, or a whole number >= 1.
    kind: Literal["text", "choice", "count"]
    #: The name of its value in usage lines.
    metavar: str
    #: The words a ``choice`` takes.
    choices: tuple[str, ...] = ()
    #: The option it means nothing without (by flag).
    requires: str | None = None

    @property
    def keyword(self) -> str:
        """The option's name as a keyword argument of :func:`rlnn.sweep` (``report_every``)."""
        return self.flag.replace("-", "_")


#: Every option of the Ray backend, in the order ``--help`` lists them.
RAY_OPTIONS: tuple[RayOption, ...] = (
    RayOption(
        "address",
        "Ray cluster address (e.g. ray://head:10001 or head:6379) [default: a Ray instance on this machine].",
        "text",
        "ADDRESS",
    ),
    RayOption(
        "scheduler",
        "Ray Tune scheduler that stops bad trials early (asha: asynchronous successive halving).",
        "choice",
        "SCHEDULER",
        choices=("asha",),
    ),
    RayOption(
        "metric",
        "What the scheduler optimises: a metrics.csv column [default: reward].",
        "text",
        "METRIC",
        requires="scheduler",
    ),
    RayOption(
        "mode",
        "Whether the scheduler maximises or minimises the metric [default: max].",
        "choice",
        "MODE",
        choices=("max", "min"),
        requires="scheduler",
    ),
    RayOption(
        "storage",
        "Where Ray Tune keeps each trial's checkpoints, which carry its folder back to --out: a path every node"
        " can write, or a pyarrow URI (s3://bucket/path, gs://...), so a cluster needs no shared disk"
        " [default: OUT/_tune].",
        "text",
        "URI",
    ),
    RayOption(
        "report-every",
        "Report to Ray Tune every K epochs [default: 1 with a scheduler, else about 50 per trial].",
        "count",
        "K",
    ),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add every Ray option to ``parser`` as a flag (``--report-every K``), in a group of its own."""
    group = parser.add_argument_group("Ray backend (--backend ray)")
    for option in RAY_OPTIONS:
        kind: dict[str, Any] = {}
        if option.kind == "choice":
            kind["choices"] = option.choices
        elif option.kind == "count":
            kind["type"] = int
        group.add_argument(f"--{option.flag}", help=option.help, metavar=option.metavar, **kind)


def given(args: argparse.Namespace) -> dict[str, Any]:
    """The Ray options given on a command line parsed with :func:`add_arguments`, by keyword.

    Raises:
        ValueError: An option was given without the one it requires (``--mode needs --scheduler``).
    """
    values = {o.keyword: getattr(args, o.keyword) for o in RAY_OPTIONS}
    for option in RAY_OPTIONS:
        needs = option.requires
        if needs is not None and values[option.keyword] is not None and values[needs.replace("-", "_")] is None:
            raise ValueError(f"--{option.flag} needs --{needs}")
    return {k: v for k, v in values.items() if v is not None}


@dataclass(frozen=True)
class RayOptions:
    """The Ray backend's settings, as :func:`rlnn.sweep` takes them (see there)."""

    address: str | None
    workers: int | None
    scheduler: Any
    metric: str
    mode: str
    report_every: int | None
    progress: bool
    storage: str | None = None
    tensorboard: Path | None = None
