"""The paper's figures, one to one (Le Goff, Buchanan & Hart: synchronous vs asynchronous update,
removal of the oldest vs the worst, goal vs novelty), per variant over its replicate runs:

- pool fitness over robot index, dots at the pool updates, median and IQR: :func:`pool_fitness_robots_figure`
  (the paper's task-performance curves);
- morphological variance of the pool over robot index: :func:`pool_morph_robots_figure`;
- top-20 box plots of task performance, morphological and behavioural variance: :func:`top_boxes_figure`;
- the trajectories grid, top 20 robots x 5 replicates per variant, in the arena: :func:`trajectory_grid_figure`;
- behavioural against morphological variance of each replicate's top 20: :func:`variance_scatter_figure`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import plotly.graph_objects as go
import polars as pl
from plotly.subplots import make_subplots

from asyncevo.report import metrics
from asyncevo.report.compare_figures import curves_figure
from asyncevo.report.figures import (
    BEHAVIOUR_AXIS, BOTTOM_LEGEND, FITNESS_AXIS, MORPH_AXIS, MORPH_DEFINITION, ROBOTS_AXIS, ReportFigure, base_layout, empty_figure, f32,
)

GRID_MAX_VARIANTS = 16  # rows of the trajectories grid
K = metrics.TOP_K


def pool_fitness_robots_figure(curves: pl.DataFrame, variants: list[str], colours: dict[str, str]) -> ReportFigure:
    """Median pool mean fitness (IQR shaded) against robots entered, a dot at every pool update."""
    return curves_figure("variant-fitness", curves, "robots_entered", "mean_fitness", variants, colours, "Parents' pool fitness over robots, per variant",
                         ROBOTS_AXIS, "pool mean " + FITNESS_AXIS,
                         "Median over each variant's replicates of the pool's mean fitness after each update (dots: the robot counts at which its runs updated the pool), "
                         "against the robots that had entered the pool, with the inter-quartile range shaded (the paper's task-performance curves).", integer=True)


def pool_morph_robots_figure(curves: pl.DataFrame, variants: list[str], colours: dict[str, str]) -> ReportFigure:
    """Median morphological variance of the pool (IQR shaded) against robots entered."""
    return curves_figure("variant-morph", curves, "robots_entered", "morph_variance", variants, colours, "Morphological variance of the parents' pool, per variant",
                         ROBOTS_AXIS, MORPH_AXIS,
                         f"Median over each variant's replicates of the pool's morphological variance ({MORPH_DEFINITION}) after each update, with the inter-quartile range shaded "
                         "(the paper's morphological-diversity curves).", integer=True)


def top_boxes_figure(top: pl.DataFrame, per_run: pl.DataFrame, variants: list[str], colours: dict[str, str]) -> ReportFigure:
    """Box plots per variant: the top-20 robots' task performance (every robot of every replicate),
    and each replicate's top-20 morphological and behavioural variance."""
    panels = [("task performance", top, "fitness", FITNESS_AXIS), ("morphological variance", per_run, "top_morph_variance", MORPH_AXIS),
              ("behavioural variance", per_run, "top_behaviour_variance", BEHAVIOUR_AXIS)]
    fig = make_subplots(rows=1, cols=3, horizontal_spacing=0.09, subplot_titles=[f"top {K}: {p[0]}" for p in panels])
    for j, (_, frame, col, axis) in enumerate(panels, start=1):
        for v in variants:
            part = frame.filter(pl.col("variant") == v)
            fig.add_trace(go.Box(y=f32(part[col].to_numpy()), name=v, marker=dict(color=colours[v], size=4), line=dict(color=colours[v]), boxpoints="all",
                                 jitter=0.4, pointpos=0, legendgroup=v, showlegend=(j == 1), hovertemplate="%{y:.4f}<extra>" + v + "</extra>"), 1, j)
        fig.update_yaxes(title_text=axis, title_font=dict(size=12), automargin=True, row=1, col=j)
        fig.update_xaxes(title_text="variant", showticklabels=len(variants) <= 6, tickangle=-30, row=1, col=j)
    base_layout(fig, f"The top {K} robots of each variant", f"task performance: every top-{K} robot of every replicate; variances: one point per replicate",
                legend=BOTTOM_LEGEND, margin=dict(b=110, t=100, l=80))
    caption = (f"Per variant, the learned task performance of each replicate's {K} fittest robots (pooled), and the morphological and behavioural variance "
               f"among each replicate's top {K} (the paper's top-{K} box plots).")
    return ReportFigure("top-boxes", fig, caption, height=560)


def _arena_outline(arena: Any, xref: str, yref: str) -> list[dict]:
    if arena is None:
        return []
    h = arena.half
    shapes = [dict(type="rect", x0=-h, x1=h, y0=-h, y1=h, xref=xref, yref=yref, line=dict(color="#333", width=1.5), fillcolor="rgba(0,0,0,0)", layer="below")]
    for ob in arena.obstacles:
        shapes.append(dict(type="rect", x0=ob.x[0], x1=ob.x[1], y0=ob.y[0], y1=ob.y[1], xref=xref, yref=yref, line=dict(width=0), fillcolor="#9a9a9a", layer="below"))
    return shapes


def trajectory_grid_figure(paths: pl.DataFrame, variants: list[str], colours: dict[str, str], arena: Any) -> ReportFigure:
    """One panel per (variant, replicate): the trajectories of the replicate's top 20 robots, in the arena."""
    title = f"Trajectories of the top {K} robots, per variant and replicate"
    rows = [v for v in variants if paths.filter(pl.col("variant") == v).height][:GRID_MAX_VARIANTS]
    if not rows:
        return empty_figure("trajectory-grid", title, "no trajectory recorded for the top robots", "x (m)", "y (m)")
    runs = {v: list(dict.fromkeys(paths.filter(pl.col("variant") == v)["run"].to_list())) for v in rows}
    cols = max(len(r) for r in runs.values())
    fig = make_subplots(rows=len(rows), cols=cols, horizontal_spacing=0.01, vertical_spacing=0.02, row_titles=rows, column_titles=[f"replicate {c + 1}" for c in range(cols)])
    lim = (arena.half + 0.05) if arena is not None else float(np.nanmax(np.abs(paths.select("x", "y").to_numpy()))) + 0.05
    shapes: list[dict] = []
    for i, v in enumerate(rows, start=1):
        for j, run in enumerate(runs[v], start=1):
            part = paths.filter(pl.col("run") == run).sort(["rank"], maintain_order=True)
            xs, ys = [], []
            for _, one in part.group_by("rank", maintain_order=True):
                xs += [*one["x"].to_list(), None]
                ys += [*one["y"].to_list(), None]
            fig.add_trace(go.Scatter(x=xs, y=ys, mode="lines", line=dict(color=colours[v], width=1), opacity=0.8, showlegend=False, name=run,
                                     hovertemplate=f"{run}<br>(%{{x:.2f}}, %{{y:.2f}}) m<extra></extra>"), i, j)
            k = (i - 1) * cols + j
            ax = "" if k == 1 else str(k)
            shapes += _arena_outline(arena, f"x{ax}", f"y{ax}")
            bare = dict(range=[-lim, lim], showticklabels=False, showgrid=False, showline=False, ticks="", constrain="domain")
            fig.update_xaxes(**bare, row=i, col=j)
            fig.update_yaxes(**bare, scaleanchor=f"x{ax}", scaleratio=1, row=i, col=j)
    fig.update_annotations(font_size=11)
    base_layout(fig, title, "each panel one replicate's fittest robots, best controller each; grey: obstacles" + ("" if arena is not None else "; arena not found"),
                shapes=shapes, margin=dict(l=20, r=120, t=100, b=20))
    caption = (f"The path of each of the {K} fittest robots of the first replicates of every variant during its best evaluation, drawn in the arena "
               "(the paper's trajectories grid: rows are variants, columns replicates).")
    return ReportFigure("trajectory-grid", fig, caption, height=int(max(130, 900 / cols) * len(rows) + 140))


def variance_scatter_figure(per_run: pl.DataFrame, variants: list[str], colours: dict[str, str]) -> ReportFigure:
    """Each replicate's top-20 behavioural against morphological variance, coloured by variant."""
    title = f"Behavioural against morphological variance of each replicate's top {K}"
    data = per_run.filter(pl.col("top_morph_variance").is_not_nan() & pl.col("top_behaviour_variance").is_not_nan())
    if data.height == 0:
        return empty_figure("variance-scatter", title, "no run with two or more top robots", MORPH_AXIS, BEHAVIOUR_AXIS)
    fig = go.Figure()
    for v in variants:
        part = data.filter(pl.col("variant") == v)
        if part.height:
            fig.add_trace(go.Scatter(x=f32(part["top_morph_variance"].to_numpy()), y=f32(part["top_behaviour_variance"].to_numpy()), mode="markers",
                                     marker=dict(size=9, color=colours[v], line=dict(color="#222", width=0.5)), name=v, text=part["run"].to_list(),
                                     hovertemplate="%{text}<br>morph. %{x:.4f}, behav. %{y:.3f} m<extra>" + v + "</extra>"))
    base_layout(fig, title, "one point per replicate run", xaxis_title=MORPH_AXIS, yaxis_title=BEHAVIOUR_AXIS, legend=BOTTOM_LEGEND, margin=dict(b=110, l=80))
    fig.update_yaxes(automargin=True)
    caption = f"Every replicate run as one point: the morphological and the behavioural variance among its {K} fittest robots (the paper's diversity scatter)."
    return ReportFigure("variance-scatter", fig, caption, height=520)
