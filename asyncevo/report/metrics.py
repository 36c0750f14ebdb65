"""The study's metrics: pure functions over the run directory's polars frames (no files, no plotting).

Definitions (where the reference leaves a choice, the choice is stated here):

- *robots entered*: each update of the parents' pool records in ``pool.parquet`` (column ``entered``)
  how many robots had entered the pool when it happened (its trigger), and curves "over robot index"
  use that as x; nothing is re-derived from N.
- *pool fitness*: mean task performance of the parents' pool after each update (its members as
  written in ``pool.parquet``).
- *morphological value* of a robot: ``(width + depth + height) / 11 + (wheels + sensors + leg joints +
  casters) / 16`` (:func:`asyncevo.body.morph_variance_value`, from the robots table's columns); with
  ``evolution.morph_extent = "connectors"`` the three dimensions are the reference's, the organ
  connectors' bounding box / 0.55 m (:func:`with_morph_value` re-decodes the genomes);
  *morphological variance* of a set of robots: the population variance (ddof 0) of that value.
- *top k robots* of a run (k = 20): the k fittest of all robots that entered the parents' pool during
  the run, ties to the earlier entrant. Their *behavioural variance*: mean over all pairs of the mean
  point-wise Euclidean distance (m) between the two best-controller trajectories (180 points each).
- *waiting time* of an evaluation: ``t_start - t_ready`` (virtual s), the time spent in the ready queue.
- *learning time* of a robot: ``learn_end - learn_start`` (virtual s, queueing included).
- *evaluation-time bias*: the mean learning time of parents, each counted once per child it fathered
  (both parents of every mated child), divided by the mean learning time of every robot that entered
  the pool before the last update (those had a chance to become parents). Below 1: robots that learn
  in less virtual time are over-represented among parents. Per update, ``learn_time_ratio`` is the
  pool's mean learning time over the mean of all robots entered so far (the same question for the
  pool's make-up).
- *time to target* F of a run (:func:`time_to_target`), for two signals: ``mean`` (the parents' pool
  mean fitness after an update) and ``best`` (the fittest member of the pool after an update). The
  first update at which the signal is >= F gives three costs: its virtual time (s), the *CPU-seconds*
  spent by then (virtual core-seconds of evaluation work up to that time, evaluations still running
  counted for the part they ran) and the *evaluations* completed by then. A run whose signal never
  reaches F is *censored*: its costs are +inf (not NaN, never dropped) and the run's end (makespan,
  CPU-seconds, evaluations at the stop) is kept beside them. Medians count +inf (so a group's median
  is "not reached" when half its runs or more never got there) and the fraction of runs that reached F
  by a cost (the ECDF, :func:`reached_fraction`) counts a censored run as "not reached" at every cost,
  its whole run long and after its end (the COCO / IOHprofiler convention of budget-bounded runs).
  Rank tests treat +inf as worse than every reached value and ties among censored runs as ties (a
  Gehan-style rank rule), which is exact when the groups' runs end at comparable costs.
- the statistics over replicate runs (bands, Mann-Whitney U, A12, Holm) are :mod:`.statistics`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import polars as pl
from scipy import stats

from asyncevo.report.morphology import MORPH_VALUE, morph_value, with_morph_value  # re-exported: metrics is where readers look
from asyncevo.report.utilisation import utilisation_over_time

TOP_K = 20
SIGNALS = {"mean": "mean_fitness", "best": "max_fitness"}  # time-to-target signal -> pool_stats column
COSTS = ("time_s", "cpu_s", "evaluations")  # what reaching a target cost: virtual s, core-s, evaluations

LEARN_TIME: pl.Expr = (pl.col("learn_end") - pl.col("learn_start")).alias("learn_time")


def entered(robots: pl.DataFrame) -> pl.DataFrame:
    """Robots that entered the parents' pool, in the order they entered."""
    return robots.filter(pl.col("pool_index") >= 0).sort("pool_index")


# -- the parents' pool --------------------------------------------------------------------------------


def pool_stats(pool: pl.DataFrame, robots: pl.DataFrame) -> pl.DataFrame:
    """One row per pool update: ``update, time, robots_entered, size, mean_fitness, min_fitness,
    max_fitness, morph_variance, mean_learn_time, entered_mean_learn_time, learn_time_ratio``
    (``robots_entered``: how many robots had entered the pool at the update, as recorded)."""
    schema = {
        "update": pl.Int64, "time": pl.Float64, "robots_entered": pl.Int64, "size": pl.UInt32,
        "mean_fitness": pl.Float64, "min_fitness": pl.Float64, "max_fitness": pl.Float64,
        "morph_variance": pl.Float64, "mean_learn_time": pl.Float64,
        "entered_mean_learn_time": pl.Float64, "learn_time_ratio": pl.Float64,
    }
    if pool.height == 0:
        return pl.DataFrame(schema=schema)
    traits = robots.select("robot_id", "fitness", morph_value(robots), LEARN_TIME)
    per_update = (
        pool.join(traits, on="robot_id", how="left")
        .group_by("update")
        .agg(
            pl.col("time").first(),
            pl.col("entered").first().alias("robots_entered"),
            pl.len().alias("size"),
            pl.col("fitness").mean().alias("mean_fitness"),
            pl.col("fitness").min().alias("min_fitness"),
            pl.col("fitness").max().alias("max_fitness"),
            pl.col("morph_value").var(ddof=0).alias("morph_variance"),
            pl.col("learn_time").mean().alias("mean_learn_time"),
        )
        .sort("update")
    )
    times = entered(robots).select(LEARN_TIME)["learn_time"].to_numpy().astype(float)
    cum = np.cumsum(times)
    counts = np.minimum(per_update["robots_entered"].to_numpy(), len(times))
    so_far = np.where(counts > 0, cum[np.maximum(counts, 1) - 1] / np.maximum(counts, 1), np.nan) if len(times) else np.full(len(counts), np.nan)
    per_update = per_update.with_columns(pl.Series("entered_mean_learn_time", so_far, dtype=pl.Float64))
    per_update = per_update.with_columns((pl.col("mean_learn_time") / pl.col("entered_mean_learn_time")).alias("learn_time_ratio"))
    return per_update.select(list(schema)).cast(schema)


def final_pool(pool: pl.DataFrame) -> pl.DataFrame:
    """The members of the parents' pool after its last update."""
    if pool.height == 0:
        return pool
    return pool.filter(pl.col("update") == pool["update"].max())


# -- top robots ---------------------------------------------------------------------------------------


def top_robots(robots: pl.DataFrame, k: int = TOP_K) -> pl.DataFrame:
    """The ``k`` fittest robots that entered the parents' pool (ties: earlier entrant first)."""
    done = robots.filter((pl.col("pool_index") >= 0) & pl.col("fitness").is_not_null())
    return done.sort(["fitness", "pool_index"], descending=[True, False]).head(k)


def trajectory_array(trajectories: pl.DataFrame, robot_ids: Sequence[int]) -> tuple[list[int], np.ndarray]:
    """Trajectories of ``robot_ids`` (those that have one) as an array ``(robots, points, 2)`` over the
    points every one of them has; returns the ids kept and the array."""
    sub = trajectories.filter(pl.col("robot_id").is_in(list(robot_ids)))
    kept = [r for r in robot_ids if r in set(sub["robot_id"].to_list())]
    if not kept:
        return [], np.zeros((0, 0, 2))
    common = sub.group_by("point").agg(pl.len().alias("n")).filter(pl.col("n") == len(kept))["point"]
    sub = sub.filter(pl.col("point").is_in(common.implode())).sort(["robot_id", "point"])
    n_points = common.len()
    by_id = {rid: frame for (rid,), frame in sub.group_by("robot_id")}
    arr = np.stack([by_id[r].select("x", "y").to_numpy() for r in kept]) if n_points else np.zeros((len(kept), 0, 2))
    return kept, arr.astype(float)


def behavioural_variance(trajectories: pl.DataFrame, robot_ids: Sequence[int]) -> float:
    """Mean over all pairs of robots of the mean point-wise Euclidean distance (m) between their
    trajectories; NaN with fewer than two trajectories."""
    kept, arr = trajectory_array(trajectories, robot_ids)
    if len(kept) < 2 or arr.shape[1] == 0:
        return math.nan
    dist = np.linalg.norm(arr[:, None, :, :] - arr[None, :, :, :], axis=-1).mean(axis=-1)
    i, j = np.triu_indices(len(kept), k=1)
    return float(dist[i, j].mean())


def morph_variance(robots: pl.DataFrame) -> float:
    """Population variance (ddof 0) of the morphological value over the robots given; NaN if none."""
    if robots.height == 0:
        return math.nan
    return float(robots.select(morph_value(robots))["morph_value"].to_numpy().var())


def top_summary(robots: pl.DataFrame, trajectories: pl.DataFrame, k: int = TOP_K) -> dict[str, float]:
    """Mean performance, morphological and behavioural variance of the run's top ``k`` robots."""
    top = top_robots(robots, k)
    return {
        "top_n": float(top.height),
        "top_fitness": float(top["fitness"].mean()) if top.height else math.nan,
        "top_morph_variance": morph_variance(top),
        "top_behaviour_variance": behavioural_variance(trajectories, top["robot_id"].to_list()),
    }


def time_to_levels(robots: pl.DataFrame, pool: pl.DataFrame, levels: Sequence[float]) -> dict[str, float | None]:
    """Virtual seconds until a robot of at least each fitness level entered the parents' pool
    (``t_to_<level>``; None: never): the time of the first pool update (``pool``'s) that holds one. A
    robot enters at an update, not when its learning ends: with N > 1 it waits for its batch's update,
    and the first P robots for the pool to form, so their learning's end would credit a synchronous
    run too early."""
    first = pool.group_by("robot_id").agg(pl.col("time").min().alias("entered_at")).join(
        robots.select("robot_id", "fitness"), on="robot_id")
    out: dict[str, float | None] = {}
    for level in levels:
        hit = first.filter(pl.col("fitness") >= level)
        out[f"t_to_{level:g}"] = float(hit["entered_at"].min()) if hit.height else None
    return out


# -- the cluster --------------------------------------------------------------------------------------


def _jobs(evaluations: pl.DataFrame, unfinished: pl.DataFrame | None) -> pl.DataFrame:
    cols = [pl.col("t_start"), pl.col("t_end")]
    done = evaluations.select(*cols, pl.lit(True).alias("completed"))
    if unfinished is None or unfinished.height == 0:
        return done
    busy = unfinished.filter(pl.col("t_start").is_not_null()).select(*cols, pl.lit(False).alias("completed"))
    return pl.concat([done, busy])


def makespan(evaluations: pl.DataFrame) -> float:
    """Virtual seconds until the last completed evaluation ended."""
    return float(evaluations["t_end"].max() or 0.0) if evaluations.height else 0.0


def utilisation(evaluations: pl.DataFrame, unfinished: pl.DataFrame | None, cores: int, bins: int = 200) -> pl.DataFrame:
    """Share of the ``cores`` busy per time bin up to the makespan (``t_start_s, t_end_s,
    utilisation``); evaluations still in flight at the stop count while they ran."""
    return utilisation_over_time(_jobs(evaluations, unfinished), cores, bins)


def mean_utilisation(evaluations: pl.DataFrame, unfinished: pl.DataFrame | None, cores: int) -> float:
    """Busy core-seconds up to the makespan over ``cores * makespan``."""
    end = makespan(evaluations)
    if end <= 0:
        return math.nan
    jobs = _jobs(evaluations, unfinished)
    busy = np.clip(np.minimum(jobs["t_end"].to_numpy(), end) - jobs["t_start"].to_numpy(), 0.0, None).sum()
    return float(busy / (cores * end))


def waiting_times(evaluations: pl.DataFrame) -> pl.DataFrame:
    """``eval_id, robot_id, t_ready, t_start, wait`` (virtual s in the ready queue) per evaluation."""
    return evaluations.select("eval_id", "robot_id", "t_ready", "t_start", (pl.col("t_start") - pl.col("t_ready")).alias("wait"))


def waiting_summary(evaluations: pl.DataFrame) -> dict[str, float]:
    """Mean, median, 95th percentile and maximum waiting time (virtual s), share that waited at all."""
    w = waiting_times(evaluations)["wait"].to_numpy()
    if w.size == 0:
        return {k: math.nan for k in ("wait_mean_s", "wait_median_s", "wait_p95_s", "wait_max_s", "waited_share")}
    return {
        "wait_mean_s": float(w.mean()),
        "wait_median_s": float(np.median(w)),
        "wait_p95_s": float(np.percentile(w, 95)),
        "wait_max_s": float(w.max()),
        "waited_share": float((w > 1e-12).mean()),
    }


def waiting_over_time(evaluations: pl.DataFrame, bins: int = 100) -> pl.DataFrame:
    """Mean and maximum waiting time of the evaluations that became ready in each time bin:
    ``t_start_s, t_end_s, n, mean_wait, max_wait`` (bins with no evaluation are left out)."""
    w = waiting_times(evaluations)
    end = makespan(evaluations)
    if w.height == 0 or end <= 0:
        return pl.DataFrame(schema={"t_start_s": pl.Float64, "t_end_s": pl.Float64, "n": pl.UInt32, "mean_wait": pl.Float64, "max_wait": pl.Float64})
    width = end / bins
    return (
        w.with_columns((pl.col("t_ready") / width).floor().clip(0, bins - 1).cast(pl.Int64).alias("bin"))
        .group_by("bin")
        .agg(pl.len().alias("n"), pl.col("wait").mean().alias("mean_wait"), pl.col("wait").max().alias("max_wait"))
        .sort("bin")
        .select((pl.col("bin") * width).alias("t_start_s"), ((pl.col("bin") + 1) * width).alias("t_end_s"), "n", "mean_wait", "max_wait")
    )


def queue_over_time(evaluations: pl.DataFrame, unfinished: pl.DataFrame | None, points: int = 400) -> pl.DataFrame:
    """Evaluations asked for but not started (``waiting``) and running (``running``) at ``points``
    evenly spaced virtual times from 0 to the makespan (counts just after each time)."""
    end = makespan(evaluations)
    frames = [evaluations.select("t_ready", "t_start", "t_end")]
    if unfinished is not None and unfinished.height:
        frames.append(unfinished.select("t_ready", "t_start", "t_end"))
    jobs = pl.concat(frames)
    t = np.linspace(0.0, end, points) if end > 0 else np.zeros(1)
    inf = np.inf
    ready = np.sort(jobs["t_ready"].to_numpy())
    start = np.sort(jobs["t_start"].fill_null(inf).to_numpy())
    stop = np.sort(jobs["t_end"].fill_null(inf).to_numpy())
    n_ready, n_start, n_end = (np.searchsorted(a, t, side="right") for a in (ready, start, stop))
    return pl.DataFrame({"time": t, "waiting": n_ready - n_start, "running": n_start - n_end})


def learner_populations(evaluations: pl.DataFrame, robots: pl.DataFrame | None = None) -> pl.DataFrame:
    """One row per learner generation: ``robot_id, restart, generation, t_ready`` (when it was asked
    for, virtual s) and ``size`` (controllers evaluated in it), ordered by ``t_ready``. With ``robots``,
    only the learners that finished (a learner cut by the stop has a partial last generation)."""
    frame = evaluations.select("robot_id", "restart", "generation", "candidate", "t_ready")
    if robots is not None:
        frame = frame.filter(pl.col("robot_id").is_in(robots.filter(pl.col("learn_end").is_not_null())["robot_id"].implode()))
    return (
        frame.group_by("robot_id", "restart", "generation")
        .agg(pl.col("t_ready").min(), pl.col("candidate").n_unique().alias("size"))
        .sort(["t_ready", "robot_id", "generation"])
    )


# -- evaluation-time bias -------------------------------------------------------------------------------


def offspring_counts(robots: pl.DataFrame) -> pl.DataFrame:
    """``robot_id, children``: how many children each robot fathered (as either parent; a child of a
    single parent counts twice, once per genome it was crossed from). Robots with none are absent."""
    parents = pl.concat([robots.select(pl.col("parent_a").alias("robot_id")), robots.select(pl.col("parent_b").alias("robot_id"))])
    return parents.filter(pl.col("robot_id") >= 0).group_by("robot_id").agg(pl.len().alias("children")).sort("robot_id")


def evaluation_time_bias(robots: pl.DataFrame, pool: pl.DataFrame) -> dict[str, float]:
    """Are robots that learn in less virtual time over-represented among parents? (module docstring)

    Returns ``parent_learn_time`` (mean over children of their parents' learning time, s),
    ``entered_learn_time`` (mean over the robots that entered the pool before the last update, s),
    ``bias_ratio`` (their quotient; < 1: fast learners over-represented), and the Spearman rank
    correlation between a robot's learning time and its number of children (``spearman_rho``,
    ``spearman_p``) over those robots."""
    nan = {k: math.nan for k in ("parent_learn_time", "entered_learn_time", "bias_ratio", "spearman_rho", "spearman_p")}
    if pool.height == 0:
        return nan
    chance = int(pool["entered"].max())
    eligible = entered(robots).filter(pl.col("pool_index") < chance).select("robot_id", LEARN_TIME)
    if eligible.height == 0:
        return nan
    kids = eligible.join(offspring_counts(robots), on="robot_id", how="left").with_columns(pl.col("children").fill_null(0))
    times = kids["learn_time"].to_numpy().astype(float)
    weights = kids["children"].to_numpy().astype(float)
    out = dict(nan)
    out["entered_learn_time"] = float(times.mean())
    if weights.sum() > 0:
        out["parent_learn_time"] = float((times * weights).sum() / weights.sum())
        out["bias_ratio"] = out["parent_learn_time"] / out["entered_learn_time"] if out["entered_learn_time"] > 0 else math.nan
    if len(times) >= 3 and np.ptp(times) > 0 and np.ptp(weights) > 0:
        rho = stats.spearmanr(times, weights)
        out["spearman_rho"], out["spearman_p"] = float(rho.statistic), float(rho.pvalue)
    return out


# -- time to target -------------------------------------------------------------------------------------


def spent_by(evaluations: pl.DataFrame, unfinished: pl.DataFrame | None, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """At each virtual time in ``times`` (s): the core-seconds of evaluation work done so far (an
    evaluation counted for the part it had run) and the evaluations completed so far."""
    jobs = _jobs(evaluations, unfinished)
    times = np.asarray(times, dtype=float)
    start = jobs["t_start"].to_numpy().astype(float)
    end = jobs["t_end"].fill_null(np.inf).to_numpy().astype(float)
    if start.size == 0:
        return np.zeros(times.shape), np.zeros(times.shape)
    by_start, by_end = np.argsort(start, kind="stable"), np.argsort(end, kind="stable")
    n_started = np.searchsorted(start[by_start], times, side="left")  # started before t
    n_ended = np.searchsorted(end[by_end], times, side="right")  # ended by t
    starts_cum = np.concatenate([[0.0], np.cumsum(start[by_start])])
    ended_starts_cum = np.concatenate([[0.0], np.cumsum(start[by_end])])
    ended_work_cum = np.concatenate([[0.0], np.cumsum(np.nan_to_num(end[by_end] - start[by_end], posinf=0.0))])
    # finished work + (t - start) for every job started before t and not ended by t
    cpu = ended_work_cum[n_ended] + (n_started * times - starts_cum[n_started]) - (n_ended * times - ended_starts_cum[n_ended])
    done = np.searchsorted(np.sort(evaluations["t_end"].to_numpy().astype(float)), times, side="right")
    return cpu, done.astype(float)


def progress_curve(stats: pl.DataFrame, evaluations: pl.DataFrame, unfinished: pl.DataFrame | None) -> pl.DataFrame:
    """:func:`pool_stats` with, at each update, ``cpu_s`` and ``evaluations`` spent by its time, plus a
    last row ``update = -1`` at the run's end (its makespan) holding the totals (for censoring)."""
    times = stats["time"].to_numpy().astype(float)
    end = max(makespan(evaluations), float(times.max()) if times.size else 0.0)
    cpu, done = spent_by(evaluations, unfinished, np.append(times, end))
    curve = stats.select("update", "time", "mean_fitness", "max_fitness").with_columns(
        pl.Series("cpu_s", cpu[:-1], dtype=pl.Float64), pl.Series("evaluations", done[:-1], dtype=pl.Float64))
    last = pl.DataFrame({"update": [-1], "time": [end], "mean_fitness": [None], "max_fitness": [None], "cpu_s": [cpu[-1]], "evaluations": [done[-1]]},
                        schema=curve.schema)
    return pl.concat([curve, last])


def time_to_target(curve: pl.DataFrame, targets: Sequence[float]) -> pl.DataFrame:
    """Per signal (``mean``, ``best``) and target F: ``signal, target, reached`` and the costs
    (``time_s, cpu_s, evaluations``; +inf when censored) of the first update whose signal >= F, and
    the run's end (``end_time_s, end_cpu_s, end_evaluations``). ``curve``: :func:`progress_curve`."""
    updates = curve.filter(pl.col("update") >= 0).sort("time")
    end = curve.filter(pl.col("update") < 0)
    ends = [float(end[c][0]) if end.height else math.nan for c in ("time", "cpu_s", "evaluations")]
    rows = []
    for signal, col in SIGNALS.items():
        values = updates[col].fill_null(-math.inf).to_numpy().astype(float)
        for target in targets:
            hit = np.flatnonzero(values >= target)
            row: dict[str, object] = {"signal": signal, "target": float(target), "reached": bool(hit.size)}
            for cost, src in zip(COSTS, ("time", "cpu_s", "evaluations")):
                row[cost] = float(updates[src][int(hit[0])]) if hit.size else math.inf
            row.update(dict(zip(("end_time_s", "end_cpu_s", "end_evaluations"), ends)))
            rows.append(row)
    schema = {"signal": pl.String, "target": pl.Float64, "reached": pl.Boolean, **{c: pl.Float64 for c in COSTS},
              "end_time_s": pl.Float64, "end_cpu_s": pl.Float64, "end_evaluations": pl.Float64}
    return pl.DataFrame(rows, schema=schema)


def reached_fraction(costs: Sequence[float], grid: np.ndarray) -> np.ndarray:
    """Share of the runs whose cost to a target is <= each grid value (a censored run, +inf, never
    counts): the empirical cumulative distribution of runs' costs, as in COCO / IOHprofiler."""
    arr = np.sort(np.asarray(costs, dtype=float))
    if arr.size == 0:
        return np.full(np.shape(grid), np.nan)
    return np.searchsorted(arr, np.asarray(grid, dtype=float), side="right") / arr.size
