"""What a report on several runs (or a sweep) reads of each run, once: a row of numbers, the pool's
progress after every update, its top robots and the trajectories of the first replicates' top robots.

Every run's tables are read, reduced and dropped in turn (a sweep of hundreds of runs fits in memory).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import polars as pl

from asyncevo.report import metrics
from asyncevo.report.inputs import Run, SweepInput, differing_keys, resolved, short_key
from asyncevo.report.run_report import run_arena

DEFAULT_LEVELS = (0.1, 0.2, 0.3)
GRID_REPLICATES = 5  # replicates per variant in the trajectories grid (the paper's)
GRID_POINTS = 60  # points kept of each trajectory in the grid
FACTOR_SKIP = {"name", "evolution.n_sync", "cluster.cores"}


@dataclass
class Collected:
    """``per_run``: one row per run; ``curves``: the pool after each update (robots entered, time,
    fitness, morphological variance); ``progress``: :func:`metrics.progress_curve` per run; ``best``:
    each run's best robot; ``top``: each run's top-k robots (rank, fitness); ``paths``: trajectories of
    the top-k robots of the first :data:`GRID_REPLICATES` runs of each variant; ``factors``: per
    variant, the settings that tell the variants apart; ``arena``: the first run's arena."""

    per_run: pl.DataFrame
    curves: pl.DataFrame
    best: pl.DataFrame
    levels: list[float]
    progress: pl.DataFrame
    top: pl.DataFrame
    paths: pl.DataFrame
    factors: dict[str, dict[str, Any]]
    arena: Any  # the first run's Arena (None when its file is not found)


def levels_of(sweep: SweepInput | None) -> list[float]:
    """Fitness levels of the sweep's time-to-level columns (else the sweep default 0.1, 0.2, 0.3)."""
    if sweep is not None:
        found = []
        for c in sweep.summary.columns:
            if c.startswith("t_to_"):
                try:
                    found.append(float(c[len("t_to_"):]))
                except ValueError:
                    continue
        if found:
            return found
    return list(DEFAULT_LEVELS)


def run_row(run: Run, levels: list[float], design: str, keep_paths: bool) -> dict[str, Any]:
    """One run's numbers and small frames (its tables are dropped afterwards)."""
    robots, pool, ev, unf, traj = (run.table(t) for t in ("robots", "pool", "evaluations", "unfinished", "trajectories"))
    robots = metrics.with_morph_value(robots, run.config.evolution)
    stats = metrics.pool_stats(pool, robots)
    cfg = run.config
    row: dict[str, Any] = {"run": run.name, "variant": run.label, "design": design, "seed": run.seed, "n_sync": run.n_sync, "cores": run.cores,
                           "pool_size": cfg.evolution.pool_size, "updates": stats.height}
    row["final_fitness"] = float(stats["mean_fitness"][-1]) if stats.height else math.nan
    row["final_morph_variance"] = float(stats["morph_variance"][-1]) if stats.height else math.nan
    row.update(metrics.top_summary(robots, traj))
    row["robots"] = metrics.entered(robots).height
    row["evaluations"] = ev.height
    row["makespan_s"] = metrics.makespan(ev)
    row["mean_utilisation"] = metrics.mean_utilisation(ev, unf, run.cores)
    row["wait_mean_s"] = metrics.waiting_summary(ev)["wait_mean_s"]
    row["bias_ratio"] = metrics.evaluation_time_bias(robots, pool)["bias_ratio"]
    for key, value in metrics.time_to_levels(robots, pool, levels).items():
        row[key] = math.nan if value is None else float(value)
    tag = [pl.lit(run.name).alias("run"), pl.lit(run.label).alias("variant")]
    curve = stats.select("update", "time", "robots_entered", "mean_fitness", "max_fitness", "morph_variance").with_columns(*tag)
    progress = metrics.progress_curve(stats, ev, unf).with_columns(*tag)
    top = metrics.top_robots(robots)
    top_frame = top.select(pl.int_range(1, top.height + 1, dtype=pl.Int64).alias("rank"), "robot_id", "fitness").with_columns(*tag)
    paths = None
    if keep_paths and top.height:
        ids, arr = metrics.trajectory_array(traj, top["robot_id"].to_list())
        if ids and arr.shape[1]:
            step = max(1, arr.shape[1] // GRID_POINTS)
            sub = arr[:, ::step, :]
            paths = pl.DataFrame({"rank": [r for r in range(1, len(ids) + 1) for _ in range(sub.shape[1])],
                                  "x": sub[:, :, 0].ravel(), "y": sub[:, :, 1].ravel()}).with_columns(*tag)
    best = {"variant": run.label, "run": run.name, "robot_id": top["robot_id"][0], "fitness": top["fitness"][0], "genome": top["genome"][0],
            "cppn_sums": run.config.evolution.cppn_sums} if top.height else None
    run.drop_tables()
    return {"row": row, "curve": curve, "progress": progress, "top": top_frame, "paths": paths, "best": best}


def factors_of(runs: list[Run]) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
    """Per variant, its values of the settings in which runs differ (the seed and name aside); and per
    variant its *design*: the same without N and M, as a label ("" when only N and M vary)."""
    keys = [k for k in differing_keys(runs) if k != "name"]
    factors: dict[str, dict[str, Any]] = {}
    designs: dict[str, str] = {}
    for run in runs:
        flat = resolved(run)
        values = {k: flat.get(k) for k in keys}
        values.setdefault("evolution.n_sync", run.n_sync)
        values.setdefault("cluster.cores", run.cores)
        factors.setdefault(run.label, values)
        designs.setdefault(run.label, ", ".join(f"{short_key(k)}={flat.get(k)}" for k in keys if k not in FACTOR_SKIP))
    return factors, designs


def collect(runs: list[Run], sweep: SweepInput | None = None) -> Collected:
    """Read every run once (see the module docstring)."""
    levels = levels_of(sweep)
    factors, designs = factors_of(runs) if len(runs) > 1 else ({runs[0].label: {}}, {runs[0].label: ""})
    parts: dict[str, list[Any]] = {k: [] for k in ("row", "curve", "progress", "top", "paths", "best")}
    seen: dict[str, int] = {}
    for run in runs:
        seen[run.label] = seen.get(run.label, 0) + 1
        got = run_row(run, levels, designs[run.label], keep_paths=seen[run.label] <= GRID_REPLICATES)
        for key, value in got.items():
            if value is not None:
                parts[key].append(value)
    best = pl.DataFrame(parts["best"]) if parts["best"] else pl.DataFrame(
        schema={"variant": pl.String, "run": pl.String, "robot_id": pl.Int64, "fitness": pl.Float64, "genome": pl.String, "cppn_sums": pl.String})
    paths = pl.concat(parts["paths"]) if parts["paths"] else pl.DataFrame(
        schema={"rank": pl.Int64, "x": pl.Float64, "y": pl.Float64, "run": pl.String, "variant": pl.String})
    return Collected(pl.DataFrame(parts["row"], infer_schema_length=None), pl.concat(parts["curve"]), best, levels, pl.concat(parts["progress"]),
                     pl.concat(parts["top"]), paths, factors, run_arena(runs[0]))
