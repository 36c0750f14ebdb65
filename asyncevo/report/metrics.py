"""The study's metrics: pure functions over the run directory's polars frames (no files, no plotting).

Definitions (where the reference leaves a choice, the choice is stated here):

- *robots entered*: update ``u`` of the parents' pool happens when the ``(u + 1) * N``-th robot has
  entered it (N = the synchrony knob), so curves "over robot index" use ``(u + 1) * N`` as x.
- *pool fitness*: mean task performance of the parents' pool after each update (its members as
  written in ``pool.parquet``).
- *morphological value* of a robot: ``(width + depth + height) / 11 + (wheels + sensors + leg joints +
  casters) / 16`` (:func:`asyncevo.body.morph_variance_value`, from the robots table's columns);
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
- *Mann-Whitney U* (two-sided, scipy) between two variants' end-point values, with the Vargha-Delaney
  A12 (probability that a run of the first variant beats one of the second, ties counted half) and
  the rank-biserial correlation ``2 A12 - 1``; p-values are Holm-adjusted within each metric.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import polars as pl
from scipy import stats

from asyncevo.body.descriptor import COUNT_SCALE
from asyncevo.body.geometry import GRID
from asyncevo.report.utilisation import utilisation_over_time

TOP_K = 20

MORPH_VALUE: pl.Expr = (
    (pl.col("width") + pl.col("depth") + pl.col("height")).cast(pl.Float64) / GRID
    + (pl.col("n_wheels") + pl.col("n_sensors") + pl.col("n_leg_joints") + pl.col("n_casters")).cast(pl.Float64) / COUNT_SCALE
).alias("morph_value")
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
    traits = robots.select("robot_id", "fitness", MORPH_VALUE, LEARN_TIME)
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
    return float(robots.select(MORPH_VALUE)["morph_value"].to_numpy().var())


def top_summary(robots: pl.DataFrame, trajectories: pl.DataFrame, k: int = TOP_K) -> dict[str, float]:
    """Mean performance, morphological and behavioural variance of the run's top ``k`` robots."""
    top = top_robots(robots, k)
    return {
        "top_n": float(top.height),
        "top_fitness": float(top["fitness"].mean()) if top.height else math.nan,
        "top_morph_variance": morph_variance(top),
        "top_behaviour_variance": behavioural_variance(trajectories, top["robot_id"].to_list()),
    }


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


# -- replicates and statistics ----------------------------------------------------------------------------


def step_sample(x: np.ndarray, y: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A step function through ``(x, y)`` (sorted by x; value holds until the next x) read at ``grid``:
    NaN before the first x and after the last one."""
    idx = np.searchsorted(x, grid, side="right") - 1
    out = np.where(idx >= 0, y[np.clip(idx, 0, None)] if len(y) else np.nan, np.nan).astype(float)
    if len(x):
        out[grid > x[-1]] = np.nan
    return out


def replicate_bands(curves: pl.DataFrame, x: str, y: str, by: str = "variant", run: str = "run", points: int = 200, integer: bool = False) -> pl.DataFrame:
    """Median and inter-quartile range over replicate runs of step curves ``y(x)``.

    ``curves`` holds one row per (run, x). Each run's curve is read at a common grid of ``points``
    values from the smallest to the largest x (integers when ``integer``); a run counts at a grid
    value from its first x to its last. Returns ``by, x, n, median, q25, q75`` (grid values where no
    run of a group has data are left out)."""
    if curves.height == 0:
        return pl.DataFrame(schema={by: curves.schema.get(by, pl.String), x: pl.Float64, "n": pl.Int64, "median": pl.Float64, "q25": pl.Float64, "q75": pl.Float64})
    lo, hi = float(curves[x].min()), float(curves[x].max())
    grid = np.linspace(lo, hi, points)
    if integer:
        grid = np.unique(np.round(grid))
    rows: list[pl.DataFrame] = []
    for (group,), frame in curves.sort(x).group_by(by, maintain_order=True):
        sampled = np.stack([step_sample(f[x].to_numpy().astype(float), f[y].to_numpy().astype(float), grid) for _, f in frame.group_by(run, maintain_order=True)])
        n = np.sum(~np.isnan(sampled), axis=0)
        keep = n > 0
        with np.errstate(all="ignore"):
            q25, med, q75 = (np.nanquantile(sampled[:, keep], q, axis=0) for q in (0.25, 0.5, 0.75))
        rows.append(pl.DataFrame({by: [group] * int(keep.sum()), x: grid[keep], "n": n[keep].astype(np.int64), "median": med, "q25": q25, "q75": q75}))
    return pl.concat(rows)


def median_with_unreached(values: Sequence[float | None]) -> float:
    """Median of times to a level, a run that never reached it counting as +inf (so the median is
    +inf when half or more never did); NaN for no runs."""
    arr = np.array([math.inf if v is None or (isinstance(v, float) and math.isnan(v)) else float(v) for v in values])
    return float(np.median(arr)) if arr.size else math.nan


def a12_magnitude(a12: float) -> str:
    """Vargha and Delaney's thresholds on ``|A12 - 0.5|``: negligible, small, medium, large."""
    d = abs(a12 - 0.5)
    return "negligible" if d < 0.06 else "small" if d < 0.14 else "medium" if d < 0.21 else "large"


def mann_whitney(a: Sequence[float], b: Sequence[float]) -> dict[str, Any]:
    """Two-sided Mann-Whitney U test of ``a`` against ``b`` (NaNs dropped) with effect sizes: ``u``
    (U of ``a``), ``p``, ``a12`` (P(a > b) + P(a = b) / 2), ``rank_biserial`` (2 A12 - 1), ``magnitude``."""
    x = np.asarray([v for v in a if v is not None and not math.isnan(v)], dtype=float)
    y = np.asarray([v for v in b if v is not None and not math.isnan(v)], dtype=float)
    out: dict[str, Any] = {"n_a": int(x.size), "n_b": int(y.size), "u": math.nan, "p": math.nan, "a12": math.nan, "rank_biserial": math.nan, "magnitude": ""}
    if x.size == 0 or y.size == 0:
        return out
    greater = (x[:, None] > y[None, :]).sum() + 0.5 * (x[:, None] == y[None, :]).sum()
    out["u"] = float(greater)
    out["a12"] = float(greater / (x.size * y.size))
    out["rank_biserial"] = 2.0 * out["a12"] - 1.0
    out["magnitude"] = a12_magnitude(out["a12"])
    if np.ptp(np.concatenate([x, y])) == 0:
        out["p"] = 1.0  # every value equal: no evidence of a difference
    else:
        out["p"] = float(stats.mannwhitneyu(x, y, alternative="two-sided").pvalue)
    return out


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm-Bonferroni adjusted p-values (NaNs stay NaN and do not count)."""
    p = np.asarray(pvalues, dtype=float)
    ok = np.flatnonzero(~np.isnan(p))
    out = np.full(p.shape, np.nan)
    order = ok[np.argsort(p[ok], kind="stable")]
    m = len(order)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out.tolist()


def pairwise_tests(values: pl.DataFrame, metrics: Sequence[str], by: str = "variant", baseline: str | None = None, order: Sequence[str] | None = None) -> pl.DataFrame:
    """Mann-Whitney U tests between the groups of ``values`` (one row per run) for each metric.

    All pairs, or each group against ``baseline`` when given. Returns ``metric, a, b, n_a, n_b,
    median_a, median_b, u, p, p_holm, a12, rank_biserial, magnitude``."""
    groups = list(order) if order is not None else list(dict.fromkeys(values[by].to_list()))
    if baseline is not None:
        pairs = [(baseline, g) for g in groups if g != baseline]
    else:
        pairs = list(itertools.combinations(groups, 2))
    rows: list[dict[str, Any]] = []
    for metric in metrics:
        block = []
        for a, b in pairs:
            va = values.filter(pl.col(by) == a)[metric].to_list()
            vb = values.filter(pl.col(by) == b)[metric].to_list()
            res = mann_whitney(va, vb)
            med = [float(np.nanmedian(np.asarray(v, dtype=float))) if any(x is not None and not math.isnan(x) for x in v) else math.nan for v in (va, vb)]
            block.append({"metric": metric, "a": str(a), "b": str(b), "median_a": med[0], "median_b": med[1], **res})
        for row, adj in zip(block, holm([r["p"] for r in block])):
            row["p_holm"] = adj
        rows.extend(block)
    cols = ["metric", "a", "b", "n_a", "n_b", "median_a", "median_b", "u", "p", "p_holm", "a12", "rank_biserial", "magnitude"]
    if not rows:
        return pl.DataFrame(schema={c: (pl.String if c in ("metric", "a", "b", "magnitude") else pl.Float64) for c in cols})
    return pl.DataFrame(rows).select(cols)
