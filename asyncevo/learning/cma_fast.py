"""pycma's ask and tell without their per-call glue: the same state changes, the same numbers.

``CMAEvolutionStrategy.ask`` / ``tell`` spend most of their time outside the arithmetic: the
sent-solutions archive (every solution hashed, stored, looked up and removed again), option look-ups,
argument checks, the boundary handler, the best-solution tracker, fitness histories, timers and
loggers. For the configuration the adapter builds (no bounds, no integer variables, no injections or
mirrors, no elitism, no diagonal phase or decoding, CSA step size without clipping, the identity
genotype-phenotype map; checked by :meth:`FastAskTell.fast_supported`), the mixin's ``fast_ask`` and
``fast_tell`` perform exactly the steps of pycma's ``ask_geno`` and ``tell2`` that change the
distribution, and skip the rest. The lazy eigendecomposition is pycma's own (``sm.update_now``) and
sampling is ``sm.sample``'s steps (``randn``, then ``B (D z)`` as one product); the evolution paths, the CSA step-size update (``adapt_sigma.hsig``/``update2``) and
the covariance update (``sm.update``) are computed on pycma's state arrays, with pycma's
arithmetic in pycma's order (every elementwise operation and every BLAS call as pycma makes it, so
every result has the same bits), with the constants of a run computed once (:class:`_Constants`)
instead of looked up in options, properties and dicts at every iteration. Rare branches (conditioning
alleviation, sigma redistribution) run pycma's own methods. While ``B`` is exactly the identity (until the
first eigendecomposition) its products are :mod:`asyncevo.learning.identity_b`'s, the values BLAS gives;
the covariance update is :mod:`asyncevo.learning.cma_covariance`'s. Tested equal, bit for bit, to pycma's
``ask``/``tell`` (tests/test_learning_cma_fast.py): the same samples, mean, covariance, evolution
paths and step size at every iteration, over many seeds, dimensions and population sizes.

What is not kept up to date (nothing of the adapter reads it): ``es.fit`` (fitness histories for
pycma's stop criteria), ``es.best``, the sent-solutions archive, the timer, the tolx-stagnation
reference, and the step-size object's private marks of the iteration it last updated (pycma's own
``tell``, should it take over, updates the path since its iteration count is ahead of the mark).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
from numba import njit

from asyncevo.learning.cma_covariance import covariance_step, decay_factor
from asyncevo.learning.identity_b import is_identity, unit_sample, unit_whitened

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # "Could not import matplotlib.pyplot" and similar import-time notes
    import cma
    from cma import evolution_strategy as _es
    from cma import sampler as _sampler
    from cma import sigma_adaptation as _sigma
    from cma import transformations as _tf
    from cma.options_parameters import CMAOptions
    from cma.utilities import utils as _utils
    from cma.utilities.math import Mh


class _Constants:
    """What ``tell2`` and the CSA recompute or look up at every iteration and which cannot change during
    a run of the supported configuration (taken once the negative weights are final, after the first
    iteration's ``finalize_negative_weights``)."""

    def __init__(self, es: Any, c1: float, cmu: float) -> None:
        sp, a = es.sp, es.adapt_sigma
        w = sp.weights
        self.c1, self.cmu, self.cc, self.cmean, self.mueff, self.mu = c1, cmu, sp.cc, sp.cmean, w.mueff, w.mu
        self.lam = len(w)
        self.positive_weights = np.asarray(w[:w.mu])
        self.cmu_weights = [cmu * x for x in w(self.lam)]  # the sampler weights after [c1a], as tell2 forms them
        self.negative = [i + 1 for i, x in enumerate(self.cmu_weights) if x < 0]  # their rows in the update
        self.pc_gain = (self.cc * (2 - self.cc) * self.mueff)**0.5
        # c1a of tell2 for hsig false / true, the same expression on the same numpy booleans
        self.c1a = {bool(h): c1 * (1 - (1 - h**2) * self.cc * (2 - self.cc)) for h in (np.False_, np.True_)}
        # per hsig: the covariance update's weights ([c1a] + cmu_weights) and its decay factor of C
        self.update_weights = {h: np.array([c1a] + self.cmu_weights) for h, c1a in self.c1a.items()}
        self.decay = {h: decay_factor([c1a] + self.cmu_weights) for h, c1a in self.c1a.items()}
        self.cs, self.damps = a.cs, a.damps
        self.ps_gain = np.sqrt(self.cs * (2 - self.cs))
        self.chi_n = Mh.chiN(es.N)
        self.dampfac, self.dampdown, self.max_delta = es.opts["CSA_dampfac"], a.dampdown_fac, a.max_delta_log_sigma
        self.hsig_limit = 1 + 4. / (es.N + 1)
        self.mindx = es.opts["mindx"]
        self.cc2_dim, self.cc2 = -1, 0.0

    def cc2_for(self, sigma_vec: Any) -> float:
        """``sigma_vec.parameters(mueff, 1, 1)["cc"]``, looked up again only when ``sigma_vec``'s size changed."""
        if sigma_vec.dim != self.cc2_dim:
            self.cc2 = sigma_vec.parameters(self.mueff, c1_factor=1.0, cmu_factor=1.0)["cc"]
            self.cc2_dim = sigma_vec.dim
        return self.cc2


class FastAskTell:
    """Mixin for a ``cma.CMAEvolutionStrategy`` subclass: :meth:`fast_ask` / :meth:`fast_tell` (module doc)."""

    _fast_k: _Constants | None = None
    _b_seen: np.ndarray | None = None  # the sampler's B when :meth:`_unit_b` last looked at it
    _b_unit = False  # whether that B is exactly the identity

    def _unit_b(self) -> bool:
        """True if the sampler's ``B`` is exactly the identity (:mod:`~asyncevo.learning.identity_b`); each new
        ``B`` is checked once (pycma replaces it, never writes into it)."""
        b = self.sm.B
        if b is not self._b_seen:
            self._b_seen, self._b_unit = b, is_identity(b)
        return self._b_unit

    def fast_supported(self) -> bool:
        """True if ``self`` runs a configuration :meth:`fast_ask` / :meth:`fast_tell` reproduce exactly."""
        o = self.opts
        cond = o["conditioncov_alleviate"]
        return bool(
            type(self.sm) is _sampler.GaussFullSampler
            and type(self.adapt_sigma) is _sigma.CMAAdaptSigmaCSA and self.adapt_sigma.is_initialized is True
            and type(self.boundary_handler) is cma.boundary_handler.BoundNone
            and type(self.sigma_vec) is _tf.DiagonalDecoding and np.ndim(self.sigma_vec.scaling) == 0
            and self.sigma_vec.scaling == 1.0 and self.gp.isidentity
            and o["CMA_diagonal"] is not True and o["CMA_diagonal"] == 0
            and not o["CMA_diagonal_decoding"] and not o["CMA_elitist"]
            and not self.sp.lam_mirr and self.sp.cmean == 1 and not self.mean_shift_samples
            and not o["integer_variables"] and not o["fixed_variables"] and not o["vv"]
            and not o["CSA_invariant_path"] and not o["pc_line_samples"] and not o["CSA_squared"]
            and o.normalize_value("CSA_clip_length_value") is None and np.isscalar(o["CSA_dampfac"])
            and not o["stall_sigma_change_on_divergence_iterations"]
            and o["CMA_on"] == 1 and o["CMA_rankone"] == 1 and o["CMA_rankmu"] == 1
            and self.c1_dynamic is None and self.cc_dynamic is None and self.cmu_dynamic is None
            and not CMAOptions._ps_for_pc and CMAOptions._hsig and not CMAOptions._stationary_sphere
            and not _es._record_hsig and _es._new_injections and not _es.mean_towards_boundary_factor
            and isinstance(cond, (list, tuple)) and len(cond) == 2
            and not self.pop_injection_directions and not self.pop_injection_solutions
            and not self._injected_solutions_archive
            and np.isscalar(o["minstd"]) and not o["minstd"] > 0
            and np.isscalar(o["maxstd"]) and not o["maxstd"] < np.inf
        )

    def _alleviate(self) -> bool:
        """pycma's two conditioning checks at the start of ``ask_geno``: the one in coordinates (moves the
        scaling into ``sigma_vec``) is applied by pycma's own method; False if the second one (a linear
        genotype-phenotype map, after which phenotypes differ from genotypes) would apply."""
        cond_coord, cond = self.opts["conditioncov_alleviate"]
        if cond_coord and math.isfinite(cond_coord) and not _max_over_min(self.dC) < cond_coord:
            _silently(self.alleviate_conditioning_in_coordinates, cond_coord)
        d = self.sm.D
        return not (cond and not (d[-1] / d[0]) ** 2 < cond)

    def fast_ask(self) -> np.ndarray | None:
        """One generation of ``popsize`` genotypes, ``(popsize, n)``: what ``self.ask()`` returns (as rows);
        None (nothing sampled) when pycma would introduce a genotype-phenotype map now: from then on only
        pycma's own ``ask``/``tell`` are right."""
        lam = self.sp.popsize
        if not self.gp.isidentity or not self._alleviate():
            return None
        if self.countiter == 0:
            self.timer = _utils.ElapsedWCTime()  # as ask() does: pycma's own ask reads it later
        if self.number_of_solutions_asked == 0:
            self.number_of_injections = 0
        sigma = self.sigma
        if self._flgtelldone:
            self._flgtelldone = False
        sm, sv = self.sm, self.sigma_vec
        sm.update_now()  # sm.sample(lam): the lazy eigendecomposition, then B (D * z) for z ~ N(0, I)
        z = sm.randn(lam, sm.dimension)
        pop = np.empty(z.shape)  # C order (ary is a transposed view): the copies made of it are plain
        ary = np.empty((z.shape[1], lam)).T  # the memory order of np.dot(B, (D * z).T).T
        # B (D z) = D z + 0.0 while B is the identity (and every D z finite), the population in the same pass
        if not (sv.is_identity and self._unit_b() and unit_sample(sm.D, z, self.mean, sigma, ary, pop)):
            ary = np.dot(sm.B, (sm.D * z).T).T
            if not sv.is_identity:  # sigma_vec * ary
                ary = sv.scaling * ary
            _shifted_rows(self.mean, sigma, ary, pop)  # self.mean + sigma * ary
        self.C, self.B, self.D = sm.C, sm.B, sm.D  # _updateBDfromSM for a full sampler
        self.dC = sm.C.diagonal()  # np.diag's view
        self.evaluations_per_f_value = 1
        self.ary = ary
        self.number_of_solutions_asked += lam
        self._is_independent_sample = lam * [True]
        return pop

    def _constants(self) -> _Constants:
        """The run's constants; on the first iteration also ``tell2``'s finalisation of the negative weights."""
        k = self._fast_k
        if k is None:
            sp = self.sp
            c1 = 1 * 1.0 * self.sm.parameters(mueff=sp.weights.mueff, lam=sp.weights.lambda_).get("c1", sp.c1)
            cmu = 1 * 1.0 * self.sm.parameters().get("cmu", sp.cmu)
            if self.countiter <= 1:
                sp.weights.finalize_negative_weights(self.N, c1, cmu, pos_def=True)
            k = self._fast_k = _Constants(self, c1, cmu)
        return k

    def fast_tell(self, pop_geno: np.ndarray, values: list[float]) -> None:
        """``self.tell(pop_geno, values)`` for the solutions of the last :meth:`fast_ask` (``values``:
        distinct floats, lower is better)."""
        if self._flgtelldone:
            raise RuntimeError("tell can currently only be called once per iteration")
        lam = len(values)
        self.number_of_solutions_asked = 0
        self.countiter += 1
        self.countevals += lam * self.evaluations_per_f_value
        pop = np.asarray(pop_geno)[np.argsort(np.asarray(values, dtype=np.float64))]
        if self.countiter > 1:
            self.mean_old_old = self.mean_old
        mold = self.mean_old = self.mean
        self.pop_sorted = pop
        k = self._fast_k
        if k is None:  # the first iteration: weights from pycma's list (the mean is taken before finalising)
            self.mean = np.dot(self.sp.weights.positive_weights, pop[:self.sp.weights.mu])
            k = _silently(self._constants)
        else:
            self.mean = np.dot(k.positive_weights, pop[:k.mu])
        if lam != k.lam:
            raise ValueError(f"fast_tell needs the {k.lam} solutions of fast_ask, got {lam}")
        shift = self.mean - mold
        squares = self._update_ps(k, shift)
        hsig = squares / (1 - (1 - k.cs)**(2 * self.countiter)) / self.N - 1 < k.hsig_limit
        c1a = k.c1a[bool(hsig)]
        sigma, scaling = self.sigma, self.sigma_vec.scaling
        unit = self.sigma_vec.is_identity  # scaling all ones: x / scaling == x, sigma * scaling == sigma
        gain = hsig * (k.pc_gain / sigma / k.cmean)
        if unit:  # (1 - cc) * pc + gain * shift
            pc = np.empty_like(shift)
            _decay_add(self.pc, 1 - k.cc, gain, shift, pc)
            self.pc = pc
        else:
            self.pc = (1 - k.cc) * self.pc + gain * shift / scaling
        cc2 = k.cc2_for(self.sigma_vec)
        if hsig:  # pc2 *= 1 - cc2; pc2 += ... * shift
            _decay_add(self.pc2, 1 - cc2, hsig * (cc2 * (2 - cc2) * k.mueff)**0.5 * ((1 / sigma / k.cmean)), shift,
                       self.pc2)
        else:
            self.pc2 *= 1 - cc2
        if c1a + k.cmu > 0:
            vectors = np.empty((lam + 1, self.N))
            if unit:
                _update_vectors((k.c1 / (c1a + 1e-23))**0.5, self.pc, pop, mold, sigma, vectors)
            else:
                vectors[0] = (k.c1 / (c1a + 1e-23))**0.5 * self.pc
                np.subtract(pop, mold, out=vectors[1:])
                vectors[1:] /= sigma * scaling
            h = bool(hsig)
            if covariance_step(self.sm, vectors, k.update_weights[h].copy(), k.decay[h], k.negative, self._unit_b()):
                raise RuntimeError("A sampler variance has become negative after the update (pycma bug)")
            self.itereigenupdated = self.countiter
        self._sigma_old = sigma
        self.sigma *= self._csa_factor(k, squares)
        if k.mindx > 0 and self.sigma * self.D.min() < k.mindx:  # sigma and D are positive: never below 0
            self.sigma = float(k.mindx / np.min(self.D))
        self._redistribute_sigma()
        self.pop_injection_directions = []
        self.number_of_injections_delivered = 0
        self.pop = []
        self.mean_after_tell[:] = self.mean
        self._flgtelldone = True

    def _update_ps(self, k: _Constants, shift: np.ndarray) -> np.floating:
        """The CSA path update of ``hsig`` (with ``isotropic_mean_shift``, from the B and D of before the
        covariance update); returns ``sum(ps**2)``, which ``hsig`` and ``update2`` both compute."""
        sm, sv = self.sm, self.sigma_vec
        x = shift if sv.is_identity else shift / sv.scaling
        z = np.empty(x.shape)  # transform_inverse, B ((B.T x) / D), is ((x + 0.0) / D) + 0.0 while B is the identity
        if not (self._unit_b() and unit_whitened(x, sm.D, k.mueff**0.5 / self.sigma / k.cmean, z)):
            z = np.dot(sm.B, np.dot(sm.B.T, x) / sm.D)  # transform_inverse
            z *= (k.mueff**0.5 / self.sigma / k.cmean)
        self._isotropic_mean_shift = z
        self._isotropic_mean_shift_iteration = self.countiter
        ps = self.adapt_sigma.ps
        _decay_add(ps, 1 - k.cs, k.ps_gain, z, ps)  # ps *= 1 - cs; ps += gain * z
        return np.add.reduce(ps**2)  # np.sum(ps**2) == np.sum(np.square(ps))

    def _csa_factor(self, k: _Constants, squares: np.floating) -> np.floating:
        """``CMAAdaptSigmaCSA.update2``: the step-size factor (also multiplied into ``adapt_sigma.delta``);
        in Python floats (the same IEEE operations; square roots are exact-rounded either way), numpy's exp."""
        s = math.sqrt(squares) / k.chi_n - 1
        s *= k.cs / k.damps
        s /= k.dampfac
        if s < 0:
            s /= k.dampdown
        factor = np.exp(Mh.minmax(s, -k.max_delta, k.max_delta))
        self.adapt_sigma.delta *= factor
        return factor

    def _redistribute_sigma(self) -> None:
        """``tell2``'s rescaling of a step size grown beyond ``_redistribute_sigma_above`` x sigma0."""
        above = _es._redistribute_sigma_above
        if not (above > 1 and self.sigma > above * self.sigma0):
            return
        try:
            alpha = float(self.sigma / max(self.sm.variances)**0.5)
        except Exception:
            return
        if alpha > 1:
            try:
                self.sm *= alpha
            except Exception:
                return
            self.sigma /= alpha**0.5
            self._sigma_old /= alpha**0.5
            self._sigma_rescaled_by /= alpha**0.5
            _silently(self._updateBDfromSM)


def _silently(fn: Any, *args: Any) -> Any:
    """``fn(*args)`` with warnings ignored: pycma's methods on the rare branches of the fast path (its
    per-iteration steps there warn at most through ``print_warning``, silent at the adapter's verbosity)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args)


# The compiled steps: IEEE operations in numpy's order, one rounding each (no fast-math: no reassociation,
# no contraction into fused multiply-adds), so every value has the bits of the numpy expression named.

@njit(cache=True, error_model="numpy")
def _decay_add(x: np.ndarray, a: float, s: float, v: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """``out = a * x + s * v`` (``x *= a; x += s * v`` when ``out`` is ``x``)."""
    for i in range(x.size):
        out[i] = a * x[i] + s * v[i]


@njit(cache=True, error_model="numpy")
def _shifted_rows(mean: np.ndarray, sigma: float, ary: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """``out = mean + sigma * ary`` (rows)."""
    for r in range(ary.shape[0]):
        for j in range(ary.shape[1]):
            out[r, j] = mean[j] + sigma * ary[r, j]


@njit(cache=True, error_model="numpy")
def _update_vectors(pc_gain: float, pc: np.ndarray, pop: np.ndarray, mold: np.ndarray, divisor: float,
                    out: np.ndarray) -> None:  # pragma: no cover - compiled
    """``out = [pc_gain * pc] + (pop - mold) / divisor`` (rows; tell2's update vectors)."""
    for j in range(pc.size):
        out[0, j] = pc_gain * pc[j]
    for r in range(pop.shape[0]):
        for j in range(pop.shape[1]):
            out[r + 1, j] = (pop[r, j] - mold[j]) / divisor


@njit(cache=True, error_model="numpy")
def _max_over_min(x: np.ndarray) -> float:  # pragma: no cover - compiled
    """``x.max() / x.min()`` (NaN if any value is NaN, as numpy's max and min)."""
    high = low = x[0]
    for v in x:
        if v != v:
            return v
        high = max(high, v)
        low = min(low, v)
    return high / low
