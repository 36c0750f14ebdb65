"""The pycma adapter: own random source, cached options, silence (the bounds map: test_learning_box_transform)."""

from __future__ import annotations

import copy
import os
import types

import numpy as np
import pytest

from asyncevo.learning import BoxTransform, CMAAdapter, cma_adapter
from asyncevo.learning.cma_adapter import _QUIET, _GeneratorRandn, cma, pycma_lazy_gap


def stream(adapter: CMAAdapter, iters: int) -> list[np.ndarray]:
    out = []
    for _ in range(iters):
        geno, pheno = adapter.ask()
        out.append(pheno)
        f = np.sum((pheno - 0.3) ** 2, axis=1)
        adapter.tell(np.argsort(np.argsort(f, kind="stable"), kind="stable"))
    return out


def test_cached_options_give_the_same_run_as_a_fresh_evaluation() -> None:
    mean = np.linspace(-0.5, 0.5, 12)
    a = CMAAdapter(mean, 1.0, 10, np.random.default_rng(5), cached_options=True)
    b = CMAAdapter(mean, 1.0, 10, np.random.default_rng(5), cached_options=False)
    for x, y in zip(stream(a, 25), stream(b, 25)):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.covariance, b.covariance)
    assert a.sigma == b.sigma
    c = CMAAdapter(mean, 1.0, 10, np.random.default_rng(5), lazy_gap=3)  # a set option is honoured too
    d = CMAAdapter(mean, 1.0, 10, np.random.default_rng(5), lazy_gap=3, cached_options=False)
    for x, y in zip(stream(c, 10), stream(d, 10)):
        np.testing.assert_array_equal(x, y)


def test_samples_come_from_the_given_generator_only(monkeypatch) -> None:
    def boom(*args, **kwargs):
        raise AssertionError("numpy's global RNG was used")

    for name in ("seed", "randn", "rand", "random", "normal", "uniform", "randint", "get_state", "set_state",
                 "standard_normal", "permutation", "shuffle", "choice"):
        monkeypatch.setattr(np.random, name, boom)
    mean = np.zeros(8)
    a = stream(CMAAdapter(mean, 1.0, 10, np.random.default_rng(1)), 15)
    b = stream(CMAAdapter(mean, 1.0, 10, np.random.default_rng(1)), 15)
    c = stream(CMAAdapter(mean, 1.0, 10, np.random.default_rng(2)), 15)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0], c[0])
    # the first sample is mean + sigma0 * N(0, I) drawn from the generator, mapped into bounds (pycma
    # perturbs its initial eigenvalues by ~1e-4 to keep them distinct, hence the tolerance)
    rng = np.random.default_rng(1)
    np.testing.assert_allclose(a[0], BoxTransform(-1, 1)(rng.standard_normal((10, 8))), rtol=0, atol=1e-3)


def test_converges_on_a_bounded_sphere_silently(tmp_path, capfd, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    state = np.random.get_state()
    adapter = CMAAdapter(np.full(10, -0.8), 1.0, 10, np.random.default_rng(0))
    phenos = stream(adapter, 200)
    assert adapter.iterations == 200
    np.testing.assert_allclose(adapter.mean, 0.3, atol=1e-3)
    assert np.sum((phenos[-1] - 0.3) ** 2, axis=1).min() < 1e-5
    after = np.random.get_state()
    assert state[0] == after[0] and np.array_equal(state[1], after[1]) and state[2:] == after[2:]
    assert os.listdir(tmp_path) == []
    assert capfd.readouterr() == ("", "")


def test_protocol_errors() -> None:
    adapter = CMAAdapter(np.zeros(5), 0.5, 6, np.random.default_rng(0))
    with pytest.raises(RuntimeError):
        adapter.tell(np.arange(6))
    adapter.ask()
    with pytest.raises(RuntimeError):
        adapter.ask()
    with pytest.raises(ValueError):
        adapter.tell(np.array([0, 0, 1, 2, 3, 4]))
    adapter.tell(np.arange(6)[::-1])
    with pytest.raises(ValueError):
        CMAAdapter(np.zeros(1), 0.5, 6, np.random.default_rng(0))
    with pytest.raises(ValueError):
        CMAAdapter(np.full(3, 2.0), 0.5, 6, np.random.default_rng(0))  # mean outside the bounds


@pytest.mark.parametrize("n, popsize", [(10, 10), (67, 10), (120, 10), (120, 40)])
def test_lazy_gap_is_pycmas_own_default_times_the_factor(n: int, popsize: int) -> None:
    es = cma.CMAEvolutionStrategy(np.zeros(n), 1.0, dict(_QUIET, popsize=popsize,
                                                          randn=_GeneratorRandn(np.random.default_rng(0))))
    assert pycma_lazy_gap(n, popsize) == es.sm.lazy_update_gap
    mean = np.zeros(n)
    assert CMAAdapter(mean, 1.0, popsize, np.random.default_rng(0)).lazy_gap == es.sm.lazy_update_gap
    five = CMAAdapter(mean, 1.0, popsize, np.random.default_rng(0), lazy_factor=5.0)
    assert five.lazy_gap == 5.0 * es.sm.lazy_update_gap and five._es.sm.lazy_update_gap == five.lazy_gap
    assert CMAAdapter(mean, 1.0, popsize, np.random.default_rng(0), lazy_gap=7, lazy_factor=5.0).lazy_gap == 7.0


@pytest.mark.parametrize("n, popsize, lazy_gap", [(12, 10, None), (40, 20, 2.0), (120, 10, None), (5, 40, 0.0)])
def test_a_copied_lean_instance_runs_as_a_fresh_plain_pycma(n, popsize, lazy_gap) -> None:
    rng = np.random.default_rng(n)
    for _ in range(2):  # the second copy of the same pristine instance: nothing leaked from the first
        mean = rng.uniform(-1, 1, n)
        seed = int(rng.integers(1 << 30))
        a = CMAAdapter(mean, 0.7, popsize, np.random.default_rng(seed), lazy_gap=lazy_gap, lazy_factor=5.0)
        b = CMAAdapter(mean, 0.7, popsize, np.random.default_rng(seed), lazy_gap=lazy_gap, lazy_factor=5.0,
                       reuse=False)
        assert type(b._es) is cma.CMAEvolutionStrategy and type(a._es) is not cma.CMAEvolutionStrategy
        for x, y in zip(stream(a, 30), stream(b, 30)):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(a.covariance, b.covariance)
        np.testing.assert_array_equal(a.mean, b.mean)
        assert a.sigma == b.sigma and a.iterations == b.iterations == 30


def test_copies_draw_from_their_own_generators_only() -> None:
    mean = np.zeros(6)
    a = CMAAdapter(mean, 1.0, 10, np.random.default_rng(1))
    b = CMAAdapter(mean, 1.0, 10, np.random.default_rng(2))
    a_first = a.ask()[1]
    c = CMAAdapter(mean, 1.0, 10, np.random.default_rng(1))  # unaffected by a's and b's draws
    np.testing.assert_array_equal(c.ask()[1], a_first)
    assert not np.array_equal(b.ask()[1], a_first)


def _arrays(es) -> dict[str, tuple]:
    """Every array reachable from ``es`` through attribute dictionaries, dicts and lists, by path:
    bytes, dtype, shape and memory order (what makes two instances compute the same bits)."""
    out, seen, stack = {}, set(), [("es", es)]
    while stack:
        path, obj = stack.pop()
        if isinstance(obj, np.ndarray):
            flags = obj.flags
            out[path] = (obj.tobytes("A"), obj.dtype.str, obj.shape, flags.c_contiguous, flags.f_contiguous,
                         flags.owndata, flags.writeable)
            continue
        if id(obj) in seen or isinstance(obj, (type, str, bytes, int, float, types.ModuleType, types.FunctionType,
                                                types.BuiltinFunctionType, types.MethodType)):
            continue
        seen.add(id(obj))
        items = obj.items() if isinstance(obj, dict) else enumerate(obj) if isinstance(obj, (list, tuple)) else (
            vars(obj).items() if hasattr(obj, "__dict__") else ())
        stack.extend((f"{path}.{k}", v) for k, v in items)
    return out


def _restarted_run(n: int, popsizes: tuple[int, ...], seed: int) -> list[tuple]:
    """A learner's CMA runs: one per population size (a restart each), all from one generator."""
    rng, out = np.random.default_rng(seed), []
    for popsize in popsizes:
        adapter = CMAAdapter(np.linspace(-0.9, 0.9, n), 1.0, popsize, rng, lazy_factor=5.0)
        out.append(_arrays(adapter._es))
        for pheno in stream(adapter, 12):
            out.append((pheno.tobytes(), adapter._es.mean.tobytes(), adapter.sigma, adapter.covariance.tobytes(),
                        adapter._es.sm.B.tobytes(), adapter._es.sm.D.tobytes(), adapter._es.adapt_sigma.ps.tobytes()))
        out.append(_arrays(adapter._es))
    return out


def _deep_copied_instance(kept: dict):
    """pycma_instance as it was before pristine instances were frozen: a deep copy of the live instance."""
    def make(mean_geno, sigma0, popsize, rng, lazy_gap):
        key = (mean_geno.size, popsize, sigma0)
        if key not in kept:
            kept[key] = cma_adapter._pristine_instance(*key)
        es, placeholder = kept[key]
        return cma_adapter.started(copy.deepcopy(es, {id(placeholder): _GeneratorRandn(rng)}), mean_geno, lazy_gap)
    return make


@pytest.mark.parametrize("n, popsizes", [(12, (10, 20, 40)), (67, (10, 20)), (120, (10, 40))])
def test_frozen_pristine_instances_run_as_deep_copies_of_the_live_ones(monkeypatch, n, popsizes) -> None:
    cma_adapter._pristine.cache_clear()
    new = [_restarted_run(n, popsizes, seed) for seed in (1, 2)]  # the second: copies of kept instances
    assert all(len(cma_adapter._pristine(n, p, 1.0)[0]) < 50_000 for p in popsizes)  # C and B stood in
    monkeypatch.setattr(cma_adapter, "pycma_instance", _deep_copied_instance({}))
    old = [_restarted_run(n, popsizes, seed) for seed in (1, 2)]
    assert new == old


def _pycma_pristine(n: int, popsize: int, sigma0: float):
    """The pristine instance as pycma constructs it from the adapter's options, strings unevaluated."""
    placeholder = _GeneratorRandn(None)
    opts = dict(_QUIET, popsize=popsize, updatecovwait=None, randn=placeholder)
    return cma_adapter._construct(np.zeros(n), sigma0, opts), placeholder


_frozen_state = cma_adapter._probe_state  # the whole instance as freeze keeps it, its logger's wall-clock timers left out


@pytest.mark.parametrize("n", [2, 5, 12, 67, 93, 120, 170])
def test_a_pristine_instance_is_the_one_pycma_constructs(n: int) -> None:
    for popsize in (4, 10, 20, 40, 80, 160):  # a learner's restarts: 10, 20, 40 ...
        for sigma0 in (1.0, 0.3):
            made = cma_adapter._pristine_instance(n, popsize, sigma0)
            assert _frozen_state(*made) == _frozen_state(*_pycma_pristine(n, popsize, sigma0))


@pytest.mark.parametrize("n", [12, 120])
def test_the_kept_instance_is_frozen_as_the_generic_search_freezes_it(n: int) -> None:
    es, placeholder = cma_adapter._pristine_instance(n, 10, 1.0)
    other, other_placeholder = cma_adapter._pristine_instance(n, 10, 1.0)
    es.logger.timer_plot = es.logger.timer_all = other.logger.timer_plot = other.logger.timer_all = None
    assert (cma_adapter.freeze(es, placeholder, n * n, (es, es.sm))
            == cma_adapter.freeze(other, other_placeholder, n * n))
    assert type(es.C).__name__ == type(es.sm.B).__name__ == "DiagonalStandIn" and es.C is es.sm.C


def test_clear_caches_empties_them_and_the_rebuilt_instances_are_the_same() -> None:
    kept = cma_adapter._pristine(23, 10, 1.0)
    gap = cma_adapter.pycma_lazy_gap(23, 10)
    cma_adapter._evaluated_options(23, 10)
    cma_adapter.clear_caches()
    for cached in (cma_adapter._pristine, cma_adapter._evaluated_options, cma_adapter.pycma_lazy_gap):
        assert cached.cache_info().currsize == 0
    def state(frozen: bytes) -> bytes:
        placeholder = _GeneratorRandn(None)
        return _frozen_state(cma_adapter.thaw(frozen, placeholder), placeholder)

    assert state(cma_adapter._pristine(23, 10, 1.0)[0]) == state(kept[0])
    assert cma_adapter.pycma_lazy_gap(23, 10) == gap
