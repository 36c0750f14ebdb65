"""Figures comparing variants (several runs, or a sweep): curves with replicate bands, box plots of the
end-point metrics, heatmaps over N x M, fitness against virtual time per N."""

from __future__ import annotations

import math

import numpy as np
import plotly.graph_objects as go
import polars as pl
from plotly.subplots import make_subplots

from asyncevo.report import metrics, statistics
from asyncevo.report.figures import (
    BOTTOM_LEGEND,
    ReportFigure,
    TimeUnit,
    band_polygon,
    base_layout,
    empty_figure,
    f32,
    hex_rgba,
    sequential,
)

# end-point metrics of a run shown in box plots and tested between variants: column -> axis title
END_METRICS = {
    "final_fitness": "final pool mean fitness (fraction of tiles)",
    "top_fitness": f"top-{metrics.TOP_K} mean fitness (fraction of tiles)",
    "top_morph_variance": f"top-{metrics.TOP_K} morphological variance (summed features, variance)",
    "top_behaviour_variance": f"top-{metrics.TOP_K} behavioural variance (m)",
}


def curves_figure(key: str, curves: pl.DataFrame, x: str, y: str, variants: list[str], colours: dict[str, str], title: str,
                  xaxis: str, yaxis: str, caption: str, integer: bool = False, unit: TimeUnit | None = None) -> ReportFigure:
    """Median over each variant's replicates of a step curve, with the inter-quartile range shaded."""
    bands = statistics.replicate_bands(curves.select("variant", "run", x, y).drop_nulls(), x, y, integer=integer, at_updates=integer)
    if bands.height == 0:
        return empty_figure(key, title, "no pool update in these runs", xaxis, yaxis)
    fig = go.Figure()
    for v in variants:
        b = bands.filter(pl.col("variant") == v)
        if b.height == 0:
            continue
        xs = b[x].to_numpy()
        xs = unit(xs) if unit is not None else xs
        colour = colours[v]
        bx, by = band_polygon(xs, b["q25"].to_numpy(), b["q75"].to_numpy())
        fig.add_trace(go.Scatter(x=f32(bx), y=f32(by), fill="toself", fillcolor=hex_rgba(colour, 0.18), line=dict(width=0), mode="lines",
                                 hoverinfo="skip", legendgroup=v, showlegend=False, name=v))
        fig.add_trace(go.Scatter(x=f32(xs), y=f32(b["median"].to_numpy()), mode="lines+markers", line=dict(color=colour, width=2, shape="hv"), name=v, legendgroup=v,
                                 marker=dict(size=5 if b.height < 150 else 3, color=colour),
                                 customdata=np.column_stack([b["q25"].to_numpy(), b["q75"].to_numpy(), b["n"].to_numpy()]).astype(np.float32),
                                 hovertemplate=f"{v}<br>" + "%{x:.4g}: median %{y:.4f}<br>IQR %{customdata[0]:.4f} - %{customdata[1]:.4f} over %{customdata[2]:.0f} runs<extra></extra>"))
    n_runs = curves["run"].n_unique()
    base_layout(fig, title, f"median over replicate runs, inter-quartile range shaded ({n_runs} runs)", xaxis_title=xaxis, yaxis_title=yaxis,
                legend=BOTTOM_LEGEND, margin=dict(b=110, l=80))
    fig.update_yaxes(automargin=True)
    return ReportFigure(key, fig, caption, height=520)


def boxes_figure(per_run: pl.DataFrame, variants: list[str], colours: dict[str, str]) -> ReportFigure:
    """Box plots of the end-point metrics per variant, every run drawn as a point."""
    cols = [c for c in END_METRICS if c in per_run.columns]
    fig = make_subplots(rows=1, cols=len(cols), horizontal_spacing=0.07, subplot_titles=[END_METRICS[c].split(" (")[0] for c in cols])
    for j, col in enumerate(cols, start=1):
        for v in variants:
            part = per_run.filter(pl.col("variant") == v)
            fig.add_trace(go.Box(y=part[col].to_numpy(), name=v, marker=dict(color=colours[v], size=5), line=dict(color=colours[v]),
                                 boxpoints="all", jitter=0.4, pointpos=0, legendgroup=v, showlegend=(j == 1),
                                 text=part["run"].to_list(), hovertemplate="%{text}<br>%{y:.4f}<extra>" + v + "</extra>"), 1, j)
        fig.update_yaxes(title_text=END_METRICS[col], title_font=dict(size=11), row=1, col=j)
        fig.update_xaxes(title_text="variant", showticklabels=len(variants) <= 6, tickangle=-30, row=1, col=j)
    base_layout(fig, "End-point metrics per variant", f"each point is one run; top {metrics.TOP_K}: the run's fittest robots", legend=BOTTOM_LEGEND,
                margin=dict(b=110, t=100), boxmode="overlay")
    return ReportFigure("boxes", fig, f"Distribution over replicate runs of the final pool fitness and of the top-{metrics.TOP_K} robots' mean fitness, morphological and behavioural variance.", height=560)


def _grid_values(per_run: pl.DataFrame, col: str) -> list:
    return sorted(set(per_run[col].to_list()))


def heatmap_figure(key: str, per_run: pl.DataFrame, metric: str, title: str, colour_title: str, caption: str,
                   reducer: str = "median", scale: float = 1.0, fmt: str = ".3g", colorscale: str = "Viridis", reverse: bool = False) -> ReportFigure:
    """One cell per (N, M): the median over the runs there of ``metric`` (times to a level: a run that
    never reached it counts as infinite; such a median is shown as "not reached")."""
    ns, ms = _grid_values(per_run, "n_sync"), _grid_values(per_run, "cores")
    z = np.full((len(ns), len(ms)), np.nan)
    text = [["" for _ in ms] for _ in ns]
    for i, n in enumerate(ns):
        for j, m in enumerate(ms):
            vals = per_run.filter((pl.col("n_sync") == n) & (pl.col("cores") == m))[metric].to_list()
            if not vals:
                text[i][j] = "no run"
                continue
            value = statistics.median_with_unreached(vals) if reducer == "unreached" else float(np.nanmedian(np.array([math.nan if v is None else v for v in vals], dtype=float)))
            if math.isinf(value):
                text[i][j] = f"not reached<br>({len(vals)} runs)"
            elif not math.isnan(value):
                z[i, j] = value * scale
                text[i][j] = f"{value * scale:{fmt}}<br>({len(vals)} runs)"
    fig = go.Figure(go.Heatmap(
        z=z, x=[str(m) for m in ms], y=[str(n) for n in ns], text=text, texttemplate="%{text}", colorscale=colorscale, reversescale=reverse,
        colorbar=dict(title=dict(text=colour_title, side="right")), hovertemplate="N = %{y}, M = %{x}<br>%{text}<extra></extra>", xgap=2, ygap=2,
    ))
    base_layout(fig, title, "median over the replicate runs of each cell", xaxis=dict(title=dict(text="M, virtual cores (cores)"), type="category"),
                yaxis=dict(title=dict(text="N, robots per pool update (robots)"), type="category"))
    return ReportFigure(key, fig, caption, height=460)


def fitness_time_per_n_figure(curves: pl.DataFrame, per_run: pl.DataFrame, unit: TimeUnit) -> ReportFigure:
    """Pool fitness against virtual wall-clock time, one line per N, one panel per M."""
    title = "Pool fitness against virtual wall-clock time, per N"
    data = curves.join(per_run.select("run", "n_sync", "cores"), on="run")
    if data.height == 0:
        return empty_figure("fitness-time-per-n", title, "no pool update in these runs", unit.axis(), "pool mean fitness (fraction of tiles)")
    ms, ns = _grid_values(per_run, "cores"), _grid_values(per_run, "n_sync")
    colours = dict(zip(ns, sequential(len(ns))))
    fig = make_subplots(rows=1, cols=len(ms), shared_yaxes=True, horizontal_spacing=0.03, subplot_titles=[f"M = {m} cores" for m in ms])
    for j, m in enumerate(ms, start=1):
        for n in ns:
            part = data.filter((pl.col("cores") == m) & (pl.col("n_sync") == n)).with_columns(pl.lit(str(n)).alias("variant"))
            if part.height == 0:
                continue
            b = statistics.replicate_bands(part.select("variant", "run", "time", "mean_fitness"), "time", "mean_fitness")
            bx, by = band_polygon(unit(b["time"].to_numpy()), b["q25"].to_numpy(), b["q75"].to_numpy())
            fig.add_trace(go.Scatter(x=f32(bx), y=f32(by), fill="toself", fillcolor=hex_rgba(colours[n], 0.15), line=dict(width=0), mode="lines",
                                     hoverinfo="skip", legendgroup=str(n), showlegend=False), 1, j)
            fig.add_trace(go.Scatter(x=f32(unit(b["time"].to_numpy())), y=f32(b["median"].to_numpy()), mode="lines+markers", line=dict(color=colours[n], width=2, shape="hv"),
                                     marker=dict(size=4 if b.height < 150 else 2, color=colours[n]),
                                     name=f"N = {n}", legendgroup=str(n), showlegend=(j == 1),
                                     hovertemplate=f"N = {n}, M = {m}<br>" + "%{x:.4g}: median %{y:.4f}<extra></extra>"), 1, j)
        fig.update_xaxes(title_text=unit.axis(), row=1, col=j)
    fig.update_yaxes(title_text="pool mean fitness (fraction of tiles)", row=1, col=1)
    base_layout(fig, title, "median over replicate runs, inter-quartile range shaded; each panel one core count M", legend=BOTTOM_LEGEND, margin=dict(b=110, t=100))
    return ReportFigure("fitness-time-per-n", fig, f"How fast, in {unit.words} of the cluster's clock, the parents' pool improves for each synchrony N, on each core count M (median and inter-quartile range over replicates).", height=500)
