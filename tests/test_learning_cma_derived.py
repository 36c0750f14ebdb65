"""Pristine pycma instances derived from a template: the instance pycma constructs, state for state."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.learning import cma_adapter, cma_derived
from asyncevo.learning.cma_adapter import _QUIET, _GeneratorRandn, cma


def _pycma_pristine(n: int, popsize: int, sigma0: float):
    """The pristine instance as pycma constructs it from the adapter's options, strings unevaluated."""
    placeholder = _GeneratorRandn(None)
    opts = dict(_QUIET, popsize=popsize, updatecovwait=None, randn=placeholder)
    return cma_adapter._construct(np.zeros(n), sigma0, opts), placeholder


_frozen_state = cma_adapter._probe_state  # the whole instance as freeze keeps it, its logger's wall-clock timers left out


@pytest.fixture
def template(monkeypatch, request):
    """The derivations' template made the one for ``request.param`` (restored afterwards)."""
    monkeypatch.setattr(cma_adapter, "_TEMPLATE_KEY", request.param)
    cma_adapter._template.cache_clear()
    yield request.param
    cma_adapter._template.cache_clear()


@pytest.mark.parametrize("template", [(2, 10, 1.0), (7, 20, 0.3), (120, 40, 1.0), (33, 160, 2.0)], indirect=True)
@pytest.mark.parametrize("n", [2, 3, 5, 12, 67, 93, 120, 170, 299])
def test_a_derived_instance_is_the_one_pycma_constructs(template, n: int) -> None:
    for popsize in (4, 10, 20, 32, 33, 40, 80, 160):  # a learner's restarts: 10, 20, 40 ...; 33: pycma's archive
        for sigma0 in (1.0, 0.3):
            made = cma_adapter._derived_instance(n, popsize, sigma0)
            assert type(made[0].sm) is cma.sampler.GaussFullSampler
            assert _frozen_state(*made) == _frozen_state(*_pycma_pristine(n, popsize, sigma0)), (n, popsize, sigma0)


def test_the_kept_instances_thaw_to_the_ones_pycma_constructs() -> None:
    cma_adapter.clear_caches()
    def thawed(frozen: bytes) -> bytes:  # thawed copies compared (their names are not the interned ones)
        placeholder = _GeneratorRandn(None)
        return _frozen_state(cma_adapter.thaw(frozen, placeholder), placeholder)

    for n, popsize in ((46, 10), (130, 20), (88, 40), (46, 20)):
        es, placeholder = _pycma_pristine(n, popsize, 1.0)
        pycmas = cma_adapter.freeze(es, placeholder, n * n, (es, es.sm))
        assert thawed(cma_adapter._pristine(n, popsize, 1.0)[0]) == thawed(pycmas)
        assert cma_adapter._pristine(n, popsize, 1.0)[1] == _pycma_pristine(n, popsize, 1.0)[0].sm.lazy_update_gap


def _derivable(n: int, popsize: int, **changed) -> bool:
    data, template_opts, _, _ = cma_adapter._template()
    placeholder = _GeneratorRandn(None)
    opts = dict(cma_adapter._pristine_options(n, popsize, placeholder)[1], **changed)
    return cma_derived.derivable(cma_adapter.thaw(data, placeholder), opts, template_opts, n)


def test_only_the_adapters_configuration_is_derived() -> None:
    assert _derivable(120, 10) and _derivable(299, 40)
    assert not _derivable(300, 10)  # pycma's TPA step-size adaptation from this dimension on
    assert not _derivable(12, 10, minstd=0.1)  # an option __init__ rewrites, evaluated otherwise
    assert not _derivable(12, 10, CMA_stds=[1.0, 2.0])
    assert not _derivable(12, 10, updatecovwait=3.0)


def test_pycma_constructs_what_is_not_derived() -> None:
    es, placeholder = cma_adapter._derived_instance(300, 10, 1.0)
    assert type(es.adapt_sigma) is cma.sigma_adaptation.CMAAdaptSigmaTPA
    assert _frozen_state(es, placeholder) == _frozen_state(*_pycma_pristine(300, 10, 1.0))


@pytest.mark.parametrize("n, popsize", [(2, 4), (67, 10), (120, 40)])
def test_pycmas_second_evaluation_of_the_options_changes_no_value(n: int, popsize: int) -> None:
    """Why CMAParameters may be given the options without its evalall (cma_derived._Evaluated)."""
    opts = cma.CMAOptions(cma_adapter._pristine_options(n, popsize, _GeneratorRandn(None))[1]).complement()
    opts.evalall({"N": n})
    before = dict(opts)
    opts.evalall({"N": n})
    assert list(opts) == list(before)
    assert all(opts[k] is v or (type(opts[k]) is type(v) and repr(opts[k]) == repr(v)) for k, v in before.items())
    assert cma_derived._Evaluated(before).evalall({"N": n}) == before


def test_the_derivation_is_checked_against_pycma_once_per_process(monkeypatch) -> None:
    cma_adapter.clear_caches()
    assert cma_adapter._template()[3]  # this pycma: the probe's derived instance is pycma's
    real = cma_derived.Derivable.derive

    def off_by_one(self, *args, **kwargs):  # a pycma release whose __init__ sets one value differently
        es = real(self, *args, **kwargs)
        es.sp.cmu *= 2
        return es

    monkeypatch.setattr(cma_derived.Derivable, "derive", off_by_one)
    cma_adapter.clear_caches()
    try:
        assert not cma_adapter._template()[3]
        made = cma_adapter._derived_instance(12, 20, 1.0)
        assert _frozen_state(*made) == _frozen_state(*_pycma_pristine(12, 20, 1.0))  # pycma's own, not derived
    finally:
        monkeypatch.undo()
        cma_adapter.clear_caches()
