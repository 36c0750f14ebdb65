"""``asyncevo report``: what it decides from its input, the page it writes, one-line errors."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest
from plotly.offline import get_plotlyjs
from test_report_data import copy_run, report_data

from asyncevo.cli import main
from asyncevo.errors import UserError
from asyncevo.report import write_report, write_run_report
from asyncevo.report.inputs import classify, label_runs, load_run

MAX_MB = 8.0


@pytest.fixture(scope="module")
def data():
    return report_data()


def figure_ids(text: str) -> list[str]:
    return re.findall(r'<script type="application/json" data-figure="([^"]+)">', text)


def check_page(path: Path) -> str:
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    head = get_plotlyjs()[:200]
    assert text.count(head) == 1, "plotly.js is embedded exactly once"
    rest = text.replace(get_plotlyjs(), "")
    assert "<script src" not in rest and "<link" not in rest, "nothing is loaded from elsewhere"
    assert not re.search(r"https?://", rest), "no URL outside plotly.js itself"
    assert path.stat().st_size < MAX_MB * 1e6
    ids = figure_ids(text)
    assert len(ids) == len(set(ids)) and ids
    for fid in ids:
        assert f'id="{fid}"' in text
    assert text.count("<figcaption>") == len(ids)
    return text


def test_one_run(data, tmp_path, capsys):
    out = tmp_path / "r.html"
    assert main(["report", str(data.run_async), "--out", str(out)]) == 0
    assert "report of the run written" in capsys.readouterr().out
    text = check_page(out)
    ids = figure_ids(text)
    for key in ("pool-fitness", "pool-fitness-time", "morph-variance", "gantt", "learner-growth", "waiting", "trajectories", "gallery", "bias"):
        assert f"fig-{key}" in ids
    assert "config.toml (resolved)" in text and "manifest.json" in text
    assert 'evaluator = &quot;trivial&quot;' in text


def test_write_run_report_defaults_to_the_run_directory(data, tmp_path):
    run = copy_run(data.run_sync, tmp_path / "sync")
    out = write_run_report(run)
    assert out == run / "report.html"
    check_page(out)
    assert write_run_report(run, tmp_path / "elsewhere.html") == tmp_path / "elsewhere.html"


def test_several_runs_are_grouped_by_their_differences(data, tmp_path):
    out, kind = write_report([data.run_async, data.run_sync, data.run_async_2], tmp_path / "m.html")
    assert kind == "runs"
    text = check_page(out)
    ids = figure_ids(text)
    for key in ("variant-fitness", "variant-fitness-time", "variant-morph", "boxes", "fitness-time-per-n", "gallery"):
        assert f"fig-{key}" in ids
    assert "fig-heat-fitness" not in ids  # only N varies
    assert "Mann-Whitney" in text and "A12" in text
    runs = [load_run(p) for p in (data.run_async, data.run_sync, data.run_async_2)]
    assert label_runs(runs) == ["N=1", "N=6"]
    assert [r.label for r in runs] == ["N=1", "N=6", "N=1"]


def test_runs_that_differ_only_by_seed_are_one_variant(data):
    runs = [load_run(data.run_async), load_run(data.run_async_2)]
    assert label_runs(runs) == ["quickstart"]


def test_sweep_gets_heatmaps(data, tmp_path):
    # these small runs end no higher than the best start-up pool: no default target measures N, and the page says so
    plain, _ = write_report([data.sweep], tmp_path / "plain.html")
    assert "above what the start-up pools already reached" in plain.read_text()
    out, kind = write_report([data.sweep], tmp_path / "s.html", targets=[0.62, 0.63])
    assert kind == "sweep"
    text = check_page(out)
    ids = figure_ids(text)
    for key in ("heat-fitness", "heat-util", "fitness-time-per-n", "boxes", "ttt-mean-time", "ttt-best-time", "top-boxes", "trajectory-grid",
                "variance-scatter", "variant-fitness", "variant-morph"):
        assert f"fig-{key}" in ids
    assert any(i.startswith("fig-heat-speedup-") for i in ids) and any(i.startswith("fig-ecdf-mean-cpu-") for i in ids)
    assert 'id="answer-table"' in text and (data.sweep / "answer.parquet").is_file()
    kind, runs, sweep = classify([data.sweep])
    assert {r.label for r in runs} == {"N=1, M=4", "N=1, M=8", "N=6, M=4", "N=6, M=8"}
    assert sweep is not None and sweep.grid_keys == ["evolution.n_sync", "cluster.cores"]
    # heatmap cells: N rows x M columns, median of the final fitness over the two seeds
    spec = json.loads(re.search(r'data-figure="fig-heat-fitness">(.*?)</script>', text).group(1))
    assert spec["data"][0]["type"] == "heatmap"
    assert spec["data"][0]["x"] == ["4", "8"] and spec["data"][0]["y"] == ["1", "6"]


def test_report_targets(data, tmp_path, capsys):
    out = tmp_path / "t.html"
    assert main(["report", str(data.sweep), "--out", str(out), "--targets", "0.55,0.6"]) == 0
    err = capsys.readouterr().err
    assert "asyncevo report: warning: " in err and "fewer than 4 runs" in err  # printed as well as shown
    text = out.read_text()
    assert "Targets 0.55, 0.6 (as given)" in text and "fig-heat-speedup-0.55" in text
    one_line_error(capsys, ["report", str(data.sweep), "--out", str(out), "--targets", "x"], "--targets 'x'")
    assert "Design warnings" in text and "fewer than 4 runs" in text


def test_sweep_default_out(data, tmp_path):
    sweep = tmp_path / "sweep"
    import shutil

    shutil.copytree(data.sweep, sweep)
    assert main(["report", str(sweep)]) == 0
    assert (sweep / "report.html").is_file()


def one_line_error(capsys, argv: list[str], message: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert message in err, err


def test_neither_run_nor_sweep(tmp_path, capsys):
    one_line_error(capsys, ["report", str(tmp_path)], "neither a run directory")
    one_line_error(capsys, ["report", str(tmp_path / "missing")], "does not exist")
    (tmp_path / "f.txt").write_text("x")
    one_line_error(capsys, ["report", str(tmp_path / "f.txt")], "is not a directory")


def test_incomplete_run(data, tmp_path, capsys):
    run = copy_run(data.run_async, tmp_path / "r")
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["status"] = "running"
    (run / "manifest.json").write_text(json.dumps(manifest))
    one_line_error(capsys, ["report", str(run)], "is not a complete run (status 'running')")
    (run / "manifest.json").write_text("{not json")
    one_line_error(capsys, ["report", str(run)], "not valid JSON")


def test_missing_or_damaged_parquet(data, tmp_path, capsys):
    run = copy_run(data.run_async, tmp_path / "r")
    (run / "pool.parquet").unlink()
    one_line_error(capsys, ["report", str(run)], "has no pool.parquet")
    run2 = copy_run(data.run_async, tmp_path / "r2")
    (run2 / "robots.parquet").write_bytes(b"not a parquet file")
    one_line_error(capsys, ["report", str(run2)], "is not the table this run wrote")  # its sha256 tells first
    run3 = copy_run(data.run_async, tmp_path / "r3")
    pl.read_parquet(run3 / "pool.parquet").drop("time").write_parquet(run3 / "pool.parquet")
    one_line_error(capsys, ["report", str(run3)], "pool.parquet is not the table this run wrote")


def test_bad_sweeps(data, tmp_path, capsys):
    import shutil

    sweep = tmp_path / "s"
    shutil.copytree(data.sweep, sweep)
    victim = pl.read_parquet(sweep / "summary.parquet")["run"][0]
    shutil.rmtree(sweep / victim)
    one_line_error(capsys, ["report", str(sweep)], f"run {victim} listed in summary.parquet is missing")
    (sweep / "summary.parquet").write_bytes(b"garbage")
    one_line_error(capsys, ["report", str(sweep)], "is not a readable parquet file")
    one_line_error(capsys, ["report", str(data.sweep), str(data.run_async)], "give one sweep directory on its own")


def test_bad_out_and_duplicates(data, tmp_path, capsys):
    one_line_error(capsys, ["report", str(data.run_async), "--out", str(tmp_path / "r.txt")], "expected a file name ending in .html")
    one_line_error(capsys, ["report", str(data.run_async), "--out", str(tmp_path / "no" / "r.html")], "does not exist")
    one_line_error(capsys, ["report", str(data.run_async), str(data.run_async), "--out", str(tmp_path / "r.html")], "given twice")
    with pytest.raises(UserError):
        write_run_report(tmp_path)


def test_a_report_among_a_runs_records_or_in_a_run_being_written_is_refused(data, tmp_path, capsys):
    """The run's segments folder holds its records, and a run being written is its writer's alone: a
    report goes next to the run (or at a finished run's top level); nothing is written where refused."""
    from asyncevo.record.lock import RunLock

    run = copy_run(data.run_async, tmp_path / "run")
    before = sorted(p.relative_to(run) for p in run.rglob("*"))
    for out in (run / "segments" / "r.html", run / "notes" / "r.html"):
        out.parent.mkdir(exist_ok=True)
        assert main(["report", str(run), "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"is inside the run directory {run.resolve()}" in err and "write it next to the run" in err, err
        assert not out.exists()
    (run / "notes").rmdir()
    with RunLock(run):
        assert main(["report", str(run), "--out", str(run / "mine.html")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "is being written by process" in err and "write it next to the run" in err, err
        assert not (run / "mine.html").exists()
    assert sorted(p.relative_to(run) for p in run.rglob("*")) == before
    assert main(["report", str(run), "--out", str(run / "mine.html")]) == 0  # finished, no writer: its top level
    assert main(["report", str(run), "--out", str(tmp_path / "beside.html")]) == 0


def test_a_file_is_not_written_over_another_runs_or_sweeps_own(tmp_path):
    """A picture or another input's report does not replace a run's or a sweep's report, nor go among a run's
    records; a directory's own report still goes there."""
    import shutil

    from asyncevo.errors import UserError
    from asyncevo.report.build import check_out, check_not_anothers
    from asyncevo.runner import check_output_outside_runs

    run = tmp_path / "run"
    shutil.copytree(Path(__file__).resolve().parent / "data" / "flat_layout" / "complete", run)
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "summary.parquet").write_bytes(b"")
    assert check_out(run / "report.html", of=run) == run / "report.html"
    with pytest.raises(UserError, match="is a run directory, and this file is not its report"):
        check_out(run / "report.html", of=sweep)
    with pytest.raises(UserError, match="is a run directory, and this file is not its report"):
        check_not_anothers(run / "body.html")
    with pytest.raises(UserError, match="would replace the sweep .*report.html"):
        check_not_anothers(sweep / "report.html")
    check_not_anothers(sweep / "body.html")  # beside the sweep's files: its own name
    check_out(sweep / "report.html", of=sweep)
    with pytest.raises(UserError, match="is a sweep directory; write into a new folder"):
        check_output_outside_runs(sweep)


def test_show_refuses_a_runs_report_and_its_records(tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(Path(__file__).resolve().parent / "data" / "flat_layout" / "complete", run)
    before = (run / "manifest.json").read_bytes()
    for out, message in ((run / "report.html", "is a run directory"), (run / "segments" / "x.html", "inside the run directory")):
        done = subprocess.run([sys.executable, "-m", "asyncevo", "show", "body", "--seed", "1", "--out", str(out)],
                              capture_output=True, text=True)
        assert done.returncode != 0 and message in done.stderr and "Traceback" not in done.stderr, done.stderr
        assert not out.exists()
    assert (run / "manifest.json").read_bytes() == before
