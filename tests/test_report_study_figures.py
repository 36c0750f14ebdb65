"""Figures of the study's answer: time to target against N puts each M on its own y-scale, so a
many-fold change of the absolute times with M does not hide the effect of N."""

from __future__ import annotations

import math

import polars as pl

from asyncevo.report.study_figures import panel_top, ttt_vs_n_figure


def groups_frame() -> pl.DataFrame:
    """Two M: at M = 4 the times are about 100 s, at M = 64 about 1 s (N = 1 twice as fast); at M = 64
    the N = 1 group of target 0.5 is censored (its median not reached)."""
    rows = []
    for cores, scale in ((4, 100.0), (64, 1.0)):
        for target in (0.4, 0.5):
            for n, factor in ((1, 0.5), (8, 1.0)):
                median = math.inf if (cores == 64 and target == 0.5 and n == 1) else scale * factor
                rows.append({"design": "", "cores": cores, "target": target, "n_sync": n, "n": 4, "censored": 2 if math.isinf(median) else 0,
                             "median": median, "q25": 0.8 * median, "q75": 1.2 * median if math.isfinite(median) else math.inf,
                             "reference_n": 8, "speedup": scale * 1.0 / median if math.isfinite(median) else 0.0})
    return pl.DataFrame(rows)


def test_each_m_panel_has_its_own_y_scale():
    groups = groups_frame()
    fig = ttt_vs_n_figure(groups, "mean", "time_s").fig
    y1, y2 = fig.layout.yaxis.range, fig.layout.yaxis2.range
    assert fig.layout.yaxis2.matches is None  # not shared with the first panel
    assert y1[1] > 100.0 * 1.2 and y2[1] < 2.0  # each panel scaled to its own times: M = 64's 1 s is not flattened under M = 4's 100 s
    assert y2[1] == panel_top(groups.filter(pl.col("cores") == 64)) * 1.12
    # the censored median at M = 64 is drawn at that panel's top (an x), not at the top of M = 4's scale
    censored = [t for t in fig.data if t.xaxis == "x2" and t.name == "target 0.5"][0]
    assert censored.marker.symbol[0] == "x-thin-open" and censored.y[0] == panel_top(groups.filter(pl.col("cores") == 64))
    assert "own y-scale" in ttt_vs_n_figure(groups, "mean", "time_s").caption


def test_panel_top_of_a_panel_with_nothing_reached():
    censored = groups_frame().filter(pl.col("cores") == 64).with_columns(pl.lit(math.inf).alias("median"), pl.lit(math.inf).alias("q75"))
    assert panel_top(censored) == 1.0
