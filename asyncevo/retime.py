"""Replaying recorded runs: re-timing on other clusters, external traces (verification:
:mod:`asyncevo.verify`).

- :func:`retime_run` re-times the run's evaluation dependency graph on other core counts / dispatch
  orders (see :mod:`asyncevo.engine.retime`).
- :func:`import_times` analyses an external ``eval,id,start_us,end_us`` trace (``id``: the worker) and
  fits a duration distribution usable as a cost model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from asyncevo.body.encoding import plan_from_json
from asyncevo.costs import cost_model
from asyncevo.engine.retime import Schedule, WorkGraph, retime
from asyncevo.errors import UserError
from asyncevo.record.rundir import RunDir
from asyncevo.report.utilisation import utilisation_over_time
from asyncevo.seeding import SeedTree
from asyncevo.schedule_trace import read_times_csv


def expected_durations(config: Any, work: pl.DataFrame, robots: pl.DataFrame) -> dict[int, float]:
    """eval id -> the expected duration (s) the run's cost model gave its dispatch order (the same
    call on the same body and task as the engine's), for every evaluation of ``work``."""
    cost = cost_model(config.cost, SeedTree(config.seed))
    task = config.task.settings()
    genomes = dict(robots.select("robot_id", "genome").iter_rows())
    plans: dict[int, Any] = {}
    expected = {}
    for eid, rid in work.select("eval_id", "robot_id").iter_rows():
        if rid not in plans:
            plans[rid] = plan_from_json(genomes[rid], config.evolution.body_encoding, config.evolution.cppn_sums)
        expected[eid] = cost.expected(eid, plans[rid], task)
    return expected


def work_graph(run_dir: str | Path) -> tuple[WorkGraph, dict]:
    run = RunDir(run_dir).require_complete()
    evaluations, unfinished, robots = run.table("evaluations"), run.table("unfinished"), run.table("robots")
    expected = expected_durations(run.config, pl.concat([evaluations.select("eval_id", "robot_id"), unfinished.select("eval_id", "robot_id")]), robots)
    graph = WorkGraph.from_tables(run.config.seed, evaluations, unfinished, robots, run.table("pool"), expected, run.config.cluster.update_s)
    return graph, {"config": run.config, "manifest": run.manifest, "run": run}


def retime_run(run_dir: str | Path, cores: list[int], dispatch: str | None = None) -> tuple[list[Schedule], dict]:
    """Schedules of the run's recorded work on each core count (dispatch: the run's own by default)."""
    graph, info = work_graph(run_dir)
    order = dispatch or info["config"].cluster.dispatch
    evaluations = info["run"].table("evaluations")
    info["recorded_makespan_s"] = float(evaluations["t_end"].max()) if evaluations.height else 0.0
    evo = info["config"].evolution
    # the reference's sequence is not generational: which child finishes first decides who meets the removal
    info["synchronous"] = evo.n_sync == evo.pool_size and evo.update_sequence == "described"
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
