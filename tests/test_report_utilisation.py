"""Core utilisation over time, by hand."""

import polars as pl
import pytest

from asyncevo.report.utilisation import utilisation_over_time


def test_utilisation_by_hand():
    jobs = pl.DataFrame({"t_start": [0.0, 0.0, 2.0], "t_end": [2.0, 1.0, 4.0]})
    u = utilisation_over_time(jobs, cores=2, bins=4)
    assert u["t_start_s"].to_list() == [0.0, 1.0, 2.0, 3.0]
    assert u["utilisation"].to_list() == pytest.approx([1.0, 0.5, 0.5, 0.5])


def test_utilisation_of_nothing_is_an_empty_table():
    assert utilisation_over_time(pl.DataFrame({"t_start": [0.0], "t_end": [0.0]}), cores=4).height == 0


def test_the_report_does_not_import_the_engine():
    import subprocess
    import sys

    code = "import sys, asyncevo.report.metrics; print('simpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "False"
