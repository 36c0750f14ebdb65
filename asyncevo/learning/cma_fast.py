"""pycma's ask and tell without their per-call glue: the same state changes, the same numbers.

``CMAEvolutionStrategy.ask`` / ``tell`` spend most of their time outside the arithmetic: the
sent-solutions archive (every solution hashed, stored, looked up and removed again), option look-ups,
argument checks, the boundary handler, the best-solution tracker, fitness histories, timers and
loggers. For the configuration the adapter builds (no bounds, no integer variables, no injections or
mirrors, no elitism, no diagonal phase or decoding, CSA step size, the identity genotype-phenotype map;
checked by :meth:`FastAskTell.fast_supported`), the mixin's ``fast_ask`` and ``fast_tell`` perform exactly the steps of
pycma's ``ask_geno`` and ``tell2`` that change the distribution -- calling pycma's own sampler
(``sm.sample``, ``sm.update``: sampling, lazy eigendecomposition, covariance update) and step-size
adaptation (``adapt_sigma.hsig``, ``update2``) on the same arguments, in the same order -- and skip
the rest. Rare branches (conditioning alleviation, sigma redistribution) run pycma's own methods.
Tested equal, bit for bit, to pycma's ``ask``/``tell`` (tests/test_cma_fast.py): the same samples,
mean, covariance, evolution paths and step size at every iteration.

What is not kept up to date (nothing of the adapter reads it): ``es.fit`` (fitness histories for
pycma's stop criteria), ``es.best``, the sent-solutions archive, the timer and the tolx-stagnation
reference.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # "Could not import matplotlib.pyplot" and similar import-time notes
    import cma
    from cma import evolution_strategy as _es
    from cma import sampler as _sampler
    from cma import sigma_adaptation as _sigma
    from cma import transformations as _tf
    from cma.options_parameters import CMAOptions
    from cma.utilities import utils as _utils


class FastAskTell:
    """Mixin for a ``cma.CMAEvolutionStrategy`` subclass: :meth:`fast_ask` / :meth:`fast_tell` (module doc)."""

    def fast_supported(self) -> bool:
        """True if ``self`` runs a configuration :meth:`fast_ask` / :meth:`fast_tell` reproduce exactly."""
        o = self.opts
        cond = o["conditioncov_alleviate"]
        return bool(
            type(self.sm) is _sampler.GaussFullSampler
            and type(self.adapt_sigma) is _sigma.CMAAdaptSigmaCSA
            and type(self.boundary_handler) is cma.boundary_handler.BoundNone
            and type(self.sigma_vec) is _tf.DiagonalDecoding and np.ndim(self.sigma_vec.scaling) == 0
            and self.sigma_vec.scaling == 1.0 and self.gp.isidentity
            and o["CMA_diagonal"] is not True and o["CMA_diagonal"] == 0
            and not o["CMA_diagonal_decoding"] and not o["CMA_elitist"]
            and not self.sp.lam_mirr and self.sp.cmean == 1 and not self.mean_shift_samples
            and not o["integer_variables"] and not o["fixed_variables"] and not o["vv"]
            and not o["CSA_invariant_path"] and not o["pc_line_samples"]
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
        if cond_coord and np.isfinite(cond_coord) and not np.max(self.dC) / np.min(self.dC) < cond_coord:
            self.alleviate_conditioning_in_coordinates(cond_coord)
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
            self.ary = []
        ary = self.sigma_vec * np.asarray(self.sm.sample(lam))
        self._updateBDfromSM(self.sm)
        pop = self.mean + sigma * ary
        self.evaluations_per_f_value = 1
        self.ary = ary
        self.number_of_solutions_asked += lam
        self._is_independent_sample = lam * [True]
        return pop

    def _rates(self) -> tuple[float, float]:
        """``(c1, cmu)`` as ``tell2`` computes them (``CMA_on``, ``CMA_rankone``, ``CMA_rankmu`` are 1)."""
        sp = self.sp
        c1 = 1 * 1.0 * self.sm.parameters(mueff=sp.weights.mueff, lam=sp.weights.lambda_).get("c1", sp.c1)
        cmu = 1 * 1.0 * self.sm.parameters().get("cmu", sp.cmu)
        return c1, cmu

    def fast_tell(self, pop_geno: np.ndarray, values: list[float]) -> None:
        """``self.tell(pop_geno, values)`` for the solutions of the last :meth:`fast_ask` (``values``:
        distinct floats, lower is better)."""
        if self._flgtelldone:
            raise RuntimeError("tell can currently only be called once per iteration")
        lam = len(values)
        sp, n = self.sp, self.N
        self.number_of_solutions_asked = 0
        self.countiter += 1
        self.countevals += lam * self.evaluations_per_f_value
        pop = np.asarray(pop_geno)[np.argsort(np.asarray(values, dtype=np.float64))]
        if self.countiter > 1:
            self.mean_old_old = self.mean_old
        self.mean_old = self.mean
        mold = self.mean_old
        self.pop_sorted = pop
        self.mean = np.dot(sp.weights.positive_weights, pop[:sp.weights.mu])
        cmean = sp.cmean
        cc = sp.cc
        c1, cmu = self._rates()
        if self.countiter <= 1:
            sp.weights.finalize_negative_weights(n, c1, cmu, pos_def=True)
        hsig = self.adapt_sigma.hsig(self)
        c1a = c1 * (1 - (1 - hsig**2) * cc * (2 - cc))
        self.pc = (1 - cc) * self.pc + hsig * (
            (cc * (2 - cc) * sp.weights.mueff)**0.5 / self.sigma / cmean) * (self.mean - mold) / self.sigma_vec.scaling
        cc2 = self.sigma_vec.parameters(sp.weights.mueff, c1_factor=1.0, cmu_factor=1.0)["cc"]
        self.pc2 *= 1 - cc2
        if hsig:
            self.pc2 += hsig * (cc2 * (2 - cc2) * sp.weights.mueff)**0.5 * ((1 / self.sigma / cmean)) * (self.mean - mold)
        self.isotropic_mean_shift  # computed before C is updated, as tell2 does
        pop_zero = pop - mold
        if c1a + cmu > 0:
            weights = sp.weights(len(pop_zero))
            sampler_weights = [c1a] + [cmu * w for w in weights]
            pop_zero_encoded = pop_zero / (self.sigma * self.sigma_vec.scaling)
            vectors = np.vstack([((c1 / (c1a + 1e-23))**0.5 * self.pc)[None, :], pop_zero_encoded])
            sampler_update(self.sm, vectors, sampler_weights)
            self.itereigenupdated = self.countiter
            if np.any(np.asarray(self.sm.variances) < 0):
                raise RuntimeError("A sampler variance has become negative after the update (pycma bug)")
        self._updateBDfromSM(self.sm)
        self._sigma_old = self.sigma
        self.sigma *= self.adapt_sigma.update2(self, function_values=values)
        if self.sigma * np.min(self.D) < self.opts["mindx"]:
            self.sigma = float(self.opts["mindx"] / np.min(self.D))
        self._redistribute_sigma()
        self.pop_injection_directions = []
        self.number_of_injections_delivered = 0
        self.pop = []
        self.mean_after_tell[:] = self.mean
        self._flgtelldone = True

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
            self._updateBDfromSM()


def sampler_update(sm: Any, vectors: np.ndarray, weights: list[float]) -> None:
    """``GaussFullSampler.update(vectors, weights)`` (no ``c1_times_delta_hsigma``), the same numbers:
    its Mahalanobis norms sum the squares left to right in Python floats, as pycma's builtin ``sum``
    over a numpy vector does, instead of one numpy scalar at a time."""
    weights = np.array(weights, copy=True)
    sm.C *= 1 + 0 - sum(weights.tolist())
    if not np.isfinite(vectors[0][0]):
        raise AssertionError("non-finite update vector (pycma's assertion)")
    b_t, d = sm.B.T, sm.D
    for k in np.nonzero(weights < 0)[0]:
        norm = np.float64(sum(((np.dot(b_t, vectors[k]) / d)**2).tolist()))**0.5
        if not np.isfinite(norm):
            raise AssertionError("non-finite Mahalanobis norm (pycma's assertion)")
        weights[k] *= len(vectors[k]) / (norm + 1e-9)**2
    sm.C += np.dot(weights * vectors.T, vectors)
    sm.count_tell += 1
