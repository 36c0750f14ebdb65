"""One request's own path (kinematic_one.evaluate_one): the result simulate_jit gives for a group of one,
bit for bit, whatever the arithmetic, noise stream, arena, body or form of the parameter vector; its
errors; and the evaluator's single requests take it."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from asyncevo.control.elman import n_params
from asyncevo.evaluators import kinematic_one
from asyncevo.evaluators.kinematic import KinematicEvaluator
from asyncevo.evaluators.kinematic_jit import _run_body_fast, simulate_jit
from asyncevo.evaluators.kinematic_one import evaluate_one
from asyncevo.evaluators.kinematic_settings import KinematicSettings
from asyncevo.evaluators.protocol import EvalRequest, EvalResult, TaskSettings
from asyncevo.task import examples
from test_evaluators_kinematic import random_requests, same
from test_evaluators_kinematic_grid import crowded_arena


def exactly_same(a: EvalResult, b: EvalResult) -> bool:
    """:func:`same`, and the same Python types (what a run directory records)."""
    return same(a, b) and all(type(getattr(a, f)) is type(getattr(b, f)) for f in ("fitness", "moved", "sim_time", "steps"))


def group_of_one(r: EvalRequest, arithmetic: str) -> EvalResult:
    return simulate_jit([r.body], [np.asarray(r.params, dtype=np.float64)], [r.seed], r.task, arithmetic=arithmetic)[0]


REQUESTS = random_requests(6, 1, seed=41) + [EvalRequest(examples.quadruped(), np.full(n_params(1, 8), 0.3), seed=9)]


@pytest.mark.parametrize("arithmetic", ["fast", "numpy"])
@pytest.mark.parametrize("noise_stream", ["counter", "seed_sequence"])
def test_one_request_gives_the_group_of_ones_result(arithmetic: str, noise_stream: str) -> None:
    for r in REQUESTS:
        r = replace(r, task=TaskSettings(noise_stream=noise_stream, stop_if_still_after=60.0))
        assert exactly_same(evaluate_one(r.body, r.params, r.seed, r.task, {}, arithmetic), group_of_one(r, arithmetic))


def test_in_a_crowded_arena_and_when_dropped_as_still(tmp_path: Path) -> None:
    arena = crowded_arena(tmp_path, 4)
    wheels = examples.two_wheeler()
    still = EvalRequest(wheels, np.zeros(n_params(*wheels.controller_shape)), seed=3)  # wheels at rest: never moves
    for r in [replace(q, task=TaskSettings(arena=arena)) for q in REQUESTS[:3]] + [still]:
        one = evaluate_one(r.body, r.params, r.seed, r.task, {}, "fast")
        assert exactly_same(one, group_of_one(r, "fast"))
    assert not one.moved and one.sim_time < still.task.duration  # the still one stopped early


def test_any_form_of_the_vector_gives_its_float64_result_and_compiles_nothing_new() -> None:
    r = REQUESTS[1]
    expected = evaluate_one(r.body, r.params, r.seed, r.task, {}, "fast")
    signatures = len(_run_body_fast.signatures)
    wide = np.repeat(r.params, 2)[::2]  # a strided view
    read_only = r.params.copy()
    read_only.flags.writeable = False
    for params in (r.params.astype(np.float32).astype(np.float64), list(r.params), wide, read_only):
        assert exactly_same(evaluate_one(r.body, params, r.seed, r.task, {}, "fast"), expected)
    assert len(_run_body_fast.signatures) == signatures
    f32 = evaluate_one(r.body, r.params.astype(np.float32), r.seed, r.task, {}, "fast")
    assert exactly_same(f32, group_of_one(replace(r, params=r.params.astype(np.float32)), "fast"))


def test_a_wrong_vector_or_arithmetic_is_an_error_naming_it() -> None:
    r = REQUESTS[2]
    n_in, n_out = r.body.controller_shape
    with pytest.raises(ValueError, match=f"{n_in} inputs and {n_out} outputs has {len(r.params)} parameters, got a vector of shape \\({len(r.params) - 1},\\)"):
        evaluate_one(r.body, r.params[:-1], r.seed, r.task, {}, "fast")
    with pytest.raises(ValueError, match="arithmetic must be one of"):
        evaluate_one(r.body, r.params, r.seed, r.task, {}, "exact")


def test_the_results_arrays_are_each_requests_own() -> None:
    a, b = REQUESTS[0], REQUESTS[3]
    first = evaluate_one(a.body, a.params, a.seed, a.task, {}, "fast")
    kept = (first.descriptor.copy(), first.trajectory.copy())
    evaluate_one(b.body, b.params, b.seed, b.task, {}, "fast")
    assert np.array_equal(first.descriptor, kept[0]) and np.array_equal(first.trajectory, kept[1])


def test_the_evaluators_single_requests_take_this_path(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    real = kinematic_one.run_scalar  # the kernel call as this module makes it (simulate_jit's is kinematic_jit's)
    monkeypatch.setattr(kinematic_one, "run_scalar", lambda args, fast: calls.append(fast) or real(args, fast))
    ev = KinematicEvaluator(KinematicSettings(arithmetic="numpy"))
    r = REQUESTS[4]
    alone, many = ev.evaluate(r), ev.evaluate_many([r])
    assert calls == [False, False] and exactly_same(alone, many[0])
    ev.evaluate_many([r, r])  # a group: simulate_jit's own path
    assert calls == [False, False]
    assert exactly_same(alone, group_of_one(r, "numpy"))
