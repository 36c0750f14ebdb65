"""Statistics over replicate runs against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import polars as pl
import pytest

from asyncevo.report import statistics as m


def test_step_sample_and_replicate_bands_by_hand():
    assert m.step_sample(np.array([1.0, 3.0]), np.array([0.1, 0.3]), np.array([0.0, 1.0, 2.0, 3.0, 4.0])) == pytest.approx(
        [math.nan, 0.1, 0.1, 0.3, math.nan], nan_ok=True)
    curves = pl.DataFrame({"variant": ["a"] * 4, "run": ["r1", "r1", "r2", "r2"], "x": [1.0, 3.0, 2.0, 3.0], "y": [0.1, 0.3, 0.2, 0.4]})
    b = m.replicate_bands(curves, "x", "y", integer=True)
    assert b["x"].to_list() == [1.0, 2.0, 3.0]
    assert b["n"].to_list() == [1, 2, 2]
    assert b["median"].to_list() == pytest.approx([0.1, 0.15, 0.35])
    assert b["q25"].to_list() == pytest.approx([0.1, 0.125, 0.325])
    assert b["q75"].to_list() == pytest.approx([0.1, 0.175, 0.375])


def test_median_with_unreached():
    assert m.median_with_unreached([1.0, None, 3.0]) == 3.0
    assert m.median_with_unreached([None, float("nan"), 1.0]) == math.inf
    assert math.isnan(m.median_with_unreached([]))


def test_mann_whitney_by_hand():
    r = m.mann_whitney([1, 2, 3, 4], [5, 6, 7, 8])
    assert (r["u"], r["a12"], r["rank_biserial"], r["magnitude"], r["note"]) == (0.0, 0.0, -1.0, "large", "")
    assert r["p"] == pytest.approx(2 / 70)  # exact: 2 of the 70 splits are as extreme
    assert r["a12_lo"] == 0.0 and r["a12_hi"] == 0.0  # every resample keeps the groups apart
    r = m.mann_whitney([1, 2], [2, 3])  # one tie (2 = 2) counts half
    assert r["u"] == 0.5 and r["a12"] == pytest.approx(0.125)
    r = m.mann_whitney([1, 1, 1, 1], [1, 1, 1, 1, float("nan")])
    assert (r["n_b"], r["a12"], r["p"], r["magnitude"]) == (4, 0.5, 1.0, "negligible")
    assert math.isnan(m.mann_whitney([], [1.0])["p"])
    assert [m.a12_magnitude(v) for v in (0.55, 0.6, 0.3, 0.1)] == ["negligible", "small", "medium", "large"]


def test_no_test_below_four_runs_per_group():
    # 3 vs 3 completely separated: the smallest two-sided p is 0.1, so no test is made, and it says so
    r = m.mann_whitney([1, 2, 3], [4, 5, 6])
    assert math.isnan(r["p"]) and math.isnan(m.holm([r["p"]])[0])
    assert r["note"] == m.TOO_FEW and "fewer than 4" in r["note"]
    assert r["a12"] == 0.0  # the effect size is still given
    t = m.pairwise_tests(pl.DataFrame({"variant": ["a"] * 3 + ["b"] * 5, "x": [1.0, 2, 3, 4, 5, 6, 7, 8]}), ["x"])
    assert math.isnan(t["p"][0]) and t["note"][0] == m.TOO_FEW


def test_a12_interval_is_seeded_and_covers_the_estimate():
    a, b = np.array([1.0, 3, 5, 7, 9]), np.array([2.0, 4, 6, 8, 10])
    lo, hi = m.a12_interval(a, b)
    assert (lo, hi) == m.a12_interval(a, b)  # the same data give the same interval
    assert lo <= m.a12(a, b) <= hi and 0.0 <= lo < hi <= 1.0
    assert m.a12(np.array([math.inf]), np.array([1.0])) == 1.0  # not reached ranks after every reached value


def test_one_factor_pairs_only():
    factors = {"N=1, M=4": {"n": 1, "m": 4}, "N=6, M=4": {"n": 6, "m": 4}, "N=1, M=8": {"n": 1, "m": 8}, "N=6, M=8": {"n": 6, "m": 8}}
    pairs = m.one_factor_pairs(factors)
    assert ("N=1, M=4", "N=6, M=8", "n") not in pairs and len(pairs) == 4
    assert {(a, b) for a, b, f in pairs if f == "n"} == {("N=1, M=4", "N=6, M=4"), ("N=1, M=8", "N=6, M=8")}


def test_holm_by_hand():
    assert m.holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert m.holm([float("nan"), 0.02]) == pytest.approx([math.nan, 0.02], nan_ok=True)
    assert m.holm([0.5, 0.6]) == pytest.approx([1.0, 1.0])


def test_pairwise_tests_all_pairs_and_baseline():
    values = pl.DataFrame({"variant": ["a"] * 4 + ["b"] * 4 + ["c"] * 4, "x": [1, 2, 3, 4, 5, 6, 7, 8, 1, 2, 3, 4]}, schema_overrides={"x": pl.Float64})
    t = m.pairwise_tests(values, ["x"])
    assert t.select("a", "b").rows() == [("a", "b"), ("a", "c"), ("b", "c")]
    assert t["a12"].to_list() == pytest.approx([0.0, 0.5, 1.0])
    assert t["median_a"].to_list() == pytest.approx([2.5, 2.5, 6.5])
    assert t["p_holm"].to_list() == pytest.approx(m.holm(t["p"].to_list()))
    t = m.pairwise_tests(values, ["x"], baseline="c", order=["c", "a", "b"])
    assert t.select("a", "b").rows() == [("c", "a"), ("c", "b")]
    assert m.pairwise_tests(values.filter(pl.col("variant") == "a"), ["x"]).height == 0
    t = m.pairwise_tests(values, ["x"], pairs=[("a", "b", "n")])
    assert t.select("a", "b").rows() == [("a", "b")] and t["p_holm"][0] == pytest.approx(t["p"][0])
