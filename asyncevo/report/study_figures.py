"""Figures of the study's answer over N x M: time to target against N, the fraction of runs that
reached a target by a cost (ECDF), and the speed-up over N = P as a heatmap scaled within each M.

Every builder takes the frames of :mod:`asyncevo.report.study` (``group_costs`` and ``ttt``)."""

from __future__ import annotations

import math

import numpy as np
import plotly.graph_objects as go
import polars as pl
from plotly.subplots import make_subplots

from asyncevo.report import metrics
from asyncevo.report.figures import BOTTOM_LEGEND, ReportFigure, base_layout, empty_figure, f32, sequential
from asyncevo.report.study import COST_TITLES, SIGNAL_TITLES

MAX_PANELS = 8


def panels_of(frame: pl.DataFrame) -> list[tuple[str, int]]:
    """The (design, M) panels of a frame, in order (at most :data:`MAX_PANELS`)."""
    return sorted(set(frame.select("design", "cores").iter_rows()), key=lambda dm: (dm[0], dm[1]))[:MAX_PANELS]


def _panel_title(design: str, cores: int) -> str:
    return f"{design + ', ' if design else ''}M = {cores} cores"


def _tag(value: float) -> str:
    return "never" if math.isinf(value) else "" if value != value else f"x{value:.2g}"


def ttt_vs_n_figure(groups: pl.DataFrame, signal: str, cost: str) -> ReportFigure:
    """Median cost to each target against N (IQR as error bars), one panel per M, each panel on its
    own y-scale (M changes the absolute times many-fold; the question is N within one M), the speed-up
    over N = P written at each point; a median that is not reached is drawn at its panel's top as an x."""
    key = f"ttt-{signal}-{cost.split('_')[0]}"
    title = f"{COST_TITLES[cost].split(' (')[0].capitalize()} until the {SIGNAL_TITLES[signal]} fitness first reaches the target, against N"
    if groups.height == 0:
        return empty_figure(key, title, "no target to reach (no pool update in these runs)", "N (robots per pool update)", COST_TITLES[cost])
    panels = panels_of(groups)
    targets = sorted(set(groups["target"].to_list()))
    colours = dict(zip(targets, sequential(len(targets))))
    fig = make_subplots(rows=1, cols=len(panels), shared_yaxes=False, horizontal_spacing=0.06, subplot_titles=[_panel_title(*p) for p in panels])
    for j, (design, cores) in enumerate(panels, start=1):
        top = panel_top(groups.filter((pl.col("design") == design) & (pl.col("cores") == cores)))
        for target in targets:
            g = groups.filter((pl.col("design") == design) & (pl.col("cores") == cores) & (pl.col("target") == target)).sort("n_sync")
            med = g["median"].to_numpy()
            shown = np.where(np.isfinite(med), med, top)
            hi = np.where(np.isfinite(g["q75"].to_numpy()), g["q75"].to_numpy(), top) - shown
            lo = shown - np.where(np.isfinite(g["q25"].to_numpy()), g["q25"].to_numpy(), top)
            text = ["not reached" if math.isinf(m) else _tag(sp) for m, sp in zip(med, g["speedup"].to_list())]
            symbols = ["circle" if np.isfinite(m) else "x-thin-open" for m in med]
            custom = np.column_stack([g["n"].to_numpy(), g["censored"].to_numpy(), g["speedup"].fill_nan(None).fill_null(float("nan")).to_numpy()]).astype(float)
            fig.add_trace(go.Scatter(
                x=[str(n) for n in g["n_sync"].to_list()], y=f32(shown), mode="lines+markers+text", text=text, textposition="top center",
                textfont=dict(size=10, color=colours[target]), line=dict(color=colours[target], width=1.5),
                marker=dict(symbol=symbols, size=9, color=colours[target], line=dict(width=2, color=colours[target])),
                error_y=dict(type="data", symmetric=False, array=f32(np.nan_to_num(hi)), arrayminus=f32(np.nan_to_num(lo)), thickness=1.2, width=4),
                name=f"target {target:g}", legendgroup=f"{target:g}", showlegend=(j == 1), customdata=custom,
                hovertemplate=f"M = {cores}, target {target:g}<br>N = %{{x}}: median %{{y:.4g}}<br>%{{customdata[0]:.0f}} runs, %{{customdata[1]:.0f}} censored"
                              "<br>speed-up over N = P: %{customdata[2]:.3g}<extra></extra>"), 1, j)
        fig.update_xaxes(title_text="N (robots per update)", type="category", row=1, col=j)
        fig.update_yaxes(range=[0.0, top * 1.12], rangemode="tozero", row=1, col=j)
    fig.update_yaxes(title_text=COST_TITLES[cost], row=1, col=1)
    base_layout(fig, title, "median and inter-quartile range over replicates, each M on its own y-scale; x: half the runs or more never reached it "
                "(drawn at the top); label: speed-up over N = P",
                legend=BOTTOM_LEGEND, margin=dict(b=110, t=110))
    caption = (f"For each core count M, the median {COST_TITLES[cost]} until the parents' pool {SIGNAL_TITLES[signal].split()[-1]} fitness first reached each target, "
               "against the synchrony N, with the inter-quartile range over replicate runs (each M on its own y-scale: compare N within a panel, "
               "not heights across panels); runs that never reached it count as not reached (censored), "
               "and the label is the speed-up over synchronous N = P in the same M (x2: twice as fast).")
    return ReportFigure(key, fig, caption, height=520)


def panel_top(panel: pl.DataFrame) -> float:
    """The top of one panel's y-scale: the largest finite upper quartile (else median) of its groups
    times 1.1, where censored medians are drawn; 1.0 when nothing in the panel is finite."""
    finite = pl.concat([panel["q75"], panel["median"]]).filter(pl.concat([panel["q75"], panel["median"]]).is_finite())
    return float(finite.max()) * 1.1 if finite.len() else 1.0


def ecdf_figure(ttt: pl.DataFrame, signal: str, cost: str, target: float) -> ReportFigure:
    """Fraction of runs whose pool reached ``target`` by each cost, one line per N, one panel per M."""
    key = f"ecdf-{signal}-{cost.split('_')[0]}-{target:g}"
    title = f"Fraction of runs whose {SIGNAL_TITLES[signal]} fitness reached {target:g}, against {COST_TITLES[cost].split(' (')[0]}"
    part = ttt.filter((pl.col("signal") == signal) & (pl.col("target") == target))
    if part.height == 0:
        return empty_figure(key, title, "no run in these groups", COST_TITLES[cost], "runs that reached it (fraction)")
    panels = panels_of(part)
    ns = sorted(set(part["n_sync"].to_list()))
    colours = dict(zip(ns, sequential(len(ns))))
    end_col = {"time_s": "end_time_s", "cpu_s": "end_cpu_s", "evaluations": "end_evaluations"}[cost]
    span = float(part[end_col].max() or 1.0)
    grid = np.linspace(0.0, span, 300)
    fig = make_subplots(rows=1, cols=len(panels), shared_yaxes=True, horizontal_spacing=0.04, subplot_titles=[_panel_title(*p) for p in panels])
    for j, (design, cores) in enumerate(panels, start=1):
        for n in ns:
            g = part.filter((pl.col("design") == design) & (pl.col("cores") == cores) & (pl.col("n_sync") == n))
            if g.height == 0:
                continue
            frac = metrics.reached_fraction(g[cost].to_list(), grid)
            fig.add_trace(go.Scatter(x=f32(grid), y=f32(frac), mode="lines", line=dict(color=colours[n], width=2, shape="hv"), name=f"N = {n}",
                                     legendgroup=str(n), showlegend=(j == 1),
                                     hovertemplate=f"N = {n}, M = {cores}<br>by %{{x:.4g}}: %{{y:.0%}} of {g.height} runs<extra></extra>"), 1, j)
        fig.update_xaxes(title_text=COST_TITLES[cost], row=1, col=j)
    fig.update_yaxes(title_text="runs that reached it (fraction)", range=[0, 1.05], row=1, col=1)
    base_layout(fig, title, "empirical cumulative distribution over replicates (COCO / IOHprofiler style); a run that never reached the target never counts",
                legend=BOTTOM_LEGEND, margin=dict(b=110, t=110))
    caption = (f"Share of each group's runs whose parents' pool {SIGNAL_TITLES[signal].split()[-1]} fitness had reached {target:g} by a given "
               f"{COST_TITLES[cost]}, one line per synchrony N and one panel per core count M; higher and further left is better.")
    return ReportFigure(key, fig, caption, height=480)


def speedup_heatmap(groups: pl.DataFrame, target: float, cost: str = "time_s") -> ReportFigure:
    """Cells (N, M): the speed-up over N = P of the same M (log colour scale centred on 1), so that
    the effect of N is visible whatever M does to the absolute times."""
    key = f"heat-speedup-{target:g}"
    title = f"Speed-up over N = P in {COST_TITLES[cost].split(' (')[0]} to pool mean {target:g}, over N x M"
    part = groups.filter(pl.col("target") == target)
    if part.height == 0:
        return empty_figure(key, title, "no group", "M, virtual cores", "N")
    ms = sorted(set(part["cores"].to_list()))
    ns = sorted(set(part["n_sync"].to_list()))
    z = np.full((len(ns), len(ms)), np.nan)
    text = [["no run" for _ in ms] for _ in ns]
    for r in part.iter_rows(named=True):
        i, j = ns.index(r["n_sync"]), ms.index(r["cores"])
        s, med = r["speedup"], r["median"]
        if s == s and math.isfinite(s) and s > 0:
            z[i, j] = math.log2(s)
        text[i][j] = f"{_tag(s) or 'n/a'}<br>{'not reached' if math.isinf(med) else f'{med:.3g}'}<br>({r['n']} runs, {r['censored']} cens.)"
    bound = max(1.0, float(np.nanmax(np.abs(z))) if np.isfinite(z).any() else 1.0)
    ticks = [v for v in range(-int(math.ceil(bound)), int(math.ceil(bound)) + 1)]
    fig = go.Figure(go.Heatmap(
        z=z, x=[str(m) for m in ms], y=[str(n) for n in ns], text=text, texttemplate="%{text}", colorscale="RdBu", zmid=0.0, zmin=-bound, zmax=bound,
        colorbar=dict(title=dict(text="speed-up over N = P", side="right"), tickvals=ticks, ticktext=[f"x{2.0 ** t:g}" for t in ticks]),
        hovertemplate="N = %{y}, M = %{x}<br>%{text}<extra></extra>", xgap=2, ygap=2))
    base_layout(fig, title, "each cell against N = P of its own M (blue: faster than synchronous); the second line is the median itself",
                xaxis=dict(title=dict(text="M, virtual cores (cores)"), type="category"), yaxis=dict(title=dict(text="N, robots per pool update (robots)"), type="category"))
    caption = (f"For every synchrony N and core count M, how many times faster than synchronous N = P (same M) the median run's pool mean reached {target:g}; "
               "the colour is scaled within each M by construction, so the effect of N shows whatever M does to the absolute time.")
    return ReportFigure(key, fig, caption, height=480)
