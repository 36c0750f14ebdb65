"""Every figure of every kind of report has a title, axis names with units and a one-sentence caption;
big schedules are capped in the Gantt chart with a note."""

from __future__ import annotations

import numpy as np
import plotly.io as pio
import polars as pl
import pytest
from test_report_data import report_data

from asyncevo.report.compare_report import compare_sections
from asyncevo.report.figures import ReportFigure, step_xy, time_unit
from asyncevo.report.inputs import classify, variant_order
from asyncevo.report.run_figures import GANTT_MAX_CORES, GANTT_MAX_EVALS, gantt_figure
from asyncevo.report.run_report import run_sections


def figures_of(sections) -> list[ReportFigure]:
    return [item for s in sections for item in s.items if isinstance(item, ReportFigure)]


@pytest.fixture(scope="module")
def all_figures() -> list[ReportFigure]:
    data = report_data()
    figs = []
    for paths in ([data.run_async], [data.run_sync], [data.run_async, data.run_sync, data.run_async_2], [data.sweep]):
        kind, runs, sweep = classify(paths)
        sections = run_sections(runs[0]) if kind == "run" else compare_sections(runs, variant_order(runs, sweep), sweep)
        figs += figures_of(sections)
    return figs


def used_axes(fig) -> set[str]:
    """Layout names of the 2D axes (xaxis, yaxis2, ...) that hold a trace."""
    axes = set()
    for trace in fig.data:
        if trace.type in ("scatter3d", "mesh3d"):
            continue
        for letter in ("x", "y"):
            ref = getattr(trace, f"{letter}axis", None) or letter
            axes.add(f"{letter}axis{ref[1:]}")
    return axes


def test_every_figure_has_title_axis_units_and_caption(all_figures):
    assert len(all_figures) >= 25
    for rf in all_figures:
        assert rf.title.strip(), rf.key
        caption = rf.caption.strip()
        assert caption.endswith(".") and caption[0].isupper(), (rf.key, caption)
        assert caption.count(". ") == 0, f"{rf.key}: one sentence, got {caption!r}"
        for name in used_axes(rf.fig):
            axis = rf.fig.layout[name]
            if axis.matches:  # a shared axis is named once, on the panel that shows it
                axis = rf.fig.layout[f"{axis.matches[0]}axis{axis.matches[1:]}"]
            if axis.type == "category" or all(t.type == "box" for t in rf.fig.data) and name.startswith("x"):
                assert axis.title.text, f"{rf.key} {name}: categorical axis without a name"
                continue  # categories (variants, N, M values) have no unit
            title = axis.title.text or ""
            if not axis.showticklabels and axis.showticklabels is not None:
                continue  # a placeholder's hidden axis still has a title, checked below
            assert "(" in title and title.endswith(")"), f"{rf.key} {name}: axis title with a unit, got {title!r}"
        for trace in rf.fig.data:
            if trace.type == "heatmap":
                assert trace.colorbar.title.text, rf.key
        if any(t.type in ("scatter3d", "mesh3d") for t in rf.fig.data):
            for axis in ("xaxis", "yaxis", "zaxis"):
                assert "(m)" in (rf.fig.layout.scene[axis].title.text or ""), rf.key


def test_figures_are_compact(all_figures):
    for rf in all_figures:
        size = len(pio.to_json(rf.fig, validate=False))
        assert size < 1_500_000, f"{rf.key}: {size} bytes"


def test_gantt_caps_rows_and_evaluations():
    rng = np.random.default_rng(0)
    n, cores = 40_000, 100
    core = np.arange(n) % cores
    start = (np.arange(n) // cores).astype(float)
    evals = pl.DataFrame({
        "eval_id": np.arange(n), "robot_id": np.arange(n) // 10, "generation": np.zeros(n, dtype=np.int64), "restart": np.zeros(n, dtype=np.int64),
        "core": core, "t_ready": start - rng.random(n), "t_start": start, "t_end": start + 1.0,
    })
    unfinished = evals.clear()
    rf = gantt_figure(evals, unfinished, cores, time_unit(float(start.max())))
    drawn = [t for t in rf.fig.data if t.type == "scattergl" and t.mode == "markers"][0]
    assert len(drawn.x) <= GANTT_MAX_EVALS
    assert int(np.max(drawn.y)) == GANTT_MAX_CORES - 1
    assert f"cores 0-{GANTT_MAX_CORES - 1} of {cores}" in rf.title
    assert "of 19,200 evaluations" in rf.title  # 48 of 100 cores hold 19,200 of the 40,000
    assert "40,000 evaluations on 100 virtual cores" in rf.title


def test_time_units_and_steps():
    assert time_unit(60).name == "virtual s"
    assert time_unit(600).name == "virtual min" and time_unit(600)(120.0) == 2.0
    assert time_unit(36_000).name == "virtual h"
    x, y = step_xy(np.array([1.0, 2.0, 4.0]), np.array([5.0, 6.0, 7.0]), end=5.0)
    assert x.tolist() == [1.0, 2.0, 2.0, 4.0, 4.0, 5.0]
    assert y.tolist() == [5.0, 5.0, 6.0, 6.0, 7.0, 7.0]


def evaluations_per_core_figure(view) -> ReportFigure:
    """A figure added the way docs/architecture.md says: a function of the RunView."""
    import plotly.graph_objects as go

    from asyncevo.report.figures import base_layout

    counts = view.evaluations.group_by("core").len().sort("core")
    fig = go.Figure(go.Bar(x=counts["core"].to_list(), y=counts["len"].to_list()))
    base_layout(fig, "Evaluations per virtual core", xaxis_title="core", yaxis_title="evaluations (count)")
    return ReportFigure("per-core", fig, "How many evaluations each virtual core ran.")


def test_a_new_run_figure_is_one_function_and_one_line(monkeypatch):
    from asyncevo.report import run_report

    parts = {k: v.copy() for k, v in run_report.RUN_PARTS.items()}
    parts["cluster"].add("evaluations-per-core", "test_report_figures:evaluations_per_core_figure")
    monkeypatch.setattr(run_report, "RUN_PARTS", parts)
    kind, runs, _ = classify([report_data().run_async])
    cluster = next(s for s in run_sections(runs[0]) if s.key == "cluster")
    added = cluster.items[-1]
    assert isinstance(added, ReportFigure) and added.key == "evaluations-per-core"  # the registered name keys it (its files' name)
    assert sum(added.fig.data[0].y) == runs[0].table("evaluations").height


def test_a_run_figure_cannot_take_a_name_another_holds():
    from asyncevo.errors import DuplicateName
    from asyncevo.report import run_report

    with pytest.raises(DuplicateName, match=r"run report part \(section 'cluster'\) 'gantt' is registered twice"):
        run_report.RUN_PARTS["cluster"].copy().add("gantt", evaluations_per_core_figure)


def test_a_run_figure_cannot_take_a_name_another_section_holds():
    # a part's name is its figure's file name (figures/NAME.pdf): two sections cannot share one
    from asyncevo.errors import DuplicateName
    from asyncevo.report import run_report

    with pytest.raises(DuplicateName, match=r"section 'bias'\): the name 'gantt' is taken already by the run report part \(section 'cluster'\)"):
        run_report.RUN_PARTS["bias"].add("gantt", evaluations_per_core_figure)
    assert "gantt" not in dict(run_report.RUN_PARTS["bias"])  # refused before anything was registered
    names: dict = {}
    copies = {k: v.copy(names) for k, v in run_report.RUN_PARTS.items()}
    copies["records"].add("evaluations-per-core", evaluations_per_core_figure)
    with pytest.raises(DuplicateName, match="share one namespace"):
        copies["evolution"].add("evaluations-per-core", evaluations_per_core_figure)
    assert "evaluations-per-core" not in run_report._PART_NAMES  # the copies' names stay theirs


def test_the_gallery_decodes_each_body_with_its_runs_cppn_sums() -> None:
    # seed 243's body (with one mutation, as test_body_decode builds it) puts a leg on another cell
    # under the BLAS sums runs recorded before evolution.cppn_sums used: the gallery must draw it so
    from asyncevo.body import mutate, random_genome
    from asyncevo.body.genome import genome_to_json
    from asyncevo.report.robot_figures import gallery_figure

    genome = mutate(mutate(mutate(random_genome(np.random.default_rng(243)), np.random.default_rng(244), rate=0.5),
                           np.random.default_rng(244), rate=0.5), np.random.default_rng(244), rate=0.5)
    robots = pl.DataFrame({"genome": [genome_to_json(genome)]})

    def coordinates(fig: ReportFigure) -> list:
        return [np.nan_to_num(np.round(np.asarray(t.x, dtype=float), 6), nan=1e9).tolist() for t in fig.fig.data]  # NaN: a gap

    ordered = coordinates(gallery_figure(robots, labels=["a"]))
    blas = coordinates(gallery_figure(robots, labels=["a"], cppn_sums="blas"))
    assert ordered != blas
    assert coordinates(gallery_figure(robots.with_columns(pl.lit("blas").alias("cppn_sums")), labels=["a"])) == blas
