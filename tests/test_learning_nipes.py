"""NIPESLearner: ask/tell protocol, tell-order independence, restarts, stop rules, dropped evaluations,
CMA-ES behaviour on test functions, determinism, and no global RNG / files / output."""

from __future__ import annotations

import dataclasses
import math
import os
import random
import subprocess
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from asyncevo.benchmarks.learner import synthetic_result
from asyncevo.evaluators.protocol import EvalResult
from asyncevo.learning import BoxTransform, Candidate, NIPESConfig, NIPESLearner, Scored
from asyncevo.learning.cma_adapter import CMAAdapter, cma, pycma_lazy_gap
from asyncevo.seeding import SeedTree

Problem = Callable[[Candidate], EvalResult]


@dataclass
class Gen:
    batch: list[Candidate]
    results: list[EvalResult]
    scores: tuple[Scored, ...]
    mean_after: np.ndarray  # the learner's CMA-ES mean (in the bounds) once this generation closed
    sigma_after: float  # and its step size (a restart's fresh CMA-ES when this generation triggered one)


def drive(learner: NIPESLearner, problem: Problem, order_rng: np.random.Generator | None = None) -> list[Gen]:
    """Run to completion; results told in id order or shuffled; checks the ask/tell protocol on the way."""
    gens = []
    while True:
        batch = learner.ask()
        if not batch:
            assert learner.done
            assert learner.ask() == []
            return gens
        assert learner.ask() == []  # nothing new while the generation is out
        assert [c.id for c in batch] == list(range(batch[0].id, batch[0].id + len(batch)))
        results = [problem(c) for c in batch]
        order = np.arange(len(batch)) if order_rng is None else order_rng.permutation(len(batch))
        for n, i in enumerate(order):
            assert not learner.done
            scores = learner.tell(batch[i].id, results[i])
            assert (scores != ()) == (n == len(batch) - 1)
        gens.append(Gen(batch, results, scores, learner.cma.mean, learner.cma.sigma))


def walk(c: Candidate) -> EvalResult:
    return synthetic_result(c.params)


def walk_some_dropped(c: Candidate) -> EvalResult:
    return dataclasses.replace(synthetic_result(c.params), moved=bool(c.params[0] > -0.5))


def make(fitness: float, desc: np.ndarray, moved: bool = True) -> EvalResult:
    return EvalResult(fitness, np.asarray(desc, dtype=bool).reshape(8, 8), np.zeros((180, 2)), moved, 60.0, 600)


START_TILE = np.zeros((8, 8), dtype=bool)
START_TILE[6, 1] = True


def constant_descriptor(c: Candidate) -> EvalResult:
    return make(0.3 + 0.2 * np.tanh(np.sum(c.params)), START_TILE)


def flat_fitness(c: Candidate) -> EvalResult:
    return make(0.5, c.params[:64] > 0)


def state(learner: NIPESLearner) -> dict:
    """Everything observable about a learner, in comparable form."""
    def arr(a):
        return None if a is None else (np.asarray(a).shape, np.asarray(a).tobytes())

    return {
        "counts": (learner.n_evals, learner.generation, learner.restart, learner.popsize, learner.novelty_ratio,
                   learner.dropped_count, learner.done, learner.stop_reason, tuple(learner.restart_log)),
        "best": (learner.best_id, learner.best_fitness, arr(learner.best_params), arr(learner.best_descriptor),
                 arr(learner.best_trajectory)),
        "archive": arr(learner.novelty_archive.items),
        "cma": (arr(learner.cma.mean), learner.cma.sigma, arr(learner.cma.covariance), learner.cma.iterations),
        "scores": tuple(tuple(repr(v) for v in s) for s in learner.last_scores),
    }


# ----------------------------------------------------------------------------- protocol and order

def test_candidates_are_those_of_the_dataclass_constructor() -> None:
    from asyncevo.learning.nipes import _candidates

    params = np.arange(12.0).reshape(3, 4)
    made = _candidates(params, 7, 2, 1)
    expected = [Candidate(7 + i, row, 2, 1) for i, row in enumerate(params)]
    assert [type(c) for c in made] == [Candidate] * 3
    assert [vars(c).keys() for c in made] == [vars(c).keys() for c in expected]
    for c, e in zip(made, expected):
        assert (c.id, c.generation, c.restart) == (e.id, e.generation, e.restart)
        assert np.shares_memory(c.params, params) and np.array_equal(c.params, e.params)
        with pytest.raises(dataclasses.FrozenInstanceError):
            c.id = 0  # type: ignore[misc]
    assert made[0] != Candidate(7, params[0], 2, 1)  # eq=False: identity


def test_ask_tell_protocol_and_errors() -> None:
    learner = NIPESLearner(16, SeedTree(0))
    batch = learner.ask()
    assert len(batch) == 10 and all(c.generation == 0 and c.restart == 0 for c in batch)
    assert all(c.params.shape == (16,) and np.all(np.abs(c.params) <= 1) for c in batch)
    with pytest.raises(ValueError):
        batch[0].params[0] = 0.0  # read-only
    assert learner.ask() == []
    with pytest.raises(KeyError):
        learner.tell(99, walk(batch[0]))
    with pytest.raises(TypeError):
        learner.tell(3.0, walk(batch[3]))  # type: ignore[arg-type]
    assert learner.tell(batch[3].id, walk(batch[3])) == ()
    assert learner.n_evals == 1 and [c.id for c in learner.outstanding()] == [0, 1, 2, 4, 5, 6, 7, 8, 9]
    with pytest.raises(ValueError, match="already told"):
        learner.tell(batch[3].id, walk(batch[3]))
    with pytest.raises(ValueError, match="finite"):
        learner.tell(batch[0].id, make(float("nan"), START_TILE))
    with pytest.raises(ValueError, match="descriptor"):
        learner.tell(batch[0].id, EvalResult(0.1, np.zeros(3), np.zeros((180, 2)), True, 1.0, 1))
    for c in batch[:3] + batch[4:]:
        learner.tell(c.id, walk(c))
    nxt = learner.ask()
    assert [c.id for c in nxt] == list(range(10, 20)) and nxt[0].generation == 1


def test_constructor_validation() -> None:
    with pytest.raises(ValueError):
        NIPESLearner(1, SeedTree(0))
    with pytest.raises(TypeError):
        NIPESLearner(8, 3)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        NIPESLearner(8, SeedTree(0), config={"budget": 3})  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        NIPESLearner(8, SeedTree(0), start=np.zeros(7))
    with pytest.raises(ValueError):
        NIPESLearner(8, SeedTree(0), start=np.full(8, 1.5))


@settings(deadline=None, max_examples=5)
@given(order_seed=st.integers(0, 2**32 - 1))
def test_shuffled_tells_give_exactly_the_same_learner(order_seed: int) -> None:
    # a restart (fitness stagnation at generation 19), then the 51st dropped evaluation (total) stops it
    config = NIPESConfig(budget=300)
    a, b = NIPESLearner(16, SeedTree(11), config), NIPESLearner(16, SeedTree(11), config)
    order_rng = np.random.default_rng(order_seed)
    restarts = 0
    while True:
        batch_a, batch_b = a.ask(), b.ask()
        assert [(c.id, c.params.tobytes()) for c in batch_a] == [(c.id, c.params.tobytes()) for c in batch_b]
        if not batch_a:
            break
        results = [walk_some_dropped(c) for c in batch_a]
        for c, r in zip(batch_a, results):
            a.tell(c.id, r)
        for i in order_rng.permutation(len(batch_b)):
            b.tell(batch_b[i].id, results[i])
        assert state(a) == state(b)
        restarts = a.restart
    assert restarts == 1 and a.done and a.stop_reason == "not_moved" and a.n_evals == 220
    assert a.dropped_count > 50


def test_same_seed_same_stream_and_different_seed_different_stream() -> None:
    def stream(learner):
        return [c.params.tobytes() for g in drive(learner, walk_some_dropped) for c in g.batch]

    assert stream(NIPESLearner(12, SeedTree(4))) == stream(NIPESLearner(12, SeedTree(4)))
    assert stream(NIPESLearner(12, np.random.default_rng(4))) == stream(NIPESLearner(12, np.random.default_rng(4)))
    assert stream(NIPESLearner(12, SeedTree(4)))[:10] != stream(NIPESLearner(12, SeedTree(5)))[:10]


# ----------------------------------------------------------------------------- restarts

@pytest.mark.parametrize("restart_point, dropped, max_not_moved", [
    ("start", "ordinary", 10_000), ("best", "ordinary", 10_000), ("best", "worst", 10_000), ("start", "ordinary", 410),
])
def test_restart_decisions_match_an_independent_oracle(restart_point: str, dropped: str, max_not_moved: int) -> None:
    config = NIPESConfig(budget=1500, target_fitness=1.0, restart_point=restart_point, dropped=dropped,
                         max_not_moved=max_not_moved)
    tree = SeedTree(2)
    learner = NIPESLearner(12, tree, config)
    x0 = tree.rng("nipes").uniform(-1.0, 1.0, 12)  # the learner's first draw from its own generator
    gens = drive(learner, walk_some_dropped)
    history: list[float] = []
    popsize, restart, gen_in_restart, log = 10, 0, 0, []
    n_evals, n_dropped, best_fit, best_params, stop = 0, 0, 0.0, None, None
    np.testing.assert_allclose(learner.x0, x0, rtol=0, atol=0)
    for g in gens:
        assert stop is None  # the learner asked for no generation after the oracle's stop
        assert len(g.batch) == popsize and all(c.restart == restart for c in g.batch)
        moved = np.array([r.moved for r in g.results])
        scored = np.ones_like(moved) if dropped == "ordinary" else moved
        fit = np.array([r.fitness for r in g.results])
        r_now = max(0.0, 1.0 - 0.05 * gen_in_restart)
        for s, res, sc in zip(g.scores, g.results, scored):
            if sc:
                assert np.isfinite(s.novelty)
                np.testing.assert_allclose(s.objective, r_now * s.novelty + (1 - r_now) * s.fitness)
            else:
                assert np.isnan(s.novelty) and np.isnan(s.objective)
        for c, res, sc in zip(g.batch, g.results, scored):
            if sc and (best_params is None or res.fitness > best_fit):
                best_fit, best_params = res.fitness, c.params
        history.append(float(fit[scored].max()) if scored.any() else 0.0)
        n_evals += len(g.batch)
        n_dropped += int((~moved).sum())
        if n_dropped > max_not_moved:
            stop = "not_moved"
        elif n_evals >= 1500:
            stop = "budget"
        if stop:
            continue  # stopped: no stagnation test
        desc = np.stack([np.asarray(r.descriptor, float).ravel() for r in g.results])
        reason = None
        if len(history) >= 20 and np.std(history[-20:], ddof=1) <= 0.05:
            reason = "fitness"
        elif np.all(np.std(desc, axis=0, ddof=1) <= 0.05):
            reason = "descriptor"
        if reason:
            log.append((g.batch[0].generation, reason))
            popsize, restart, gen_in_restart, history = min(2 * popsize, 40), restart + 1, 0, []
            # the fresh CMA-ES: mean x0 (or the best so far), step size sigma0
            expected = x0 if restart_point == "start" or best_params is None else best_params
            np.testing.assert_allclose(g.mean_after, expected, rtol=0, atol=1e-12)
            assert g.sigma_after == 1.0
        else:
            gen_in_restart += 1
            assert not np.allclose(g.mean_after, x0, atol=1e-3)  # the mean moved on within a restart
    assert learner.restart_log == log
    assert len(log) >= 3 and learner.popsize == 40  # 10 -> 20 -> 40 -> 40 ...
    assert learner.stop_reason == stop and learner.n_evals == n_evals
    assert learner.best_fitness == best_fit and np.array_equal(learner.best_params, best_params)
    if max_not_moved == 10_000:
        assert stop == "budget" and 1500 <= learner.n_evals <= 1500 + 40 - 1
    else:
        assert stop == "not_moved" and learner.dropped_count == n_dropped and n_evals < 1500


def test_descriptor_stagnation_restarts_every_generation_and_doubles_up_to_the_cap() -> None:
    learner = NIPESLearner(8, SeedTree(0))
    gens = drive(learner, constant_descriptor)
    assert [len(g.batch) for g in gens] == [10, 20, 40, 40, 40, 40, 40]
    assert [g.batch[0].restart for g in gens] == list(range(7))
    assert learner.restart_log == [(i, "descriptor") for i in range(6)]
    assert learner.n_evals == 230 and learner.stop_reason == "budget"  # 190 < 200: one more generation of 40


def test_fitness_stagnation_restarts_after_20_generations() -> None:
    learner = NIPESLearner(64, SeedTree(0), NIPESConfig(budget=260, pop_size=4, pop_max=8))
    gens = drive(learner, flat_fitness)
    assert learner.restart_log == [(19, "fitness"), (39, "fitness")]
    assert [len(g.batch) for g in gens] == [4] * 20 + [8] * 23  # 80 + 160 + 3 * 8 (the cap) >= 260


@pytest.mark.parametrize("inherited", [False, True])
def test_a_restart_starts_again_from_x0_with_sigma0(inherited: bool) -> None:
    """Default restart_point "start": each restart's fresh CMA-ES has mean x0 (the inherited start, else
    the learner's first uniform draw), step size sigma0, and twice the population."""
    tree = SeedTree(3)
    start = np.linspace(-0.8, 0.7, 8) if inherited else None
    given_start = None if start is None else start.copy()
    learner = NIPESLearner(8, tree, NIPESConfig(sigma0=0.6), start=start)
    expected_x0 = given_start if inherited else tree.rng("nipes").uniform(-1.0, 1.0, 8)
    np.testing.assert_array_equal(learner.x0, expected_x0)
    with pytest.raises(ValueError):
        learner.x0[0] = 0.0  # read-only
    if start is not None:
        start[:] = 0.0  # the learner keeps its own copy
        np.testing.assert_array_equal(learner.x0, given_start)
    np.testing.assert_allclose(learner.cma.mean, expected_x0, rtol=0, atol=1e-12)
    assert learner.cma.sigma == 0.6 and learner.popsize == 10
    for restart, popsize in ((1, 20), (2, 40), (3, 40)):
        batch = learner.ask()
        assert all(c.restart == restart - 1 for c in batch)
        for c in batch:
            learner.tell(c.id, constant_descriptor(c))  # identical descriptors: descriptor stagnation
        assert learner.restart == restart and learner.restart_log[-1][1] == "descriptor"
        assert learner.popsize == popsize and learner.novelty_ratio == 1.0
        np.testing.assert_allclose(learner.cma.mean, expected_x0, rtol=0, atol=1e-12)
        assert learner.cma.sigma == 0.6 and learner.cma.iterations == 0
        fresh = CMAAdapter(expected_x0, 0.6, popsize, np.random.default_rng(0))  # pycma's initial C
        np.testing.assert_array_equal(learner.cma.covariance, fresh.covariance)
        assert not np.allclose(learner.cma.mean, learner.best_params, atol=0.05)  # not the best
    nxt = learner.ask()
    assert len(nxt) == 40 and all(c.restart == 3 for c in nxt)


def test_without_a_restart_the_mean_moves_away_from_x0() -> None:
    """What the restart test above resets: after an ordinary generation the mean is no longer x0."""
    learner = NIPESLearner(8, SeedTree(3), NIPESConfig(sigma0=0.6))
    for c in learner.ask():
        learner.tell(c.id, walk(c))
    assert learner.restart == 0 and learner.cma.iterations == 1 and learner.cma.sigma != 0.6
    assert not np.allclose(learner.cma.mean, learner.x0, atol=1e-3)


def test_restart_point_best_starts_from_the_best_and_random_from_neither() -> None:
    best = NIPESLearner(8, SeedTree(3), NIPESConfig(restart_point="best"))
    rand = NIPESLearner(8, SeedTree(3), NIPESConfig(restart_point="random"))
    for learner in (best, rand):
        for c in learner.ask():
            learner.tell(c.id, constant_descriptor(c))
        assert learner.restart == 1 and learner.novelty_ratio == 1.0 and learner.popsize == 20
        assert learner.cma.sigma == 1.0
    np.testing.assert_allclose(best.cma.mean, best.best_params, rtol=0, atol=1e-12)
    assert not np.allclose(best.cma.mean, best.x0, atol=0.05)
    np.testing.assert_array_equal(rand.x0, best.x0)  # the same seed: the same x0 ...
    assert not np.allclose(rand.cma.mean, rand.x0, atol=0.05)  # ... but a random restart leaves it
    assert not np.allclose(rand.cma.mean, rand.best_params, atol=0.05)
    assert np.all(np.abs(rand.cma.mean) <= 1.0)


def test_restart_point_best_uses_x0_while_there_is_no_best() -> None:
    config = NIPESConfig(restart_point="best", dropped="worst")  # nothing moves: nothing scored, no best
    learner = NIPESLearner(8, SeedTree(4), config)
    for c in learner.ask():
        learner.tell(c.id, make(0.9, START_TILE, moved=False))
    assert learner.restart == 1 and learner.best_params is None
    np.testing.assert_allclose(learner.cma.mean, learner.x0, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- stop rules, dropped

@settings(deadline=None, max_examples=25)
@given(budget=st.integers(1, 150), pop=st.integers(4, 12), growth=st.integers(1, 3), restarting=st.booleans())
def test_budget_is_respected(budget: int, pop: int, growth: int, restarting: bool) -> None:
    config = NIPESConfig(budget=budget, pop_size=pop, pop_max=pop * growth, target_fitness=1.0)
    learner = NIPESLearner(6, SeedTree(budget), config)
    gens = drive(learner, constant_descriptor if restarting else walk)
    told = 0
    for g in gens:
        assert told < budget  # a generation only starts while the budget is not spent
        told += len(g.batch)
    assert learner.stop_reason == "budget" and learner.n_evals == told
    assert budget <= told <= budget + len(gens[-1].batch) - 1


def test_default_budget_is_exactly_200_without_restart() -> None:
    learner = NIPESLearner(16, SeedTree(1))
    drive(learner, walk)
    assert learner.n_evals == 200 and learner.restart == 0 and learner.stop_reason == "budget"


def test_target_fitness_stops_after_finishing_the_generation() -> None:
    def problem(c: Candidate) -> EvalResult:
        return make(0.96 if c.id == 13 else 0.2, c.params[:64] > 0 if c.params.size >= 64 else START_TILE, True)

    learner = NIPESLearner(64, SeedTree(0))
    gens = drive(learner, problem, np.random.default_rng(0))
    assert learner.stop_reason == "target" and learner.n_evals == 20 and len(gens) == 2
    assert learner.best_id == 13 and learner.best_fitness == 0.96
    np.testing.assert_array_equal(learner.best_params, gens[1].batch[3].params)


def never_moving_walk(c: Candidate) -> EvalResult:
    """Dropped at 10 s, but with the fitness and (differing) descriptor of its walk so far."""
    return dataclasses.replace(synthetic_result(c.params), moved=False)


@pytest.mark.parametrize("max_not_moved, n_evals", [(50, 60), (49, 50), (59, 60), (60, 70)])
def test_never_moving_robot_stops_once_more_than_max_not_moved_were_dropped(max_not_moved: int,
                                                                          n_evals: int) -> None:
    # defaults: total count, stop when it *exceeds* max_not_moved (50 dropped of 50 evaluations: not yet)
    learner = NIPESLearner(16, SeedTree(0), NIPESConfig(max_not_moved=max_not_moved))
    gens = drive(learner, never_moving_walk)
    assert [len(g.batch) for g in gens] == [10] * (n_evals // 10) and learner.restart == 0
    assert learner.stop_reason == "not_moved" and learner.n_evals == n_evals and learner.dropped_count == n_evals
    # dropped evaluations are ordinary: scored, and the best controller is one of them
    assert all(np.isfinite(s.novelty) and np.isfinite(s.objective) and not s.moved for g in gens for s in g.scores)
    assert learner.best_params is not None and learner.best_fitness == max(r.fitness for g in gens for r in g.results)


def test_never_moving_robot_with_identical_descriptors_restarts_and_stops_in_the_third_generation() -> None:
    learner = NIPESLearner(8, SeedTree(0))
    gens = drive(learner, lambda c: make(0.9, START_TILE, moved=False))
    # 10 (restart: identical descriptors) + 20 (restart) + 40: the 51st dropped evaluation is in gen 2
    assert [len(g.batch) for g in gens] == [10, 20, 40]
    assert learner.stop_reason == "not_moved" and learner.n_evals == 70 and learner.dropped_count == 70
    assert learner.best_id == 0 and learner.best_fitness == 0.9  # ordinary: the first one wins the tie
    np.testing.assert_array_equal(learner.best_params, gens[0].batch[0].params)
    for g in gens:
        assert [s.rank for s in g.scores] == list(range(len(g.batch)))  # equal objectives: id order
        assert all(s.novelty == 0.0 and s.objective == 0.0 and not s.moved for s in g.scores)  # r = 1


def test_never_moving_robot_with_dropped_worst_is_never_scored() -> None:
    config = NIPESConfig(dropped="worst", not_moved_count="consecutive")  # the former behaviour
    learner = NIPESLearner(8, SeedTree(0), config)
    gens = drive(learner, lambda c: make(0.9, START_TILE, moved=False))
    assert [len(g.batch) for g in gens] == [10, 20, 40]  # 51 in a row in generation 2 as well
    assert learner.stop_reason == "not_moved" and learner.n_evals == 70 and learner.dropped_count == 70
    assert learner.best_params is None and learner.best_fitness == 0.0 and learner.best_trajectory is None
    assert len(learner.novelty_archive) == 0
    for g in gens:
        assert [s.rank for s in g.scores] == list(range(len(g.batch)))  # all dropped: id order
        assert all(np.isnan(s.novelty) and np.isnan(s.objective) and not s.moved for s in g.scores)


@pytest.mark.parametrize("period, reason", [(49, "budget"), (51, "budget"), (52, "not_moved")])
def test_a_moving_evaluation_resets_the_consecutive_not_moved_count(period: int, reason: str) -> None:
    def problem(c: Candidate) -> EvalResult:  # moves only once every `period` evaluations (by id)
        return dataclasses.replace(synthetic_result(c.params), moved=c.id % period == period - 1)

    config = NIPESConfig(descriptor_stagnation_std=None, budget=300, not_moved_count="consecutive")
    learner = NIPESLearner(16, SeedTree(0), config)
    gens = drive(learner, problem, np.random.default_rng(1))
    assert learner.stop_reason == reason
    last_id = gens[-1].batch[-1].id
    assert learner.dropped_count == (last_id + 1) % period
    if reason == "not_moved":
        assert learner.n_evals == 60  # ids 0..50 are 51 in a row (id 51 moves): generation 5 closes it
    else:
        assert learner.n_evals >= 300  # runs of period - 1 <= 50 never exceed max_not_moved


def test_total_count_stops_on_dropped_evaluations_that_are_never_51_in_a_row() -> None:
    def problem(c: Candidate) -> EvalResult:  # even ids move, odd ids are dropped: never 2 in a row
        return dataclasses.replace(synthetic_result(c.params), moved=c.id % 2 == 0)

    total = NIPESLearner(16, SeedTree(0), NIPESConfig())
    drive(total, problem, np.random.default_rng(4))
    # the 51st dropped evaluation is id 101, in generation 10 (ids 100..109)
    assert total.stop_reason == "not_moved" and total.n_evals == 110 and total.dropped_count == 55
    consecutive = NIPESLearner(16, SeedTree(0), NIPESConfig(not_moved_count="consecutive"))
    drive(consecutive, problem, np.random.default_rng(4))
    assert consecutive.stop_reason == "budget" and consecutive.n_evals == 200
    assert consecutive.dropped_count == 1  # id 199 (dropped) ends the last generation


def test_dropped_evaluations_are_told_with_their_fitness_by_default() -> None:
    fits = [0.30, 0.72, 0.05, 0.61, 0.44, 0.18, 0.83, 0.27, 0.56, 0.39]  # best: candidate 6
    descs = np.zeros((10, 64), dtype=bool)
    for i in range(10):
        descs[i, [i, 2 * i + 20, 63 - 3 * i]] = True  # distinct, so novelties differ

    def first_generation(config: NIPESConfig) -> tuple[NIPESLearner, list[Candidate], tuple[Scored, ...]]:
        learner = NIPESLearner(16, SeedTree(6), config)
        batch = learner.ask()
        scores: tuple[Scored, ...] = ()
        for k in np.random.default_rng(0).permutation(10):
            scores = learner.tell(batch[k].id, make(fits[k], descs[k], moved=False)) or scores
        return learner, batch, scores

    # novelty against the other nine (fewer than k = 15 neighbours: all of them), computed here
    dist = np.linalg.norm(descs[:, None, :].astype(float) - descs[None, :, :].astype(float), axis=2)
    expected_novelty = dist.sum(axis=1) / 9

    learner, batch, scores = first_generation(NIPESConfig())  # r = 1: objective = novelty
    assert [s.id for s in scores] == [c.id for c in batch] and not any(s.moved for s in scores)
    np.testing.assert_allclose([s.novelty for s in scores], expected_novelty, rtol=1e-12)
    np.testing.assert_allclose([s.objective for s in scores], expected_novelty, rtol=1e-12)
    assert [s.fitness for s in scores] == fits
    by_objective = sorted(range(10), key=lambda i: (-scores[i].objective, i))
    assert [scores[i].rank for i in by_objective] == list(range(10))
    assert learner.best_id == batch[6].id and learner.best_fitness == 0.83
    np.testing.assert_array_equal(learner.best_params, batch[6].params)
    np.testing.assert_array_equal(learner.best_descriptor, descs[6].reshape(8, 8))
    assert len(learner.novelty_archive) == 10  # every novelty >= 2 > 0.9: all join the archive
    assert learner.dropped_count == 10 and not learner.done

    learner, batch, scores = first_generation(NIPESConfig(novelty_ratio=0.0))  # objective = fitness
    np.testing.assert_allclose([s.objective for s in scores], fits, rtol=0, atol=0)
    assert [s.rank for s in scores] == [int(np.sum(np.array(fits) > f)) for f in fits]  # by fitness
    assert learner.best_id == batch[6].id

    learner, batch, scores = first_generation(NIPESConfig(dropped="worst"))  # the former behaviour
    assert all(np.isnan(s.novelty) and np.isnan(s.objective) for s in scores)
    assert [s.rank for s in scores] == list(range(10)) and learner.best_params is None
    assert len(learner.novelty_archive) == 0


def test_dropped_worst_ranks_them_last_unscored_and_never_best() -> None:
    def problem(c: Candidate) -> EvalResult:
        r = synthetic_result(c.params)
        return dataclasses.replace(r, moved=c.id % 3 != 0, fitness=0.99 if c.id % 3 == 0 else r.fitness)

    config = NIPESConfig(budget=60, descriptor_stagnation_std=None, dropped="worst")
    learner = NIPESLearner(16, SeedTree(5), config)
    gens = drive(learner, problem, np.random.default_rng(2))
    n_moved = 0
    for g in gens:
        moved = [s for s in g.scores if s.moved]
        dropped = [s for s in g.scores if not s.moved]
        n_moved += len(moved)
        assert sorted(s.rank for s in moved) == list(range(len(moved)))
        assert [s.rank for s in dropped] == list(range(len(moved), len(g.scores)))  # after all, in id order
        by_rank = sorted(moved, key=lambda s: s.rank)
        assert all(x.objective >= y.objective for x, y in zip(by_rank, by_rank[1:]))
        assert all(np.isnan(s.novelty) and np.isnan(s.objective) for s in dropped)
    assert learner.best_fitness < 0.99 and learner.best_id % 3 != 0 and learner.stop_reason == "budget"
    assert 0 < len(learner.novelty_archive) <= n_moved


def test_dropped_ordinary_ranks_them_by_objective_and_they_can_be_best() -> None:
    def problem(c: Candidate) -> EvalResult:  # the same problem as above, default config
        r = synthetic_result(c.params)
        return dataclasses.replace(r, moved=c.id % 3 != 0, fitness=0.99 if c.id % 3 == 0 else r.fitness)

    config = NIPESConfig(budget=60, descriptor_stagnation_std=None, target_fitness=1.0)
    learner = NIPESLearner(16, SeedTree(5), config)
    gens = drive(learner, problem, np.random.default_rng(2))
    assert len(gens) == 6 and learner.stop_reason == "budget"
    dropped_above_moving = 0
    for g in gens:
        assert all(np.isfinite(s.novelty) and np.isfinite(s.objective) for s in g.scores)
        by_rank = sorted(g.scores, key=lambda s: s.rank)
        assert [s.rank for s in by_rank] == list(range(len(g.scores)))
        assert all((x.objective, -x.id) > (y.objective, -y.id) for x, y in zip(by_rank, by_rank[1:]))
        dropped_above_moving += sum(not x.moved and y.moved for i, x in enumerate(by_rank) for y in by_rank[i + 1:])
    assert dropped_above_moving > 0  # not ranked last any more
    assert learner.best_fitness == 0.99 and learner.best_id == 0  # dropped (id % 3 == 0); the first wins ties


@pytest.mark.parametrize("dropped", ["ordinary", "worst"])
def test_best_controller_is_the_highest_fitness_scored_evaluation(dropped: str) -> None:
    learner = NIPESLearner(16, SeedTree(8), NIPESConfig(budget=100, dropped=dropped))
    gens = drive(learner, walk_some_dropped, np.random.default_rng(3))
    pairs = [(r.fitness, c, r) for g in gens for c, r in zip(g.batch, g.results)
             if r.moved or dropped == "ordinary"]
    best_fit = max(p[0] for p in pairs)
    fit, cand, res = next(p for p in pairs if p[0] == best_fit)  # the first one (lowest id) wins ties
    assert learner.best_fitness == fit and learner.best_id == cand.id
    np.testing.assert_array_equal(learner.best_params, cand.params)
    np.testing.assert_array_equal(learner.best_descriptor, res.descriptor)
    np.testing.assert_array_equal(learner.best_trajectory, res.trajectory)
    if dropped == "ordinary":  # this run's best is a dropped evaluation: "worst" must pick another one
        assert not res.moved
    else:
        assert res.moved


# ----------------------------------------------------------------------------- CMA-ES behaviour

def sphere(x: np.ndarray) -> float:
    return float(np.sum((np.asarray(x) - 0.3) ** 2))


def rastrigin(x: np.ndarray) -> float:
    z = 5.12 * (np.asarray(x) - 0.1)
    return float(10 * z.size + np.sum(z**2 - 10 * np.cos(2 * np.pi * z)))


def task(f: Callable[[np.ndarray], float], scale: float) -> Problem:
    """Task performance in (0, 1]: 1 / (1 + f / scale); descriptor from the walk."""
    def problem(c: Candidate) -> EvalResult:
        return dataclasses.replace(synthetic_result(c.params), fitness=1.0 / (1.0 + f(c.params) / scale))
    return problem


PURE_CMA = NIPESConfig(novelty_ratio=0.0, novelty_decrement=0.0, fitness_stagnation_std=None,
                       descriptor_stagnation_std=None, budget=1500, target_fitness=1.0)


@pytest.mark.parametrize("factor", [1.0, 5.0])
def test_pure_task_objective_is_exactly_pycma_on_the_bounded_problem(factor: float) -> None:
    """With r = 0 and no restart the learner *is* pycma (factor 1: pycma's own eigendecomposition
    schedule; 5: the learner's default, pycma's updatecovwait = 5 x its default)."""
    tree = SeedTree(3)
    learner = NIPESLearner(10, tree, dataclasses.replace(PURE_CMA, cma_lazy_factor=factor))
    cma_rng = tree.rng("cma")
    box = BoxTransform(-1.0, 1.0)
    opts = {"popsize": 10, "randn": lambda lam, n: cma_rng.standard_normal((lam, n)), "seed": np.nan, "verbose": -9}
    if factor != 1.0:
        opts["updatecovwait"] = factor * pycma_lazy_gap(10, 10)
    es = cma.CMAEvolutionStrategy(box.inverse(tree.rng("nipes").uniform(-1, 1, 10)), 1.0, opts)
    problem = task(sphere, 1.0)
    best_per_gen = []
    for _ in range(150):
        batch = learner.ask()
        xs = es.ask()
        phenos = box(np.asarray(xs))
        np.testing.assert_array_equal(np.stack([c.params for c in batch]), phenos)
        fs = [sphere(p) for p in phenos]
        es.tell(xs, fs)
        for c in batch:
            learner.tell(c.id, problem(c))
        best_per_gen.append(min(fs))
    assert learner.done and learner.n_evals == 1500
    assert best_per_gen[-1] < 1e-5 < 1e-2 < best_per_gen[0]  # converges as CMA-ES does
    assert sphere(learner.best_params) == min(best_per_gen)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pure_cma_finds_a_good_local_optimum_of_rastrigin(seed: int) -> None:
    learner = NIPESLearner(5, SeedTree(seed), dataclasses.replace(PURE_CMA, budget=2000))
    gens = drive(learner, task(rastrigin, 10.0))
    first = min(rastrigin(c.params) for c in gens[0].batch)
    assert rastrigin(learner.best_params) < min(0.2 * first, 15.0)


def test_nipes_defaults_improve_on_sphere_and_ipop_restarts_improve_on_rastrigin() -> None:
    for seed in (0, 1):
        learner = NIPESLearner(10, SeedTree(seed), NIPESConfig(budget=1000, target_fitness=1.0))
        gens = drive(learner, task(sphere, 1.0))
        first = min(sphere(c.params) for c in gens[0].batch)
        assert learner.restart >= 1 and sphere(learner.best_params) < 0.02 * first
    config = NIPESConfig(novelty_ratio=0.0, budget=2500, target_fitness=1.0)  # IPOP-CMA-ES on the task alone
    learner = NIPESLearner(5, SeedTree(2), config)
    gens = drive(learner, task(rastrigin, 10.0))
    first = min(rastrigin(c.params) for c in gens[0].batch)
    assert learner.restart >= 2 and learner.popsize == 40
    assert rastrigin(learner.best_params) < 0.35 * first


# ----------------------------------------------------------------------------- hygiene

def test_full_run_leaves_global_rng_files_and_output_untouched(tmp_path, capfd, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    np_state, py_state = np.random.get_state(), random.getstate()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        learner = NIPESLearner(120, SeedTree(9), NIPESConfig(budget=300, max_not_moved=300))
        drive(learner, lambda c: constant_descriptor(c) if c.generation < 2 else walk_some_dropped(c),
              np.random.default_rng(0))
    assert learner.restart >= 2 and learner.n_evals >= 300 and learner.stop_reason == "budget"
    after = np.random.get_state()
    assert np_state[0] == after[0] and np.array_equal(np_state[1], after[1]) and np_state[2:] == after[2:]
    assert random.getstate() == py_state
    assert os.listdir(tmp_path) == []
    assert capfd.readouterr() == ("", "")
    assert caught == []


def test_fresh_interpreter_import_and_run_are_silent(tmp_path) -> None:
    code = (
        "import numpy as np\n"
        "before = np.random.get_state()\n"
        "from asyncevo.learning import NIPESLearner\n"
        "from asyncevo.benchmarks.learner import synthetic_result\n"
        "from asyncevo.seeding import SeedTree\n"
        "learner = NIPESLearner(20, SeedTree(1))\n"
        "while batch := learner.ask():\n"
        "    for c in batch:\n"
        "        learner.tell(c.id, synthetic_result(c.params))\n"
        "after = np.random.get_state()\n"
        "assert learner.done and before[0] == after[0] and (before[1] == after[1]).all() and before[2:] == after[2:]\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert (proc.stdout, proc.stderr) == ("", "")
    assert os.listdir(tmp_path) == []


def test_scores_are_plain_python_values_and_ties_rank_by_id() -> None:
    # identical results: every objective ties, so ranks follow candidate ids; the whole-generation
    # numpy close hands the engine Python scalars (what the records are built from), not numpy ones
    learner = NIPESLearner(8, SeedTree(3), NIPESConfig(budget=10, descriptor_stagnation_std=None))
    batch = learner.ask()
    for c in reversed(batch):
        scores = learner.tell(c.id, make(0.25, START_TILE))
    assert [s.rank for s in scores] == list(range(len(batch)))
    for s in scores:
        assert type(s.id) is int and type(s.moved) is bool and type(s.rank) is int
        assert type(s.fitness) is float and type(s.novelty) is float and type(s.objective) is float
    assert learner.best_id == batch[0].id and type(learner.best_fitness) is float


def test_reference_k_rule_with_self_gives_zero_novelty_after_the_first_generation() -> None:
    # k = 1 (#kValue) with the candidate among its own neighbours at distance 0: every novelty is 0
    # once the shared static k has left lambda / 2 (the first generation of the whole run)
    from asyncevo.learning.k_rule import SharedK

    config = NIPESConfig(novelty_k=1, novelty_k_rule="reference", novelty_self=True, budget=40,
                         target_fitness=2.0, archive_threshold=None, archive_probability=0.0)
    shared = SharedK()
    first = NIPESLearner(12, SeedTree(5), config, shared_k=shared)
    gens = drive(first, lambda c: synthetic_result(c.params))
    assert len(gens) >= 2
    assert shared.value == 1
    assert max(s.novelty for s in gens[0].scores) > 0  # k = 10 / 2 = 5: the other four count
    for g in gens[1:]:
        assert all(s.novelty == 0.0 for s in g.scores)
    second = NIPESLearner(12, SeedTree(6), config, shared_k=shared)  # a later learner of the same run
    assert all(s.novelty == 0.0 for g in drive(second, lambda c: synthetic_result(c.params)) for s in g.scores)


def test_novelty_self_counts_the_candidate_at_distance_zero() -> None:
    from asyncevo.learning.novelty import novelty_scores

    pop = np.array([[0.0], [1.0], [3.0]])
    np.testing.assert_allclose(novelty_scores(pop, k=2), [2.0, 1.5, 2.5])
    np.testing.assert_allclose(novelty_scores(pop, k=2, include_self=True), [0.5, 0.5, 1.0])
    np.testing.assert_array_equal(novelty_scores(pop, k=1, include_self=True), [0.0, 0.0, 0.0])


@pytest.mark.parametrize("weights_from, beyond", [("phenotype", False), ("genotype", True)])
def test_weights_from_sets_the_range_of_the_controller_weights(weights_from: str, beyond: bool) -> None:
    # the controller takes tanh of each parameter: tanh(box value) is within tanh(1) = 0.76; tanh of
    # the raw genotype (the reference's CMAESLearner::update_ctrl) reaches past it, towards +-1
    from asyncevo.control.elman import n_params, unpack

    config = NIPESConfig(weights_from=weights_from, sigma0=1.0)
    learner = NIPESLearner(n_params(2, 2), SeedTree(8), config)
    params = np.stack([c.params for c in learner.ask()])
    weights = np.concatenate([np.ravel(w) for w in dataclasses.astuple(unpack(params[0], 2, 2))])
    assert np.all(np.abs(np.tanh(params)) < 1.0)
    assert bool(np.abs(np.tanh(params)).max() > math.tanh(1.0)) == beyond
    assert np.all(np.abs(weights) < (1.0 if beyond else math.tanh(1.0) + 1e-12))


def test_genotype_weights_accept_an_unbounded_start_and_keep_it_as_the_mean() -> None:
    start = np.linspace(-2.5, 2.5, 12)
    learner = NIPESLearner(12, SeedTree(9), NIPESConfig(weights_from="genotype"), start=start)
    np.testing.assert_allclose(learner.cma._es.mean, start)
    with pytest.raises(ValueError, match="start must lie"):
        NIPESLearner(12, SeedTree(9), NIPESConfig(), start=start)
