"""The report of several runs or a sweep: variants side by side, statistics, N x M heatmaps."""

from __future__ import annotations

import math
from html import escape as html_escape
from typing import Any

import numpy as np
import polars as pl

from asyncevo.report import metrics, statistics
from asyncevo.report.answer_section import answer_sections, study_warnings
from asyncevo.report.collect import Collected, collect
from asyncevo.report.compare_figures import END_METRICS, boxes_figure, curves_figure, fitness_time_per_n_figure, heatmap_figure
from asyncevo.report.figures import FITNESS_AXIS, ReportFigure, time_unit, variant_colours
from asyncevo.report.html import Html, Section, table_html
from asyncevo.report.inputs import Run, SweepInput
from asyncevo.report.paper_figures import pool_fitness_robots_figure, pool_morph_robots_figure, top_boxes_figure, trajectory_grid_figure, variance_scatter_figure
from asyncevo.report.robot_figures import gallery_figure

ALL_PAIRS_MAX = 6  # without one-factor pairs, more variants than this: each is tested against the first only


def test_pairs(data: Collected, variants: list[str]) -> tuple[list[tuple[str, str]], str]:
    """The pairs to test and how they were chosen: groups that differ in one factor (N within one M,
    variants of one design); without such pairs, each against the first (or all pairs, few variants)."""
    pairs = statistics.one_factor_pairs(data.factors, order=variants) if len(data.factors) > 1 else []
    if pairs:
        return [(a, b) for a, b, _ in pairs], f"every pair of groups that differ in one setting only ({len(pairs)} pairs)"
    if len(variants) > ALL_PAIRS_MAX:
        return [(variants[0], v) for v in variants[1:]], f"every variant against the first, {variants[0]} ({len(variants)} variants)"
    return [(a, b) for i, a in enumerate(variants) for b in variants[i + 1:]], "every pair of variants"


def tests_section(data: Collected, variants: list[str]) -> Section:
    pairs, scope = test_pairs(data, variants)
    tests = statistics.pairwise_tests(data.per_run, list(END_METRICS), order=variants, pairs=pairs)
    rows, classes = [], []
    for r in tests.iter_rows(named=True):
        untested = bool(r["note"])
        rows.append([END_METRICS[r["metric"]].split(" (")[0], r["a"], r["b"], r["n_a"], r["n_b"], r["median_a"], r["median_b"],
                     r["note"] if untested else r["u"], "" if untested else r["p"], "" if untested else r["p_holm"],
                     r["a12"], f"[{r['a12_lo']:.2f}, {r['a12_hi']:.2f}]" if r["a12_lo"] == r["a12_lo"] else "", r["magnitude"]])
        classes.append("significant" if r["p_holm"] == r["p_holm"] and r["p_holm"] < 0.05 else "")
    cols = ["metric (family)", "group A", "group B", "runs A", "runs B", "median A", "median B", "U (of A)", "p", "p (Holm)", "A12", "A12 95% CI", "effect"]
    intro = (f"Two-sided Mann-Whitney U tests (scipy) between {scope}, on the runs' end-point values; groups that differ in more than one setting "
             f"(for example in N and in M) are not compared. No test is made when a group has fewer than {statistics.MIN_N_TEST} runs: a two-sided "
             "test cannot reach p < 0.05 with so few. A12 (Vargha-Delaney) is the probability that a run of A beats one of B (0.5: no difference), with a "
             f"95% bootstrap interval ({statistics.BOOTSTRAP} resamples, seeded); effect sizes by Vargha-Delaney thresholds (|A12 - 0.5| < 0.06 negligible, "
             "< 0.14 small, < 0.21 medium, else large). Holm's adjustment runs over one family: one metric's tests; rows with adjusted p < 0.05 are highlighted.")
    if tests.height == 0:
        return Section("tests", "Statistical tests", [Html('<p class="note">Only one group: nothing to compare.</p>')], intro=intro)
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


def compare_sections(runs: list[Run], variants: list[str], sweep: SweepInput | None = None, data: Collected | None = None,
                     targets: list[float] | None = None) -> list[Section]:
    """Every section of a report on several runs (variants = groups of runs) or a sweep; ``data``:
    what :func:`collect` gathered, when the caller has it already; ``targets``: fitness targets of the
    time-to-target answer (None: the sweep's, else the default rule of :mod:`.study`)."""
    data = data if data is not None else collect(runs, sweep)
    per_run, curves = data.per_run, data.curves
    colours = variant_colours(variants)
    unit = time_unit(float(per_run["makespan_s"].max() or 0.0))
    sections: list[Section] = []
    warnings = study_warnings(runs)
    if warnings:
        sections.append(Section("warnings", "Design warnings", [Html('<ul class="note">' + "".join(f"<li>{html_escape(w)}</li>" for w in warnings) + "</ul>")],
                                intro="The study's set-up limits what it can show:"))
    sections += answer_sections(data, targets if targets is not None else (sweep.targets if sweep is not None else None))
    sections.append(Section("evolution", "Evolution per variant", [
        pool_fitness_robots_figure(curves, variants, colours),
        curves_figure("variant-fitness-time", curves, "time", "mean_fitness", variants, colours, "Parents' pool fitness over virtual time, per variant",
                      unit.axis("virtual wall-clock time of the cluster"), "pool mean " + FITNESS_AXIS,
                      "Median over each variant's replicates of the pool's mean fitness against the cluster's virtual time, with the inter-quartile range shaded.", unit=unit),
        pool_morph_robots_figure(curves, variants, colours),
    ], intro=f"{len(runs)} runs in {len(variants)} variant{'s' if len(variants) != 1 else ''}: " + ", ".join(
        f"{v} ({per_run.filter(pl.col('variant') == v).height})" for v in variants) + "."))
    sections.append(Section("top", f"Top {metrics.TOP_K} robots per variant", [
        top_boxes_figure(data.top, per_run, variants, colours),
        trajectory_grid_figure(data.paths, variants, colours, data.arena),
        variance_scatter_figure(per_run, variants, colours),
    ], intro=f"What evolution found: each replicate's {metrics.TOP_K} fittest robots, their performance, their diversity of bodies and of behaviours."))
    sections.append(Section("endpoints", "End points", [Html(variant_table_html(variant_table(per_run, variants, data.levels), data.levels)),
                                                        boxes_figure(per_run, variants, colours)],
                            intro="Per variant, the median and inter-quartile range over its runs of each end-point metric."))
    sections.append(tests_section(data, variants))
    sections += grid_sections(per_run, curves, unit)
    if data.best.height:
        best = data.best.sort("fitness", descending=True).unique(subset=["variant"], keep="first", maintain_order=True)
        best = best.with_columns(pl.col("variant").cast(pl.Enum(variants)).alias("_order")).sort("_order").drop("_order").head(6)
        labels = [f"{v}: {f:.3f}" for v, f in best.select("variant", "fitness").iter_rows()]
        gallery = gallery_figure(best, title="3D gallery: the best body of each variant", labels=labels)
        gallery.caption = "The decoded body of the fittest robot of each variant (first six variants), labelled with its variant and fitness."
        sections.append(Section("bodies", "Best bodies", [gallery]))
    sections.append(Section("runs", "Runs", [Html(runs_table(per_run, data.levels))]))
    return sections


def grid_sections(per_run: pl.DataFrame, curves: pl.DataFrame, unit) -> list[Section]:
    """The N x M heatmaps of end points and fitness over time per N (where N and M vary)."""
    if per_run["n_sync"].n_unique() >= 2 and per_run["cores"].n_unique() >= 2:
        items: list[ReportFigure | Html] = [
            heatmap_figure("heat-fitness", per_run, "final_fitness", "Final pool fitness over N x M", "fitness", "Median final mean fitness of the parents' pool for each synchrony N and core count M."),
            heatmap_figure("heat-util", per_run, "mean_utilisation", "Mean core utilisation over N x M", "busy (%)",
                           "Median share of core time spent evaluating, for each synchrony N and core count M.", scale=100.0, fmt=".1f"),
            fitness_time_per_n_figure(curves, per_run, unit),
        ]
        return [Section("grid", "Synchrony N x cores M", items,
                        intro="Where the runs vary the synchrony knob N and the core count M: end points per cell (other settings pooled within each cell).")]
    if per_run["n_sync"].n_unique() >= 2:
        return [Section("grid", "Synchrony N", [fitness_time_per_n_figure(curves, per_run, unit)])]
    return []
