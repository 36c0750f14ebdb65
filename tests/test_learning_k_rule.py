"""SharedK: the reference's static k of the learners' novelty (CMAESLearner::iterate@d91150b4)."""

from __future__ import annotations

from asyncevo.learning.k_rule import REFERENCE_INITIAL_K, SharedK


def test_first_generation_takes_half_lambda_then_k_value() -> None:
    k = SharedK()
    assert k.value == REFERENCE_INITIAL_K == 15
    assert k.next(10, 1) == 5  # 15 >= 10: lambda / 2
    assert k.next(10, 1) == 1  # 5 < 10: #kValue
    assert [k.next(lam, 1) for lam in (20, 40, 10)] == [1, 1, 1]


def test_a_lambda_above_the_static_k_gives_k_value_at_once() -> None:
    assert SharedK().next(16, 3) == 3
    k = SharedK(initial=4)
    assert (k.next(4, 9), k.next(4, 9), k.next(4, 9)) == (2, 9, 2)  # the rule flips when #kValue >= lambda
