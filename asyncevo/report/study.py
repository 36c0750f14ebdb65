"""The study's answer: for each core count M, which synchrony N reaches a target fitness soonest.

Pure functions over polars frames (no files, no plotting). Their input, ``ttt``, holds one row per
(run, signal, target) as :func:`asyncevo.report.metrics.time_to_target` gives them, with the run's
``design`` (the settings other than N and M, as a label), ``cores`` (M), ``n_sync`` (N) and
``pool_size`` (P). Censored runs (target never reached) have cost +inf and count as such.

*Targets* are the user's (``--targets 0.2,0.3``, or ``targets = [...]`` in a sweep file), the same for
both signals. Without them, :func:`default_targets` derives them from the data, for each signal (the
pool mean, the pool best) on its own, by one rule: a default target must lie **above what every run's
start-up pool already reaches** (else its time to target is the first update's for every N and
measures nothing) and **at or below what most runs reach at their end** (else it is censored
everywhere). So, with S the highest, over every run, of the signal at the run's first pool update, and
L the lowest, over the groups (design x M x N), of the group's lower median (of an even number of runs,
the lower middle value) of the signal at the run's last update (rounded down to 3 significant digits), the targets are halfway, S + (L - S) / 2, and L, keeping only
those above S. Every group's median run reaches both (it ended at L or above), no run reaches either
at its first update, and the comparison is between finite times wherever a median is shown. When
L <= S (the start-up already reaches what the runs end with: evolution made no visible progress on
that signal), the signal gets no default target and the report says so; give ``--targets``.

The *speed-up* of N in its (design, M) is ``median cost at N = P / median cost at N`` (> 1: N is
faster than synchronous); where no run has N = P, the largest N run stands in (``reference_n``). Its
95 % interval is a percentile bootstrap over both groups' runs (:data:`BOOTSTRAP` resamples, a
generator seeded with :data:`BOOTSTRAP_SEED`): ratios of +inf (the reference never reached) are kept
as +inf, ratios of two censored medians are left out.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl

from asyncevo.errors import UserError
from asyncevo.report import metrics
from asyncevo.report.statistics import BOOTSTRAP, BOOTSTRAP_SEED, holm, mann_whitney
from asyncevo.task.scoring import fitness_values_problem

GROUP = ["design", "cores", "n_sync"]
COST_TITLES = {"time_s": "virtual time (s)", "cpu_s": "CPU time (virtual core-s)", "evaluations": "evaluations (count)"}
SIGNAL_TITLES = {"mean": "pool mean", "best": "pool best"}


def ttt_frame(progress: pl.DataFrame, per_run: pl.DataFrame, targets: Sequence[float] | Mapping[str, Sequence[float]]) -> pl.DataFrame:
    """One row per (run, signal, target): :func:`~asyncevo.report.metrics.time_to_target` of each
    run's progress curve, with the run's ``variant, design, cores, n_sync, pool_size``. ``targets``:
    one list for both signals, or one per signal (:func:`default_targets`)."""
    by_signal = targets_by_signal(targets)
    union = sorted({t for ts in by_signal.values() for t in ts})
    wanted = pl.DataFrame([(s, t) for s, ts in by_signal.items() for t in ts], schema={"signal": pl.String, "target": pl.Float64}, orient="row")
    frames = []
    for (run,), curve in progress.group_by(["run"], maintain_order=True):
        frames.append(metrics.time_to_target(curve, union).join(wanted, on=["signal", "target"], how="semi").with_columns(pl.lit(run).alias("run")))
    if not frames or not union:
        return pl.DataFrame(schema={"run": pl.String, "signal": pl.String, "target": pl.Float64, "reached": pl.Boolean, **{c: pl.Float64 for c in metrics.COSTS},
                                    "variant": pl.String, "design": pl.String, "cores": pl.Int64, "n_sync": pl.Int64, "pool_size": pl.Int64})
    return pl.concat(frames).join(per_run.select("run", "variant", "design", "cores", "n_sync", "pool_size"), on="run", how="left")


def parse_targets(text: str | Sequence[float] | None) -> list[float] | None:
    """``"0.2,0.3"`` (or a list of numbers) as sorted distinct floats; None stays None."""
    if text is None:
        return None
    hint = "--targets 0.2,0.3" if isinstance(text, str) else "targets=[0.2, 0.3]"
    if isinstance(text, str):
        parts: list[Any] = [p.strip() for p in text.split(",") if p.strip() != ""]
    elif isinstance(text, (list, tuple)) or type(text).__name__ == "ndarray":
        parts = list(text)  # numbers only: a str or a bool in a list is a slip, not a value to parse
        if not all(isinstance(p, numbers.Real) and not isinstance(p, (bool, np.bool_)) for p in parts):
            raise UserError(f"targets {text!r}: give a list of fitness values (numbers), e.g. {hint}")
    else:
        raise UserError(f"targets {text!r}: give a list of fitness values, e.g. {hint}")
    try:
        values = sorted({float(p) for p in parts})
    except (TypeError, ValueError):
        raise UserError(f"--targets {text!r}: give fitness values separated by commas, e.g. {hint}") from None
    if (problem := fitness_values_problem(values)) is not None:
        raise UserError(f"targets {text!r}: {problem}, e.g. {hint}")
    return values


def _round(value: float, digits: int = 3, down: bool = False) -> float:
    if value <= 0 or not math.isfinite(value):
        return value
    scale = 10 ** (digits - 1 - math.floor(math.log10(value)))
    return (math.floor(value * scale) if down else round(value * scale)) / scale


def _first_last(progress: pl.DataFrame, column: str) -> pl.DataFrame:
    """Per run: ``first`` and ``last`` value of ``column`` over the run's pool updates, in time order."""
    updates = progress.filter((pl.col("update") >= 0) & pl.col(column).is_not_null() & pl.col(column).is_not_nan()).sort(["run", "update"])
    return updates.group_by("run", maintain_order=True).agg(pl.col(column).first().alias("first"), pl.col(column).last().alias("last"))


def default_targets(per_run: pl.DataFrame, progress: pl.DataFrame | None) -> dict[str, list[float]]:
    """The default targets of each signal (``{"mean": [...], "best": [...]}``, module docstring):
    S + (L - S) / 2 and L, above S, the highest signal of any run at its first update, with L the
    lowest group lower median of the signal at the runs' last update (rounded down to 3 significant
    digits). A signal with L <= S (or no update) gets no target."""
    keys = [k for k in GROUP if k in per_run.columns]
    out: dict[str, list[float]] = {signal: [] for signal in metrics.SIGNALS}
    if progress is None or progress.height == 0:
        return out
    for signal, column in metrics.SIGNALS.items():
        ends = _first_last(progress, column).join(per_run.select("run", *keys), on="run")
        if ends.height == 0:
            continue
        start = float(ends["first"].max())
        low = _round(float(ends.group_by(keys).agg(pl.col("last").quantile(0.5, interpolation="lower"))["last"].min()), down=True)
        if not low > start:
            continue
        out[signal] = sorted(t for t in {_round(start + (low - start) / 2), low} if t > start)
    return out


def targets_by_signal(targets: Sequence[float] | Mapping[str, Sequence[float]]) -> dict[str, list[float]]:
    """``targets`` for each signal: a mapping as it is, a list (the user's) for both signals."""
    if isinstance(targets, Mapping):
        return {signal: sorted({float(t) for t in targets.get(signal, [])}) for signal in metrics.SIGNALS}
    return {signal: sorted({float(t) for t in targets}) for signal in metrics.SIGNALS}


def censored_quantile(values: Sequence[float], q: float) -> float:
    """Linear-interpolation quantile where +inf (not reached) is larger than every value: +inf as soon
    as an infinite value takes part in the interpolation. NaN for no values."""
    arr = np.sort(np.asarray(values, dtype=float))
    if arr.size == 0:
        return math.nan
    h = (arr.size - 1) * q
    lo, hi = math.floor(h), math.ceil(h)
    if math.isinf(arr[lo]) or (hi != lo and math.isinf(arr[hi])):
        return math.inf
    return float(arr[lo] + (arr[hi] - arr[lo]) * (h - lo))


def _median(values: np.ndarray) -> float:
    return censored_quantile(values, 0.5)


def _reference_n(ns: Sequence[int], pool_size: int) -> int:
    return pool_size if pool_size in ns else max(ns)


def speedup_interval(reference: np.ndarray, other: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of ``median(reference) / median(other)`` (module docstring)."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    ri = rng.integers(0, reference.size, size=(BOOTSTRAP, reference.size))
    oi = rng.integers(0, other.size, size=(BOOTSTRAP, other.size))
    med_r = np.array([_median(row) for row in reference[ri]])
    med_o = np.array([_median(row) for row in other[oi]])
    with np.errstate(all="ignore"):
        ratio = med_r / med_o
    ratio = np.sort(ratio[~np.isnan(ratio)])
    if ratio.size == 0:
        return math.nan, math.nan
    k = ratio.size - 1
    return float(ratio[int(math.floor(k * (1 - level) / 2))]), float(ratio[int(math.ceil(k * (1 + level) / 2))])


def _ratio(a: float, b: float) -> float:
    if math.isinf(a) and math.isinf(b):
        return math.nan
    return math.inf if b == 0 else a / b


def group_costs(ttt: pl.DataFrame, signal: str = "mean", cost: str = "time_s") -> pl.DataFrame:
    """Per (design, M, target, N): ``n, censored, median, q25, q75`` of the cost, the reference N
    (N = P, else the largest N) and the ``speedup`` over it (module docstring)."""
    rows: list[dict[str, Any]] = []
    part = ttt.filter(pl.col("signal") == signal)
    for (design, cores, target), block in part.group_by(["design", "cores", "target"], maintain_order=True):
        ns = sorted(set(block["n_sync"].to_list()))
        ref_n = _reference_n(ns, int(block["pool_size"][0]))
        ref = block.filter(pl.col("n_sync") == ref_n)[cost].to_numpy().astype(float)
        for n in ns:
            vals = block.filter(pl.col("n_sync") == n)[cost].to_numpy().astype(float)
            rows.append({"design": design, "cores": cores, "target": target, "n_sync": n, "n": int(vals.size), "censored": int(np.isinf(vals).sum()),
                         "median": _median(vals), "q25": censored_quantile(vals, 0.25), "q75": censored_quantile(vals, 0.75),
                         "reference_n": ref_n, "speedup": _ratio(_median(ref), _median(vals))})
    schema = {"design": pl.String, "cores": pl.Int64, "target": pl.Float64, "n_sync": pl.Int64, "n": pl.Int64, "censored": pl.Int64, "median": pl.Float64,
              "q25": pl.Float64, "q75": pl.Float64, "reference_n": pl.Int64, "speedup": pl.Float64}
    return pl.DataFrame(rows, schema=schema).sort(["design", "cores", "target", "n_sync"])


def answer_table(ttt: pl.DataFrame, signal: str = "mean", cost: str = "time_s") -> pl.DataFrame:
    """The study's answer: per (design, M, target) the N with the lowest median cost to the target
    (ties: the smaller N), its speed-up over N = P with a 95 % bootstrap interval, n per group and
    the censored runs. Columns: ``design, cores, target, signal, cost, best_n, best_median, best_q25,
    best_q75, n_best, censored_best, reference_n, reference_median, n_reference, censored_reference,
    speedup, speedup_lo, speedup_hi, runs, censored``."""
    groups = group_costs(ttt, signal, cost)
    part = ttt.filter(pl.col("signal") == signal)
    rows = []
    for (design, cores, target), block in groups.group_by(["design", "cores", "target"], maintain_order=True):
        reached = block.filter(pl.col("median").is_finite())
        best = (reached if reached.height else block).sort(["median", "n_sync"]).row(0, named=True)
        ref = block.filter(pl.col("n_sync") == best["reference_n"]).row(0, named=True)
        runs = part.filter((pl.col("design") == design) & (pl.col("cores") == cores) & (pl.col("target") == target))
        ref_vals = runs.filter(pl.col("n_sync") == ref["n_sync"])[cost].to_numpy().astype(float)
        best_vals = runs.filter(pl.col("n_sync") == best["n_sync"])[cost].to_numpy().astype(float)
        lo, hi = speedup_interval(ref_vals, best_vals) if math.isfinite(best["median"]) else (math.nan, math.nan)
        rows.append({"design": design, "cores": cores, "target": target, "signal": signal, "cost": cost,
                     "best_n": best["n_sync"] if math.isfinite(best["median"]) else None, "best_median": best["median"], "best_q25": best["q25"], "best_q75": best["q75"],
                     "n_best": best["n"], "censored_best": best["censored"], "reference_n": ref["n_sync"], "reference_median": ref["median"],
                     "n_reference": ref["n"], "censored_reference": ref["censored"], "speedup": best["speedup"], "speedup_lo": lo, "speedup_hi": hi,
                     "runs": runs.height, "censored": int(runs[cost].is_infinite().sum())})
    if not rows:
        return pl.DataFrame(schema={"design": pl.String, "cores": pl.Int64, "target": pl.Float64, "best_n": pl.Int64})
    return pl.DataFrame(rows, infer_schema_length=None).sort(["design", "cores", "target"])


def time_tests(ttt: pl.DataFrame, signal: str = "mean", cost: str = "time_s") -> pl.DataFrame:
    """Mann-Whitney U of each N against the reference N (N = P) within each (design, M), on the cost
    to each target (+inf ranked last). Family of Holm's adjustment: one target's tests (every N
    against N = P in every M). Returns ``design, cores, target, family, a, b, n_a, n_b, median_a,
    median_b, p, p_holm, a12, a12_lo, a12_hi, magnitude, note``; ``a`` is N, ``b`` the reference."""
    groups = group_costs(ttt, signal, cost)
    part = ttt.filter(pl.col("signal") == signal)
    rows: list[dict[str, Any]] = []
    for (target,), by_target in groups.group_by(["target"], maintain_order=True):
        block = []
        for g in by_target.filter(pl.col("n_sync") != pl.col("reference_n")).iter_rows(named=True):
            cell = part.filter((pl.col("design") == g["design"]) & (pl.col("cores") == g["cores"]) & (pl.col("target") == target))
            a = cell.filter(pl.col("n_sync") == g["n_sync"])[cost].to_list()
            b = cell.filter(pl.col("n_sync") == g["reference_n"])[cost].to_list()
            res = mann_whitney(a, b)
            block.append({"design": g["design"], "cores": g["cores"], "target": target, "a": g["n_sync"], "b": g["reference_n"],
                          "median_a": g["median"], "median_b": _median(np.asarray(b, dtype=float)), **res})
        family = f"{SIGNAL_TITLES[signal]} to {target:g}, {COST_TITLES[cost]}: each N against N = P within its M ({len(block)} comparisons)"
        for row, adj in zip(block, holm([r["p"] for r in block])):
            row["p_holm"], row["family"] = adj, family
        rows.extend(block)
    cols = ["design", "cores", "target", "family", "a", "b", "n_a", "n_b", "median_a", "median_b", "p", "p_holm", "a12", "a12_lo", "a12_hi", "magnitude", "note"]
    if not rows:
        return pl.DataFrame(schema={c: pl.String for c in cols})
    return pl.DataFrame(rows, infer_schema_length=None).select(cols)
