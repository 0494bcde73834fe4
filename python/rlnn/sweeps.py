"""Sweeps: hyperparameter, map, algorithm and seed sweeps, on this machine or on Ray, and
:func:`compare`, the sweep over both learners and seeds that the paper's Figure 8 is drawn from.

:func:`sweep` runs every trial of a spec (a TOML file, or the same keys as a dict) into one
folder per trial under ``out``, then writes the combined table ``sweep.csv`` (and
``sweep.parquet`` when pyarrow is installed) and the figure ``sweep.png``. The spec is parsed,
checked and expanded by the Rust core, the same code as ``rlnn sweep``, so a bad spec raises
:class:`~rlnn.ConfigError` naming the key before any trial starts, and both backends run the
same trials with the same configs and names:

- ``backend="local"``: the core's rayon pool, one trial per thread; no Ray needed.
- ``backend="ray"``: Ray Tune (``pip install 'rlnn[ray]'``), one Tune trial per sweep trial,
  each running in the Rust core with the GIL released and reporting every epoch's metrics, so a
  Tune scheduler (``scheduler="asha"``) can stop bad trials early. ``ray.init()`` on this
  machine by default, a running cluster with ``address``.

A sweep is resumable: trials whose folder says they finished are skipped, half-done ones
continue from their checkpoint, bit-identically. See docs/SWEEPS.md.

From the command line: ``python -m rlnn sweep SPEC --out DIR [--backend ray] [--address ADDR]``
(which ``rlnn sweep --backend ray`` runs), and ``python -m rlnn sweep --plot DIR``.

The spec key and keyword ``lanes`` are accepted with a ``UserWarning``: lanes were removed, and
every run trains alone.
"""

from __future__ import annotations

import csv
import itertools
import os
import sys
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Union

from rlnn import _ray, _rlnn
from rlnn.training import ConfigLike, ProgressCallback, Run

if TYPE_CHECKING:
    import pandas  # type: ignore[import-untyped, unused-ignore]

__all__ = ["SweepResult", "compare", "expand_sweep", "plot_sweep", "sweep"]

#: What a spec can be: a dict of the spec's keys, or a path to a spec TOML file.
SpecLike = Union[Mapping[str, Any], str, "os.PathLike[str]"]

#: The columns of ``sweep.csv`` before the swept parameters (the core's).
FIXED_COLUMNS: list[str] = _rlnn.SWEEP_COLUMNS
#: The columns of ``sweep.csv`` after the swept parameters: the final metrics (the core's).
TABLE_METRICS: list[str] = _rlnn.TABLE_METRICS
#: The final metrics the figure shows, with their axis labels.
FIGURE_METRICS = {
    "last50_collisions": "collisions / epoch\n(last 50 epochs)",
    "last50_reward": "reward / epoch\n(last 50 epochs)",
    "last50_coverage": "coverage\n(last 50 epochs)",
}


def _warn_once(notices: Iterable[str]) -> None:
    """A ``UserWarning`` for each notice, once each, pointing at the caller's caller."""
    for notice in dict.fromkeys(notices):
        warnings.warn(notice, UserWarning, stacklevel=3)


def _lanes_notices(lanes: object) -> list[str]:
    """The notice of a ``lanes`` keyword (lanes were removed), if one was passed."""
    return [] if lanes is None else [_rlnn.LANES_REMOVED]


def expand_sweep(spec: SpecLike, out: str | os.PathLike[str] | None = None) -> list[dict[str, Any]]:
    """Every trial of ``spec``, in order, as the core expands it: dicts with ``index``, ``name``
    (its folder), ``params`` (the swept values), ``algo``, ``map``, ``seed``, ``epochs``,
    ``config`` (the full resolved config) and ``config_toml``; given the sweep folder ``out``,
    also ``status``: ``"done"``, ``"diverged"``, ``"stopped"``, or None for a trial not finished
    there. Raises ``ConfigError`` naming the key of a bad spec."""
    trials = _rlnn.expand_sweep(spec, out)
    _warn_once(_rlnn.sweep_notices(spec))
    return trials


@dataclass
class SweepResult:
    """What :func:`sweep` did.

    Attributes:
        dir: The sweep folder: one run folder per trial, ``sweep.csv``, ``sweep.png``.
        table: ``sweep.csv``: a row per finished trial with its parameters and final metrics.
        parquet: ``sweep.parquet``, the same table, when pyarrow is installed.
        figure: ``sweep.png``, final collisions, reward and coverage against each swept
            parameter (None with ``plot=False`` or before any trial finished).
        trials: Trials in the spec.
        ran: Trials run by this call.
        skipped: Trials already finished, so not run again.
        complete: Every trial is finished.
        backend: ``"local"`` or ``"ray"``.
    """

    dir: Path
    table: Path
    parquet: Path | None
    figure: Path | None
    trials: int
    ran: int
    skipped: int
    complete: bool
    backend: str

    def rows(self) -> list[dict[str, str]]:
        """The table's rows, as strings keyed by column."""
        with open(self.table, newline="") as f:
            return list(csv.DictReader(f))

    def to_pandas(self) -> pandas.DataFrame:
        """The table as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.read_csv(self.table)


class _TrialLines:
    """A line on stderr per trial that ends."""

    def __init__(self, total: int) -> None:
        self.total = total
        self.done = 0

    def __call__(self, event: dict[str, Any]) -> None:
        self.done += 1
        if not event["ran"]:
            return
        what = event["status"] + (f" at epoch {event['epoch']}" if "epoch" in event else "")
        # One write per line, so lines from trials ending at once do not interleave.
        sys.stderr.write(f"[{self.done}/{self.total}] {event['name']} {what}\n")
        sys.stderr.flush()


def sweep(
    spec: SpecLike,
    out: str | os.PathLike[str],
    backend: Literal["local", "ray"] = "local",
    address: str | None = None,
    *,
    workers: int | None = None,
    max_trials: int | None = None,
    scheduler: Any = None,
    metric: str = "reward",
    mode: Literal["min", "max"] = "max",
    report_every: int | None = None,
    storage: str | os.PathLike[str] | None = None,
    tensorboard: str | os.PathLike[str] | None = None,
    plot: bool = True,
    progress: bool = True,
    lanes: object = None,
) -> SweepResult:
    """Run every unfinished trial of ``spec`` into the sweep folder ``out``.

    Args:
        spec: A dict of the spec's keys (``base``, ``config``, ``params``, ``samples``,
            ``sample_seed``, ``seeds``, ``maps``, ``algos``; see docs/SWEEPS.md) or a path to a
            spec TOML file.
        out: The sweep folder; a trial's run folder is ``out/<trial name>``.
        backend: ``"local"`` (rayon threads here) or ``"ray"`` (Ray Tune).
        address: Ray only: the cluster to join (``"auto"``, ``"ray://head:10001"``, ...); None
            starts a Ray instance on this machine with ``workers`` CPUs.
        workers: Trials run at once; default one per core (local), every CPU Ray has (ray).
        max_trials: Run at most this many of the unfinished trials, then return (a rerun
            continues with the rest).
        scheduler: Ray only: a Tune ``TrialScheduler``, or ``"asha"`` for ASHA over epochs
            (grace period a tenth of the run); trials it stops are recorded as ``stopped`` and
            not rerun.
        metric, mode: Ray only: what the scheduler optimises, from each epoch's metrics
            (``reward``, ``collisions``, ``coverage``, ...).
        report_every: Ray only: report to Tune every this many epochs (and the last). Default:
            every epoch with a scheduler; without one, about 50 reports per trial (each costs
            Tune a few milliseconds; the trial's ``metrics.csv`` has every epoch anyway).
        storage: Ray only: where Tune keeps each trial's checkpoints (its folder, handed back
            to ``out`` on this machine): a path every node can write, or a pyarrow URI such as
            ``s3://bucket/sweeps``, so the nodes need no shared disk. Default ``out/_tune``.
        tensorboard: A folder for TensorBoard event files: each trial writes its epochs'
            collisions, reward, coverage, TD loss and temperature to ``tensorboard/<trial
            name>/`` (``tensorboard --logdir`` it to see the trials side by side).
        plot: Write ``sweep.png``.
        progress: Print a line per trial that ends.
        lanes: Removed: accepted with a ``UserWarning``; every trial trains alone.

    Raises:
        ConfigError: The spec is invalid (before any trial starts; the message names the key).
        KeyboardInterrupt: Ctrl-C; running trials stop at an epoch boundary after a checkpoint,
            and running the same sweep again continues them.
    """
    if backend not in ("local", "ray"):
        raise _rlnn.ArgumentError(f"backend must be 'local' or 'ray', got {backend!r}")
    for name, value in (("workers", workers), ("max_trials", max_trials), ("report_every", report_every)):
        if value is not None and (not isinstance(value, int) or value < 1):
            raise _rlnn.ArgumentError(f"{name} must be an int >= 1, got {value!r}")
    folder = Path(out).absolute()
    events = Path(tensorboard).absolute() if tensorboard is not None else None
    trials = _rlnn.expand_sweep(spec, folder)  # checks the whole spec before anything runs
    _warn_once([*_lanes_notices(lanes), *_rlnn.sweep_notices(spec)])
    if backend == "local":
        for name, given in (
            ("address", address),
            ("scheduler", scheduler),
            ("report_every", report_every),
            ("storage", storage),
        ):
            if given is not None:
                raise _rlnn.ArgumentError(f"{name} is a Ray option; use backend='ray'")
        lines = _TrialLines(len(trials)) if progress else None
        report = _rlnn.sweep_local(spec, folder, workers=workers, max_trials=max_trials, callback=lines, tensorboard=events)
        ran, skipped = report["ran"], report["skipped"]
    else:
        where = os.fspath(storage) if storage is not None else None
        options = _ray.RayOptions(address, workers, scheduler, metric, mode, report_every, progress, where, events)
        ran, skipped = _sweep_ray(trials, folder, options, max_trials)
    table = Path(_rlnn.write_sweep_table(spec, folder))
    finished = sum(1 for t in _rlnn.expand_sweep(spec, folder) if t["status"] is not None)
    parquet = _write_parquet(table)
    figure = plot_sweep(folder) if plot and finished else None
    if progress:
        left = len(trials) - finished
        rest = f"; {left} left: run again to continue" if left else ""
        print(f"{len(trials)} trials: {ran} run, {skipped} already finished{rest}; wrote {table}", file=sys.stderr)
    return SweepResult(
        dir=folder,
        table=table,
        parquet=parquet,
        figure=figure,
        trials=len(trials),
        ran=ran,
        skipped=skipped,
        complete=finished == len(trials),
        backend=backend,
    )


class _RunLines:
    """A line on stderr per run of a comparison that finishes."""

    def __init__(self, total: int) -> None:
        self.total = total
        self.done = 0

    def __call__(self, report: dict[str, Any]) -> None:
        if report["epoch"] < report["epochs"]:
            return
        self.done += 1
        sys.stderr.write(
            f"[{self.done}/{self.total}] {report['trial']}: {report['epochs']} epochs, last epoch "
            f"{report['collisions']} collisions, reward {report['reward']:.2f}\n"
        )
        sys.stderr.flush()


def _seed_list(seeds: int | Iterable[int]) -> list[int]:
    if isinstance(seeds, int):
        if isinstance(seeds, bool) or seeds < 1:
            raise _rlnn.ArgumentError(f"seeds must be a count >= 1 or seeds >= 0, got {seeds!r}")
        return _rlnn.compare_seeds(seeds)
    # One past the cap is enough for the core to refuse the list; an endless iterable ends here.
    listed = list(itertools.islice(seeds, _rlnn.MAX_SEEDS + 1))
    for s in listed:
        if not isinstance(s, int) or isinstance(s, bool) or s < 0:
            raise _rlnn.ArgumentError(f"seeds must hold ints >= 0, got {s!r}")
    return listed


def compare(
    config: ConfigLike = None,
    *,
    out: str | os.PathLike[str],
    algos: Sequence[Literal["rlnn", "tabular"]] = ("rlnn", "tabular"),
    seeds: int | Iterable[int] = 5,
    map: str | os.PathLike[str] | None = None,
    epochs: int | None = None,
    steps_per_epoch: int | None = None,
    checkpoint_every: int | None = None,
    overwrite: bool = False,
    workers: int | None = None,
    progress: bool | ProgressCallback = True,
    lanes: object = None,
) -> list[Run]:
    """Train every learner of ``algos`` with every seed of ``seeds`` from the same config, as
    ``rlnn compare`` does: a sweep on the core's engine (rayon threads, the GIL released), each
    run in ``out/<algo>-seed<k>/`` and every epoch of every run in ``out/compare.csv``.

    Args:
        config, map, epochs, steps_per_epoch, checkpoint_every: The runs' config and overrides,
            as :func:`~rlnn.train` takes them.
        out: The comparison's folder.
        algos: The learners, ``"rlnn"`` and/or ``"tabular"``.
        seeds: A count ``k`` (seeds ``0 .. k-1``) or the seeds themselves.
        overwrite: Train every run afresh. Otherwise runs already finished in ``out`` are kept
            (not trained again) and interrupted ones continue from their checkpoint; a folder
            holding a run of another config raises ``ArgumentError`` before any training.
        workers: Runs trained at once; default one per core.
        progress: True prints a line per run that finishes, False nothing; a callable is
            called after every epoch of every run (from the engine's threads, one call at a
            time) with that epoch's metrics, ``epochs``, ``wall_seconds``, ``trial`` (the run's
            folder name), ``algo`` and ``seed``; an exception it raises stops every run at its
            next epoch boundary and propagates.
        lanes: Removed: accepted with a ``UserWarning``; every run trains alone.

    Returns:
        The runs, learner by learner and seed by seed within each (the order of
        ``compare.csv``), as :func:`~rlnn.train` returns them.

    Raises:
        ConfigError, ParseError, MapError: the config or map is invalid (before any training).
        ArgumentError: a bad learner or seed list, or a folder holding another config's run.
        KeyboardInterrupt: Ctrl-C; running the same comparison again continues it.
    """
    seed_list = _seed_list(seeds)
    algo_list = [algos] if isinstance(algos, str) else list(algos)
    if workers is not None and (not isinstance(workers, int) or isinstance(workers, bool) or workers < 1):
        raise _rlnn.ArgumentError(f"workers must be an int >= 1, got {workers!r}")
    _warn_once(_lanes_notices(lanes))
    resolved = _rlnn.resolve_config(
        config, map=map, epochs=epochs, steps_per_epoch=steps_per_epoch, checkpoint_every=checkpoint_every
    )
    callback = _RunLines(len(algo_list) * len(seed_list)) if progress is True else (progress or None)
    report = _rlnn.compare(
        resolved,
        Path(out),
        algos=algo_list,
        seeds=seed_list,
        overwrite=overwrite,
        workers=workers,
        callback=callback,
    )
    return [Run.load(d) for d in report["runs"]]


def _write_parquet(table: Path) -> Path | None:
    """``sweep.parquet`` beside ``sweep.csv``, when pyarrow is installed."""
    try:
        import pyarrow.csv as pacsv  # type: ignore[import-untyped, unused-ignore]
        import pyarrow.parquet as pq  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        return None
    path = table.with_suffix(".parquet")
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(pacsv.read_csv(table), tmp)
    os.replace(tmp, path)
    return path


def _sweep_ray(
    trials: list[dict[str, Any]], out: Path, options: _ray.RayOptions, max_trials: int | None
) -> tuple[int, int]:
    """Run the unfinished trials (at most ``max_trials``) on Ray: (ran, skipped)."""
    try:
        from rlnn import _tune
    except ImportError as e:
        raise ImportError(f"backend='ray' needs Ray: pip install 'rlnn[ray]' ({e})") from e
    pending = [t for t in trials if t["status"] is None]
    skipped = len(trials) - len(pending)
    if max_trials is not None:
        pending = pending[:max_trials]
    if not pending:
        return 0, skipped
    out.mkdir(parents=True, exist_ok=True)
    _tune.run(pending, out, total=len(trials), skipped=skipped, options=options)
    return len(pending), skipped


def _column(rows: list[dict[str, str]], key: str) -> list[Any]:
    values: list[Any] = []
    for r in rows:
        v = r[key]
        try:
            values.append(float(v))
        except ValueError:
            values.append(v)
    return values


def plot_sweep(dir: str | os.PathLike[str], *, path: str | os.PathLike[str] | None = None) -> Path:
    """Draw ``sweep.png`` from the sweep folder's ``sweep.csv``: final collisions, reward and
    coverage (means over the last 50 epochs) against each swept parameter, one column per
    parameter (maps and algorithms too, when the sweep varies them), one dot per trial and the
    mean over trials (seeds) per value. Numeric parameters spanning over a decade get a log axis.
    Returns the figure's path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(dir)
    with open(folder / "sweep.csv", newline="") as f:
        reader = csv.DictReader(f)
        header = list(reader.fieldnames or [])
        rows = [r for r in reader if r["epochs"] not in ("", "0")]
    params = header[len(FIXED_COLUMNS) : header.index(TABLE_METRICS[0])]
    params += [k for k in ("map", "algo") if len({r[k] for r in rows}) > 1]
    if not params:
        params = ["seed"]
    fig, axes = plt.subplots(len(FIGURE_METRICS), len(params), figsize=(3.2 * len(params) + 0.8, 7.5), squeeze=False)
    for j, param in enumerate(params):
        xs = _column(rows, param)
        numeric = all(isinstance(x, float) for x in xs)
        if numeric:
            positions = xs
            ticks = None
        else:
            labels = sorted({str(x) for x in xs})
            positions = [float(labels.index(str(x))) for x in xs]
            ticks = labels
        for i, (metric, label) in enumerate(FIGURE_METRICS.items()):
            ax = axes[i][j]
            ys = [float(r[metric]) for r in rows]
            ax.scatter(positions, ys, s=14, alpha=0.6, color="tab:blue")
            groups: dict[float, list[float]] = {}
            for x, y in zip(positions, ys):
                groups.setdefault(x, []).append(y)
            if any(len(g) > 1 for g in groups.values()):
                mx = sorted(groups)
                ax.plot(mx, [sum(groups[x]) / len(groups[x]) for x in mx], color="tab:orange", marker="o", ms=4, label="mean")
            if numeric and positions and min(positions) > 0 and max(positions) / min(positions) >= 10:
                ax.set_xscale("log")
            if ticks is not None:
                ax.set_xticks(range(len(ticks)), ticks, rotation=20)
            if j == 0:
                ax.set_ylabel(label)
            if i == len(FIGURE_METRICS) - 1:
                ax.set_xlabel(param)
            ax.grid(alpha=0.3)
    fig.suptitle(f"{folder.name}: {len(rows)} trials")
    fig.tight_layout()
    target = Path(path) if path is not None else folder / "sweep.png"
    fig.savefig(target, dpi=110)
    plt.close(fig)
    return target
