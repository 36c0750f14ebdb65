"""The Python API of a run: ``run(config, out)`` makes one run directory, ``resume(out)`` finishes one.

```python
from asyncevo.config import load_config
from asyncevo.runner import run
run(load_config("scenarios/quickstart.toml", sets=["cluster.cores=32"]), "runs/q32")
```
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from asyncevo.config import RunConfig, to_toml
from asyncevo.engine import Engine
from asyncevo.executors import make_executor
from asyncevo.costs import is_deterministic
from asyncevo.executors import DEFAULT_RETRIES, DEFAULT_TIMEOUT_S, ExecutorOptions
from asyncevo.executors import EvaluationFailed
from asyncevo.executors.replay import ReplayExecutor, ReplayMismatch
from asyncevo.errors import UserError
from asyncevo.record import RunStore
from asyncevo.record.rundir import RunDir
from asyncevo.record.checkpoint import load_checkpoint
from asyncevo.record.store import CONFIG, MANIFEST


def make_evaluator(name: str) -> Any:
    """The evaluator called ``name``: pybullet, kinematic, or trivial (a synthetic one for engine tests).
    With ``ASYNCEVO_INJECT_FAULTS`` set it is wrapped in a fault injector (:mod:`asyncevo.evaluators.faults`)."""
    faults = os.environ.get("ASYNCEVO_INJECT_FAULTS")
    if faults:
        from asyncevo.evaluators.faults import FaultyEvaluator, parse_faults

        marker_dir = os.environ.get("ASYNCEVO_FAULT_DIR") or "."
        return FaultyEvaluator(functools.partial(_plain_evaluator, name), marker_dir, parse_faults(faults))
    return _plain_evaluator(name)


def _plain_evaluator(name: str) -> Any:
    from asyncevo.evaluators import evaluator_for

    return evaluator_for(name)


@dataclass(frozen=True)
class ExecutorSpec:
    """Where evaluations really run: ``kind`` inline | process | ray; workers (None: one per core);
    retries of a failed evaluation; real-time limit per evaluation chunk (s); Ray address."""

    kind: str = "inline"
    workers: int | None = None
    retries: int = DEFAULT_RETRIES
    timeout_s: float | None = DEFAULT_TIMEOUT_S
    ray_address: str | None = None

    def make(self, config: RunConfig) -> Any:
        options = ExecutorOptions(self.workers, self.retries, self.timeout_s, self.ray_address)
        return make_executor(self.kind, evaluator_factory(config), options)


def _spec(executor: "str | ExecutorSpec", workers: int | None) -> ExecutorSpec:
    return executor if isinstance(executor, ExecutorSpec) else ExecutorSpec(executor, workers)


def evaluator_factory(config: RunConfig):
    """A picklable zero-argument factory of the config's evaluator (for worker processes)."""
    return functools.partial(make_evaluator, config.task.evaluator)


def _finish(store: RunStore, engine_run, progress: Any) -> dict[str, Any]:
    status, counts = "failed", {}
    failures: list = []
    try:
        outcome, failures = engine_run()
        status, counts = outcome.status, outcome.counts
    except EvaluationFailed as exc:
        raise UserError(
            f"{exc}; the run stopped and its records are kept: fix the cause and run asyncevo resume {store.dir}"
        ) from None
    finally:
        if failures:
            store.manifest["failures"] = store.manifest.get("failures", []) + failures
        store.finalize(status, counts)
        if progress is not None and hasattr(progress, "close"):
            progress.close()
    return counts


def run(
    config: RunConfig,
    out: str | Path,
    executor: "str | ExecutorSpec" = "inline",
    workers: int | None = None,
    progress: Any = None,
    flush_rows: int | None = None,
) -> dict[str, Any]:
    """Run ``config`` into ``out``; returns the manifest's counts. ``flush_rows``: rows buffered per
    table before a segment (a checkpoint) is written.

    ``out`` new or empty: a new run. ``out`` holding a run of the same resolved config: that run is
    resumed (or, if complete, left as it is). Any other run there: a UserError, nothing touched."""
    out = Path(out)
    text = to_toml(config.to_dict())
    if (out / MANIFEST).exists():
        recorded = (out / CONFIG).read_text(encoding="utf-8") if (out / CONFIG).exists() else ""
        if recorded != text:
            raise UserError(f"output directory {out} already holds another run; choose another --out")
        return resume(out, executor=executor, workers=workers, progress=progress, flush_rows=flush_rows)
    if config.cost.model == "trace" and not Path(config.cost.trace).is_file():
        raise UserError(f"cost.trace = {config.cost.trace!r}: no such file")
    spec = _spec(executor, workers)
    store = RunStore(out, flush_rows=flush_rows)
    store.create(
        text,
        seed=config.seed,
        deterministic=is_deterministic(config.cost.model),
        extra={"executor": spec.kind, "workers": spec.workers or 0},
    )

    def go():
        with spec.make(config) as ex:
            return Engine(config, ex, store=store, progress=progress).run(), list(ex.failures)

    return _finish(store, go, progress)


def load_run_config(run_dir: Path) -> RunConfig:
    """The resolved config of a run directory, checked against the manifest's hash."""
    return RunDir(run_dir).config


def resume(
    run_dir: str | Path,
    executor: "str | ExecutorSpec" = "inline",
    workers: int | None = None,
    progress: Any = None,
    flush_rows: int | None = None,
) -> dict[str, Any]:
    """Finish an interrupted run: replay its recorded evaluations (no physics), then go on live.
    A complete run is left as it is. Returns the counts."""
    recorded = RunDir(run_dir)
    run_dir = recorded.path
    if recorded.complete:
        return dict(recorded.manifest.get("counts", {}), already_complete=True)
    config = recorded.config
    checkpoint = load_checkpoint(run_dir)
    store = RunStore(run_dir, flush_rows=flush_rows)
    store.reopen(set(checkpoint.evaluations))
    spec = _spec(executor, workers)

    def go():
        with spec.make(config) as live:
            replay = ReplayExecutor(checkpoint.evaluations, live)

            def recompute_trajectory(robot: Any, request: Any) -> Any:
                # the records keep no per-evaluation trajectory: a replayed best is computed again
                return live.submit([request])[0].result()[0].trajectory

            try:
                engine = Engine(config, replay, store=store, progress=progress, trajectory_source=recompute_trajectory)
                return engine.run(), list(live.failures)
            except ReplayMismatch as exc:
                raise UserError(f"cannot resume {run_dir}: its records do not match its config ({exc})") from None

    counts = _finish(store, go, progress)
    counts["replayed"] = len(checkpoint.evaluations)
    counts["dropped_segments"] = checkpoint.dropped
    return counts
