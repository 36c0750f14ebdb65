"""cma_fast: pycma's ask/tell without the glue, equal to pycma's own ask/tell bit for bit (the "slow" runs
call the inherited ``ask``/``tell`` of the same lean class, itself tested equal to plain pycma)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from asyncevo.learning import CMAAdapter
from asyncevo.learning.cma_adapter import _construct, _LeanCMA, cma, cma_options, pycma_instance
from asyncevo.learning.cma_fast import _max_over_min


def _ranks(x: np.ndarray, n: int) -> list[float]:
    """Ranks (as floats, 0 = best) of an ill-conditioned ellipsoid around 0.3: C becomes anisotropic."""
    f = np.sum((x - 0.3) ** 2 * np.logspace(0, 3, n), axis=1)
    return [float(v) for v in np.argsort(np.argsort(f))]


def _state(es) -> list[np.ndarray]:
    return [es.mean, es.sm.C, es.sm.B, es.sm.D, es.pc, es.pc2, es.adapt_sigma.ps, np.asarray(es.sigma),
            np.asarray(es.sigma_vec.scaling), np.asarray([es.countiter, es.countevals, es.sm.count_eigen])]


def _run(es, iters: int, fast: bool) -> list[np.ndarray]:
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(iters):
            x = es.fast_ask() if fast else np.asarray(es.ask())
            assert x is not None
            values = _ranks(x, es.N)
            if fast:
                es.fast_tell(x, values)
            else:
                es.tell(list(x), values)
            out.append(x.copy())
    return out


@pytest.mark.parametrize("n, popsize, lazy_gap", [(120, 10, 12.0), (120, 40, 3.0), (67, 20, 0.0), (8, 10, 1.0)])
def test_fast_ask_and_tell_equal_pycmas_bit_for_bit(n: int, popsize: int, lazy_gap: float) -> None:
    a = pycma_instance(np.full(n, 0.1), 1.0, popsize, np.random.default_rng(5), lazy_gap)
    b = pycma_instance(np.full(n, 0.1), 1.0, popsize, np.random.default_rng(5), lazy_gap)
    assert a.fast_supported()
    slow, fast = _run(a, 40, fast=False), _run(b, 40, fast=True)
    for x, y in zip(slow, fast):
        assert np.array_equal(x, y)
    assert b.sm.count_eigen >= 2  # eigendecompositions happened on the way
    for u, v in zip(_state(a), _state(b)):
        assert np.array_equal(u, v)


def _linear_ranks(x: np.ndarray, n: int) -> list[float]:
    """Ranks on a linear slope: systematic selection, a long evolution path (hsig stalls the rank-one update)."""
    return [float(v) for v in np.argsort(np.argsort(-x @ np.linspace(1.0, 2.0, n)))]


def _step_by_step(a, b, iters: int, ranks) -> int:
    """Run pycma's ask/tell on ``a`` and the fast ones on ``b``; every sample and the whole state equal after
    every iteration; returns how many iterations stalled the rank-one update (hsig false)."""
    stalls = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(iters):
            x, y = np.asarray(a.ask()), b.fast_ask()
            assert np.array_equal(x, y)
            values = ranks(x, a.N)
            a.tell(list(x), values)
            b.fast_tell(y, values)
            for u, v in zip(_state(a), _state(b)):
                assert np.array_equal(u, v)
            assert a.adapt_sigma.delta == b.adapt_sigma.delta and np.array_equal(a.isotropic_mean_shift, b.isotropic_mean_shift)
            stalls += not a.adapt_sigma.hsig(a)
    return stalls


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("n, popsize", [(120, 10), (120, 20), (67, 40), (170, 10), (10, 8), (30, 13)])
def test_fast_path_equals_pycma_every_iteration_over_seeds_and_sizes(seed: int, n: int, popsize: int) -> None:
    rng = np.random.default_rng(seed)
    lazy_gap = float(rng.choice([0.0, 1.0, 2.5, 12.0]))
    mean, sigma0 = rng.uniform(-1, 1, n), float(rng.choice([0.3, 1.0, 2.0]))
    a = pycma_instance(mean, sigma0, popsize, np.random.default_rng([seed, 1]), lazy_gap)
    b = pycma_instance(mean, sigma0, popsize, np.random.default_rng([seed, 1]), lazy_gap)
    assert b.fast_supported()
    stalls = _step_by_step(a, b, 15, _linear_ranks) + _step_by_step(a, b, 25, _ranks)
    assert stalls < 40


def test_the_step_by_step_comparison_sees_hsig_stalls_and_a_one_bit_change() -> None:
    a = pycma_instance(np.zeros(20), 1.0, 10, np.random.default_rng(1), 0.0)
    b = pycma_instance(np.zeros(20), 1.0, 10, np.random.default_rng(1), 0.0)
    assert _step_by_step(a, b, 10, _linear_ranks) > 0  # the linear slope exercises the stalled branch
    b.adapt_sigma.ps[3] = np.nextafter(b.adapt_sigma.ps[3], np.inf)
    with pytest.raises(AssertionError):
        _step_by_step(a, b, 3, _ranks)


def _instance(condition: list[float], n: int = 6, cls=_LeanCMA):
    opts = cma_options(n, 8, np.random.default_rng(3), 0.0)
    opts["conditioncov_alleviate"] = condition
    return _construct(np.zeros(n), 1.0, opts, cls)


def test_alleviation_in_coordinates_follows_pycma() -> None:
    a, b = _instance([20.0, 1e12]), _instance([20.0, 1e12])
    assert b.fast_supported()
    slow, fast = _run(a, 60, fast=False), _run(b, 60, fast=True)
    assert np.ndim(b.sigma_vec.scaling) == 1  # the scaling moved into sigma_vec at least once
    for x, y in zip(slow, fast):
        assert np.array_equal(x, y)
    for u, v in zip(_state(a), _state(b)):
        assert np.array_equal(u, v)


def test_a_genotype_phenotype_map_hands_over_to_pycma() -> None:
    es = _instance([1e8, 30.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(200):
            before = es.countiter
            x = es.fast_ask()
            if x is None:
                assert es.countiter == before and es.number_of_solutions_asked == 0
                es.ask()  # pycma's own path works from this state on (it introduces the map)
                assert not es.gp.isidentity and es.fast_ask() is None
                return
            es.fast_tell(x, _ranks(x, es.N))
    pytest.fail("the condition limit was never reached")


def test_unsupported_configurations_are_refused() -> None:
    opts = cma_options(5, 8, np.random.default_rng(0), 0.0)
    assert _construct(np.zeros(5), 1.0, opts).fast_supported()
    for key, value in (("bounds", [-1, 1]), ("CMA_elitist", True), ("CMA_mirrors", 1), ("CMA_diagonal", True),
                       ("integer_variables", [0])):
        o = dict(opts, **{key: value})
        assert not _construct(np.zeros(5), 1.0, o).fast_supported(), key


def test_adapter_fast_and_pycma_paths_give_the_same_run() -> None:
    streams = []
    for fast in (True, False):
        ad = CMAAdapter(np.full(40, 0.2), 0.5, 10, np.random.default_rng(9), lazy_factor=5.0, fast=fast)
        out = []
        for _ in range(30):
            geno, pheno = ad.ask()
            out.append(pheno)
            ad.tell(np.argsort(np.argsort(np.sum((pheno - 0.5) ** 2, axis=1))))
        streams.append((out, ad.mean, ad.sigma, ad.covariance))
    (o1, m1, s1, c1), (o2, m2, s2, c2) = streams
    assert all(np.array_equal(x, y) for x, y in zip(o1, o2))
    assert np.array_equal(m1, m2) and s1 == s2 and np.array_equal(c1, c2)


def test_the_condition_in_coordinates_is_numpys_max_over_min() -> None:
    rng = np.random.default_rng(4)
    for x in (rng.uniform(0.1, 3.0, 50), np.array([2.0]), np.array([1.0, 0.0]), np.array([1.0, np.nan, 3.0])):
        with np.errstate(divide="ignore", invalid="ignore"):
            expected = x.max() / x.min()
        assert np.array_equal(_max_over_min(x), expected, equal_nan=True)
    assert _max_over_min(np.diag(np.diag([4.0, 1.0, 2.0]))) == 4.0  # a strided diagonal view


def test_the_fast_path_sees_when_b_stops_being_the_identity() -> None:
    es = pycma_instance(np.zeros(12), 1.0, 8, np.random.default_rng(2), 3.0)
    seen = []
    for _ in range(8):
        x = es.fast_ask()
        seen.append(es._unit_b())
        es.fast_tell(x, _ranks(x, es.N))
    assert seen[0] and not seen[-1] and es.sm.count_eigen >= 1  # pycma's B before and after an eigendecomposition
