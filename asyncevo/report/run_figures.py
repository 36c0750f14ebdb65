"""Figures of one run: pool fitness and morphological variance, the virtual cluster's Gantt chart and
utilisation, learner population growth and the ready queue, evaluation-time bias."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
import polars as pl
from plotly.subplots import make_subplots

from asyncevo.report import metrics
from asyncevo.report.figures import (
    FITNESS_AXIS,
    MORPH_AXIS,
    MORPH_DEFINITION,
    PALETTE,
    BOTTOM_LEGEND,
    ROBOTS_AXIS,
    ReportFigure,
    TimeUnit,
    band_polygon,
    base_layout,
    empty_figure,
    f32,
    hex_rgba,
)

GANTT_MAX_CORES = 48  # rows of the Gantt chart
GANTT_MAX_EVALS = 15_000  # evaluations drawn in it (the first ones in virtual time)
SCATTER_MAX_POINTS = 4_000


def _pool_line(stats: pl.DataFrame, x: np.ndarray, name_x: str, colour: str = PALETTE[0]) -> list[go.Scatter]:
    custom = f32(stats.select("update", "robots_entered", "time", "size", "min_fitness", "max_fitness").to_numpy().astype(float))
    hover = ("update %{customdata[0]:.0f}: %{customdata[1]:.0f} robots entered, t = %{customdata[2]:.1f} virtual s<br>"
             "pool of %{customdata[3]:.0f}: mean %{y:.3f}, min %{customdata[4]:.3f}, max %{customdata[5]:.3f}<extra></extra>")
    bx, by = band_polygon(x, stats["min_fitness"].to_numpy(), stats["max_fitness"].to_numpy())
    return [
        go.Scatter(x=f32(bx), y=f32(by), fill="toself", fillcolor=hex_rgba(colour, 0.15), line=dict(width=0), mode="lines", hoverinfo="skip", name="pool min - max"),
        go.Scatter(x=f32(x), y=f32(stats["mean_fitness"].to_numpy()), mode="lines+markers", line=dict(color=colour, shape="hv", width=2),
                   marker=dict(size=5 if len(x) < 400 else 3, color=colour), name="pool mean (dot: pool update)", customdata=custom, hovertemplate=hover),
    ]


def pool_fitness_figure(stats: pl.DataFrame, n_sync: int, pool_size: int) -> ReportFigure:
    """Mean fitness of the parents' pool against the number of robots that entered it."""
    if stats.height == 0:
        return empty_figure("pool-fitness", "Parents' pool fitness", "no pool update in this run", ROBOTS_AXIS, FITNESS_AXIS)
    fig = go.Figure(_pool_line(stats, stats["robots_entered"].to_numpy().astype(float), "robots"))
    base_layout(fig, "Parents' pool fitness over robots", f"P = {pool_size}, N = {n_sync}: after the start-up update, the pool is updated every {n_sync} robot{'s' if n_sync > 1 else ''}",
                xaxis_title=ROBOTS_AXIS, yaxis_title=FITNESS_AXIS, legend=BOTTOM_LEGEND, margin=dict(b=95))
    return ReportFigure("pool-fitness", fig, "Mean task performance of the parents' pool after each update (dots) against the number of robots that had finished learning, with the pool's range shaded.")


def pool_fitness_time_figure(stats: pl.DataFrame, unit: TimeUnit) -> ReportFigure:
    """Mean fitness of the parents' pool against virtual time."""
    if stats.height == 0:
        return empty_figure("pool-fitness-time", "Parents' pool fitness over virtual time", "no pool update in this run", unit.axis(), FITNESS_AXIS)
    fig = go.Figure(_pool_line(stats, unit(stats["time"].to_numpy()), "time", PALETTE[2]))
    base_layout(fig, "Parents' pool fitness over virtual time", xaxis_title=unit.axis("virtual wall-clock time of the cluster"), yaxis_title=FITNESS_AXIS,
                legend=BOTTOM_LEGEND, margin=dict(b=95))
    return ReportFigure("pool-fitness-time", fig, "Mean task performance of the parents' pool after each update against the virtual time of the cluster at that update.")


def morph_variance_figure(stats: pl.DataFrame) -> ReportFigure:
    """Morphological variance of the parents' pool over robots."""
    if stats.height == 0:
        return empty_figure("morph-variance", "Morphological variance of the parents' pool", "no pool update in this run", ROBOTS_AXIS, MORPH_AXIS)
    x = stats["robots_entered"].to_numpy().astype(float)
    fig = go.Figure(go.Scatter(x=x, y=stats["morph_variance"].to_numpy(), mode="lines+markers", line=dict(shape="hv", color=PALETTE[4]),
                               marker=dict(size=4 if len(x) < 400 else 2), name="pool", hovertemplate="%{x} robots: %{y:.4f}<extra></extra>"))
    base_layout(fig, "Morphological variance of the parents' pool", MORPH_DEFINITION.replace("the robots", "the pool"),
                xaxis_title=ROBOTS_AXIS, yaxis_title=MORPH_AXIS, showlegend=False, margin=dict(l=80, t=90))
    fig.update_yaxes(automargin=True)
    return ReportFigure("morph-variance", fig, "Variance across the parents' pool of each body's summed normalised size and organ counts, after each pool update.")


def _gantt_lines(frame: pl.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    s, e, c = (frame[k].to_numpy().astype(float) for k in ("t_start", "t_end", "core"))
    nan = np.full_like(s, np.nan)
    return np.column_stack([s, e, nan]).ravel(), f32(np.column_stack([c, c, nan]).ravel())


def gantt_figure(evaluations: pl.DataFrame, unfinished: pl.DataFrame, cores: int, unit: TimeUnit, bins: int = 300) -> ReportFigure:
    """Gantt chart of the virtual cores (zoomable, WebGL) above the cluster's utilisation over time."""
    jobs = pl.concat([
        evaluations.select("eval_id", "robot_id", "generation", "restart", "core", "t_ready", "t_start", "t_end", pl.lit(True).alias("done")),
        unfinished.filter(pl.col("t_start").is_not_null()).select("eval_id", "robot_id", "generation", "restart", "core", "t_ready", "t_start", "t_end", pl.lit(False).alias("done")),
    ]).sort("t_start")
    rows = min(cores, GANTT_MAX_CORES)
    shown = jobs.filter(pl.col("core") < rows)
    notes = []
    if rows < cores:
        notes.append(f"cores 0-{rows - 1} of {cores}")
    cutoff = None
    if shown.height > GANTT_MAX_EVALS:
        cutoff = float(shown["t_start"][GANTT_MAX_EVALS])
        total = shown.height
        shown = shown.filter(pl.col("t_start") < cutoff)
        notes.append(f"the first {shown.height:,} of {total:,} evaluations (up to {unit(cutoff):.3g} {unit.name.split()[-1]})")
    gantt_px = int(np.clip(rows * 16, 220, 640))
    util_px = 170
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.05, row_heights=[gantt_px, util_px])
    width = float(np.clip(gantt_px / rows * 0.72, 1.5, 18))
    for k in range(6):
        part = shown.filter(pl.col("done") & (pl.col("robot_id") % 6 == k))
        if part.height == 0:
            continue
        x, y = _gantt_lines(part)
        fig.add_trace(go.Scattergl(x=f32(unit(x)), y=y, mode="lines", line=dict(width=width, color=PALETTE[k]), hoverinfo="skip", showlegend=False, connectgaps=False), 1, 1)
    busy = shown.filter(~pl.col("done"))
    if busy.height:
        x, y = _gantt_lines(busy)
        fig.add_trace(go.Scattergl(x=f32(unit(x)), y=y, mode="lines", line=dict(width=width, color="#bbbbbb"), name="in flight at the stop", hoverinfo="skip", connectgaps=False), 1, 1)
    mid = shown.with_columns(((pl.col("t_start") + pl.col("t_end")) / 2).alias("mid"), (pl.col("t_start") - pl.col("t_ready")).alias("wait"))
    custom = f32(mid.select("eval_id", "robot_id", "generation", "restart", "wait").to_numpy().astype(float))
    fig.add_trace(go.Scattergl(
        x=f32(unit(mid["mid"].to_numpy())), y=mid["core"].to_numpy().astype(np.int16), mode="markers", marker=dict(size=max(4.0, width), color="rgba(0,0,0,0)"),
        customdata=custom, showlegend=False, name="evaluations",
        hovertemplate="eval %{customdata[0]:.0f} of robot %{customdata[1]:.0f}<br>generation %{customdata[2]:.0f}, restart %{customdata[3]:.0f}<br>"
                      "core %{y}, mid-time %{x:.4g} " + unit.name + "<br>waited %{customdata[4]:.2f} virtual s<extra></extra>",
    ), 1, 1)
    util = metrics.utilisation(evaluations, unfinished, cores, bins)
    if util.height:
        ux = unit(np.append(util["t_start_s"].to_numpy(), util["t_end_s"][-1]))
        uy = np.append(util["utilisation"].to_numpy(), util["utilisation"][-1])
        fig.add_trace(go.Scatter(x=ux, y=uy * 100, mode="lines", line=dict(shape="hv", color="#444", width=1), fill="tozeroy",
                                 fillcolor="rgba(31,119,180,0.25)", name="utilisation", hovertemplate="%{x:.3g}: %{y:.1f}% busy<extra></extra>", showlegend=False), 2, 1)
    if cutoff is not None:
        end = unit(float(jobs["t_end"].max()))
        fig.add_shape(type="rect", x0=unit(cutoff), x1=end, y0=0, y1=1, xref="x", yref="y domain", fillcolor="rgba(0,0,0,0.04)", line=dict(width=0), layer="below")
        fig.add_annotation(x=(unit(cutoff) + end) / 2, y=0.5, xref="x", yref="y domain", showarrow=False, font=dict(color="#777"),
                           text=f"not drawn: a Gantt chart holds at most {GANTT_MAX_EVALS:,} evaluations<br>(the utilisation below covers the whole run)")
    mean_util = metrics.mean_utilisation(evaluations, unfinished, cores)
    subtitle = f"{evaluations.height:,} evaluations on {cores} virtual cores, mean utilisation {mean_util * 100:.1f}%" + (f"; showing {', '.join(notes)}" if notes else "") + "; drag to zoom, double-click to reset"
    base_layout(fig, "Virtual cluster: Gantt chart of the cores and their utilisation", subtitle, hovermode="closest", dragmode="zoom")
    fig.update_yaxes(title_text="core (index)", autorange="reversed", range=None, row=1, col=1)
    fig.update_yaxes(title_text="busy cores (%)", range=[0, 105], row=2, col=1)
    fig.update_xaxes(title_text=unit.axis(), row=2, col=1)
    fig.update_xaxes(showticklabels=True, row=1, col=1)
    caption = ("Each bar is one evaluation on its virtual core (colours tell neighbouring learners apart, grey: still running at the stop); "
               "the lower panel is the share of cores busy per time bin over the whole run.")
    return ReportFigure("gantt", fig, caption, height=gantt_px + util_px + 150)


def _thin(frame: pl.DataFrame, cap: int) -> pl.DataFrame:
    """At most about ``cap`` generations, evenly spaced in time; the rarer restarted ones are kept first."""
    if frame.height <= cap:
        return frame
    rare = frame.filter(pl.col("restart") > 0)
    if rare.height > cap // 2:
        rare = rare.gather_every(int(np.ceil(rare.height / (cap // 2))))
    common = frame.filter(pl.col("restart") == 0)
    room = max(cap - rare.height, 1)
    if common.height > room:
        common = common.gather_every(int(np.ceil(common.height / room)))
    return pl.concat([common, rare]).sort("t_ready")


def learner_growth_figure(evaluations: pl.DataFrame, unfinished: pl.DataFrame, robots: pl.DataFrame, cores: int, unit: TimeUnit) -> ReportFigure:
    """Learners' population sizes over time (restarts double them) and the ready queue they feed."""
    pops = metrics.learner_populations(evaluations, robots)
    queue = metrics.queue_over_time(evaluations, unfinished)
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08, row_heights=[0.55, 0.45])
    shown = _thin(pops, SCATTER_MAX_POINTS)
    Scatter = go.Scattergl if shown.height > 1500 else go.Scatter
    restarts = sorted(set(shown["restart"].to_list()))
    for r in restarts:
        part = shown.filter(pl.col("restart") == r)
        fig.add_trace(Scatter(
            x=unit(part["t_ready"].to_numpy()), y=part["size"].to_numpy(), mode="markers", name=f"restart {r}",
            marker=dict(size=5, color=PALETTE[r % len(PALETTE)], opacity=0.6), customdata=part.select("robot_id", "generation").to_numpy(),
            hovertemplate="robot %{customdata[0]}, generation %{customdata[1]}<br>%{y} controllers<extra>restart " + str(r) + "</extra>",
        ), 1, 1)
    qx = unit(queue["time"].to_numpy())
    fig.add_trace(go.Scatter(x=qx, y=queue["waiting"].to_numpy(), mode="lines", name="waiting in the ready queue", line=dict(color="#d62728", shape="hv")), 2, 1)
    fig.add_trace(go.Scatter(x=qx, y=queue["running"].to_numpy(), mode="lines", name="running on a core", line=dict(color="#1f77b4", shape="hv")), 2, 1)
    fig.add_trace(go.Scatter(x=[qx[0], qx[-1]], y=[cores, cores], mode="lines", name=f"M = {cores} cores", line=dict(color="#555", dash="dot"), hoverinfo="skip"), 2, 1)
    note = f" ({shown.height:,} of {pops.height:,} generations shown)" if shown.height < pops.height else ""
    base_layout(fig, "Learner population growth and the ready queue", f"each dot is one learner generation{note}; a restart doubles the learner's population",
                legend=BOTTOM_LEGEND, margin=dict(b=95))
    fig.update_yaxes(title_text="generation size (controllers)", row=1, col=1)
    fig.update_yaxes(title_text="evaluations (count)", row=2, col=1)
    fig.update_xaxes(title_text=unit.axis("virtual time the generation was asked for / queue time"), row=2, col=1)
    return ReportFigure("learner-growth", fig, "Upper panel: the population size of every learner generation when it was asked for; lower panel: evaluations waiting for a core and running, against the cluster's core count.", height=620)


def waiting_figure(evaluations: pl.DataFrame, unit: TimeUnit) -> ReportFigure:
    """Waiting time of evaluations in the ready queue over the run."""
    w = metrics.waiting_over_time(evaluations)
    summary = metrics.waiting_summary(evaluations)
    if w.height == 0:
        return empty_figure("waiting", "Waiting time of evaluations", "no evaluation in this run", unit.axis(), "waiting time (virtual s)")
    x = unit(((w["t_start_s"] + w["t_end_s"]) / 2).to_numpy())
    fig = go.Figure([
        go.Scatter(x=x, y=w["max_wait"].to_numpy(), mode="lines", name="longest wait in the bin", line=dict(color="#ff7f0e", shape="hvh")),
        go.Scatter(x=x, y=w["mean_wait"].to_numpy(), mode="lines+markers", name="mean wait", line=dict(color="#1f77b4"), marker=dict(size=4),
                   customdata=w["n"].to_numpy(), hovertemplate="%{x:.3g}: mean %{y:.2f} s over %{customdata} evaluations<extra></extra>"),
    ])
    sub = f"mean {summary['wait_mean_s']:.2f} s, median {summary['wait_median_s']:.2f} s, 95th percentile {summary['wait_p95_s']:.2f} s, max {summary['wait_max_s']:.2f} s; {summary['waited_share'] * 100:.0f}% of evaluations waited"
    base_layout(fig, "Waiting time of evaluations in the ready queue", sub, xaxis_title=unit.axis("virtual time the evaluation became ready"),
                yaxis_title="waiting time (virtual s)", legend=BOTTOM_LEGEND, margin=dict(b=95))
    return ReportFigure("waiting", fig, "Mean and longest time evaluations spent between being asked for and starting on a core, by the time they became ready.")


def bias_figure(robots: pl.DataFrame, stats: pl.DataFrame, pool: pl.DataFrame) -> ReportFigure:
    """Evaluation-time bias: learning time against children, and the pool's learning-time ratio."""
    bias = metrics.evaluation_time_bias(robots, pool)
    done = metrics.entered(robots).select("robot_id", "fitness", "pool_index", metrics.LEARN_TIME)
    done = done.join(metrics.offspring_counts(robots), on="robot_id", how="left").with_columns(pl.col("children").fill_null(0))
    fig = make_subplots(rows=1, cols=2, horizontal_spacing=0.12, column_widths=[0.5, 0.5],
                        subplot_titles=("learning time and children per robot", "pool's mean learning time over all entrants' so far"))
    fig.add_trace(go.Scatter(
        x=done["learn_time"].to_numpy(), y=done["children"].to_numpy(), mode="markers", name="robot",
        marker=dict(size=7, color=done["fitness"].to_numpy(), colorscale="Viridis", opacity=0.7, showscale=True,
                    colorbar=dict(title=dict(text="fitness"), x=0.44, len=0.8)),
        customdata=done.select("robot_id", "fitness").to_numpy(),
        hovertemplate="robot %{customdata[0]:.0f} (fitness %{customdata[1]:.3f})<br>learnt in %{x:.1f} virtual s<br>%{y} children<extra></extra>",
        showlegend=False,
    ), 1, 1)
    if stats.height:
        fig.add_trace(go.Scatter(x=stats["robots_entered"].to_numpy(), y=stats["learn_time_ratio"].to_numpy(), mode="lines", line=dict(color="#8c564b", shape="hv"),
                                 name="ratio", showlegend=False, hovertemplate="%{x} robots: %{y:.3f}<extra></extra>"), 1, 2)
        fig.add_hline(y=1.0, line=dict(color="#888", dash="dot"), row=1, col=2)
    ratio = bias["bias_ratio"]
    sub = (f"parents' mean learning time (per child) / all entrants': {ratio:.3f}" if ratio == ratio else "no child was mated from the pool")
    if bias["spearman_rho"] == bias["spearman_rho"]:
        sub += f"; Spearman rho(learning time, children) = {bias['spearman_rho']:+.2f} (p = {bias['spearman_p']:.2g})"
    base_layout(fig, "Evaluation-time bias: do fast learners become parents more often?", sub, margin=dict(t=110))
    fig.update_xaxes(title_text="learning time (virtual s)", row=1, col=1)
    fig.update_yaxes(title_text="children fathered (robots)", row=1, col=1)
    fig.update_xaxes(title_text=ROBOTS_AXIS, row=1, col=2)
    fig.update_yaxes(title_text="pool mean / entrants' mean learning time (ratio)", row=1, col=2)
    return ReportFigure("bias", fig, "A ratio below 1 means robots that learnt in less virtual time are over-represented among parents (left: each robot that entered the pool; right: the pool's make-up after each update).", height=500)
