"""cma_options: pycma's evaluated options, the strings that cannot depend on (N, popsize) evaluated once."""

from __future__ import annotations

import pickle
import warnings

import pytest

from asyncevo.learning.cma_adapter import _QUIET, cma
from asyncevo.learning.cma_options import OptionValues, is_fixed


def _pycma(inopts: dict, n: int, popsize: int) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        opts = cma.CMAOptions(dict(inopts, popsize=popsize)).complement()
        opts.evalall({"N": n})
    return dict(opts)


def _same_values(a: dict, b: dict) -> None:
    assert list(a) == list(b)
    for key in a:
        x, y = a[key], b[key]
        assert type(x) is type(y), key
        assert x is y or pickle.dumps(x) == pickle.dumps(y), (key, x, y)


@pytest.mark.parametrize("inopts", [_QUIET, {"verbose": -9, "CMA_active": "False", "tolx": "1e-3 * N"}])
def test_values_equal_pycmas_evaluation_over_dimensions_and_population_sizes(inopts) -> None:
    values = OptionValues(inopts)
    for n in (2, 3, 12, 67, 120, 301):
        for popsize in (2, 5, 10, 20, 40, 80, 160):
            _same_values(_pycma(inopts, n, popsize), values.evaluate(n, popsize))


def test_the_dependent_strings_are_evaluated_each_time() -> None:
    values = OptionValues(_QUIET)
    a, b = values.evaluate(10, 10), values.evaluate(200, 40)
    assert a["tolstagnation"] != b["tolstagnation"] and a["verb_log_expensive"] != b["verb_log_expensive"]
    assert a["CMA_mirrors"] is b["CMA_mirrors"] is False and a["popsize"] == 10 and b["popsize"] == 40


@pytest.mark.parametrize("text, fixed", [
    ("True  # comment with N", True), ("np.inf", True), ("BoundTransform", True), ("[1e-9, 20, 0.1]", True),
    ("int(100 + 100 * N**1.5 / popsize)", False), ("popsize < 6", False), ("dim", False),
    ("np.random.randn", False), ("time", False), ("cma_signals.in", False), ("", False),
])
def test_is_fixed_reads_the_compiled_names(text: str, fixed: bool) -> None:
    assert is_fixed(text) is fixed
