"""``asyncevo figures``: every figure of a run and of a sweep as PDF and PNG (kaleido driving the system
Chromium), the tables as CSV and markdown, the answer table; bad formats and targets are one-line errors."""

from __future__ import annotations

import os
import subprocess
import sys

import polars as pl
import pytest
from test_report_data import report_data

from asyncevo.errors import UserError
from asyncevo.report.browser import find_chromium
from asyncevo.report.export import paper_figure, parse_formats
from asyncevo.report.figures import ReportFigure


def need_browser() -> None:
    if find_chromium() is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (.ci/apt-packages lists it)")
        pytest.skip("no chromium on this machine")


def figures(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "asyncevo", "figures", *args], capture_output=True, text=True, timeout=1200)


def test_formats_and_paper_style():
    assert parse_formats("PDF, png,pdf") == ["pdf", "png"]
    with pytest.raises(UserError, match="choose from pdf, svg, png"):
        parse_formats("pdf,jpeg")
    import plotly.graph_objects as go

    fig = ReportFigure("k", go.Figure([go.Scattergl(x=[1, 2], y=[3, 4])]), "A caption.", height=333)
    paper = paper_figure(fig)
    assert [t.type for t in paper.data] == ["scatter"]  # vector in PDF and SVG
    assert (paper.layout.width, paper.layout.height) == (1000, 333) and paper.layout.font.family.startswith("Arial")
    assert fig.fig.data[0].type == "scattergl"  # the report's own figure is untouched


def test_bad_input_is_one_line(tmp_path):
    for args, message in ((["--format", "gif"], "--format 'gif'"), (["--targets", "a,b"], "--targets 'a,b'")):
        res = figures(str(report_data().run_async), "--out", str(tmp_path / "o"), *args)
        assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1 and message in res.stderr, res.stderr


@pytest.mark.browser
def test_figures_of_a_sweep_and_a_run(tmp_path):
    need_browser()
    data = report_data()
    out = tmp_path / "sweep"
    res = figures(str(data.sweep), "--out", str(out), "--format", "pdf,png", "--targets", "0.55,0.6")
    assert res.returncode == 0, res.stderr
    assert "warning: " in res.stderr  # 2 runs per group: no test, said so
    written = sorted(p.name for p in (out / "figures").iterdir())
    for key in ("ttt-mean-time", "ecdf-mean-time-0.6", "ecdf-mean-cpu-0.6", "ecdf-mean-evaluations-0.6", "heat-speedup-0.55", "variant-fitness",
                "variant-morph", "top-boxes", "trajectory-grid", "variance-scatter", "gallery"):
        for fmt in ("pdf", "png"):
            assert f"{key}.{fmt}" in written, (key, fmt)
    for name in written:
        blob = (out / "figures" / name).read_bytes()
        assert blob.startswith(b"%PDF" if name.endswith(".pdf") else b"\x89PNG"), name
    answer = pl.read_csv(out / "tables" / "answer.csv")
    assert set(answer["target"].to_list()) == {0.55, 0.6} and {"best_n", "speedup", "speedup_lo", "speedup_hi", "n_best", "censored"} <= set(answer.columns)
    assert "ttt-mean-time" in (out / "index.md").read_text() and (out / "report.html").is_file()
    run_out = tmp_path / "run"
    res = figures(str(data.run_async), "--out", str(run_out), "--format", "svg")
    assert res.returncode == 0, res.stderr
    svg = (run_out / "figures" / "pool-fitness.svg").read_text()
    assert svg.startswith("<svg") and "modebar" not in svg  # vector, and no toolbar
    assert (run_out / "tables" / "top_robots.csv").is_file()


@pytest.mark.parametrize("obstacle", ["index.md", "report.html", "tables/summary.csv", "figures/gantt.svg"])
def test_a_folder_where_a_file_goes_is_refused_before_anything_is_written(tmp_path, obstacle):
    import shutil
    from pathlib import Path

    from asyncevo.report.export import write_figures

    run = tmp_path / "run"
    shutil.copytree(Path(__file__).resolve().parent / "data" / "flat_layout" / "complete", run)
    out = tmp_path / "figs"
    (out / "figures").mkdir(parents=True)
    (out / "tables").mkdir()
    old = out / "figures" / "old.svg"
    old.write_text("an earlier figure")
    if obstacle != "index.md":  # these inputs' figures folder, written before
        (out / "index.md").write_text(f"# figures\n<!-- asyncevo figures of: {run.resolve()} -->\n")
    (out / obstacle).mkdir(parents=True, exist_ok=True)
    before = sorted(str(p.relative_to(out)) for p in out.rglob("*"))
    expected = "holds files that are not these inputs' figures" if obstacle == "index.md" else \
        f"{obstacle.split('/')[-1]} is a folder where a file is to be written.*nothing was written"
    with pytest.raises(UserError, match=expected):
        write_figures([run], out, ["svg"])
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*")) == before and old.read_text() == "an earlier figure"


def test_figures_go_into_a_new_folder_or_these_inputs_own_never_someone_elses(tmp_path):
    import shutil
    from pathlib import Path

    from asyncevo.report.export import check_figures_folder

    run = tmp_path / "run"
    shutil.copytree(Path(__file__).resolve().parent / "data" / "flat_layout" / "complete", run)
    marker = f"<!-- asyncevo figures of: {run.resolve()} -->"
    check_figures_folder(tmp_path / "new", marker)
    (tmp_path / "empty").mkdir()
    check_figures_folder(tmp_path / "empty", marker)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "index.md").write_text("# my notes\n")
    with pytest.raises(UserError, match="holds files that are not these inputs' figures; choose a new or empty folder"):
        check_figures_folder(mine, marker)
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "index.md").write_text("# x\n<!-- asyncevo figures of: /elsewhere/run -->\n")
    with pytest.raises(UserError, match="holds the figures of /elsewhere/run"):
        check_figures_folder(theirs, marker)
    (theirs / "index.md").write_text(f"# x\n{marker}\n")
    check_figures_folder(theirs, marker)  # these inputs' own: updated in place
