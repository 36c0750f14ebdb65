"""report.run_report: a run's headline rows and tables say what the run did not record, never a made-up
number (a run recorded before asyncevo wrote its wall clock, or a pool that never updated)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from asyncevo.report.html import table_html
from asyncevo.report.run_report import run_summary_rows, run_tables
from asyncevo.results import Run

FLAT = Path(__file__).resolve().parent / "data" / "flat_layout" / "complete"
WALL = "real wall-clock of the run (s)"


def _run_without(tmp_path: Path, key: str) -> Run:
    out = tmp_path / "run"
    shutil.copytree(FLAT, out)
    manifest = json.loads((out / "manifest.json").read_text())
    del manifest[key]
    (out / "manifest.json").write_text(json.dumps(manifest))
    return Run(out)


def test_a_recorded_wall_clock_is_its_number() -> None:
    rows = dict((r[0], r[1]) for r in run_summary_rows(Run(FLAT)))
    assert rows[WALL] == json.loads((FLAT / "manifest.json").read_text())["wall_clock_s"]


def test_a_missing_wall_clock_reads_not_recorded_in_the_report_and_its_csv(tmp_path: Path) -> None:
    run = _run_without(tmp_path, "wall_clock_s")
    rows = dict((r[0], r[1]) for r in run_summary_rows(run))
    assert rows[WALL] == "not recorded"
    assert "nan" not in table_html(["what", "value"], run_summary_rows(run), text_columns=2)
    summary = run_tables(run)["summary"]
    assert dict(zip(summary["what"], summary["value"]))[WALL] == "not recorded"


def test_a_missing_number_is_an_empty_cell_in_the_summary_csv(monkeypatch) -> None:
    from asyncevo.report import run_report

    rows = run_summary_rows(Run(FLAT))
    values = [str(v) for v in run_tables(Run(FLAT))["summary"]["value"]]
    assert "nan" not in values and "None" not in values and values == [str(r[1]) for r in rows]
    # a number the run does not have (nan: a pool that never updated has no final mean) is an empty cell
    monkeypatch.setattr(run_report, "run_summary_rows", lambda run: [["final pool mean fitness", float("nan")], ["robots born", 3]])
    summary = run_tables(Run(FLAT))["summary"]
    assert summary["value"].to_list() == ["", "3"]


def test_a_run_in_progress_has_no_real_time_yet(tmp_path: Path) -> None:
    out = tmp_path / "run"
    shutil.copytree(FLAT, out)
    manifest = json.loads((out / "manifest.json").read_text())
    (out / "manifest.json").write_text(json.dumps({**manifest, "status": "running", "wall_clock_s": 0.0}))
    from asyncevo.record.rundir import RunDir

    assert RunDir(out).real_time_s is None  # 0.0 is the time of its first manifest write, not its real time
    assert RunDir(FLAT).real_time_s == manifest["wall_clock_s"]
