"""Statistics over replicate runs: median and IQR bands of step curves, times to a level, and
pairwise tests between variants.

- *Mann-Whitney U* (two-sided, scipy) between two variants' end-point values, with the Vargha-Delaney
  A12 (probability that a run of the first variant beats one of the second, ties counted half), its
  95 % bootstrap confidence interval (both groups resampled, :data:`BOOTSTRAP` times, a generator
  seeded with :data:`BOOTSTRAP_SEED`) and the rank-biserial correlation ``2 A12 - 1``.
- Only groups that differ in one factor are compared (:func:`one_factor_pairs`: N within one M,
  variants of one design). With fewer than :data:`MIN_N_TEST` runs in a group no test is made (a
  two-sided Mann-Whitney test cannot reach p < 0.05; the row says so). p-values are Holm-adjusted over
  a named *family*: one metric's tests.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import polars as pl
from scipy import stats

from asyncevo.design import MIN_REPLICATES as MIN_N_TEST

BOOTSTRAP = 2000  # resamples of the bootstrap confidence intervals
BOOTSTRAP_SEED = 18  # the bootstrap's generator seed: the same data give the same intervals
TOO_FEW = f"no test: fewer than {MIN_N_TEST} runs in a group (a two-sided Mann-Whitney test cannot reach p < 0.05)"


def step_sample(x: np.ndarray, y: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A step function through ``(x, y)`` (sorted by x; value holds until the next x) read at ``grid``:
    NaN before the first x and after the last one."""
    idx = np.searchsorted(x, grid, side="right") - 1
    out = np.where(idx >= 0, y[np.clip(idx, 0, None)] if len(y) else np.nan, np.nan).astype(float)
    if len(x):
        out[grid > x[-1]] = np.nan
    return out


def replicate_bands(curves: pl.DataFrame, x: str, y: str, by: str = "variant", run: str = "run", points: int = 200, integer: bool = False,
                    at_updates: bool = False) -> pl.DataFrame:
    """Median and inter-quartile range over replicate runs of step curves ``y(x)``.

    ``curves`` holds one row per (run, x). Each run's curve is read at a common grid of ``points``
    values from the smallest to the largest x (integers when ``integer``); with ``at_updates``, each
    group's grid is instead the x values its runs have (their updates; evenly thinned to ``points``).
    A run counts at a grid value from its first x to its last. Returns ``by, x, n, median, q25, q75``
    (grid values where no run of a group has data are left out)."""
    if curves.height == 0:
        return pl.DataFrame(schema={by: curves.schema.get(by, pl.String), x: pl.Float64, "n": pl.Int64, "median": pl.Float64, "q25": pl.Float64, "q75": pl.Float64})
    lo, hi = float(curves[x].min()), float(curves[x].max())
    grid = np.linspace(lo, hi, points)
    if integer:
        grid = np.unique(np.round(grid))
    rows: list[pl.DataFrame] = []
    for (group,), frame in curves.sort(x).group_by(by, maintain_order=True):
        if at_updates:
            grid = np.unique(frame[x].to_numpy().astype(float))
            grid = grid[np.unique(np.linspace(0, grid.size - 1, points).round().astype(int))] if grid.size > points else grid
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
    out: dict[str, Any] = {"n_a": int(x.size), "n_b": int(y.size), "u": math.nan, "p": math.nan, "a12": math.nan, "a12_lo": math.nan, "a12_hi": math.nan,
                           "rank_biserial": math.nan, "magnitude": "", "note": ""}
    if x.size == 0 or y.size == 0:
        out["note"] = "no runs in a group"
        return out
    out["a12"] = a12(x, y)
    out["u"] = out["a12"] * x.size * y.size
    out["a12_lo"], out["a12_hi"] = a12_interval(x, y)
    out["rank_biserial"] = 2.0 * out["a12"] - 1.0
    out["magnitude"] = a12_magnitude(out["a12"])
    if min(x.size, y.size) < MIN_N_TEST:
        out["note"] = TOO_FEW
        return out
    both = np.concatenate([x, y])
    if np.all(both == both[0]):
        out["p"] = 1.0  # every value equal: no evidence of a difference
    else:
        out["p"] = float(stats.mannwhitneyu(x, y, alternative="two-sided").pvalue)
    return out


def a12(x: np.ndarray, y: np.ndarray) -> float:
    """Vargha-Delaney A12: P(x > y) + P(x = y) / 2 over all pairs (+inf compares as larger than any
    finite value, and equal to +inf)."""
    return float(((x[:, None] > y[None, :]).sum() + 0.5 * (x[:, None] == y[None, :]).sum()) / (x.size * y.size))


def a12_interval(x: np.ndarray, y: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of A12 (both groups resampled with replacement)."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    xi = rng.integers(0, x.size, size=(BOOTSTRAP, x.size))
    yi = rng.integers(0, y.size, size=(BOOTSTRAP, y.size))
    xs, ys = x[xi][:, :, None], y[yi][:, None, :]
    values = ((xs > ys).sum(axis=(1, 2)) + 0.5 * (xs == ys).sum(axis=(1, 2))) / (x.size * y.size)
    lo, hi = np.quantile(values, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def one_factor_pairs(factors: dict[str, dict[str, Any]], order: Sequence[str] | None = None) -> list[tuple[str, str, str]]:
    """Pairs of groups (``label -> {factor: value}``) that differ in exactly one factor, with that
    factor's name: ``(a, b, factor)`` in ``order``."""
    labels = list(order) if order is not None else list(factors)
    out = []
    for a, b in itertools.combinations(labels, 2):
        keys = set(factors[a]) | set(factors[b])
        diff = [k for k in keys if factors[a].get(k) != factors[b].get(k)]
        if len(diff) == 1:
            out.append((a, b, diff[0]))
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


def pairwise_tests(values: pl.DataFrame, metrics: Sequence[str], by: str = "variant", baseline: str | None = None, order: Sequence[str] | None = None,
                   pairs: Sequence[tuple[str, str]] | None = None) -> pl.DataFrame:
    """Mann-Whitney U tests between the groups of ``values`` (one row per run) for each metric.

    ``pairs`` when given (e.g. :func:`one_factor_pairs`), else each group against ``baseline``, else
    all pairs. The family of Holm's adjustment is one metric's tests. Returns ``metric, a, b, n_a, n_b,
    median_a, median_b, u, p, p_holm, a12, a12_lo, a12_hi, rank_biserial, magnitude, note`` (``note``:
    why no test was made)."""
    groups = list(order) if order is not None else list(dict.fromkeys(values[by].to_list()))
    if pairs is not None:
        pairs = [(a, b) for a, b, *_ in pairs]
    elif baseline is not None:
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
    cols = ["metric", "a", "b", "n_a", "n_b", "median_a", "median_b", "u", "p", "p_holm", "a12", "a12_lo", "a12_hi", "rank_biserial", "magnitude", "note"]
    if not rows:
        return pl.DataFrame(schema={c: (pl.String if c in ("metric", "a", "b", "magnitude", "note") else pl.Float64) for c in cols})
    return pl.DataFrame(rows).select(cols)
