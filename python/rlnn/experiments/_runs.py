"""Reusing an experiment's finished runs: a run folder is taken back only when it finished and
was trained with the config the experiment would train it with now, so an experiment rerun
after a change of its settings (or of rlnn's defaults) trains afresh instead of reporting the
old runs."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import rlnn


def finished_as(folder: Path, config: dict[str, Any] | None = None, **settings: Any) -> bool:
    """Whether ``folder`` holds a finished run whose resolved config is that of ``config`` with
    ``settings`` (``rlnn.resolve_config``'s keywords: epochs, seed, map, ...)."""
    if not (folder / "summary.json").exists():
        return False
    try:
        written = rlnn.resolve_config(str(folder / "config.toml"))
    except rlnn.RlnnError:
        return False
    return bool(written == rlnn.resolve_config(config, **settings))
