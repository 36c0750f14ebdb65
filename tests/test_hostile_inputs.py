"""Every hostile case of issue 20 (``tests/hostile_cases.py``), each its own test in a real process:
the exit code (2 for bad input, 130/143 for signals) and one-line message expected, no traceback,
nothing left behind, the existing run untouched; a scenario (a second writer, a signal, damaged
records) ends as the issue asks."""

from __future__ import annotations

import pytest

from hostile_cases import CASES, verdict, workspace


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    return workspace(tmp_path_factory.mktemp("hostile"))


def test_the_table_holds_every_case_once():
    assert len(CASES) >= 35 and len({c.name for c in CASES}) == len(CASES)


PARAMS = [pytest.param(c, id=c.name, marks=[pytest.mark.slow] if c.scenario else []) for c in CASES]


@pytest.mark.parametrize("case", PARAMS)
def test_hostile_case_is_handled(case, ws):
    result, detail = verdict(case, ws)
    if result == "skipped":
        pytest.skip(detail)
    assert result == "handled", detail
