"""Replaying recorded runs: verification of determinism, re-timing on other clusters, external traces.

- :func:`verify` re-runs a run from its config with every evaluation's result taken from its records
  and checks that every record comes out the same, plus each record's own consistency (fitness agrees
  with the visited tiles, durations agree with the cost model, nothing overlaps on a core).
- :func:`retime_run` re-times the run's evaluation dependency graph on other core counts / dispatch
  orders (see :mod:`asyncevo.engine.retime`).
- :func:`import_times` analyses an external ``eval,id,start_us,end_us`` trace (``id``: the worker) and
  fits a duration distribution usable as a cost model.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import polars as pl

from asyncevo.body import decode, genome_from_json
from asyncevo.config import to_toml
from asyncevo.engine import Engine
from asyncevo.costs import cost_model, is_deterministic
from asyncevo.executors.replay import ReplayExecutor, ReplayMismatch
from asyncevo.engine.retime import Schedule, WorkGraph, retime
from asyncevo.report.utilisation import utilisation_over_time
from asyncevo.errors import UserError
from asyncevo.evaluators.protocol import EvalResult
from asyncevo.record import RunStore
from asyncevo.record.rundir import RunDir
from asyncevo.record.checkpoint import recorded_from_frame
from asyncevo.record.schema import unpack_descriptor
from asyncevo.seeding import SeedTree
from asyncevo.trace import read_times_csv

COMPARED = ("evaluations", "robots", "pool", "trajectories", "unfinished")


@dataclass
class VerifyReport:
    ok: bool
    checked: dict[str, int] = field(default_factory=dict)  # table -> rows compared
    problems: list[str] = field(default_factory=list)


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


def _self_consistency(run_dir: Path, config, evaluations: pl.DataFrame, robots: pl.DataFrame) -> list[str]:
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
        cost = cost_model(config.cost, SeedTree(config.seed))
        genomes = dict(robots.select("robot_id", "genome").iter_rows())
        bodies: dict[int, object] = {}
        for row in evaluations.select("eval_id", "robot_id", "t_start", "t_end", "sim_time", "fitness", "moved", "steps").iter_rows(named=True):
            rid = row["robot_id"]
            if rid not in bodies:
                bodies[rid] = decode(genome_from_json(genomes[rid])) if rid in genomes else None
            result = EvalResult(row["fitness"], None, None, row["moved"], row["sim_time"], row["steps"])  # type: ignore[arg-type]
            expected = max(cost.duration(row["eval_id"], bodies[rid], result, 0.0), 1e-9)
            if abs((row["t_end"] - row["t_start"]) - expected) > 1e-9 * max(1.0, expected):
                problems.append(f"evaluations: eval {row['eval_id']} took {row['t_end'] - row['t_start']:.6g} s, the cost model gives {expected:.6g} s")
                break
    return problems


def verify(run_dir: str | Path) -> VerifyReport:
    """Re-run ``run_dir`` with results from its records; compare every record."""
    run = RunDir(run_dir).require_complete()
    run_dir, config = run.path, run.config
    recorded = {t: run.table(t) for t in COMPARED}
    report = VerifyReport(ok=True)
    report.problems += _self_consistency(run_dir, config, recorded["evaluations"], recorded["robots"])
    results = recorded_from_frame(pl.concat([recorded["evaluations"].select(recorded["unfinished"].columns), recorded["unfinished"]]))
    trajectories = {
        rid: frame.sort("point").select("x", "y").to_numpy()
        for (rid,), frame in recorded["trajectories"].group_by("robot_id")
    }

    def trajectory_of(robot, request):
        if robot.robot_id not in trajectories:
            raise ReplayMismatch(f"robot {robot.robot_id} has no recorded trajectory")
        return trajectories[robot.robot_id]

    with tempfile.TemporaryDirectory(prefix="asyncevo-verify-") as tmp:
        out = Path(tmp) / "replay"
        store = RunStore(out, flush_rows=10**9, flush_seconds=math.inf)
        store.create(to_toml(config.to_dict()), seed=config.seed, deterministic=True)
        try:
            outcome = Engine(config, ReplayExecutor(results), store=store, trajectory_source=trajectory_of).run()
        except ReplayMismatch as exc:
            report.problems.append(f"replay diverged from the records: {exc}")
            report.ok = False
            return report
        store.finalize(outcome.status, outcome.counts)
        for table in COMPARED:
            replayed = pl.read_parquet(out / f"{table}.parquet")
            report.checked[table] = recorded[table].height
            if not recorded[table].equals(replayed):
                report.problems.append(_first_difference(table, recorded[table], replayed))
    report.ok = not report.problems
    return report


def work_graph(run_dir: str | Path) -> tuple[WorkGraph, dict]:
    run = RunDir(run_dir).require_complete()
    graph = WorkGraph.from_tables(
        run.config.seed, run.table("evaluations"), run.table("unfinished"), run.table("robots"), run.table("pool")
    )
    return graph, {"config": run.config, "manifest": run.manifest, "run": run}


def retime_run(run_dir: str | Path, cores: list[int], dispatch: str | None = None) -> tuple[list[Schedule], dict]:
    """Schedules of the run's recorded work on each core count (dispatch: the run's own by default)."""
    graph, info = work_graph(run_dir)
    order = dispatch or info["config"].cluster.dispatch
    evaluations = info["run"].table("evaluations")
    info["recorded_makespan_s"] = float(evaluations["t_end"].max()) if evaluations.height else 0.0
    info["synchronous"] = info["config"].n_sync == info["config"].evolution.pool_size
    return [retime(graph, m, order) for m in cores], info


# -- external traces ------------------------------------------------------------------------------
@dataclass
class TraceAnalysis:
    jobs: pl.DataFrame  # eval_id, core, t_start, t_end (seconds from the first start), completed
    cores: int
    makespan_s: float
    utilisation: float
    idle_gap_mean_s: float
    lognormal_mean_s: float
    lognormal_sigma: float
    ks_statistic: float
    durations_s: np.ndarray


def import_times(path: str | Path) -> TraceAnalysis:
    """Schedule, utilisation and a fitted lognormal duration model of an external trace."""
    from scipy import stats

    frame = read_times_csv(Path(path))
    if frame.height == 0:
        raise UserError(f"trace file {path} holds no evaluation")
    if (frame["duration_s"] <= 0).any():
        bad = frame.filter(pl.col("duration_s") <= 0)["eval"][0]
        raise UserError(f"trace file {path}: evaluation {bad} has a zero or negative duration")
    ordered = frame.sort(["id", "start_us"])
    for (core,), group in ordered.group_by("id", maintain_order=True):
        starts, ends = group["start_us"].to_numpy(), group["end_us"].to_numpy()
        overlap = np.flatnonzero(starts[1:] < ends[:-1])
        if overlap.size:
            raise UserError(
                f"trace file {path}: worker {core} runs evaluations {group['eval'][int(overlap[0])]} and "
                f"{group['eval'][int(overlap[0]) + 1]} at the same time; each id must be one worker"
            )
    t0 = int(frame["start_us"].min())
    cores_ids = sorted(frame["id"].unique().to_list())
    core_index = {c: i for i, c in enumerate(cores_ids)}
    jobs = frame.select(
        pl.col("eval").alias("eval_id"),
        pl.col("id").replace_strict(core_index).alias("core"),
        ((pl.col("start_us") - t0) / 1e6).alias("t_start"),
        ((pl.col("end_us") - t0) / 1e6).alias("t_end"),
        pl.lit(True).alias("completed"),
    ).sort("t_start")
    makespan = float(jobs["t_end"].max())
    durations = frame["duration_s"].to_numpy()
    busy = float(durations.sum())
    gaps = []
    for (_,), group in jobs.sort("t_start").group_by("core", maintain_order=True):
        g = group["t_start"].to_numpy()[1:] - group["t_end"].to_numpy()[:-1]
        gaps.extend(g.tolist())
    sigma, _, scale = stats.lognorm.fit(durations, floc=0.0)
    mean = float(scale * math.exp(sigma * sigma / 2))
    ks = float(stats.kstest(durations, "lognorm", args=(sigma, 0.0, scale)).statistic)
    return TraceAnalysis(
        jobs=jobs,
        cores=len(cores_ids),
        makespan_s=makespan,
        utilisation=busy / (len(cores_ids) * makespan) if makespan > 0 else 0.0,
        idle_gap_mean_s=float(np.mean(gaps)) if gaps else 0.0,
        lognormal_mean_s=mean,
        lognormal_sigma=float(sigma),
        ks_statistic=ks,
        durations_s=durations,
    )


def schedule_outputs(out: Path, name: str, jobs: pl.DataFrame, cores: int) -> None:
    """Write a schedule (one row per evaluation) and its utilisation over time as parquet."""
    out.mkdir(parents=True, exist_ok=True)
    jobs.write_parquet(out / f"schedule_{name}.parquet")
    utilisation_over_time(jobs, cores).write_parquet(out / f"utilisation_{name}.parquet")
