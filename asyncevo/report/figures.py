"""Shared pieces of the report's figures: a light template, colours, time units, the caption holder.

Every figure builder returns a :class:`ReportFigure`: a plotly figure with a title and axis titles
(with units) plus a one-sentence caption the HTML page prints under it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import plotly.graph_objects as go

PALETTE = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f",
    "#393b79", "#ad494a", "#637939", "#8c6d31", "#7b4173", "#3182bd",
]
AXIS = dict(showgrid=True, gridcolor="#e6e6e6", linecolor="#555", zeroline=False, ticks="outside", showline=True, mirror=False)
TEMPLATE = go.layout.Template(
    layout=go.Layout(
        font=dict(family="system-ui, -apple-system, Segoe UI, Roboto, sans-serif", size=13, color="#222"),
        colorway=PALETTE,
        plot_bgcolor="white",
        paper_bgcolor="white",
        xaxis=AXIS,
        yaxis=AXIS,
        hovermode="closest",
        legend=dict(bgcolor="rgba(255,255,255,0.8)"),
        margin=dict(l=70, r=30, t=70, b=60),
        title=dict(x=0.01, xanchor="left", font=dict(size=16)),
    )
)
FITNESS_AXIS = "fitness (fraction of tiles)"
MORPH_AXIS = "morphological variance (unitless)"  # short: a long axis title is clipped and runs into the title
MORPH_DEFINITION = "variance over the robots of (width + depth + height) / 11 + (wheels + sensors + leg joints + casters) / 16"
BEHAVIOUR_AXIS = "behavioural variance (mean pairwise trajectory distance, m)"
ROBOTS_AXIS = "robots entered the parents' pool (robots)"


@dataclass
class ReportFigure:
    """A figure of the report: ``key`` names it in the page (the div id), ``caption`` is one sentence."""

    key: str
    fig: go.Figure
    caption: str
    height: int = 480

    @property
    def title(self) -> str:
        return str(self.fig.layout.title.text or "")


@dataclass(frozen=True)
class TimeUnit:
    """How virtual seconds are shown on an axis: divided by ``scale`` and labelled ``name``."""

    scale: float
    name: str

    def __call__(self, seconds: np.ndarray | float) -> np.ndarray | float:
        return np.asarray(seconds, dtype=float) / self.scale if not isinstance(seconds, float) else seconds / self.scale

    @property
    def words(self) -> str:
        """The unit in words, for captions: virtual seconds, minutes or hours."""
        return {"virtual s": "virtual seconds", "virtual min": "virtual minutes", "virtual h": "virtual hours"}.get(self.name, self.name)

    def axis(self, what: str = "virtual time") -> str:
        return f"{what} ({self.name})"


def time_unit(max_seconds: float) -> TimeUnit:
    """Seconds below 2 minutes, minutes below 2 hours, hours above."""
    if max_seconds < 120:
        return TimeUnit(1.0, "virtual s")
    if max_seconds < 7200:
        return TimeUnit(60.0, "virtual min")
    return TimeUnit(3600.0, "virtual h")


def f32(values: object) -> np.ndarray:
    """Values as float32 (half the bytes of float64 in the page; ample for plotting)."""
    return np.asarray(values, dtype=np.float32)


def compact_mesh(trace: go.Mesh3d) -> None:
    """Shrink a Mesh3d in place: shared vertices merged, float32 coordinates, int32 indices."""
    xyz = np.column_stack([np.asarray(trace.x, dtype=float), np.asarray(trace.y, dtype=float), np.asarray(trace.z, dtype=float)])
    if xyz.size == 0:
        return
    unique, inverse = np.unique(np.round(xyz, 6), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    trace.x, trace.y, trace.z = (unique[:, k].astype(np.float32) for k in range(3))
    for key in ("i", "j", "k"):
        setattr(trace, key, inverse[np.asarray(getattr(trace, key), dtype=np.int64)].astype(np.int32))


def step_xy(x: np.ndarray, y: np.ndarray, end: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Vertices of a step line through ``(x, y)`` (each value holds until the next x; the last one
    until ``end`` when given), so that bands between two steps can be filled."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size == 0:
        return x, y
    nxt = np.append(x[1:], x[-1] if end is None else end)
    return np.column_stack([x, nxt]).ravel(), np.column_stack([y, y]).ravel()


def band_polygon(x: np.ndarray, lo: np.ndarray, hi: np.ndarray, step: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """A closed outline (upper edge forward, lower edge back) of the band between ``lo`` and ``hi``."""
    if step:
        xs, ys_hi = step_xy(x, hi)
        _, ys_lo = step_xy(x, lo)
    else:
        xs, ys_hi, ys_lo = np.asarray(x, float), np.asarray(hi, float), np.asarray(lo, float)
    return np.concatenate([xs, xs[::-1]]), np.concatenate([ys_hi, ys_lo[::-1]])


BOTTOM_LEGEND = dict(orientation="h", yref="container", y=0.005, yanchor="bottom", x=0.0, xanchor="left")


def variant_colours(labels: list[str]) -> dict[str, str]:
    return {label: PALETTE[i % len(PALETTE)] for i, label in enumerate(labels)}


def hex_rgba(colour: str, alpha: float) -> str:
    c = colour.lstrip("#")
    r, g, b = (int(c[i : i + 2], 16) for i in (0, 2, 4))
    return f"rgba({r},{g},{b},{alpha})"


def sequential(n: int) -> list[str]:
    """``n`` colours from dark blue to orange (for ordered things: N values, ranks)."""
    stops = np.array([[49, 54, 149], [69, 117, 180], [116, 173, 209], [253, 174, 97], [244, 109, 67], [165, 0, 38]], dtype=float)
    if n <= 1:
        return ["#4575b4"]
    pos = np.linspace(0, len(stops) - 1, n)
    out = []
    for p in pos:
        i = min(int(p), len(stops) - 2)
        c = stops[i] + (stops[i + 1] - stops[i]) * (p - i)
        out.append("#%02x%02x%02x" % tuple(int(round(v)) for v in c))
    return out


def base_layout(fig: go.Figure, title: str, subtitle: str = "", **kwargs: object) -> go.Figure:
    """Apply the report's template and a title (with an optional smaller second line)."""
    text = f"{title}<br><sup>{subtitle}</sup>" if subtitle else title
    fig.update_layout(template=TEMPLATE, title=dict(text=text), **kwargs)
    return fig


def empty_figure(key: str, title: str, message: str, xaxis: str, yaxis: str) -> ReportFigure:
    """A placeholder with a message, for data a run does not have (keeps the page's layout)."""
    fig = go.Figure(go.Scatter(x=[0], y=[0], mode="text", text=[message], textfont=dict(size=15, color="#888"), hoverinfo="skip", showlegend=False))
    base_layout(fig, title, xaxis=dict(title=dict(text=xaxis), showticklabels=False), yaxis=dict(title=dict(text=yaxis), showticklabels=False))
    return ReportFigure(key, fig, message, height=260)
