"""The Python API of a run: ``run(config, out)`` makes one run directory, ``resume(out)`` finishes one.

```python
from asyncevo.config import load_config
from asyncevo.runner import run
run(load_config("scenarios/quickstart.toml", sets=["cluster.cores=32"]), "runs/q32")
```
"""

from __future__ import annotations

import functools
import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from asyncevo.config import RunConfig, to_toml
from asyncevo.costs import cost_model, is_deterministic
from asyncevo.engine import Engine
from asyncevo.engine.driver import EngineParts, TrajectorySource
from asyncevo.engine.queue import ReadyQueue
from asyncevo.evolution import EvolutionPolicy
from asyncevo.errors import UserError
from asyncevo.executors import DEFAULT_RETRIES, DEFAULT_TIMEOUT_S, EvaluationFailed, ExecutorOptions, make_executor
from asyncevo.executors.recorded import RecordedExecutor, RecordMismatch
from asyncevo.record.checkpoint import load_checkpoint
from asyncevo.record.inputs import INPUTS, check_inputs, record_inputs
from asyncevo.record.lock import RunLock
from asyncevo.record.rundir import RunDir, enclosing_run, is_run_dir
from asyncevo.interrupts import as_interrupted
from asyncevo.learning.learners import LearnerFactory, learner_factory as config_learner_factory
from asyncevo.limits import check_fits
from asyncevo.protocols import RunningExecutor
from asyncevo.record.store import CONFIG, MANIFEST, RecordsNotWritten, RunStore, consolidated_frames
from asyncevo.seeding import SeedTree


def make_evaluator(name: str, settings: Any = None) -> Any:
    """The evaluator called ``name`` (pybullet, kinematic, or trivial: a synthetic one for engine tests)
    with its ``settings`` (the ``[task.<name>]`` table; None: its defaults). With
    ``ASYNCEVO_INJECT_FAULTS`` set it is wrapped in a fault injector (:mod:`asyncevo.evaluators.faults`)."""
    faults = os.environ.get("ASYNCEVO_INJECT_FAULTS")
    if faults:
        from asyncevo.evaluators.faults import FaultyEvaluator, parse_faults

        marker_dir = os.environ.get("ASYNCEVO_FAULT_DIR") or "."
        return FaultyEvaluator(functools.partial(_plain_evaluator, name, settings), marker_dir, parse_faults(faults))
    return _plain_evaluator(name, settings)


def _plain_evaluator(name: str, settings: Any = None) -> Any:
    from asyncevo.evaluators import evaluator_for

    return evaluator_for(name, settings)


@dataclass(frozen=True)
class ExecutorSpec:
    """Where evaluations really run: ``kind`` inline | process | ray; workers (None: one per core);
    retries of a failed evaluation; real-time limit per evaluation chunk (s); Ray address."""

    kind: str = "inline"
    workers: int | None = None
    retries: int = DEFAULT_RETRIES
    timeout_s: float | None = DEFAULT_TIMEOUT_S
    ray_address: str | None = None

    def __post_init__(self) -> None:
        if self.kind == "inline" and self.workers not in (None, 1):  # asked for, it would be ignored
            raise UserError(f"{self.workers} workers with the inline executor, which evaluates one request at a time "
                            "in this process: drop --workers (workers=) or use the process or ray executor")

    def parallelism(self) -> int:
        """Evaluations computed at once in real time: 1 inline, else the workers (default one per CPU)."""
        return 1 if self.kind == "inline" else (self.workers or os.cpu_count() or 1)

    def make(self, config: RunConfig) -> Any:
        options = ExecutorOptions(self.workers, self.retries, self.timeout_s, self.ray_address)
        return make_executor(self.kind, evaluator_factory(config), options)


def _spec(executor: "str | ExecutorSpec", workers: int | None) -> ExecutorSpec:
    return executor if isinstance(executor, ExecutorSpec) else ExecutorSpec(executor, workers)


def evaluator_factory(config: RunConfig):
    """A picklable zero-argument factory of the config's evaluator with its settings (for worker processes)."""
    return functools.partial(make_evaluator, config.task.evaluator, config.task.evaluator_settings)


def engine_parts(config: RunConfig, executor: RunningExecutor, store: RunStore | None = None, *,
                 learner_factory: LearnerFactory | None = None, policy: EvolutionPolicy | None = None,
                 trajectory_source: TrajectorySource | None = None) -> EngineParts:
    """The parts a run of ``config`` is assembled from: one seed tree, the config's cost model, ready
    queue (dispatch order, on the ``dispatch`` stream), evolution policy and NIP-ES learners, and the
    given executor and store. ``learner_factory`` and ``policy`` replace the config's (tests,
    benchmarks); ``trajectory_source``: see :class:`~asyncevo.engine.driver.EngineParts`."""
    tree = SeedTree(config.seed)
    return EngineParts(
        tree=tree,
        executor=executor,
        cost=cost_model(config.cost, tree),
        queue=ReadyQueue(config.cluster.dispatch, tree.rng("dispatch")),
        policy=policy if policy is not None else EvolutionPolicy(config.evolution, tree),
        make_learner=learner_factory if learner_factory is not None else config_learner_factory(config),
        store=store,
        trajectory_source=trajectory_source,
    )


def _finish(store: RunStore, engine_run: Callable[[list], Any], progress: Any) -> dict[str, Any]:
    """Run ``engine_run(failures)`` and finalize the store whatever happens: the status, the counts and
    every failed evaluation attempt the executor logged (into ``failures``) reach the manifest. A signal
    (SIGINT, SIGTERM), a closed stdout or a disk that refuses writes marks the run ``interrupted``
    (resumable) and keeps what was written."""
    status, counts = "failed", {}
    failures: list = []
    try:
        outcome = engine_run(failures)
        status, counts = outcome.status, outcome.counts
    except EvaluationFailed as exc:
        raise UserError(
            f"{exc}; the run stopped and its records are kept: fix the cause and run asyncevo resume {store.dir}"
        ) from None
    except (KeyboardInterrupt, BrokenPipeError, RecordsNotWritten) as exc:
        status = "interrupted"
        if isinstance(exc, KeyboardInterrupt):
            stop = as_interrupted(exc)
            stop.note = f"the records so far are kept; finish the run with: asyncevo resume {store.dir}"
            raise stop from None
        raise
    finally:
        if failures:
            store.manifest["failures"] = store.manifest.get("failures", []) + failures
        _close_store(store, status, counts)
        if progress is not None and hasattr(progress, "close"):
            progress.close()
    return counts


def _close_store(store: RunStore, status: str, counts: dict[str, Any]) -> None:
    """Finalize the store; when the disk refuses (full, read-only), at least try to mark the manifest
    ``interrupted`` — the segments already written are the checkpoint a resume starts from."""
    try:
        store.finalize(status, counts)
    except RecordsNotWritten:
        store.manifest["status"] = "interrupted"
        try:
            store.write_manifest()
        except RecordsNotWritten:
            pass  # the manifest on disk still says running: resume treats that the same
        if status == "complete":
            raise  # otherwise the error that stopped the run is the one reported


def _writable(out: Path) -> None:
    """A UserError unless ``out`` can be created (or is a directory) and written: tried with a file in
    its nearest existing ancestor, which is then removed (nothing is left behind)."""
    check_out_path(out)
    out = out.absolute()
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: it exists and is not a directory; choose another --out")
    ancestor = out
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise UserError(f"--out {out}: {ancestor} is a file, not a directory; choose another --out")
    try:
        fd, probe = tempfile.mkstemp(prefix=".asyncevo-probe-", dir=ancestor)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UserError(f"--out {out}: cannot write in {ancestor} ({exc.strerror}); choose another --out") from None


def check_out_path(out: Path, flag: str = "--out") -> None:
    """A UserError, before anything is written, for an output path no run directory should have: not
    valid UTF-8 or holding control characters (the manifest and every message must carry it), a
    filesystem root or mount point, or a place inside another run directory (its records would change)."""
    text = str(out)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise UserError(f"{flag} {text.encode('utf-8', 'backslashreplace').decode()}: the name is not valid UTF-8; choose a UTF-8 name") from None
    if any(ord(ch) < 0x20 or ord(ch) == 0x7F for ch in text):
        raise UserError(f"{flag} {text!r}: the name holds control characters; choose a plain name")
    resolved = out.resolve()
    if resolved == resolved.parent or os.path.ismount(resolved):
        raise UserError(f"{flag} {out}: {resolved} is a filesystem root; give a directory inside it")
    enclosing = enclosing_run(resolved.parent)
    if enclosing is not None:
        raise UserError(f"{flag} {out} is inside the run directory {enclosing}; choose a directory outside it")


def check_output_outside_runs(out: Path, flag: str = "--out") -> None:
    """:func:`check_out_path` for a command's files that belong to no run (schedules, figures): also a
    UserError if ``out`` is itself a run directory (its contents would no longer be the run's alone) or a
    sweep directory (its own report.html would be replaced)."""
    check_out_path(out, flag)
    if is_run_dir(out):
        raise UserError(f"{flag} {out} is a run directory; write into a directory outside it")
    from asyncevo.report.inputs import is_sweep_dir

    if is_sweep_dir(out):  # its report and answer would be replaced
        raise UserError(f"{flag} {out} is a sweep directory; write into a new folder (inside it, or outside)")


def check_arena(config: RunConfig) -> None:
    """A UserError naming the arena unless ``config.task.arena`` loads (a packaged name or a readable file)."""
    from asyncevo.task.arena import load_arena

    try:
        load_arena(config.task.arena)
    except ValueError as exc:
        raise UserError(f"task.arena = {config.task.arena!r}: {exc}") from None


def check_before_start(config: RunConfig, out: Path) -> None:
    """Every input a run reads besides its config, checked before anything is created: the arena,
    each chosen plug-in's own check (a cost trace, the physics step), an injected-fault spec, and that
    ``out`` can be written. One UserError each."""
    from asyncevo.config_tables import check_plugins

    check_arena(config)
    check_plugins(config)
    faults = os.environ.get("ASYNCEVO_INJECT_FAULTS")
    if faults:
        from asyncevo.evaluators.faults import parse_faults

        parse_faults(faults)
    _writable(out)


def run(
    config: RunConfig,
    out: str | Path,
    executor: "str | ExecutorSpec" = "inline",
    workers: int | None = None,
    progress: Any = None,
    flush_rows: int | None = None,
) -> dict[str, Any]:
    """Run ``config`` into ``out``; returns the manifest's counts. ``flush_rows``: evaluations buffered
    before a segment (a checkpoint) is written (None: :func:`flush_rows_for` the config).

    ``out`` new or empty: a new run. ``out`` holding a run of the same resolved config: that run is
    resumed (or, if complete, left as it is). Any other run there: a UserError, nothing touched.
    The run directory has one writer: while this runs, another ``run`` or ``resume`` of it is refused."""
    out = Path(out)
    check_before_start(config, out)
    spec = _spec(executor, workers)
    check_fits(config, spec.workers or 0 if spec.kind == "process" else 0)
    with RunLock(out):
        return _run_locked(config, out, executor, workers, progress, flush_rows)


def flush_rows_for(config: RunConfig) -> int:
    """Evaluations between two segments of a run of ``config``: about ``FLUSH_SECONDS`` of its evaluator's
    measured or modelled CPU time per evaluation (``estimate.cpu_s_per_evaluation``: what a crash can
    lose), at most ``FLUSH_ROWS``; a function of the config alone, so the segments are the same files on
    any machine (kinematic: 20000; PyBullet on the published task: ~80)."""
    from asyncevo.estimate import cpu_s_per_evaluation
    from asyncevo.record.store import FLUSH_ROWS, FLUSH_SECONDS

    return max(1, min(FLUSH_ROWS, math.ceil(FLUSH_SECONDS / max(cpu_s_per_evaluation(config), 1e-9))))


def _run_locked(config: RunConfig, out: Path, executor: "str | ExecutorSpec", workers: int | None, progress: Any,
                flush_rows: int | None) -> dict[str, Any]:
    text = to_toml(config.to_dict())
    if is_run_dir(out):  # (a folder named manifest.json is no run: create refuses the directory as not empty)
        recorded = (out / CONFIG).read_text(encoding="utf-8") if (out / CONFIG).exists() else ""
        if recorded != text and not same_config(out, text):
            raise UserError(f"output directory {out} already holds another run; choose another --out")
        return _resume_locked(out, executor, workers, progress, flush_rows)
    spec = _spec(executor, workers)
    store = RunStore(out, flush_rows=flush_rows or flush_rows_for(config))
    store.create(
        text,
        seed=config.seed,
        deterministic=is_deterministic(config.cost.model),
        extra={"executor": spec.kind, "workers": spec.workers or 0, INPUTS: record_inputs(config)},
    )

    def go(failures: list) -> Any:
        with spec.make(config) as ex:
            store.manifest["workers"] = int(getattr(ex, "workers", spec.workers or 0))  # as started (a default resolved)
            try:
                return Engine(config, engine_parts(config, ex, store), progress=progress).run()
            finally:
                failures.extend(ex.failures)

    return _finish(store, go, progress)


def same_config(out: Path, text: str) -> bool:
    """Whether the run in ``out``, read as it ran (an older layout of config.toml included), has the
    resolved config ``text``."""
    try:
        return to_toml(RunDir(out).config.to_dict()) == text
    except UserError:
        return False


def load_run_config(run_dir: Path) -> RunConfig:
    """The resolved config of a run directory, checked against the manifest's hash."""
    return RunDir(run_dir).config


def _check_complete(recorded: RunDir) -> dict[str, Any]:
    """A complete run is left as it is, unless its tables disagree with its manifest (rows, sha256):
    then they are written again from the segments (the checkpoint, each checked against its own
    sha256), or, if those disagree too, a UserError. Its config is checked against its hash first."""
    recorded.config_text  # a changed or truncated config.toml is a UserError here, before anything is written
    counts = dict(recorded.manifest.get("counts", {}), already_complete=True)
    problems = recorded.count_mismatches()
    if not problems:
        return counts
    try:
        frames = consolidated_frames(recorded.path)
    except UserError as exc:
        raise UserError(f"{recorded.path} is marked complete but {problems[0]}, and its segments cannot restore it "
                        f"({exc}; nothing was changed)") from None
    if recorded.count_mismatches(frames):
        raise UserError(f"{recorded.path} is marked complete but {problems[0]}, and its segments cannot restore it "
                        "(nothing was changed); the run directory is damaged")
    RunStore(recorded.path).repair(frames)
    counts["repaired"] = problems
    return counts


def resume(
    run_dir: str | Path,
    executor: "str | ExecutorSpec" = "inline",
    workers: int | None = None,
    progress: Any = None,
    flush_rows: int | None = None,
) -> dict[str, Any]:
    """Finish an interrupted run: replay its recorded evaluations (no physics), then go on live.
    A complete run is left as it is. Returns the counts. Refused while another process writes it."""
    run_dir = Path(run_dir)
    RunDir(run_dir)  # a clear error for what is not a run directory, before any lock file is made
    with RunLock(run_dir):
        return _resume_locked(run_dir, executor, workers, progress, flush_rows)


def _resume_locked(run_dir: Path, executor: "str | ExecutorSpec", workers: int | None, progress: Any,
                   flush_rows: int | None) -> dict[str, Any]:
    recorded = RunDir(run_dir)
    run_dir = recorded.path
    if recorded.complete:
        return _check_complete(recorded)
    config = recorded.config
    check_inputs(recorded.manifest, run_dir)
    checkpoint = load_checkpoint(run_dir)
    store = RunStore(run_dir, flush_rows=flush_rows or flush_rows_for(config))
    store.reopen(set(checkpoint.evaluations))
    spec = _spec(executor, workers)

    def go(failures: list) -> Any:
        with spec.make(config) as live:
            store.manifest["executor"] = spec.kind  # the executor that finishes the run, with its workers
            store.manifest["workers"] = int(getattr(live, "workers", spec.workers or 0))
            recorded_first = RecordedExecutor(checkpoint.evaluations, live)

            def recompute_trajectory(robot: Any, request: Any) -> Any:
                # the records keep no per-evaluation trajectory: a replayed best is computed again
                return live.submit([request])[0].result()[0].trajectory

            try:
                parts = engine_parts(config, recorded_first, store, trajectory_source=recompute_trajectory)
                return Engine(config, parts, progress=progress).run()
            except RecordMismatch as exc:
                raise UserError(f"cannot resume {run_dir}: its records do not match its config ({exc})") from None
            finally:
                failures.extend(live.failures)

    counts = _finish(store, go, progress)
    counts["replayed"] = len(checkpoint.evaluations)
    counts["dropped_segments"] = checkpoint.dropped
    return counts
