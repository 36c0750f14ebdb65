"""The kinematic evaluator: the issue's checks, batching, determinism across processes."""

from __future__ import annotations

import multiprocessing as mp

import numpy as np
import pytest

from asyncevo.body import decode, random_genome
from asyncevo.control.elman import n_params
from asyncevo.evaluators import EvalRequest, EvalResult, TaskSettings, evaluator_for
from asyncevo.seeding import SeedTree
from asyncevo.task import examples
from asyncevo.task.arena import load_arena

HEAD_HALF = 0.042  # metres: the head sits at the chassis centre, so the centre stays this far from walls


def same(a: EvalResult, b: EvalResult) -> bool:
    return (
        a.fitness == b.fitness and a.moved == b.moved and a.sim_time == b.sim_time and a.steps == b.steps
        and np.array_equal(a.descriptor, b.descriptor) and np.array_equal(a.trajectory, b.trajectory)
    )


def clearance(xy: np.ndarray, arena_name: str) -> np.ndarray:
    """Distance (m) from each point to the nearest wall or obstacle (negative inside an obstacle)."""
    arena = load_arena(arena_name)
    d = arena.half - np.abs(xy).max(axis=1)
    for ob in arena.obstacles:
        dx = np.maximum(ob.x[0] - xy[:, 0], xy[:, 0] - ob.x[1])
        dy = np.maximum(ob.y[0] - xy[:, 1], xy[:, 1] - ob.y[1])
        outside = np.hypot(np.maximum(dx, 0), np.maximum(dy, 0))
        d = np.minimum(d, np.where((dx < 0) & (dy < 0), np.maximum(dx, dy), outside))
    return d


def random_requests(n_bodies: int, per_body: int, seed: int) -> list[EvalRequest]:
    rng = SeedTree(seed).rng("test", "bodies")
    out = []
    while len(out) < n_bodies * per_body:
        plan = decode(random_genome(rng))
        if not plan.viable:
            continue
        size = n_params(*plan.controller_shape)
        out += [EvalRequest(plan, rng.uniform(-1, 1, size), seed=len(out) + j) for j in range(per_body)]
    return out


def _evaluate_in_fresh_process(args: tuple[str, EvalRequest, EvalRequest | None]) -> EvalResult:
    name, request, warmup = args
    ev = evaluator_for(name)
    if warmup is not None:
        ev.evaluate(warmup)
    return ev.evaluate(request)


def results_in_two_processes(name: str, request: EvalRequest, warmup: EvalRequest) -> tuple[EvalResult, EvalResult]:
    ctx = mp.get_context("spawn")
    with ctx.Pool(1) as pool:
        first = pool.map(_evaluate_in_fresh_process, [(name, request, None)])[0]
    with ctx.Pool(1) as pool:
        second = pool.map(_evaluate_in_fresh_process, [(name, request, warmup)])[0]
    return first, second


def test_two_wheeler_driven_forward_moves_forward_and_visits_tiles() -> None:
    plan = examples.two_wheeler()
    res = evaluator_for("kinematic").evaluate(EvalRequest(plan, examples.constant_output_params(plan, [1, -1]), seed=0))
    assert res.moved and res.sim_time == pytest.approx(60.0)
    # forward = body +x = world -x at the start heading of 180 degrees
    five_s = res.trajectory[int(round(5 / (60 / 179)))]
    assert five_s[0] < 0.6 - 0.5 and abs(five_s[1] + 0.61) < 0.02
    assert res.descriptor.sum() > 1 and res.fitness == res.descriptor.sum() / 64


def test_zero_outputs_are_not_moved_after_ten_seconds() -> None:
    plan = examples.two_wheeler()
    res = evaluator_for("kinematic").evaluate(EvalRequest(plan, np.zeros(n_params(*plan.controller_shape)), seed=1))
    assert not res.moved and res.sim_time == pytest.approx(10.0) and res.fitness == 1 / 64
    assert np.all(res.trajectory == res.trajectory[0])


def test_batch_equals_single_evaluations_bit_for_bit() -> None:
    ev = evaluator_for("kinematic")
    reqs = random_requests(2, 5, seed=3) + [EvalRequest(examples.quadruped(), np.full(n_params(1, 8), 0.3), seed=9)]
    batched = ev.evaluate_many(reqs)
    assert all(same(b, ev.evaluate(r)) for b, r in zip(batched, reqs))


def test_nothing_leaves_the_arena_or_enters_an_obstacle() -> None:
    ev = evaluator_for("kinematic")
    reqs = random_requests(48, 4, seed=11)
    results = ev.evaluate_many(reqs)
    assert sum(r.moved for r in results) > len(results) // 3
    for res in results:
        assert clearance(res.trajectory, "side_obstacles").min() > HEAD_HALF - 1e-9


def test_same_request_in_two_processes_is_identical() -> None:
    req, warm = random_requests(2, 1, seed=5)
    a, b = results_in_two_processes("kinematic", req, warm)
    assert same(a, b) and same(a, evaluator_for("kinematic").evaluate(req))


def test_wrong_parameter_count_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="parameters"):
        evaluator_for("kinematic").evaluate(EvalRequest(examples.two_wheeler(), np.zeros(3), seed=0))


def test_empty_arena_and_unknown_evaluator() -> None:
    plan = examples.two_wheeler()
    task = TaskSettings(arena="empty")
    res = evaluator_for("kinematic").evaluate(EvalRequest(plan, examples.constant_output_params(plan, [1, 0]), 0, task))
    assert res.moved
    with pytest.raises(ValueError, match="pybullet"):
        evaluator_for("nope")


def test_genome_requests_are_decoded() -> None:
    rng = SeedTree(4).rng("test", "genome")
    genome = random_genome(rng)
    while not decode(genome).viable:
        genome = random_genome(rng)
    plan = decode(genome)
    params = rng.uniform(-1, 1, n_params(*plan.controller_shape))
    ev = evaluator_for("kinematic")
    assert same(ev.evaluate(EvalRequest(genome, params, seed=2)), ev.evaluate(EvalRequest(plan, params, seed=2)))


def moving_steps(xyz: np.ndarray, threshold: float, steps: int) -> int:
    """Independent count of the control steps among the first ``steps`` that moved the body more than
    ``threshold`` in some coordinate."""
    d = np.abs(np.diff(np.asarray(xyz)[: steps + 1], axis=0))
    return int((d > threshold).any(axis=1).sum())


def test_not_moved_rule_drops_at_most_still_moves_moving_steps_in_the_first_ten_seconds() -> None:
    from asyncevo.evaluators.kinematic import simulate
    from asyncevo.evaluators.kinematic_settings import KinematicSettings

    plan = examples.two_wheeler()
    params = examples.constant_output_params(plan, [1, -1])  # drives into the wall ahead, then stands
    base = TaskSettings(stop_if_still_after=60.0)  # no drop: record the whole path
    positions: list[np.ndarray] = []
    simulate([plan], [params], [0], base, positions=positions)
    m = moving_steps(positions[0], base.move_threshold, 100)
    assert 10 < m < 100  # it moved, then stood still against the wall within the first 10 s
    for still_moves, dropped in ((m, True), (m - 1, False), (10, False)):
        numpy_bits = evaluator_for("kinematic", KinematicSettings(arithmetic="numpy"))  # the positions above are simulate's
        res = numpy_bits.evaluate(EvalRequest(plan, params, seed=0, task=TaskSettings(still_moves=still_moves)))
        assert res.moved is not dropped
        assert res.sim_time == pytest.approx(10.0 if dropped else 60.0)
    # the default: 10 moving steps of the first 10 s are dropped, 11 are not
    assert TaskSettings().still_moves == 10 and TaskSettings().stop_if_still_after == 10.0


def test_a_dropped_evaluation_keeps_its_own_fitness_and_descriptor() -> None:
    plan = examples.two_wheeler()
    params = examples.constant_output_params(plan, [1, -1])
    res = evaluator_for("kinematic").evaluate(EvalRequest(plan, params, seed=0, task=TaskSettings(still_moves=99)))
    assert not res.moved and res.sim_time == pytest.approx(10.0)
    assert res.fitness > 1 / 64 and res.fitness == res.descriptor.sum() / 64  # the tiles it crossed before it stopped


def test_one_request_alone_equals_it_inside_a_mixed_batch_of_300_through_the_evaluator() -> None:
    reqs = random_requests(60, 5, seed=21)
    batch = evaluator_for("kinematic").evaluate_many(reqs)
    for i in (0, 33, 150, 299):
        assert same(evaluator_for("kinematic").evaluate(reqs[i]), batch[i])


def test_evaluators_are_a_registry_of_lazy_imports(monkeypatch):
    import asyncevo.evaluators as evaluators
    from asyncevo.config import config_from_dict
    from asyncevo.evaluators.trivial import TrivialEvaluator

    assert set(evaluators.EVALUATORS) >= {"pybullet", "kinematic", "trivial"}
    assert isinstance(evaluator_for("trivial"), TrivialEvaluator)
    monkeypatch.setitem(evaluators.EVALUATORS, "also_trivial", "asyncevo.evaluators.trivial:TrivialEvaluator")
    assert isinstance(evaluator_for("also_trivial"), TrivialEvaluator)
    assert config_from_dict({"stop": {"robots": 1}, "task": {"evaluator": "also_trivial"}}).task.evaluator == "also_trivial"
