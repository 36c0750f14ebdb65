"""``asyncevo verify``: does a run directory hold what its config and seed produce?

Four checks, each reported with what it covered:

1. **replay**: the run is re-run from its config with every evaluation's result taken from its records;
   every consolidated table must come out identical (the learners, the pools, the schedule);
2. **recomputed results**: a deterministic sample of evaluations (``recompute``: all dropped
   evaluations first, up to half the sample, then moved ones, evenly spread over the run; or every
   evaluation) is evaluated again by the run's evaluator, from the requests the replay re-derives, and
   each recorded result (fitness, visited tiles, moved, simulated time, steps) must equal the new one;
3. **consistency** of every record: fitness = visited tiles / 64, the simulated time the not-moved rule
   gives, each duration the cost model's;
4. **segments**: the append-only segments (the checkpoint) consolidate to exactly the tables.

A result that is neither recomputed nor contradicted by a check is *consistent*, not proven: the
report says how many results were recomputed and how many were not.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from asyncevo.body.encoding import plan_from_json
from asyncevo.config import to_toml
from asyncevo.costs import cost_model, is_deterministic
from asyncevo.engine import Engine
from asyncevo.runner import engine_parts
from asyncevo.errors import UserError
from asyncevo.evaluators.protocol import EvalRequest, EvalResult
from asyncevo.executors.recorded import RecordedExecutor, RecordMismatch
from asyncevo.protocols import Evaluator, Handle
from asyncevo.record import RunStore
from asyncevo.record.checkpoint import recorded_from_frame
from asyncevo.record.inputs import check_inputs
from asyncevo.record.rundir import RunDir
from asyncevo.record.schema import pack_descriptor, unpack_descriptor
from asyncevo.record.store import consolidated_frames
from asyncevo.seeding import SeedTree

COMPARED = ("evaluations", "robots", "pool", "trajectories", "unfinished")
DEFAULT_RECOMPUTE = 32  # evaluations recomputed by default (``--recompute all``: every one)


@dataclass
class VerifyReport:
    ok: bool
    checked: dict[str, int] = field(default_factory=dict)  # table -> rows compared on replay
    problems: list[str] = field(default_factory=list)
    recomputed: int = 0  # results evaluated again and compared
    recomputed_dropped: int = 0  # of which dropped (not-moved) evaluations
    not_recomputed: int = 0  # results checked for consistency only
    segments: int = 0  # segment rows checked against the tables


def _first_difference(table: str, recorded: pl.DataFrame, replayed: pl.DataFrame) -> str:
    if recorded.columns != replayed.columns:
        return f"{table}: columns differ ({recorded.columns} vs {replayed.columns})"
    if recorded.height != replayed.height:
        return f"{table}: {recorded.height} recorded rows, {replayed.height} on replay"
    for col in recorded.columns:
        a, b = recorded[col], replayed[col]
        same = (a == b) | (a.is_null() & b.is_null())
        if a.dtype.is_float():
            same = same | (a.is_nan() & b.is_nan())
        same = same.fill_null(False)
        if not same.all():
            i = int(np.flatnonzero(~same.to_numpy())[0])
            return f"{table}: row {i}, column {col}: recorded {a[i]!r}, replay gives {b[i]!r}"
    return f"{table}: rows differ"


def _consistency(config: Any, evaluations: pl.DataFrame, robots: pl.DataFrame) -> list[str]:
    problems = []
    visited = np.array([unpack_descriptor(v).sum() for v in evaluations["descriptor"].to_list()], dtype=float)
    bad = np.flatnonzero(np.abs(visited / 64.0 - evaluations["fitness"].to_numpy()) > 1e-12)
    if bad.size:
        problems.append(f"evaluations: eval {evaluations['eval_id'][int(bad[0])]} has fitness {evaluations['fitness'][int(bad[0])]} but visited {int(visited[bad[0]])} tiles ({bad.size} such rows)")
    # the not-moved rule: a dropped evaluation stopped at stop_if_still_after, the others ran the whole task
    task = config.task
    if task.duration > task.stop_if_still_after:
        expected_time = np.where(evaluations["moved"].to_numpy(), task.duration, task.stop_if_still_after)
        bad = np.flatnonzero(np.abs(evaluations["sim_time"].to_numpy() - expected_time) > 1e-6)
        if bad.size:
            row = evaluations.row(int(bad[0]), named=True)
            problems.append(f"evaluations: eval {row['eval_id']} has moved={row['moved']} but ran {row['sim_time']:.6g} simulated s "
                            f"({bad.size} such rows)")
    if is_deterministic(config.cost.model):
        problems += _duration_problems(config, evaluations, robots)
    return problems


def _duration_problems(config: Any, evaluations: pl.DataFrame, robots: pl.DataFrame) -> list[str]:
    cost = cost_model(config.cost, SeedTree(config.seed))
    genomes = dict(robots.select("robot_id", "genome").iter_rows())
    bodies: dict[int, object] = {}
    for row in evaluations.select("eval_id", "robot_id", "t_start", "t_end", "sim_time", "fitness", "moved", "steps").iter_rows(named=True):
        rid = row["robot_id"]
        if rid not in bodies:
            bodies[rid] = plan_from_json(genomes[rid], config.evolution.body_encoding, config.evolution.cppn_sums) if rid in genomes else None
        result = EvalResult(row["fitness"], None, None, row["moved"], row["sim_time"], row["steps"])  # type: ignore[arg-type]
        expected = max(cost.duration(row["eval_id"], bodies[rid], result, 0.0), 1e-9)
        if abs((row["t_end"] - row["t_start"]) - expected) > 1e-9 * max(1.0, expected):
            return [f"evaluations: eval {row['eval_id']} took {row['t_end'] - row['t_start']:.6g} s, the cost model gives {expected:.6g} s"]
    return []


def _segment_problems(run: RunDir, recorded: dict[str, pl.DataFrame], report: VerifyReport) -> list[str]:
    """The segments must consolidate to exactly the tables."""
    try:
        frames = consolidated_frames(run.path)
    except UserError as exc:
        return [f"segments: {exc}"]
    except (pl.exceptions.PolarsError, OSError) as exc:
        return [f"segments: cannot be read ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"]
    problems = []
    for table in COMPARED:
        report.segments += frames[table].height
        if not frames[table].equals(recorded[table]):
            problems.append("segments disagree with the table: " + _first_difference(table, recorded[table], frames[table]))
    return problems


def recompute_sample(evaluations: pl.DataFrame, count: int | None) -> set[int]:
    """The eval ids to evaluate again: every one (``count`` None), else up to ``count``: dropped
    evaluations first (at most half, unless fewer moved ones exist), evenly spread over the run."""
    ids = evaluations.sort("eval_id").select("eval_id", "moved")
    if count is None or count >= ids.height:
        return set(ids["eval_id"].to_list())
    dropped = ids.filter(~pl.col("moved"))["eval_id"].to_numpy()
    moved = ids.filter(pl.col("moved"))["eval_id"].to_numpy()
    n_dropped = min(dropped.size, max(count // 2, count - moved.size))
    n_moved = min(moved.size, count - n_dropped)

    def spread(values: np.ndarray, n: int) -> list[int]:
        return [] if n == 0 else values[np.linspace(0, values.size - 1, n).round().astype(int)].tolist()

    return set(spread(dropped, n_dropped)) | set(spread(moved, n_moved))


class RecomputingExecutor(RecordedExecutor):
    """Recorded results, as for a replay; the requests of ``sample`` are also evaluated again by
    ``evaluator`` and compared with their records (differences go to ``problems``)."""

    def __init__(self, recorded: dict, evaluator: Evaluator, sample: set[int], frame: pl.DataFrame) -> None:
        super().__init__(recorded)
        self.evaluator, self.sample = evaluator, sample
        self.rows = {r["eval_id"]: r for r in frame.filter(pl.col("eval_id").is_in(list(sample))).iter_rows(named=True)}
        self.problems: list[str] = []
        self.done: set[int] = set()

    def submit(self, requests: list[EvalRequest]) -> list[Handle]:
        for request in requests:
            if request.eval_id in self.rows and request.eval_id not in self.done:
                self.done.add(request.eval_id)
                self._compare(self.rows[request.eval_id], self.evaluator.evaluate(request))
        return super().submit(requests)

    def _compare(self, row: dict, result: EvalResult) -> None:
        got = {"fitness": result.fitness, "descriptor": pack_descriptor(result.descriptor), "moved": result.moved,
               "sim_time": result.sim_time, "steps": result.steps}
        for key, value in got.items():
            if row[key] != value and not (isinstance(value, float) and math.isnan(value) and math.isnan(row[key])):
                self.problems.append(f"evaluations: eval {row['eval_id']} recorded {key} = {row[key]!r}, evaluating it again gives {value!r}")
                return


def verify(run_dir: str | Path, recompute: int | None = DEFAULT_RECOMPUTE) -> VerifyReport:
    """Check ``run_dir`` (see the module docstring); ``recompute``: how many results to evaluate again
    (None: every one)."""
    from asyncevo.evaluators import evaluator_for

    run = RunDir(run_dir).require_complete()
    config = run.config
    check_inputs(run.manifest, run.path)
    recorded = {t: run.table(t, checksum=False) for t in COMPARED}  # a changed table is a finding here
    report = VerifyReport(ok=True)
    report.problems += [f"checksums: {p}" for p in run.count_mismatches()]
    report.problems += _consistency(config, recorded["evaluations"], recorded["robots"])
    report.problems += _segment_problems(run, recorded, report)
    both = pl.concat([recorded["evaluations"].select(recorded["unfinished"].columns), recorded["unfinished"]])
    sample = recompute_sample(recorded["evaluations"], recompute)
    executor = RecomputingExecutor(recorded_from_frame(both), evaluator_for(config.task.evaluator, config.task.evaluator_settings), sample, recorded["evaluations"])
    trajectories = {rid: f.sort("point").select("x", "y").to_numpy() for (rid,), f in recorded["trajectories"].group_by("robot_id")}

    def trajectory_of(robot: Any, request: EvalRequest) -> np.ndarray:
        if robot.robot_id not in trajectories:
            raise RecordMismatch(f"robot {robot.robot_id} has no recorded trajectory")
        return trajectories[robot.robot_id]

    with tempfile.TemporaryDirectory(prefix="asyncevo-verify-") as tmp:
        out = Path(tmp) / "replay"
        store = RunStore(out, flush_rows=10**9)
        store.create(to_toml(config.to_dict()), seed=config.seed, deterministic=True)
        try:
            outcome = Engine(config, engine_parts(config, executor, store, trajectory_source=trajectory_of)).run()
        except RecordMismatch as exc:
            report.problems.append(f"replay diverged from the records: {exc}")
            report.ok = False
            return report
        store.finalize(outcome.status, outcome.counts)
        for table in COMPARED:
            replayed = pl.read_parquet(out / f"{table}.parquet")
            report.checked[table] = recorded[table].height
            if not recorded[table].equals(replayed):
                report.problems.append(_first_difference(table, recorded[table], replayed))
    report.problems += executor.problems
    report.recomputed = len(executor.done)
    report.recomputed_dropped = sum(1 for e in executor.done if not executor.rows[e]["moved"])
    report.not_recomputed = recorded["evaluations"].height - report.recomputed
    report.ok = not report.problems
    return report
