"""A pristine pycma instance for one dimension, population size and sigma0, derived from another one.

pycma's ``CMAEvolutionStrategy.__init__`` spends about two thirds of its 3 ms in option handling: the
options are checked four times (each check builds pycma's full default dict and resolves every key) and
evaluated twice (``evalall``, which copies the options module's globals once per option), although the
adapter gives it options already evaluated (:mod:`asyncevo.learning.cma_options`). :func:`derive` makes
the instance pycma constructs for ``(n, popsize, sigma0)`` from a thawed copy of one pycma constructed for
other settings (the *template*): every attribute that can depend on the dimension, the population size,
sigma0 or the working directory is made again by pycma's own classes, functions and methods, in
``__init__``'s order (the options, ``GenoPheno``, the boundary handler and its cached bounds, the initial
point's arrays, ``CMAParameters``, the step-size adaptation, the sampler, the negative weights, ``B``, ``D``
and ``C``, the archives, ``chiN``, the logger, the tolx-stagnation reference); what cannot (empty lists,
counters, the fitness record, the empty injection archive, the flags) is the template's, as pycma sets it
for every instance. ``CMAParameters`` is given the options as they are after pycma's first ``evalall``,
whose second ``evalall`` changes no value (every value already evaluated): :class:`_Evaluated` skips it.

Only the adapter's configuration is derived (:func:`derivable`): CSA step-size adaptation (dimension below
pycma's ``TPA_dimension``), no bounds, the full sampler, and the options pycma's ``__init__`` rewrites after
evaluating them (:data:`REWRITTEN`) evaluating to the template's; otherwise pycma constructs it. Tested:
the same frozen bytes as pycma constructing the instance from the option strings, over many dimensions,
population sizes, sigma0 and templates (tests/test_learning_cma_derived.py).
"""

from __future__ import annotations

import copy
import math
import warnings
from typing import Any

import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # "Could not import matplotlib.pyplot" and similar import-time notes
    from cma import evolution_strategy as _es
    from cma import logger as _logger
    from cma import options_parameters as _op
    from cma import sampler as _sampler
    from cma import sigma_adaptation as _sigma
    from cma import transformations as _tf
    from cma.boundary_handler import BoundNone

REWRITTEN = ("verbose", "verb_disp", "verb_log", "verb_plot", "fixed_variables", "CMA_diagonal",
             "integer_variables", "minstd", "maxstd")
"""Options whose evaluated value ``__init__`` may change (``minstd``: ``0`` becomes ``0.0``): the template's
final values are kept."""

CHOOSING = REWRITTEN + ("AdaptSigma", "BoundaryHandler", "bounds", "CMA_sampler", "CMA_stds", "CMA_teststds",
                        "CMA_dampsvec_fac", "mean_shift_line_samples", "updatecovwait")
"""Options that choose what ``__init__`` does or rewrites: derived only while they evaluate to the
template's values."""


class _Evaluated(dict):
    """Options every value of which pycma has evaluated: ``evalall`` leaves them as they are."""

    def evalall(self, loc: Any = None, defaults: Any = None) -> "_Evaluated":
        return self


def _same(a: Any, b: Any) -> bool:
    """``a`` and ``b`` of one type and equal (arrays: of one shape, equal everywhere; NaN never equal)."""
    if type(a) is not type(b):
        return False
    if a is b:
        return True
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and bool(np.all(a == b))
    try:
        return bool(a == b)
    except Exception:  # an equality without a truth value: not the same
        return False


def derivable(template: Any, evaluated: dict[str, Any], template_evaluated: dict[str, Any], n: int) -> bool:
    """True if :func:`derive` makes pycma's instance of dimension ``n`` from ``template`` (see the module
    docstring): ``evaluated`` / ``template_evaluated``: the options given to pycma for either, evaluated."""
    return bool(
        type(template.adapt_sigma) is _sigma.CMAAdaptSigmaCSA and n < _es.TPA_dimension
        and type(template.boundary_handler) is BoundNone and type(template.sm) is _sampler.GaussFullSampler
        and template.gp.isidentity and not template.mean_shift_samples and np.isscalar(template.sigma_vec0)
        and evaluated.get("AdaptSigma") is True and evaluated.get("CMA_sampler") is None
        and evaluated.get("CMA_teststds") is None and evaluated.get("CMA_stds") is None
        and evaluated.get("updatecovwait") is None and not evaluated.get("CMA_diagonal")
        and not math.isfinite(evaluated.get("CMA_dampsvec_fac", 0.0))
        and all(_same(evaluated.get(k), template_evaluated.get(k)) for k in CHOOSING)
    )


class Derivable:
    """Mixin for a ``cma.CMAEvolutionStrategy`` subclass: :meth:`derive` (see the module docstring)."""

    def derive(self, options: Any, evaluated: dict[str, Any], given: dict[str, Any], n: int,
               sigma0: float) -> "Derivable":
        """``self`` (a thawed copy of a pristine template, changed in place) made pycma's pristine instance
        for dimension ``n``, ``sigma0`` and the options ``given`` to pycma (its record ``inopts``);
        ``evaluated``: those options evaluated, in pycma's order; ``options``: the template's options
        object as pycma left it, never changed (:func:`derivable` must hold)."""
        x0 = np.zeros(n)
        self.inputargs = {"x0": x0, "sigma0": sigma0, "inopts": given}  # keys as pycma's: the interned names
        self.inopts = given
        self.x0 = np.array(x0, dtype=float, copy=True)
        self.N_pheno = n
        self.sigma0 = self.sigma = self._sigma_old = float(sigma0)
        # pycma's options object (its attributes too: the thawed copy's names are not the interned ones),
        # refilled in pycma's order
        self.opts = opts = copy.copy(options)
        opts.clear()
        for key, value in evaluated.items():
            opts[key] = options[key] if key in REWRITTEN else value
        self.gp = _tf.GenoPheno(n, opts["scaling_of_variables"], opts["typical_x"], opts["fixed_variables"],
                                opts["transformation"])
        self.boundary_handler = BoundNone()
        self.mean = np.array(self.x0, copy=True)
        self.mean_after_tell = np.array(self.mean, copy=True)
        self.mean0 = np.array(self.mean, copy=True)
        self.N = n
        self.sp = self.sp0 = _op.CMAParameters(n, _Evaluated(opts), verbose=False)
        self.adapt_sigma = _sigma.CMAAdaptSigmaCSA(dimension=n, popsize=self.sp.popsize)
        self.pc, self.pc2, self.pc_neg = np.zeros(n), np.zeros(n), np.zeros(n)
        self.sigma_vec = _tf.DiagonalDecoding(self.sigma_vec0)
        self._sample_model(n)
        self._relative_bounds()
        try:  # as pycma: a late initialization must not overwrite values during the first update
            self.adapt_sigma.initialize(self)
        except Exception:
            pass
        self.sent_solutions = _es.get_CMASolutionDict(_es.archive_sent_solutions)()
        self._round_integer_variables = _tf.RoundIntegerVariables(opts, _es.round_integer_variables)
        self.archive = _es.get_CMASolutionDict(self.sp.popsize < 33 if _es.archive_after_sent is None
                                               else _es.archive_after_sent)()
        self.const.chiN = n**0.5 * (1 - 1. / (4. * n) + 1. / (21. * n**2))  # pycma's expression, term for term
        self.logger = _logger.CMADataLogger(opts["verb_filenameprefix"], modulo=opts["verb_log"],
                                            expensive_modulo=opts["verb_log_expensive"]).register(self)
        self._stoptolxstagnation.x = self.mean  # its parameters are pycma's defaults; it refers to the mean
        return self

    def _sample_model(self, n: int) -> None:
        """The full sampler as ``__init__`` makes it (pycma's lazy gap, the negative weights finalised with
        the sampler's learning rates), then ``B``, ``D``, ``C`` and the variances taken from it."""
        sp, opts = self.sp, self.opts
        self.sm = _sampler.GaussFullSampler(
            1.0 * np.ones(n),  # CMA_teststds unset: standard deviations 1
            lazy_update_gap=1. / (sp.c1 + sp.cmu + 1e-23) / n / 10,  # updatecovwait unset: pycma's own gap
            constant_trace=opts["CMA_const_trace"], randn=opts["randn"], eigenmethod=opts["CMA_eigenmethod"])
        p = self.sm.parameters(mueff=sp.weights.mueff, lam=sp.weights.lambda_)
        sp.weights.finalize_negative_weights(n, p["c1"], p["cmu"])
        self._updateBDfromSM(self.sm)
        self._stds_into_limits(warn=False)
        self.dC = self.sm.variances
        self.D = self.dC**0.5

    def _relative_bounds(self) -> None:
        """The boundary handler's bounds of dimension ``N_pheno`` looked up as ``__init__`` does (upper,
        then lower, for its check of the initial standard deviations), which caches them in the handler."""
        self.boundary_handler.get_bounds("upper", self.N_pheno)
        self.boundary_handler.get_bounds("lower", self.N_pheno)

