"""pycma behind a small ask/tell adapter that owns its random source and stays silent.

How pycma is kept in line:

- **Randomness**: pycma draws every normal sample through its ``randn`` option (default
  ``np.random.randn``, i.e. numpy's global RNG). We pass ``randn=_GeneratorRandn(rng)`` (a callable
  ``randn(lam, n)`` over our own ``numpy.random.Generator``) and ``seed=nan``, so pycma neither seeds,
  reads nor draws from the global state (pycma only calls ``np.random.seed`` when ``randn`` is
  ``np.random.randn``).
- **Files and output**: ``verbose=-9`` (which also zeroes ``verb_log``, ``verb_disp``, ``verb_plot``),
  ``verb_log=0``, ``verb_time=False``: no ``outcmaes/`` directory, no console line. pycma's warnings
  (and the "matplotlib not found" one at import) are suppressed inside this module only (on the fast
  path, around the pycma calls that may warn: :mod:`asyncevo.learning.cma_fast`).
- **Bounds**: pycma's bound handling (``BoundTransform``) repairs each solution in a Python loop and
  caps every coordinate's standard deviation at a third of the range, which costs more than 100 us
  per evaluation at 120 parameters. Instead the ES runs unbounded in genotype space and
  :class:`~asyncevo.learning.box_transform.BoxTransform` -- the same piecewise linear/quadratic periodic
  map as pycma's ``BoxConstraintsLinQuadTransformation`` (and libcmaes' ``pwqBoundStrategy`` used by the
  reference framework), one compiled pass over the population -- maps genotypes into ``[lower, upper]``.
- **Cost**: pycma evaluates ~80 option strings at construction (about 2.5 ms); the adapter gives it
  options already evaluated (:mod:`asyncevo.learning.cma_options`: a string that cannot depend on the
  dimension or population size is evaluated once per process), cached per (dimension, population size);
  the instance built from them is the one pycma builds from the strings (tested: the same state).
  Construction itself (options checked, parameters, sampler, loggers: about 3 ms on a quiet
  machine, paid by every learner and at every restart) is paid once per process: every other
  (dimension, population size, sigma0) is derived from a copy of that template
  (:mod:`asyncevo.learning.cma_derived`, pycma's own classes without its option checks and evaluations;
  tested the same state as pycma's construction). Per (dimension, population size, sigma0) a never-used
  *pristine* instance is kept, and each new run is a copy of it with
  its own ``randn`` and the mean set in place -- the only state that depends on the initial point
  (``x0``, ``mean``, ``mean_after_tell``, ``mean0``, the ``tolxstagnation`` reference; tested to give the
  same runs as a fresh construction). The instance is kept frozen (:mod:`asyncevo.learning.pristine`:
  pickle bytes, its diagonal covariance and eigenvector matrices as diagonals), 20-40 kB instead of
  250-350 kB, so the cache keeps every (dimension, population size) of a run (a run of 100 robots meets
  about 76; keeping 32 live instances, the study rebuilt 106 of 3-4 ms each), and a copy is thawed from
  it in about 0.25 ms instead of a 0.6 ms deep copy (tested equal to deep copies of the live instance,
  through restarts). The instances are of a subclass,
  ``_LeanCMA``, that skips bookkeeping the adapter never reads (best-solution tracking, the empty
  injection archive, disabled standard-deviation limits): about 15 % of pycma's ``tell``.
- **ask and tell**: :mod:`asyncevo.learning.cma_fast` replaces ``es.ask()`` / ``es.tell()`` by the steps
  that change the distribution, on pycma's own state (pycma's sampler draws and decomposes; the paths,
  step size and covariance update are computed there with pycma's arithmetic), skipping the per-call
  glue (sent-solutions archive, option look-ups, checks, histories): the same numbers, bit for bit
  (tested against pycma); ``fast=False`` calls pycma's own methods.
- **Eigendecompositions**: pycma decomposes the covariance matrix every ``1 / (10 n (c1 + cmu))``
  iterations (about every 2-3 iterations for an Elman controller of 67-170 parameters at population
  10); at n = 120 one ``eigh`` costs as much as the rest of an iteration. The learner's default is 5
  times that interval (``NIPESConfig.cma_lazy_factor``; 1 restores pycma's schedule exactly): with
  ``c1 + cmu`` of 3e-4 .. 1e-3 per iteration, C moves by well under 1% between two decompositions
  either way, and learning runs of 200 evaluations showed no difference in outcome.
- **BLAS threads**: the eigendecompositions and products go through numpy's BLAS. Its default
  multi-threading can be many times slower when the cores are busy (measured 1.4 ms instead of
  0.17 ms of learner overhead per evaluation on a loaded 2-core machine): processes that run learners
  should set ``OPENBLAS_NUM_THREADS=1`` (before numpy is imported).
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from asyncevo.learning.box_transform import BoxTransform
from asyncevo.learning.cma_derived import Derivable, derivable
from asyncevo.learning.cma_fast import FastAskTell
from asyncevo.learning.cma_options import OptionValues
from asyncevo.learning.pristine import freeze, thaw

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # "Could not import matplotlib.pyplot" and similar import-time notes
    import cma

_QUIET: dict[str, Any] = {
    "verbose": -9,
    "verb_log": 0,
    "verb_disp": 0,
    "verb_plot": 0,
    "verb_time": False,
    "seed": math.nan,  # seeding is ours: see _GeneratorRandn
    "maxiter": math.inf,  # stopping is the learner's business
    "maxfevals": math.inf,
}


class _GeneratorRandn:
    """``randn(lam, n)`` for pycma, drawing from one ``numpy.random.Generator``."""

    __slots__ = ("rng",)

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


_OPTION_VALUES = OptionValues(_QUIET)


@functools.lru_cache(maxsize=256)
def _evaluated_options(n: int, popsize: int) -> tuple[tuple[str, Any], ...]:
    """pycma's full option set for dimension ``n`` and ``popsize``, every string already evaluated (the
    strings that cannot depend on them once: :mod:`asyncevo.learning.cma_options`)."""
    return tuple((k, v) for k, v in _OPTION_VALUES.evaluate(n, popsize).items() if k != "randn")


@functools.lru_cache(maxsize=256)
def pycma_lazy_gap(n: int, popsize: int) -> float:
    """pycma's default number of iterations between two eigendecompositions of the covariance matrix:
    ``1 / (10 n (c1 + cmu))`` (Hansen's tutorial; the sampler's ``lazy_update_gap``), as pycma set it in
    the pristine instance for ``(n, popsize)`` (sigma0 1: the learning rates do not depend on it)."""
    return _pristine(n, popsize, 1.0)[1]


def clear_caches() -> None:
    """Empty this process's caches of pristine pycma instances, evaluated options and lazy gaps, as a new
    process starts (a benchmark measuring a run as a run's own process pays it calls this first)."""
    _pristine.cache_clear()
    _template.cache_clear()
    _evaluated_options.cache_clear()
    pycma_lazy_gap.cache_clear()


def resolve_lazy_gap(n: int, popsize: int, lazy_gap: float | None, lazy_factor: float) -> float:
    """The ``updatecovwait`` given to pycma: ``lazy_gap`` if set, else ``lazy_factor`` x pycma's default."""
    return float(lazy_gap) if lazy_gap is not None else lazy_factor * pycma_lazy_gap(n, popsize)


def cma_options(n: int, popsize: int, rng: np.random.Generator, lazy_gap: float,
                cached: bool = True) -> dict[str, Any]:
    """The options the adapter gives pycma (a fresh dict; ``cached=False`` lets pycma evaluate them)."""
    if cached:
        opts = {k: _own(v) for k, v in _evaluated_options(n, popsize)}
    else:
        opts = dict(_QUIET, popsize=popsize)
    opts["updatecovwait"] = float(lazy_gap)
    opts["randn"] = _GeneratorRandn(rng)
    return opts


class _NoBest:
    """Stands in for pycma's best-solution tracker, which the adapter never reads (the learner keeps
    its own best): ``update`` does nothing, ``f`` stays inf (only ``CMA_elitist``, off, reads it)."""

    f = math.inf
    x = x_geno = evals = None

    def update(self, *args: Any, **kwargs: Any) -> None:
        return None

    def get(self) -> tuple[None, float, None]:
        return None, self.f, None


class _LeanCMA(FastAskTell, Derivable, cma.CMAEvolutionStrategy):
    """pycma without the per-iteration bookkeeping that cannot change a run of this adapter (tested
    equal to the plain class): no best-solution tracking (:class:`_NoBest`); no search of the
    injected-solutions archive while it is empty (nothing is ever injected); no standard-deviation
    limits while ``minstd`` is 0 and ``maxstd`` infinite (pycma's defaults, which the adapter keeps). Its
    ``fast_ask`` / ``fast_tell`` (:mod:`asyncevo.learning.cma_fast`) replace ``ask`` / ``tell``."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.best = _NoBest()

    def _clean_injected_solutions_archive(self, pop: Any) -> list[int]:
        if not self._injected_solutions_archive:
            return []
        return super()._clean_injected_solutions_archive(pop)

    def _stds_into_limits(self, warn: bool = False) -> None:
        low, high = self.opts["minstd"], self.opts["maxstd"]
        if np.isscalar(low) and np.isscalar(high) and not low > 0 and not high < math.inf:
            return
        super()._stds_into_limits(warn)


def _construct(mean_geno: np.ndarray, sigma0: float, opts: dict[str, Any],
               cls: type = _LeanCMA) -> "cma.CMAEvolutionStrategy":
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return cls(mean_geno, sigma0, opts)


def _pristine_instance(n: int, popsize: int, sigma0: float) -> tuple[Any, _GeneratorRandn]:
    """A never-used pycma instance at mean 0 with pycma's own lazy gap (``updatecovwait`` unset) and the
    placeholder ``randn`` it holds: constructed from the evaluated options, its record of the options
    passed (``inopts``) made the adapter's own (tested equal to pycma constructing it from those)."""
    placeholder = _GeneratorRandn(None)  # type: ignore[arg-type]
    given, opts = _pristine_options(n, popsize, placeholder)
    es = _construct(np.zeros(n), sigma0, opts)
    es.inopts = es.inputargs["inopts"] = given
    return es, placeholder


def _own(value: Any) -> Any:
    """``value``, a copy of it if it is a list, dict or array (a cached evaluated option shared otherwise)."""
    return value.copy() if isinstance(value, (list, dict, np.ndarray)) else value


def _pristine_options(n: int, popsize: int, randn: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """The options a pristine instance is given (the adapter's, pycma's own lazy gap, ``randn``) and the
    full evaluated set constructing it from, the given options first (the order of pycma's options dict),
    the others as :func:`cma_options` gives them."""
    given = dict(_QUIET, popsize=popsize, updatecovwait=None, randn=randn)
    opts = dict(given)
    for key, value in _evaluated_options(n, popsize):
        if key not in opts:
            opts[key] = _own(value)
    return given, opts


_TEMPLATE_KEY = (2, 10, 1.0)
"""The settings of the one pristine instance a process has pycma construct (the others are derived)."""


_PROBE_KEY = (7, 23, 0.3)
"""Settings the derivation is checked on once per process against pycma's own construction (a pycma
release whose ``__init__`` the derivation does not follow is then constructed by pycma, never derived)."""


@functools.lru_cache(maxsize=1)
def _template() -> tuple[bytes, dict[str, Any], Any, bool]:
    """pycma's pristine instance for :data:`_TEMPLATE_KEY`, frozen, the evaluated options it was constructed
    from, its options object as pycma left it, and whether the derivation from it reproduces pycma's own
    construction of :data:`_PROBE_KEY` (the same frozen bytes)."""
    es, placeholder = _pristine_instance(*_TEMPLATE_KEY)
    template = (freeze(es, placeholder, 0), _pristine_options(*_TEMPLATE_KEY[:2], placeholder)[1], es.opts)
    derived = _derive(*template, *_PROBE_KEY)
    trusted = derived is not None and _probe_state(*derived) == _probe_state(*_pristine_instance(*_PROBE_KEY))
    return (*template, trusted)


def _probe_state(es: Any, placeholder: _GeneratorRandn) -> bytes:
    """A throw-away instance's whole state as :func:`freeze` keeps it, its logger's wall-clock timers
    (the one thing two constructions never share) cleared first."""
    es.logger.timer_plot = es.logger.timer_all = None
    return freeze(es, placeholder, 0)


def _derive(data: bytes, template_opts: dict[str, Any], options: Any, n: int, popsize: int,
            sigma0: float) -> tuple[Any, _GeneratorRandn] | None:
    """The pristine instance for ``(n, popsize, sigma0)`` derived from the frozen template ``data``, or None
    where :func:`~asyncevo.learning.cma_derived.derivable` says the derivation does not apply."""
    placeholder = _GeneratorRandn(None)  # type: ignore[arg-type]
    given, opts = _pristine_options(n, popsize, placeholder)
    es = thaw(data, placeholder)
    if not derivable(es, opts, template_opts, n):
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return es.derive(options, opts, given, n, float(sigma0)), placeholder


def _derived_instance(n: int, popsize: int, sigma0: float) -> tuple[Any, _GeneratorRandn]:
    """What :func:`_pristine_instance` constructs, derived from a copy of the template
    (:mod:`asyncevo.learning.cma_derived`; constructed by pycma where that does not apply or where the
    derivation failed its check against pycma in this process)."""
    *template, trusted = _template()
    derived = _derive(*template, n, popsize, sigma0) if trusted else None
    return derived if derived is not None else _pristine_instance(n, popsize, sigma0)


@functools.lru_cache(maxsize=512)
def _pristine(n: int, popsize: int, sigma0: float) -> tuple[bytes, float]:
    """The pristine instance for these settings kept by :func:`~asyncevo.learning.pristine.freeze` with
    its ``randn`` left out (20-40 kB: every (dimension, population size) of a run can stay cached), and
    the sampler's lazy gap pycma set in it."""
    es, placeholder = _derived_instance(n, popsize, sigma0)
    gap = float(es.sm.lazy_update_gap)
    return freeze(es, placeholder, n * n, (es, es.sm)), gap  # C and B: the sampler's, also the instance's


def started(es: Any, mean_geno: np.ndarray, lazy_gap: float) -> Any:
    """A copy of a pristine instance made a run at genotype ``mean_geno`` (the state that depends on the
    initial point: ``x0``, ``mean``, ``mean_after_tell``, ``mean0``, the ``tolxstagnation`` reference) with
    ``updatecovwait = lazy_gap`` set where pycma's construction puts it (the sampler's ``lazy_update_gap``,
    the options)."""
    for arr in (es.x0, es.mean, es.mean_after_tell, es.mean0, es.inputargs["x0"], es._stoptolxstagnation.x):
        arr[...] = mean_geno
    es.sm.lazy_update_gap = es.opts["updatecovwait"] = float(lazy_gap)
    if isinstance(es.inputargs.get("inopts"), dict):
        es.inputargs["inopts"]["updatecovwait"] = float(lazy_gap)
    return es


def pycma_instance(mean_geno: np.ndarray, sigma0: float, popsize: int, rng: np.random.Generator,
                   lazy_gap: float) -> "cma.CMAEvolutionStrategy":
    """A fresh pycma run at genotype ``mean_geno`` sampling from ``rng``: a copy of the pristine instance
    for these settings (see the module docstring) made :func:`started`, equal to
    ``CMAEvolutionStrategy(...)``."""
    mean_geno = np.asarray(mean_geno, dtype=np.float64)
    return started(thaw(_pristine(mean_geno.size, int(popsize), float(sigma0))[0], _GeneratorRandn(rng)),
                   mean_geno, lazy_gap)


class CMAAdapter:
    """One CMA-ES run (pycma) on ``[lower, upper]^n``: ``ask() -> (genotypes, phenotypes)``, ``tell``.

    ``mean``: the initial mean as a point inside the bounds (phenotype). ``lazy_gap``: iterations
    between two eigendecompositions of the covariance matrix; ``None``: ``lazy_factor`` times pycma's
    default (1.0: pycma's own schedule). ``tell(ranks)`` takes a rank per asked solution (0 = best, all
    distinct): pycma's update depends on the ordering only, so passing ranks makes ties impossible and
    keeps the update independent of how values are scaled. ``reuse=False`` (or ``cached_options=False``)
    constructs pycma's plain class afresh instead of copying a pristine lean instance (the same run,
    slower). ``fast=False`` calls pycma's own ``ask``/``tell`` instead of :mod:`asyncevo.learning.cma_fast`'s
    equivalents (the same run, slower).
    """

    def __init__(self, mean: np.ndarray, sigma0: float, popsize: int, rng: np.random.Generator,
                 lower: float = -1.0, upper: float = 1.0, lazy_gap: float | None = None,
                 lazy_factor: float = 1.0, cached_options: bool = True, reuse: bool = True, genotype_mean: bool = False,
                 fast: bool = True) -> None:
        mean = np.asarray(mean, dtype=np.float64)
        if mean.ndim != 1 or mean.size < 2:
            raise ValueError(f"the CMA-ES mean must be a vector of >= 2 parameters, got shape {mean.shape}")
        self.box = BoxTransform(lower, upper)
        self.popsize = int(popsize)
        self.lazy_gap = resolve_lazy_gap(mean.size, self.popsize, lazy_gap, lazy_factor)
        x0 = mean if genotype_mean else self.box.inverse(mean)  # genotype_mean: ``mean`` is a genotype already
        if cached_options and reuse:
            self._es = pycma_instance(x0, float(sigma0), self.popsize, rng, self.lazy_gap)
        else:
            opts = cma_options(mean.size, self.popsize, rng, self.lazy_gap, cached_options)
            self._es = _construct(x0, float(sigma0), opts, cma.CMAEvolutionStrategy)
        self._asked: Any = None
        self._fast = fast and isinstance(self._es, FastAskTell) and self._es.fast_supported()

    @property
    def n(self) -> int:
        return int(self._es.N)

    @property
    def iterations(self) -> int:
        """Number of completed ask/tell iterations."""
        return int(self._es.countiter)

    @property
    def sigma(self) -> float:
        return float(self._es.sigma)

    @property
    def mean(self) -> np.ndarray:
        """The distribution mean mapped into the bounds (a copy)."""
        return self.box(self._es.mean)

    @property
    def covariance(self) -> np.ndarray:
        """pycma's covariance matrix (genotype space, without sigma; a copy)."""
        return np.array(self._es.sm.C, copy=True)

    def ask(self) -> tuple[np.ndarray, np.ndarray]:
        """Sample one generation: ``(genotypes, phenotypes)``, both ``(popsize, n)``."""
        if self._asked is not None:
            raise RuntimeError("CMAAdapter.ask() called twice without tell()")
        asked = self._es.fast_ask() if self._fast else None  # its rare pycma calls are silenced there
        if asked is None:  # pycma's own path from now on (see cma_fast.fast_ask)
            self._fast = False
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                asked = self._es.ask()
        self._asked = asked
        geno = np.array(asked)
        return geno, self.box(geno)

    def tell(self, ranks: Sequence[int] | np.ndarray) -> None:
        """Update with ``ranks[i]`` of asked solution ``i`` (a permutation of ``0..popsize-1``)."""
        if self._asked is None:
            raise RuntimeError("CMAAdapter.tell() before ask()")
        values = ranks.tolist() if isinstance(ranks, np.ndarray) and ranks.ndim == 1 else [float(r) for r in ranks]
        if sorted(values) != list(range(self.popsize)):
            raise ValueError(f"tell() needs a permutation of 0..{self.popsize - 1}, got {list(ranks)}")
        values = [float(r) for r in values] if not self._fast else values  # fast_tell takes any numbers
        if self._fast:
            self._es.fast_tell(self._asked, values)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self._es.tell(self._asked, values)
        self._asked = None
