"""``python -m rlnn sweep ...``: the Python side's command line, what ``rlnn sweep --backend ray``
hands its arguments to. It takes the same arguments as ``rlnn sweep`` (the options of both
backends from the core's table, ``_rlnn.SWEEP_OPTIONS``), Ray's own options (``rlnn._ray``), and
``--plot DIR`` to redraw a sweep's figure. ``python -m rlnn sweep --help`` lists them. Bad usage
prints one line and returns 2, as ``rlnn`` does."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

from rlnn import _ray, _rlnn


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors on one line (``error: ... (see `... --help`)``), exit 2."""

    def error(self, message: str) -> NoReturn:
        print(f"error: {message} (see `{self.prog} --help`)", file=sys.stderr)
        sys.exit(2)


def _parser() -> _Parser:
    parser = _Parser(prog="python -m rlnn sweep", description="Run a sweep (see docs/SWEEPS.md).")
    parser.add_argument("spec", nargs="?", help="the sweep spec (TOML)")
    parser.add_argument("--out", help="sweep folder: one run folder per trial, sweep.csv, sweep.png")
    parser.add_argument("--backend", choices=["local", "ray"], default="local", help="where trials run [default: local]")
    for option in _rlnn.SWEEP_OPTIONS:  # the table `rlnn sweep` builds its flags from
        kind: dict[str, Any] = {"type": int} if option["kind"] == "count" else {}
        parser.add_argument(f"--{option['flag']}", help=option["help"], metavar=option["metavar"], **kind)
    _ray.add_arguments(parser)
    parser.add_argument("--lanes", type=int, help=argparse.SUPPRESS)  # removed: a note, no effect
    parser.add_argument("--dry-run", action="store_true", help="print the trials and run nothing")
    parser.add_argument("--no-plot", action="store_true", help="do not draw sweep.png")
    parser.add_argument("--plot", metavar="DIR", help="only redraw DIR/sweep.png from DIR/sweep.csv")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress output")
    return parser


def _dry_run(spec: str) -> None:
    """The trials, one line each, as ``rlnn sweep --dry-run`` prints them."""
    from rlnn.sweeps import expand_sweep

    for t in expand_sweep(spec):
        params = "".join(f"  {k}={json.dumps(v, separators=(',', ':'))}" for k, v in t["params"].items())
        print(f"{t['name']}{params}  algo={t['algo']} map={t['map']} seed={t['seed']}")


def _note(message: Warning | str, category: type[Warning], filename: str, lineno: int, file: Any = None, line: str | None = None) -> None:
    """A warning of ours as one ``note: ...`` line on stderr, as ``rlnn`` prints its notes."""
    print(f"note: {message}", file=sys.stderr)


def sweep(argv: Sequence[str]) -> int:
    """``python -m rlnn sweep``: run a sweep, or ``--plot DIR`` to redraw a sweep's figure."""
    from rlnn.sweeps import plot_sweep
    from rlnn.sweeps import sweep as run_sweep

    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.plot:
            print(plot_sweep(args.plot))
            return 0
        if not args.spec or (not args.out and not args.dry_run):
            parser.error("give SPEC and --out DIR (or --plot DIR)")
        ray_options = _ray.given(args)
        with warnings.catch_warnings():
            warnings.simplefilter("always", UserWarning)
            warnings.showwarning = _note
            if args.dry_run:
                _dry_run(args.spec)
                return 0
            given = {o["keyword"]: getattr(args, o["keyword"]) for o in _rlnn.SWEEP_OPTIONS}
            run_sweep(
                args.spec,
                args.out,
                backend=args.backend,
                plot=not args.no_plot,
                progress=not args.quiet,
                lanes=args.lanes,
                **{k: v for k, v in given.items() if v is not None},
                **ray_options,
            )
    except (_rlnn.RlnnError, ValueError, OSError, ImportError) as e:
        print(f"error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        print(str(e) or "interrupted", file=sys.stderr)
        return 130
    return 0


def main(argv: list[str]) -> int:
    """Dispatch ``python -m rlnn <command> ...``; bad usage prints one line and returns 2."""
    if not argv or argv[0] != "sweep":
        print("error: usage: python -m rlnn sweep SPEC --out DIR [options] (see `python -m rlnn sweep --help`)", file=sys.stderr)
        return 2
    return sweep(argv[1:])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
