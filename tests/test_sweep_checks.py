"""sweep_checks: a Sweep made in Python is checked as a sweep file is (seeds, grid, variants, levels and
targets), each a one-line UserError naming the value, before anything is planned or written."""

from __future__ import annotations

from pathlib import Path

import re

import pytest

from asyncevo.errors import UserError
from asyncevo.sweep import Sweep
from asyncevo.sweep_checks import check_design


@pytest.mark.parametrize("kwargs, message", [
    ({"grid": {"cluster.cores": []}}, 'grid."cluster.cores" must be a non-empty list of values, not []'),
    ({"grid": {"cluster.cores": 8}}, 'grid."cluster.cores" must be a non-empty list of values, not 8'),
    ({"grid": {"cluster.cores": "8"}}, "not '8'"),
    ({"grid": [("cluster.cores", [1])]}, "grid must be a dict"),
    ({"seeds": []}, "seeds must be a non-empty list of non-negative integers, not []"),
    ({"seeds": "1-2"}, "not '1-2'"),
    ({"seeds": [1, -3]}, "seeds: -3"),
    ({"seeds": [1.5]}, "seeds: 1.5"),
    ({"variants": {"a": 1}}, "variants.a must be a table of overrides"),
    ({"targets": []}, "targets"),
])
def test_a_sweep_made_in_python_is_checked_as_its_file_would_be(kwargs, message):
    with pytest.raises(UserError, match=f"^Sweep: .*{re.escape(message)}"):
        Sweep(base={}, **kwargs)


def test_a_good_sweep_passes_and_ranges_are_lists_of_values():
    sweep = Sweep(base={}, grid={"evolution.n_sync": range(1, 3)}, seeds=range(1, 4))
    assert len(sweep.points()) == 6


def test_a_sweep_file_and_a_sweep_share_the_rule(tmp_path: Path):
    scenario = tmp_path / "s.toml"
    scenario.write_text("")
    (tmp_path / "w.toml").write_text('base = "s.toml"\nseeds = []\n')
    with pytest.raises(UserError, match="w.toml: seeds must be a non-empty list"):
        Sweep.from_toml(tmp_path / "w.toml")
    with pytest.raises(UserError, match=r"^here: grid\.\"k\""):
        check_design("here", [1], {"k": []}, {})
