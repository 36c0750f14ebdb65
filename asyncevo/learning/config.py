"""``NIPESConfig``: every number of the NIP-ES learner, with the reference's defaults, validated."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and not math.isnan(value)


@dataclass(frozen=True)
class NIPESConfig:
    """Settings of one NIP-ES learning run (defaults: the reference algorithm).

    Population and restarts (IPOP): ``pop_size`` candidates per generation at first, multiplied by
    ``pop_factor`` at each restart up to ``pop_max``. ``sigma0``: initial CMA-ES step size (a restart
    resets it, with the covariance, as libcmaes' IPOP does); the parameters are bounded in
    ``[lower, upper]``. ``restart_point``: where a restart's mean starts -- ``"start"`` the learner's
    initial point x0 (the archive controller when one was inherited, else its first uniform draw;
    libcmaes IPOP, the reference), ``"random"`` a new uniform point, ``"best"`` the best controller so
    far (the reference's ``#elitistRestart``; x0 while none).

    Objective: ``r * novelty + (1 - r) * fitness``; ``r`` is ``novelty_ratio`` in the first generation
    of every restart and decreases by ``novelty_decrement`` per generation (never below 0).
    Novelty: mean distance to the ``novelty_k`` nearest descriptors (novelty archive + current
    population; the candidate itself among them, at distance 0, with ``novelty_self``, as
    ``Novelty::distances`` does in the reference); ``novelty_k_rule = "reference"`` takes k from the
    reference's shared static rule (:mod:`asyncevo.learning.k_rule`), ``novelty_k`` then being its
    ``#kValue``; a descriptor joins the archive when its novelty exceeds ``archive_threshold``, or
    else with probability ``archive_probability`` (``archive_threshold=None``: by probability only).

    Stagnation (triggers a restart): the per-generation best fitness of the last
    ``stagnation_length`` generations of this restart has standard deviation
    <= ``fitness_stagnation_std``; or every descriptor dimension has standard deviation
    <= ``descriptor_stagnation_std`` across the generation. ``None`` disables a test.

    Dropped evaluations (the evaluator's not-moved rule stopped them at 10 s): ``dropped =
    "ordinary"`` tells them like any other, with their own fitness and descriptor (the reference);
    ``"worst"`` ranks them below every moving candidate, unscored, never the best nor in the archive.

    Stop: ``budget`` evaluations (the generation in progress is finished); best fitness above
    ``target_fitness``; more than ``max_not_moved`` dropped evaluations, counted over the whole
    learning run (``not_moved_count = "total"``, what the reference's ``CMAESLearner::is_learning_finish``
    compares) or in a row (``"consecutive"``).

    Controller parameters (``weights_from``): ``"phenotype"`` sends CMA-ES's genotype mapped into
    ``[lower, upper]`` (so the controller's ``tanh`` makes weights in (-0.76, 0.76)); ``"genotype"``
    sends the raw genotype, unbounded, so the weights ``tanh(x)`` cover (-1, 1) as in the reference's
    ``CMAESLearner::update_ctrl`` (cmaes_learner.cpp@d91150b4: ``std::tanh(_population[counter](i))`` of
    what ``ask()`` returned); the start point, restart means and the best controller are then genotypes.

    Search dimension (``inputs``): ``"tof"`` one controller input per sensor; ``"reference"`` the
    reference's 2 S + 1 (time of flight, passive IR per sensor, a camera input), the S + 1 extra
    ones reading 0 in the paper's arena, so only the search grows (:mod:`asyncevo.learning.dead_inputs`;
    the engine applies it).

    ``cma_lazy_gap``: iterations between two eigendecompositions of the covariance matrix (pycma's
    ``updatecovwait``); ``None``: ``cma_lazy_factor`` times pycma's default ``1 / (10 n (c1 + cmu))``
    (``cma_lazy_factor=1``: pycma's own schedule); why the default is 5: ``asyncevo.learning.cma_adapter``.
    """

    pop_size: int = 10
    pop_factor: int = 2
    pop_max: int = 40
    sigma0: float = 1.0
    lower: float = -1.0
    upper: float = 1.0
    restart_point: str = "start"
    novelty_ratio: float = 1.0
    novelty_decrement: float = 0.05
    novelty_k: int = 15
    novelty_k_rule: str = "fixed"
    novelty_self: bool = False
    weights_from: str = "phenotype"
    inputs: str = "tof"
    archive_threshold: float | None = 0.9
    archive_probability: float = 0.4
    stagnation_length: int = 20
    fitness_stagnation_std: float | None = 0.05
    descriptor_stagnation_std: float | None = 0.05
    budget: int = 200
    target_fitness: float = 0.95
    max_not_moved: int = 50
    not_moved_count: str = "total"
    dropped: str = "ordinary"
    cma_lazy_gap: float | None = None
    cma_lazy_factor: float = 5.0

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, what: str) -> None:
            if not ok:
                raise ValueError(f"NIPESConfig.{name} must be {what}, got {getattr(self, name)!r}")

        for name, low in (("pop_size", 4), ("pop_factor", 1), ("novelty_k", 1), ("stagnation_length", 2),
                          ("budget", 1), ("max_not_moved", 1)):
            value = getattr(self, name)
            need(_is_int(value) and value >= low, name, f"an integer >= {low}")
        need(_is_int(self.pop_max) and self.pop_max >= self.pop_size, "pop_max", "an integer >= pop_size")
        need(_is_real(self.sigma0) and 0 < self.sigma0 < math.inf, "sigma0", "a finite number > 0")
        need(_is_real(self.lower) and math.isfinite(self.lower), "lower", "a finite number")
        need(_is_real(self.upper) and math.isfinite(self.upper) and self.upper > self.lower, "upper",
             "a finite number > lower")
        need(isinstance(self.novelty_self, bool), "novelty_self", "true or false")
        for name, options in (("restart_point", ("start", "random", "best")), ("not_moved_count", ("total", "consecutive")),
                              ("novelty_k_rule", ("fixed", "reference")), ("weights_from", ("phenotype", "genotype")),
                              ("inputs", ("tof", "reference")),
                              ("dropped", ("ordinary", "worst"))):
            need(getattr(self, name) in options, name, "one of " + ", ".join(options))
        for name in ("novelty_ratio", "novelty_decrement", "archive_probability"):
            value = getattr(self, name)
            need(_is_real(value) and 0 <= value <= 1, name, "a number in [0, 1]")
        for name in ("archive_threshold", "fitness_stagnation_std", "descriptor_stagnation_std"):
            value = getattr(self, name)
            need(value is None or (_is_real(value) and 0 <= value < math.inf), name,
                 "None (test disabled) or a finite number >= 0")
        need(_is_real(self.target_fitness), "target_fitness", "a number (inf disables)")
        need(self.cma_lazy_gap is None or (_is_real(self.cma_lazy_gap) and 0 <= self.cma_lazy_gap < math.inf),
             "cma_lazy_gap", "None or a finite number >= 0")
        need(_is_real(self.cma_lazy_factor) and 0 < self.cma_lazy_factor < math.inf, "cma_lazy_factor",
             "a finite number > 0")

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> "NIPESConfig":
        """A config from a plain mapping (e.g. a TOML table); unknown keys raise ValueError naming them."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown NIPESConfig field(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        return cls(**dict(values))

    def to_dict(self) -> dict[str, Any]:
        """Every field as a plain value (the inverse of :meth:`from_mapping`)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
