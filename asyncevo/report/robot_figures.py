"""Figures of robots: the top robots' trajectories drawn in the arena, a 3D gallery of the best bodies."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
import polars as pl

from asyncevo.body.encoding import plan_from_json
from asyncevo.body.figure import KIND_COLOURS, body_figure
from asyncevo.report import metrics
from asyncevo.report.figures import ReportFigure, base_layout, compact_mesh, empty_figure, f32, sequential
from asyncevo.task import Arena

GALLERY_SIZE = 6
GALLERY_SPACING = 0.4  # metres between neighbouring bodies of a row in the gallery
GALLERY_ROW_SPACING = 0.55  # metres between rows


def arena_shapes(arena: Arena) -> list[dict]:
    """Layout shapes of the arena: floor tiles (inaccessible ones shaded), obstacles, walls."""
    h, t, ts = arena.half, arena.wall_thickness, arena.tile_size
    shapes: list[dict] = []
    blocked = arena.inaccessible_tiles()
    for ix in range(arena.tiles):
        for iy in range(arena.tiles):
            if blocked[ix, iy]:
                x0, y0 = -h + ix * ts, -h + iy * ts
                shapes.append(dict(type="rect", x0=x0, x1=x0 + ts, y0=y0, y1=y0 + ts, line=dict(width=0), fillcolor="rgba(0,0,0,0.06)", layer="below"))
    for k in range(1, arena.tiles):
        v = -h + k * ts
        shapes.append(dict(type="line", x0=v, x1=v, y0=-h, y1=h, line=dict(color="#d8d8d8", width=1), layer="below"))
        shapes.append(dict(type="line", x0=-h, x1=h, y0=v, y1=v, line=dict(color="#d8d8d8", width=1), layer="below"))
    for ob in arena.obstacles:
        shapes.append(dict(type="rect", x0=ob.x[0], x1=ob.x[1], y0=ob.y[0], y1=ob.y[1], line=dict(color="#555", width=1), fillcolor="#9a9a9a", layer="below"))
    shapes.append(dict(type="rect", x0=-h - t, x1=h + t, y0=-h - t, y1=h + t, line=dict(color="#333", width=3), fillcolor="rgba(0,0,0,0)", layer="below"))
    shapes.append(dict(type="rect", x0=-h, x1=h, y0=-h, y1=h, line=dict(color="#333", width=1), fillcolor="rgba(0,0,0,0)", layer="below"))
    return shapes


def trajectories_figure(robots: pl.DataFrame, trajectories: pl.DataFrame, arena: Arena | None, k: int = metrics.TOP_K) -> ReportFigure:
    """The best controller's trajectory of each of the run's top ``k`` robots, over the arena."""
    top = metrics.top_robots(robots, k)
    ids, arr = metrics.trajectory_array(trajectories, top["robot_id"].to_list())
    title = f"Trajectories of the top {k} robots in the arena"
    if not ids:
        return empty_figure("trajectories", title, "no trajectory recorded for the top robots", "x (m)", "y (m)")
    fitness = dict(zip(top["robot_id"].to_list(), top["fitness"].to_list()))
    colours = sequential(len(ids))
    fig = go.Figure()
    ends_x, ends_y, ends_text = [], [], []
    for rank, (rid, path) in enumerate(zip(ids, arr), start=1):
        fig.add_trace(go.Scatter(
            x=f32(path[:, 0]), y=f32(path[:, 1]), mode="lines", line=dict(color=colours[rank - 1], width=2), opacity=0.85,
            name=f"#{rank} robot {rid} ({fitness[rid]:.3f})", legendgroup=str(rid),
            hovertemplate=f"#{rank} robot {rid}, fitness {fitness[rid]:.3f}<br>" + "(%{x:.3f}, %{y:.3f}) m<extra></extra>",
        ))
        ends_x.append(path[-1, 0])
        ends_y.append(path[-1, 1])
        ends_text.append(f"end of #{rank} robot {rid}")
    fig.add_trace(go.Scatter(x=ends_x, y=ends_y, mode="markers", marker=dict(size=7, color=colours, line=dict(color="black", width=1)),
                             text=ends_text, hoverinfo="text", name="end points"))
    subtitle = "fittest robots that entered the parents' pool, each with its best controller; grey: obstacles"
    if len(ids) < top.height:
        subtitle += f"; {top.height - len(ids)} of the {top.height} have no recorded trajectory"
    lim = float(np.nanmax(np.abs(arr))) + 0.05
    if arena is not None:
        fig.add_trace(go.Scatter(x=[arena.start_xy[0]], y=[arena.start_xy[1]], mode="markers", marker=dict(symbol="star", size=14, color="gold", line=dict(color="black", width=1)),
                                 name="start", hovertemplate="start (%{x}, %{y}) m<extra></extra>"))
        lim = max(lim, arena.half + arena.wall_thickness + 0.05)
        subtitle = f"arena {arena.name} ({arena.size:g} m, {arena.tiles} x {arena.tiles} tiles); " + subtitle
    else:
        subtitle = "arena not found; " + subtitle
    base_layout(fig, title, subtitle, shapes=arena_shapes(arena) if arena is not None else [],
                xaxis=dict(title=dict(text="x (m)"), range=[-lim, lim], constrain="domain", showgrid=False),
                yaxis=dict(title=dict(text="y (m)"), range=[-lim, lim], scaleanchor="x", scaleratio=1, showgrid=False),
                legend=dict(font=dict(size=11), itemclick="toggle"))
    return ReportFigure("trajectories", fig, f"Paths (x, y) of the chassis centre during the best evaluation of each of the run's {len(ids)} fittest robots, darker = fitter, over the arena's tiles and obstacles.", height=720)


def best_distinct(robots: pl.DataFrame, n: int) -> pl.DataFrame:
    """The ``n`` fittest robots that entered the pool, one per distinct genome."""
    ranked = metrics.top_robots(robots, robots.height)
    return ranked.unique(subset=["genome"], keep="first", maintain_order=True).head(n)


def gallery_figure(robots: pl.DataFrame, n: int = GALLERY_SIZE, title: str = "3D gallery of the best bodies", labels: list[str] | None = None,
                   cppn_sums: str = "ordered") -> ReportFigure:
    """The fittest distinct bodies side by side in one 3D scene (one WebGL context), each drawn with
    the body figure's traces and labelled; ``labels`` given: ``robots`` are the bodies to show. Each is
    decoded with its run's ``evolution.cppn_sums``: the ``cppn_sums`` column where ``robots`` has one
    (bodies of several runs), else ``cppn_sums``."""
    best = best_distinct(robots, n) if labels is None else robots
    if best.height == 0:
        return empty_figure("gallery", title, "no robot entered the parents' pool", "x (m)", "y (m)")
    names = labels or [f"robot {rid}: {fit:.3f}" for rid, fit in best.select("robot_id", "fitness").iter_rows()]
    cols = min(3, best.height)
    rows = int(np.ceil(best.height / cols))
    fig = go.Figure()
    label_x, label_y, label_z = [], [], []
    sums = best["cppn_sums"].to_list() if "cppn_sums" in best.columns else [cppn_sums] * best.height
    for i, genome in enumerate(best["genome"].to_list()):
        plan = plan_from_json(genome, cppn_sums=sums[i])  # the JSON's format names its body encoding (runs of a study may differ)
        body = body_figure(plan, names[i])
        r, c = divmod(i, cols)
        dx, dy = c * GALLERY_SPACING, -r * GALLERY_ROW_SPACING
        for trace in body.data:
            trace.showlegend = False
            trace.legendgroup = None
            trace.x = f32(np.asarray(trace.x, dtype=float) + dx)
            trace.y = f32(np.asarray(trace.y, dtype=float) + dy)
            trace.z = f32(np.asarray(trace.z, dtype=float))
            if trace.type == "mesh3d":
                compact_mesh(trace)
            fig.add_trace(trace)
        label_x.append(dx)
        label_y.append(dy)
        label_z.append(0.21)  # above the body
    fig.add_trace(go.Scatter3d(x=label_x, y=label_y, z=label_z, mode="text", text=names, textfont=dict(size=12, color="#111"), hoverinfo="text", showlegend=False))
    for kind, colour in [("chassis", "#8da0cb"), ("head", "#7f7f7f"), *KIND_COLOURS.items()]:
        fig.add_trace(go.Scatter3d(x=[None], y=[None], z=[None], mode="markers", marker=dict(size=8, color=colour), name=kind, showlegend=True, hoverinfo="skip"))
    axis = dict(showbackground=True, backgroundcolor="#f4f4f4", gridcolor="#d8d8d8", tickfont=dict(size=13), nticks=5)
    titled = lambda text: dict(text=text, font=dict(size=14))  # noqa: E731
    half = GALLERY_SPACING / 2
    x_span, y_span = cols * GALLERY_SPACING, (rows - 1) * GALLERY_ROW_SPACING + GALLERY_SPACING
    base_layout(fig, title, "bodies in rows of three, fittest first; drag to rotate, scroll to zoom",
                scene=dict(xaxis=dict(title=titled("x (m)"), range=[-half, (cols - 1) * GALLERY_SPACING + half], **axis),
                           yaxis=dict(title=titled("y (m)"), range=[-(rows - 1) * GALLERY_ROW_SPACING - half, half], **axis),
                           zaxis=dict(title=titled("z (m)"), range=[-0.12, 0.24], **{**axis, "nticks": 3}),
                           aspectmode="manual", aspectratio=dict(x=1.0, y=y_span / x_span, z=0.36 / x_span),
                           camera=dict(eye=dict(x=0.05, y=-0.45 - 0.22 * rows, z=0.38 + 0.22 * rows), up=dict(x=0, y=0, z=1))),
                legend=dict(orientation="h", y=0.0, x=0.5, xanchor="center", traceorder="normal"), margin=dict(l=0, r=0, t=80, b=10))
    caption = ("The decoded bodies (voxel chassis in blue, head grey, wheels red, sensors green, legs purple, casters orange; metres) "
               "of the fittest distinct robots, each labelled with its learned performance.")
    return ReportFigure("gallery", fig, caption, height=300 * rows + 160)
