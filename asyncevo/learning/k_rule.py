"""The number k of nearest neighbours the learner's novelty uses, generation by generation.

``novelty_k_rule = "fixed"``: k = ``novelty_k`` always (the paper's description).

``novelty_k_rule = "reference"``: ``CMAESLearner::iterate`` (EAFramework/src/learning/
cmaes_learner.cpp@d91150b4) keeps k in a *static* member shared by every learner of the process
(``novelty_params::k_value``, 15 at start-up) and, at each generation of any learner, sets it to
λ / 2 (integer division) when it is >= λ, else to ``#kValue`` (``novelty_k``; 1 in every
experiments/mnipes_v2/parameters.csv since 2022). So the first generation of the whole run uses
λ / 2 and, with ``#kValue`` < λ, every later one ``#kValue``. :class:`SharedK` is that static
member, one per run (the engine hands the same instance to every learner of a run, in the virtual-time
order of their generations, so a resumed run replays the same sequence).
"""

from __future__ import annotations

REFERENCE_INITIAL_K = 15  # CMAESLearner::novelty_params::k_value at start-up (cmaes_learner.cpp@d91150b4)
K_RULES = ("fixed", "reference")


class SharedK:
    """The reference's process-wide k of the learners' novelty (see the module docstring)."""

    def __init__(self, initial: int = REFERENCE_INITIAL_K) -> None:
        self.value = int(initial)

    def next(self, lam: int, k_value: int) -> int:
        """k for a generation of ``lam`` candidates (``k_value``: the configured ``#kValue``)."""
        self.value = lam // 2 if self.value >= lam else int(k_value)
        return self.value
