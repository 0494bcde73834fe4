"""``python -m rlnn sweep ...``: the Python side's command line (what ``rlnn sweep --backend ray``
runs). ``python -m rlnn sweep --help`` lists the options."""

from __future__ import annotations

import sys


def main(argv: list[str]) -> int:
    """Dispatch ``python -m rlnn <command> ...``; bad usage prints one line and returns 2."""
    if not argv or argv[0] != "sweep":
        print("usage: python -m rlnn sweep SPEC --out DIR [--backend local|ray] [--address ADDR] (or --plot DIR)", file=sys.stderr)
        return 2
    from rlnn.sweeps import main as sweep_main

    return sweep_main(argv[1:])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
