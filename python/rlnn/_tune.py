"""The Ray backend of :func:`rlnn.sweep`: each sweep trial is one Ray Tune trial, a class
trainable whose epochs are the core's (imported only with ``backend="ray"``; needs Ray). Its
options are :mod:`rlnn._ray`'s.

Why a class trainable and not a function: when Tune stops a trial (a scheduler's decision, or the
experiment ending), it calls the trainable's ``cleanup`` and waits for it before the actor goes;
a function trainable's thread is not waited for, and the process could exit while the core is
still writing the trial's checkpoint. Here the core runs in a thread of the actor, handing each
epoch's metrics to ``step`` and waiting for the answer; ``cleanup`` tells it to stop, and returns
once the checkpoint is written.

Where trials keep their files: no node but the driver ever sees the sweep folder. A trial works
in a scratch folder on the node it runs on, and reaches the driver through Tune's checkpoints,
which Tune copies to its ``storage_path`` (a path or a pyarrow URI such as ``s3://``). Each actor
has a scratch folder of its own: Tune may start an actor for a trial, then hand the trial to a
cached actor instead and stop the first, whose setup and cleanup would otherwise empty the
folder the trial works in (trials failed on a missing file, or trained a half-done trial again
from scratch). For a checkpoint, ``save_checkpoint`` stops the core at that epoch (it writes its
own checkpoint and the run's files, as on Ctrl-C) and copies the trial folder; the next ``step``
resumes the core from it, bit-identically. So every Tune checkpoint is a whole trial folder at a
reported epoch: a trial Tune retries on another node (its node lost) starts from it, and after
``Tuner.fit`` the driver copies each trial's last one into the sweep folder. Trials half done in the sweep folder
(an interrupted sweep) reach their node through the object store (``seeds``).

A trial stopped by Tune is interrupted, not finished, from the actor's point of view: whether it
was the scheduler's decision (final: recorded as ``stopped`` so a rerun skips it) or the end of
the experiment (Ctrl-C: resumable) is known only to the driver, which wraps the scheduler to see
its decisions and records them after ``Tuner.fit``.
"""

from __future__ import annotations

import io
import os
import queue
import shutil
import signal
import sys
import tarfile
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import ray  # type: ignore[import-not-found, unused-ignore]
from ray import tune  # type: ignore[import-not-found, unused-ignore]
from ray.tune.schedulers import ASHAScheduler, TrialScheduler  # type: ignore[import-not-found, unused-ignore]

from rlnn import _rlnn
from rlnn._ray import RayOptions

#: What each trial reports to Tune after every epoch (``epoch`` is ASHA's time axis): the core's.
REPORTED: list[str] = _rlnn.TUNE_METRICS

#: The reason recorded for trials a Tune scheduler stopped.
STOP_REASON = "stopped early by the Ray Tune scheduler"

#: The environment variable naming the folder trials work in on each node (default: the node's
#: temporary folder); each node and sweep gets its own folder below it.
SCRATCH_VAR = "RLNN_SCRATCH"

#: In a Tune checkpoint: the trial's folder, and its TensorBoard event files, each under the
#: trial's name.
FOLDERS, EVENTS = "trials", "tensorboard"

#: How often Tune restarts a failed trial (a node lost) from its last checkpoint before giving up.
MAX_FAILURES = 3


class _Interrupt(Exception):
    """Raised in the core's epoch callback to stop a trial resumably (after its checkpoint)."""


def _replace_folder(source: Path | None, target: Path) -> None:
    """Make ``target`` a copy of ``source`` (absent when None or missing)."""
    shutil.rmtree(target, ignore_errors=True)
    if source is not None and source.is_dir():
        shutil.copytree(source, target)


def pack_folder(folder: Path) -> bytes:
    """A folder as an uncompressed tar (its files are small or already dense)."""
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w") as tar:
        tar.add(folder, arcname=".")
    return buffer.getvalue()


def _unpack_folder(data: bytes, folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r") as tar:
        tar.extractall(folder, filter="data")


class RlnnTrial(tune.Trainable):  # type: ignore[misc, unused-ignore]
    """One Tune trial: one sweep trial; ``step`` is one epoch of the core's run (or several, with
    ``report_every``)."""

    def setup(
        self,
        config: dict[str, Any],
        trials: dict[int, dict[str, Any]] | None = None,
        experiment: str = "",
        seeds: dict[int, Any] | None = None,
        tensorboard: bool = False,
        report_every: int = 1,
    ) -> None:
        assert trials is not None
        self.trials = trials
        self.seeds = seeds or {}
        self.every = report_every
        context = ray.get_runtime_context()
        self.node = node = context.get_node_id()
        base = Path(os.environ.get(SCRATCH_VAR) or tempfile.gettempdir())
        # This actor's own folder: another actor may have been started for the same trial.
        self.scratch = base / "rlnn-ray" / node / experiment / (context.get_actor_id() or f"pid-{os.getpid()}")
        self.with_events = tensorboard
        self._start(config["index"])

    def _start(self, index: int) -> None:
        """Take sweep trial ``index``: its folder in scratch as the sweep folder left it (or none)."""
        self.trial = self.trials[index]
        self.label = self.trial["name"]
        self.out = self.scratch / FOLDERS  # the core's sweep folder: the trial's is out/<name>
        self.events = self.scratch / EVENTS if self.with_events else None  # events/<name>
        for folder in (self.out, self.events):
            if folder is not None:
                shutil.rmtree(folder, ignore_errors=True)
        if index in self.seeds:
            _unpack_folder(ray.get(self.seeds[index]), self.out / self.label)
        self.results: queue.Queue[tuple[str, Any]] = queue.Queue()
        self.answers: queue.Queue[bool] = queue.Queue()
        # Running means waiting for the answer to its last epoch.
        self.thread: threading.Thread | None = None
        self.since_saved = 0  # epochs trained since the last Tune checkpoint (or the start)

    def _run(self) -> None:
        def on_epoch(metrics: dict[str, Any]) -> bool:
            self.results.put(("epoch", metrics))
            if not self.answers.get():
                raise _Interrupt
            return True

        try:
            events = None if self.events is None else str(self.events / self.label)
            end = _rlnn.run_trial(self.trial, self.out, callback=on_epoch, tensorboard=events)
            self.results.put(("end", end))
        except _Interrupt:
            self.results.put(("end", {"status": "interrupted"}))
        except BaseException as e:  # noqa: BLE001 - handed to step, which raises it in Tune
            self.results.put(("error", e))

    def _next(self) -> tuple[str, Any]:
        """The core's next message; an ended run leaves no thread behind."""
        assert self.thread is not None
        kind, value = self.results.get()
        if kind != "epoch":
            self.thread.join()
            self.thread = None
        if kind == "error":
            raise value
        return kind, value

    def step(self) -> dict[str, Any]:
        if self.thread is None:
            self.thread = threading.Thread(target=self._run, name=f"rlnn-{self.label}", daemon=True)
            self.thread.start()
        else:
            self.answers.put(True)
        while True:
            kind, value = self._next()
            if kind == "end":  # finished (or diverged) without another epoch to report
                return {"done": True, "trial": self.label}
            self.since_saved += 1
            if value["epoch"] % self.every == 0 or value["epoch"] >= value["epochs"]:
                break
            self.answers.put(True)  # an epoch Tune is not told about: go on
        metrics: dict[str, Any] = {k: value[k] for k in REPORTED}
        metrics["trial"] = self.label
        metrics["node"] = self.node  # where each epoch ran, in Tune's records
        # Done at its last epoch; Tune then saves it (checkpoint_at_end), which lets the core
        # finish the run's files.
        metrics["done"] = value["epoch"] >= value["epochs"]
        # A Tune checkpoint as often as the core would write its own, so a lost node costs
        # what a crash costs a local run.
        every = self.trial["config"]["checkpoint_every"]
        metrics["should_checkpoint"] = bool(every) and self.since_saved >= every
        return metrics

    def _stop_core(self) -> None:
        """Stop the core at its epoch boundary, after it has written the trial folder's files
        (past the last epoch the answer is ignored and the run finishes instead)."""
        if self.thread is None:
            return
        self.answers.put(False)
        while self.thread is not None:
            self._next()

    def reset_config(self, new_config: dict[str, Any]) -> bool:
        """Take the next trial in this actor (Tune reuses actors, calling this instead of
        ``cleanup``): end the last trial as ``cleanup`` does, then start afresh."""
        self.cleanup()
        self._start(new_config["index"])
        return True

    def save_checkpoint(self, checkpoint_dir: str) -> None:
        """The trial folder (and its event files) as the core leaves it at this epoch; the next
        ``step`` resumes the core from it."""
        self._stop_core()
        _replace_folder(self.out, Path(checkpoint_dir) / FOLDERS)
        if self.events is not None:
            _replace_folder(self.events, Path(checkpoint_dir) / EVENTS)
        self.since_saved = 0

    def load_checkpoint(self, checkpoint: Any) -> None:
        """Put the trial folder back as a checkpoint holds it (a trial Tune restarts, perhaps on
        another node); the core resumes from its own checkpoint in it."""
        self._stop_core()
        _replace_folder(Path(checkpoint) / FOLDERS, self.out)
        if self.events is not None:
            _replace_folder(Path(checkpoint) / EVENTS, self.events)
        self.since_saved = 0

    def cleanup(self) -> None:
        # Wait for the core's files, then drop them: what the driver gets is Tune's checkpoint.
        self._stop_core()
        shutil.rmtree(self.scratch, ignore_errors=True)


def _materialise(checkpoint: Any, trial: dict[str, Any], out: Path, tensorboard: Path | None) -> None:
    """Copy a trial's folder from its Tune checkpoint into the sweep folder ``out`` (replacing
    the trial's folder whole) and its event files into ``tensorboard/<trial name>/``."""
    with tempfile.TemporaryDirectory(dir=out, prefix=".checkpoint.") as tmp:
        checkpoint.to_directory(tmp)
        name = trial["name"]
        got = Path(tmp) / FOLDERS / name
        if got.is_dir():
            target, old = out / name, Path(tmp) / f"old-{name}"
            if target.exists():
                target.rename(old)
            got.rename(target)
        events = Path(tmp) / EVENTS / name
        if tensorboard is not None and events.is_dir():
            dest = tensorboard / name
            dest.mkdir(parents=True, exist_ok=True)
            for f in events.iterdir():
                shutil.copy2(f, dest / f.name)


class RecordingScheduler(TrialScheduler):  # type: ignore[misc, unused-ignore]
    """A Tune scheduler that delegates to another and remembers the trials it stopped early
    (sweep trial index -> last epoch), so the driver can record them as ``stopped``."""

    def __init__(self, inner: Any, epochs: dict[int, int]) -> None:
        self.inner = inner
        self.epochs = epochs
        self.stopped: dict[int, int] = {}

    @property
    def metric(self) -> Any:
        return self.inner.metric

    @property
    def supports_buffered_results(self) -> bool:
        return bool(self.inner.supports_buffered_results)

    def set_search_properties(self, metric: Any, mode: Any, **spec: Any) -> bool:
        return bool(self.inner.set_search_properties(metric, mode, **spec))

    def on_trial_add(self, tune_controller: Any, trial: Any) -> None:
        self.inner.on_trial_add(tune_controller, trial)

    def on_trial_error(self, tune_controller: Any, trial: Any) -> None:
        self.inner.on_trial_error(tune_controller, trial)

    def on_trial_result(self, tune_controller: Any, trial: Any, result: dict[str, Any]) -> str:
        decision = self.inner.on_trial_result(tune_controller, trial, result)
        index = trial.config["index"]
        if decision == TrialScheduler.STOP and result.get("epoch", 0) < self.epochs[index]:
            self.stopped[index] = result["epoch"]
        return str(decision)

    def on_trial_complete(self, tune_controller: Any, trial: Any, result: dict[str, Any]) -> None:
        self.inner.on_trial_complete(tune_controller, trial, result)

    def on_trial_remove(self, tune_controller: Any, trial: Any) -> None:
        self.inner.on_trial_remove(tune_controller, trial)

    def choose_trial_to_run(self, tune_controller: Any) -> Any:
        return self.inner.choose_trial_to_run(tune_controller)

    def debug_string(self) -> str:
        return str(self.inner.debug_string())

    def save(self, checkpoint_path: str) -> None:
        self.inner.save(checkpoint_path)

    def restore(self, checkpoint_path: str) -> None:
        self.inner.restore(checkpoint_path)


class TrialLines(tune.Callback):  # type: ignore[misc, unused-ignore]
    """A line on stderr per Tune trial that ends, naming its sweep trial."""

    def __init__(self, trials: dict[int, dict[str, Any]], total: int, skipped: int) -> None:
        self.trials = trials
        self.total = total
        self.done = skipped
        # Each trial's last reported epoch: the last result of a trial that diverged (its
        # core's end) reports none.
        self.epochs: dict[int, int] = {}

    def on_trial_result(self, iteration: int, trials: list[Any], trial: Any, result: dict[str, Any], **info: Any) -> None:
        if "epoch" in result:
            self.epochs[trial.config["index"]] = result["epoch"]

    def on_trial_complete(self, iteration: int, trials: list[Any], trial: Any, **info: Any) -> None:
        index = trial.config["index"]
        self.done += 1
        epoch = self.epochs.get(index, "?")
        sys.stderr.write(f"[{self.done}/{self.total}] {self.trials[index]['name']} ended at epoch {epoch}\n")
        sys.stderr.flush()


def _signal_handlers() -> dict[int, Any]:
    if threading.current_thread() is not threading.main_thread():
        return {}
    names = ["SIGINT", "SIGUSR1"]
    return {int(getattr(signal, n)): signal.getsignal(getattr(signal, n)) for n in names if hasattr(signal, n)}


def _restore(handlers: dict[int, Any]) -> None:
    for number, handler in handlers.items():
        signal.signal(number, handler)


def asha(max_t: int) -> Any:
    """ASHA over epochs: a first rung at a tenth of the run, a third of the trials kept per rung."""
    return ASHAScheduler(time_attr="epoch", max_t=max_t, grace_period=max(1, max_t // 10), reduction_factor=3)


def _storage_path(storage: str | None, out: Path) -> str:
    """Tune's ``storage_path``: a URI as given, a path made absolute, ``out/_tune`` by default."""
    if storage is None:
        return str(out / "_tune")
    return storage if "://" in storage else str(Path(storage).absolute())


def _start_ray(options: RayOptions, env: dict[str, str]) -> bool:
    """``ray.init`` for the sweep unless Ray is already up; whether it was started here."""
    if ray.is_initialized():
        return False
    if options.address is None:
        # "local": a new instance for this sweep, even when a cluster was started on this node
        # (join that one with address="auto").
        ray.init(
            address="local",
            num_cpus=options.workers or os.cpu_count(),
            include_dashboard=False,
            log_to_driver=options.progress,
            runtime_env={"env_vars": env},
        )
    else:
        ray.init(address=options.address, log_to_driver=options.progress, runtime_env={"env_vars": env})
    return True


def _tuner(
    by_index: dict[int, dict[str, Any]], out: Path, recording: RecordingScheduler | None, options: RayOptions, total: int, skipped: int
) -> Any:
    """The Tune experiment of the trials ``by_index``: one Tune trial each."""
    report_every = options.report_every
    if report_every is None:
        # Every epoch for a scheduler to act on; without one, Tune only watches, and each
        # report costs some milliseconds: about 50 per trial then.
        report_every = 1 if recording is not None else max(1, max(t["epochs"] for t in by_index.values()) // 50)
    # A fresh Tune experiment per call: a resumed sweep is resumed by rlnn (from the trial
    # folders), not by Tune.
    experiment = time.strftime("tune-%Y%m%d-%H%M%S-") + str(os.getpid())
    # Half-done trials (an interrupted sweep) go to whichever node runs them, each its own
    # object, so that an actor fetches only the folders of the trials it runs.
    seeds = {i: ray.put(pack_folder(out / t["name"])) for i, t in by_index.items() if (out / t["name"]).is_dir()}
    trainable = tune.with_resources(
        tune.with_parameters(
            RlnnTrial,
            trials=by_index,
            experiment=experiment,
            seeds=seeds,
            tensorboard=options.tensorboard is not None,
            report_every=report_every,
        ),
        {"cpu": 1},
    )
    return tune.Tuner(
        trainable,
        param_space={"index": tune.grid_search(sorted(by_index))},
        tune_config=tune.TuneConfig(
            scheduler=recording,
            metric=options.metric if recording is not None else None,
            mode=options.mode if recording is not None else None,
            max_concurrent_trials=options.workers,
            # One actor (a Python process with rlnn imported) runs trial after trial.
            reuse_actors=True,
        ),
        run_config=tune.RunConfig(
            name=experiment,
            storage_path=_storage_path(options.storage, out),
            verbose=0,
            # Only the last checkpoint matters: each holds the whole trial folder. One at the end
            # (a scheduler's stop included) holds the trial's final files.
            checkpoint_config=tune.CheckpointConfig(num_to_keep=1, checkpoint_at_end=True),
            failure_config=tune.FailureConfig(max_failures=MAX_FAILURES),
            callbacks=[TrialLines(by_index, total, skipped)] if options.progress else [],
        ),
    )


def _conclude(results: Any, by_index: dict[int, dict[str, Any]], out: Path, recording: RecordingScheduler | None, options: RayOptions) -> None:
    """Bring each trial's last checkpoint into ``out`` and record the scheduler's stops; raise
    the first trial's error, or ``KeyboardInterrupt`` when trials were left unfinished."""
    for k in range(len(results)):
        result = results[k]
        if result.checkpoint is not None and result.config is not None:
            _materialise(result.checkpoint, by_index[result.config["index"]], out, options.tensorboard)
    if recording is not None:
        for index, epoch in recording.stopped.items():
            _rlnn.mark_trial_stopped(by_index[index], out, epoch, STOP_REASON)
    errors: list[Any] = results.errors
    if errors:
        first = errors[0]
        # Tune wraps a trial's exception; raise the trial's own (a DivergedError stays one).
        cause = getattr(first, "cause", None) or first
        if isinstance(cause, BaseException):
            raise cause
        raise _rlnn.RlnnError(f"{len(errors)} trials failed on Ray; the first: {cause}")
    unfinished = sum(1 for t in by_index.values() if _rlnn.trial_status(t, out) is None)
    if unfinished:
        # Only an interrupted run (Ctrl-C, which Tune turns into a graceful end) leaves trials
        # neither finished nor failed.
        raise KeyboardInterrupt(
            f"sweep interrupted with {unfinished} trials unfinished; {out} keeps them: run the same sweep again to continue"
        )


def run(
    pending: list[dict[str, Any]],
    out: Path,
    *,
    total: int,
    skipped: int,
    options: RayOptions,
) -> None:
    """Run the ``pending`` trials (dicts from ``expand_sweep``) as one Tune experiment, then copy
    each one's last checkpoint into the sweep folder ``out`` (on this machine only);
    ``ray.init`` first unless Ray is already up (then it is left up)."""
    # Trials run in the caller's working folder (relative map paths keep their meaning), not in
    # Tune's per-trial folders.
    env = {"RAY_CHDIR_TO_TRIAL_DIR": "0"}
    os.environ.update(env)
    # Tune warns when trials checkpoint often; keeping one checkpoint a trial makes every save
    # snapshot the experiment, which is cheap here (a few kB of state).
    os.environ.setdefault("TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S", "0")
    started_here = _start_ray(options, env)
    try:
        by_index = {t["index"]: t for t in pending}
        scheduler = options.scheduler
        if scheduler == "asha":
            scheduler = asha(max(t["epochs"] for t in pending))
        recording = RecordingScheduler(scheduler, {i: t["epochs"] for i, t in by_index.items()}) if scheduler is not None else None
        tuner = _tuner(by_index, out, recording, options, total, skipped)
        # Tune replaces the SIGINT handler for the run (Ctrl-C ends the run gracefully) and does
        # not put it back; the caller's process keeps its own.
        handlers = _signal_handlers()
        try:
            results = tuner.fit()
        finally:
            _restore(handlers)
        _conclude(results, by_index, out, recording, options)
    finally:
        if started_here:
            ray.shutdown()
