"""The report of several runs or a sweep: variants side by side, statistics, N x M heatmaps."""

from __future__ import annotations

import math
from html import escape as html_escape
from dataclasses import dataclass
from typing import Any

import numpy as np
import polars as pl

from asyncevo.report import metrics, statistics
from asyncevo.report.compare_figures import END_METRICS, boxes_figure, curves_figure, fitness_time_per_n_figure, heatmap_figure
from asyncevo.report.figures import FITNESS_AXIS, MORPH_AXIS, ROBOTS_AXIS, ReportFigure, time_unit, variant_colours
from asyncevo.report.html import Html, Section, table_html
from asyncevo.report.inputs import Run, SweepInput
from asyncevo.report.robot_figures import gallery_figure
from asyncevo.sweep import time_to_levels

DEFAULT_LEVELS = (0.1, 0.2, 0.3)
ALL_PAIRS_MAX = 6  # more variants than this: each is tested against the first (the baseline) only


@dataclass
class Collected:
    """What the comparison needs of every run: a row of numbers, the pool curves, its best robot."""

    per_run: pl.DataFrame
    curves: pl.DataFrame
    best: pl.DataFrame
    levels: list[float]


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


def run_row(run: Run, levels: list[float]) -> tuple[dict[str, Any], pl.DataFrame, dict[str, Any] | None]:
    """One run's numbers, pool curve and best robot (its tables are dropped afterwards)."""
    robots, pool, ev, unf, traj = (run.table(t) for t in ("robots", "pool", "evaluations", "unfinished", "trajectories"))
    robots = metrics.with_morph_value(robots, run.config.evolution)
    stats = metrics.pool_stats(pool, robots)
    row: dict[str, Any] = {"run": run.name, "variant": run.label, "seed": run.seed, "n_sync": run.n_sync, "cores": run.cores}
    row["final_fitness"] = float(stats["mean_fitness"][-1]) if stats.height else math.nan
    row["final_morph_variance"] = float(stats["morph_variance"][-1]) if stats.height else math.nan
    row.update(metrics.top_summary(robots, traj))
    row["robots"] = metrics.entered(robots).height
    row["evaluations"] = ev.height
    row["makespan_s"] = metrics.makespan(ev)
    row["mean_utilisation"] = metrics.mean_utilisation(ev, unf, run.cores)
    row["wait_mean_s"] = metrics.waiting_summary(ev)["wait_mean_s"]
    row["bias_ratio"] = metrics.evaluation_time_bias(robots, pool)["bias_ratio"]
    for key, value in time_to_levels(robots, levels).items():
        row[key] = math.nan if value is None else float(value)
    curve = stats.select("update", "time", "robots_entered", "mean_fitness", "morph_variance").with_columns(
        pl.lit(run.name).alias("run"), pl.lit(run.label).alias("variant"))
    top = metrics.top_robots(robots, 1)
    best = {"variant": run.label, "run": run.name, "robot_id": top["robot_id"][0], "fitness": top["fitness"][0], "genome": top["genome"][0]} if top.height else None
    run.drop_tables()
    return row, curve, best


def collect(runs: list[Run], sweep: SweepInput | None = None) -> Collected:
    levels = levels_of(sweep)
    rows, curves, best = [], [], []
    for run in runs:
        row, curve, b = run_row(run, levels)
        rows.append(row)
        curves.append(curve)
        if b is not None:
            best.append(b)
    per_run = pl.DataFrame(rows, infer_schema_length=None)
    curve_frame = pl.concat(curves) if curves else pl.DataFrame()
    best_frame = pl.DataFrame(best) if best else pl.DataFrame(schema={"variant": pl.String, "run": pl.String, "robot_id": pl.Int64, "fitness": pl.Float64, "genome": pl.String})
    return Collected(per_run, curve_frame, best_frame, levels)


def heatmap_level(per_run: pl.DataFrame, levels: list[float]) -> float | None:
    """The highest fitness level that at least half of the runs reached (else the lowest level)."""
    reached = [lv for lv in levels if f"t_to_{lv:g}" in per_run.columns and per_run[f"t_to_{lv:g}"].is_not_nan().sum() * 2 >= per_run.height]
    if reached:
        return max(reached)
    return min(levels) if levels else None


def tests_section(per_run: pl.DataFrame, variants: list[str]) -> Section:
    baseline = variants[0] if len(variants) > ALL_PAIRS_MAX else None
    tests = statistics.pairwise_tests(per_run, list(END_METRICS), baseline=baseline, order=variants)
    rows, classes = [], []
    for r in tests.iter_rows(named=True):
        rows.append([END_METRICS[r["metric"]].split(" (")[0], r["a"], r["b"], r["n_a"], r["n_b"], r["median_a"], r["median_b"], r["u"], r["p"], r["p_holm"],
                     r["a12"], r["rank_biserial"], r["magnitude"]])
        classes.append("significant" if r["p_holm"] == r["p_holm"] and r["p_holm"] < 0.05 else "")
    cols = ["metric", "variant A", "variant B", "runs A", "runs B", "median A", "median B", "U (of A)", "p", "p (Holm)", "A12", "rank-biserial", "effect"]
    scope = "every pair of variants" if baseline is None else f"every variant against the first, {baseline} ({len(variants)} variants)"
    intro = (f"Two-sided Mann-Whitney U tests (scipy) between {scope}, on the runs' end-point values. "
             "A12 (Vargha-Delaney) is the probability that a run of A beats one of B (0.5: no difference); rank-biserial = 2 A12 - 1; "
             "effect sizes by Vargha-Delaney thresholds (|A12 - 0.5| < 0.06 negligible, < 0.14 small, < 0.21 medium, else large). "
             "p-values are Holm-adjusted within each metric; rows with adjusted p < 0.05 are highlighted.")
    if tests.height == 0:
        return Section("tests", "Statistical tests", [Html('<p class="note">Only one variant: nothing to compare.</p>')], intro=intro)
    return Section("tests", "Statistical tests", [Html(table_html(cols, rows, text_columns=3, row_classes=classes))], intro=intro)


def runs_table(per_run: pl.DataFrame, levels: list[float]) -> str:
    level_cols = [f"t_to_{lv:g}" for lv in levels]
    cols = ["run", "variant", "seed", "n_sync", "cores", "robots", "evaluations", "final_fitness", "top_fitness", "top_morph_variance",
            "top_behaviour_variance", "makespan_s", "mean_utilisation", "wait_mean_s", "bias_ratio", *level_cols]
    heads = ["run", "variant", "seed", "N", "M", "robots", "evaluations", "final pool fitness", f"top-{metrics.TOP_K} fitness", f"top-{metrics.TOP_K} morph var.",
             f"top-{metrics.TOP_K} behav. var. (m)", "makespan (virtual s)", "utilisation", "mean wait (virtual s)", "bias ratio",
             *[f"time to {lv:g} (virtual s)" for lv in levels]]
    rows = [[(math.inf if c in level_cols and isinstance(r[c], float) and math.isnan(r[c]) else r[c]) for c in cols] for r in per_run.iter_rows(named=True)]
    return table_html(heads, rows, text_columns=2)


def variant_table(per_run: pl.DataFrame, variants: list[str], levels: list[float]) -> pl.DataFrame:
    """Per variant: number of runs, median and inter-quartile range of every end-point metric, mean
    utilisation, and the median virtual time to each fitness level (inf: half the runs or more never
    reached it)."""
    rows = []
    for v in variants:
        part = per_run.filter(pl.col("variant") == v)
        row: dict[str, Any] = {"variant": v, "runs": part.height}
        for col in (*END_METRICS, "final_morph_variance", "mean_utilisation", "bias_ratio", "makespan_s"):
            vals = part[col].drop_nans().drop_nulls().to_numpy() if col in part.columns else []
            row[f"{col}_median"] = float(np.median(vals)) if len(vals) else math.nan
            row[f"{col}_q25"] = float(np.quantile(vals, 0.25)) if len(vals) else math.nan
            row[f"{col}_q75"] = float(np.quantile(vals, 0.75)) if len(vals) else math.nan
        for lv in levels:
            key = f"t_to_{lv:g}"
            row[f"{key}_median"] = statistics.median_with_unreached(part[key].to_list()) if key in part.columns else math.nan
        rows.append(row)
    return pl.DataFrame(rows)


def variant_table_html(table: pl.DataFrame, levels: list[float]) -> str:
    def iqr(row: dict[str, Any], col: str, scale: float = 1.0) -> str:
        med, lo, hi = (row[f"{col}_{k}"] * scale for k in ("median", "q25", "q75"))
        return "&ndash;" if med != med else f"{med:.3g} [{lo:.3g}, {hi:.3g}]"

    heads = ["variant", "runs", *[END_METRICS[c].split(" (")[0] for c in END_METRICS], "utilisation (%)", "bias ratio",
             *[f"median time to {lv:g} (virtual s)" for lv in levels]]
    body = []
    for row in table.iter_rows(named=True):
        cells = [html_escape(str(row["variant"])), str(row["runs"]), *[iqr(row, c) for c in END_METRICS], iqr(row, "mean_utilisation", 100.0), iqr(row, "bias_ratio")]
        for lv in levels:
            t = row[f"t_to_{lv:g}_median"]
            cells.append("not reached" if math.isinf(t) else "&ndash;" if t != t else f"{t:.4g}")
        body.append("<tr>" + "".join(f'<td class="{"text" if i == 0 else ""}">{c}</td>' for i, c in enumerate(cells)) + "</tr>")
    head = "".join(f'<th class="{"text" if i == 0 else ""}">{html_escape(h)}</th>' for i, h in enumerate(heads))
    return f'<div class="scroll"><table class="data" id="variant-table"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table></div>'


def compare_sections(runs: list[Run], variants: list[str], sweep: SweepInput | None = None, data: Collected | None = None) -> list[Section]:
    """Every section of a report on several runs (variants = groups of runs) or a sweep; ``data``:
    what :func:`collect` gathered, when the caller has it already."""
    data = data if data is not None else collect(runs, sweep)
    per_run, curves = data.per_run, data.curves
    colours = variant_colours(variants)
    span = float(per_run["makespan_s"].max() or 0.0)
    unit = time_unit(span)
    sections: list[Section] = []
    evolution: list[ReportFigure | Html] = [
        curves_figure("variant-fitness", curves, "robots_entered", "mean_fitness", variants, colours, "Parents' pool fitness over robots, per variant",
                      ROBOTS_AXIS, "pool mean " + FITNESS_AXIS, "Median over each variant's replicates of the pool's mean fitness after each update, against the robots that had entered the pool, with the inter-quartile range shaded.", integer=True),
        curves_figure("variant-fitness-time", curves.with_columns(pl.col("time")), "time", "mean_fitness", variants, colours, "Parents' pool fitness over virtual time, per variant",
                      unit.axis("virtual wall-clock time of the cluster"), "pool mean " + FITNESS_AXIS, "Median over each variant's replicates of the pool's mean fitness against the cluster's virtual time, with the inter-quartile range shaded.", unit=unit),
        curves_figure("variant-morph", curves, "robots_entered", "morph_variance", variants, colours, "Morphological variance of the parents' pool, per variant",
                      ROBOTS_AXIS, MORPH_AXIS, "Median over each variant's replicates of the pool's morphological variance after each update, with the inter-quartile range shaded.", integer=True),
    ]
    sections.append(Section("evolution", "Evolution per variant", evolution,
                            intro=f"{len(runs)} runs in {len(variants)} variant{'s' if len(variants) != 1 else ''}: " + ", ".join(
                                f"{v} ({per_run.filter(pl.col('variant') == v).height})" for v in variants) + "."))
    sections.append(Section("endpoints", "End points", [Html(variant_table_html(variant_table(per_run, variants, data.levels), data.levels)),
                                                        boxes_figure(per_run, variants, colours)],
                            intro="Per variant, the median and inter-quartile range over its runs of each end-point metric."))
    sections.append(tests_section(per_run, variants))
    if per_run["n_sync"].n_unique() >= 2 and per_run["cores"].n_unique() >= 2:
        level = heatmap_level(per_run, data.levels)
        grid_items: list[ReportFigure | Html] = [
            heatmap_figure("heat-fitness", per_run, "final_fitness", "Final pool fitness over N x M", "fitness", "Median final mean fitness of the parents' pool for each synchrony N and core count M."),
        ]
        if level is not None:
            grid_items.append(heatmap_figure("heat-time", per_run, f"t_to_{level:g}", f"Virtual time to a robot of fitness {level:g} over N x M", unit.name,
                                             f"Median virtual time until a robot of fitness at least {level:g} entered the parents' pool, brighter = sooner ('not reached' when half the runs or more never got there).",
                                             reducer="unreached", scale=1.0 / unit.scale, reverse=True))
        grid_items.append(heatmap_figure("heat-util", per_run, "mean_utilisation", "Mean core utilisation over N x M", "busy (%)",
                                         "Median share of core time spent evaluating, for each synchrony N and core count M.", scale=100.0, fmt=".1f"))
        grid_items.append(fitness_time_per_n_figure(curves, per_run, unit))
        sections.append(Section("grid", "Synchrony N x cores M", grid_items,
                                intro="Where the runs vary the synchrony knob N and the core count M, the study's grid: other settings pooled within each cell."))
    elif per_run["n_sync"].n_unique() >= 2:
        sections.append(Section("grid", "Synchrony N", [fitness_time_per_n_figure(curves, per_run, unit)]))
    if data.best.height:
        best = data.best.sort("fitness", descending=True).unique(subset=["variant"], keep="first", maintain_order=True)
        best = best.with_columns(pl.col("variant").cast(pl.Enum(variants)).alias("_order")).sort("_order").drop("_order").head(6)
        labels = [f"{v}: {f:.3f}" for v, f in best.select("variant", "fitness").iter_rows()]
        gallery = gallery_figure(best, title="3D gallery: the best body of each variant", labels=labels)
        gallery.caption = "The decoded body of the fittest robot of each variant (first six variants), labelled with its variant and fitness."
        sections.append(Section("bodies", "Best bodies", [gallery]))
    sections.append(Section("runs", "Runs", [Html(runs_table(per_run, data.levels))]))
    return sections
