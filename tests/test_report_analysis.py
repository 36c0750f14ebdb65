"""analysis/study_figures.py rebuilds figures and tables from a sweep directory."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import plotly.io as pio
import polars as pl
import pytest
from test_report_data import report_data

ROOT = Path(__file__).resolve().parents[1]


def load_script():
    spec = importlib.util.spec_from_file_location("study_figures", ROOT / "analysis" / "study_figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_study_figures_from_a_sweep(tmp_path, capsys):
    script = load_script()
    out = tmp_path / "study"
    assert script.main([str(report_data().sweep), "--out", str(out), "--baseline", "N=1, M=4"]) == 0
    assert '"runs": 8' in capsys.readouterr().out
    runs = pl.read_csv(out / "tables" / "runs.csv")
    assert runs.height == 8 and {"final_fitness", "top_behaviour_variance", "bias_ratio", "t_to_0.5"} <= set(runs.columns)
    variants = pl.read_csv(out / "tables" / "variants.csv")
    assert variants["variant"].to_list() == ["N=1, M=4", "N=1, M=8", "N=6, M=4", "N=6, M=8"]
    assert (variants["runs"] == 2).all()
    tests = pl.read_csv(out / "tables" / "tests.csv")
    assert set(tests["a"]) == {"N=1, M=4"} and tests.height == 3 * 4
    assert (out / "tables" / "tests.md").read_text().startswith("| metric | a | b |")
    for key in ("variant-fitness", "boxes", "heat-fitness", "heat-time", "heat-util", "fitness-time-per-n"):
        fig = pio.read_json(out / "figures" / f"{key}.json")
        assert fig.layout.title.text
    assert (out / "study.html").stat().st_size > 1e6


def test_study_figures_bad_input(tmp_path, capsys):
    script = load_script()
    assert script.main([str(report_data().run_async), "--out", str(tmp_path / "o")]) == 2
    assert "one run has no variants" in capsys.readouterr().err
    assert script.main([str(report_data().sweep), "--out", str(tmp_path / "o"), "--baseline", "nope"]) == 2
    assert "not a variant" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        script.main([])
