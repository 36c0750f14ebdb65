"""NIPESLearner: ask/tell protocol, tell-order independence, restarts, stop rules, dropped evaluations,
CMA-ES behaviour on test functions, determinism, and no global RNG / files / output."""

from __future__ import annotations

import dataclasses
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
from asyncevo.learning.cma_adapter import cma, pycma_lazy_gap
from asyncevo.seeding import SeedTree

Problem = Callable[[Candidate], EvalResult]


@dataclass
class Gen:
    batch: list[Candidate]
    results: list[EvalResult]
    scores: tuple[Scored, ...]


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
        gens.append(Gen(batch, results, scores))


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
                   learner.not_moved_run, learner.done, learner.stop_reason, tuple(learner.restart_log)),
        "best": (learner.best_id, learner.best_fitness, arr(learner.best_params), arr(learner.best_descriptor),
                 arr(learner.best_trajectory)),
        "archive": arr(learner.novelty_archive.items),
        "cma": (arr(learner.cma.mean), learner.cma.sigma, arr(learner.cma.covariance), learner.cma.iterations),
        "scores": tuple(tuple(repr(v) for v in s) for s in learner.last_scores),
    }


# ----------------------------------------------------------------------------- protocol and order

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
    config = NIPESConfig(budget=300)  # includes a restart (fitness stagnation at generation 19)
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
    assert restarts == 1 and a.done and a.n_evals == 300


def test_same_seed_same_stream_and_different_seed_different_stream() -> None:
    def stream(learner):
        return [c.params.tobytes() for g in drive(learner, walk_some_dropped) for c in g.batch]

    assert stream(NIPESLearner(12, SeedTree(4))) == stream(NIPESLearner(12, SeedTree(4)))
    assert stream(NIPESLearner(12, np.random.default_rng(4))) == stream(NIPESLearner(12, np.random.default_rng(4)))
    assert stream(NIPESLearner(12, SeedTree(4)))[:10] != stream(NIPESLearner(12, SeedTree(5)))[:10]


# ----------------------------------------------------------------------------- restarts

def test_restart_decisions_match_an_independent_oracle() -> None:
    config = NIPESConfig(budget=1500, target_fitness=1.0)
    learner = NIPESLearner(12, SeedTree(2), config)
    gens = drive(learner, walk_some_dropped)
    history: list[float] = []
    popsize, restart, gen_in_restart, log = 10, 0, 0, []
    for g in gens:
        assert len(g.batch) == popsize and all(c.restart == restart for c in g.batch)
        moved = np.array([r.moved for r in g.results])
        fit = np.array([r.fitness for r in g.results])
        r_now = max(0.0, 1.0 - 0.05 * gen_in_restart)
        for s, res in zip(g.scores, g.results):
            if res.moved:
                np.testing.assert_allclose(s.objective, r_now * s.novelty + (1 - r_now) * s.fitness)
        history.append(float(fit[moved].max()) if moved.any() else 0.0)
        desc = np.stack([np.asarray(r.descriptor, float).ravel() for r in g.results])
        if g is gens[-1]:
            break  # the budget stopped it before any stagnation test
        reason = None
        if len(history) >= 20 and np.std(history[-20:], ddof=1) <= 0.05:
            reason = "fitness"
        elif np.all(np.std(desc, axis=0, ddof=1) <= 0.05):
            reason = "descriptor"
        if reason:
            log.append((g.batch[0].generation, reason))
            popsize, restart, gen_in_restart, history = min(2 * popsize, 40), restart + 1, 0, []
        else:
            gen_in_restart += 1
    assert learner.restart_log == log
    assert len(log) >= 3 and learner.popsize == 40  # 10 -> 20 -> 40 -> 40 ...
    assert learner.stop_reason == "budget" and 1500 <= learner.n_evals <= 1500 + 40 - 1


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


def test_elitist_restart_starts_from_the_best_and_random_restart_does_not() -> None:
    elitist = NIPESLearner(8, SeedTree(3), NIPESConfig(elitist_restart=True))
    plain = NIPESLearner(8, SeedTree(3))
    for learner in (elitist, plain):
        for c in learner.ask():
            learner.tell(c.id, constant_descriptor(c))
        assert learner.restart == 1 and learner.novelty_ratio == 1.0
    np.testing.assert_allclose(elitist.cma.mean, elitist.best_params, atol=1e-12)
    assert not np.allclose(plain.cma.mean, plain.best_params, atol=0.05)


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


def test_never_moving_robot_stops_after_50_not_moved() -> None:
    learner = NIPESLearner(8, SeedTree(0))
    gens = drive(learner, lambda c: make(0.9, START_TILE, moved=False))
    # 10 (restart: identical descriptors) + 20 (restart) + 40: the 50th not-moved evaluation is in gen 2
    assert [len(g.batch) for g in gens] == [10, 20, 40]
    assert learner.stop_reason == "not_moved" and learner.n_evals == 70 and learner.not_moved_run == 70
    assert learner.best_params is None and learner.best_fitness == 0.0 and learner.best_trajectory is None
    assert len(learner.novelty_archive) == 0
    for g in gens:
        assert [s.rank for s in g.scores] == list(range(len(g.batch)))  # all dropped: id order
        assert all(np.isnan(s.novelty) and np.isnan(s.objective) and not s.moved for s in g.scores)


@pytest.mark.parametrize("period, reason", [(49, "budget"), (51, "not_moved")])
def test_a_moving_evaluation_resets_the_not_moved_run(period: int, reason: str) -> None:
    def problem(c: Candidate) -> EvalResult:  # moves only once every `period` evaluations (by id)
        return dataclasses.replace(synthetic_result(c.params), moved=c.id % period == period - 1)

    config = NIPESConfig(descriptor_stagnation_std=None, budget=300)
    learner = NIPESLearner(16, SeedTree(0), config)
    gens = drive(learner, problem, np.random.default_rng(1))
    assert learner.stop_reason == reason
    last_id = gens[-1].batch[-1].id
    assert learner.not_moved_run == (last_id + 1) % period
    if reason == "not_moved":
        assert learner.n_evals == 50  # ids 0..49 are 50 in a row (id 50 moves): generation 4 closes it


def test_dropped_evaluations_rank_last_are_unscored_and_never_best() -> None:
    def problem(c: Candidate) -> EvalResult:
        r = synthetic_result(c.params)
        return dataclasses.replace(r, moved=c.id % 3 != 0, fitness=0.99 if c.id % 3 == 0 else r.fitness)

    config = NIPESConfig(budget=60, descriptor_stagnation_std=None)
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


def test_best_controller_is_the_highest_fitness_moving_evaluation() -> None:
    learner = NIPESLearner(16, SeedTree(8), NIPESConfig(budget=100))
    gens = drive(learner, walk_some_dropped, np.random.default_rng(3))
    pairs = [(r.fitness, c, r) for g in gens for c, r in zip(g.batch, g.results) if r.moved]
    best_fit = max(p[0] for p in pairs)
    fit, cand, res = next(p for p in pairs if p[0] == best_fit)  # the first one (lowest id) wins ties
    assert learner.best_fitness == fit and learner.best_id == cand.id
    np.testing.assert_array_equal(learner.best_params, cand.params)
    np.testing.assert_array_equal(learner.best_descriptor, res.descriptor)
    np.testing.assert_array_equal(learner.best_trajectory, res.trajectory)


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
        learner = NIPESLearner(120, SeedTree(9), NIPESConfig(budget=300))
        drive(learner, lambda c: constant_descriptor(c) if c.generation < 2 else walk_some_dropped(c),
              np.random.default_rng(0))
    assert learner.restart >= 2 and learner.n_evals >= 300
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
