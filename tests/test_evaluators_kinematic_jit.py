"""The compiled kinematic kernel: equal to the numpy evaluator, batch-independent, deterministic."""

from __future__ import annotations

import multiprocessing as mp

import numpy as np
import pytest

from asyncevo.body import decode, random_genome
from asyncevo.body.plan import BodyPlan
from asyncevo.control.elman import activation, n_params
from asyncevo.evaluators import EvalRequest, EvalResult, TaskSettings
from asyncevo.evaluators import kinematic_jit as kj
from asyncevo.evaluators import kinematic_jit_math as km
from asyncevo.evaluators.kinematic import simulate
from asyncevo.evaluators.kinematic_jit import simulate_jit
from asyncevo.evaluators.kinematic_settings import ARITHMETICS
from asyncevo.evaluators.kinematic_model import fcos, fsin
from asyncevo.seeding import SeedTree
from asyncevo.task import examples
from asyncevo.task.arena import load_arena
from asyncevo.task.robot_io import footprint, leg_target


def same(a: EvalResult, b: EvalResult) -> bool:
    return (
        a.fitness == b.fitness and a.moved == b.moved and a.sim_time == b.sim_time and a.steps == b.steps
        and np.array_equal(a.descriptor, b.descriptor) and np.array_equal(a.trajectory, b.trajectory)
    )


def random_requests(n_bodies: int, per_body: int, seed: int, task: TaskSettings | None = None) -> list[EvalRequest]:
    rng = SeedTree(seed).rng("test", "bodies")
    out: list[EvalRequest] = []
    while len(out) < n_bodies * per_body:
        plan = decode(random_genome(rng))
        if not plan.viable:
            continue
        size = n_params(*plan.controller_shape)
        out += [EvalRequest(plan, rng.uniform(-1, 1, size), seed=len(out) + j, task=task or TaskSettings())
                for j in range(per_body)]
    return out


def example_requests(task: TaskSettings | None = None) -> list[EvalRequest]:
    task = task or TaskSettings()
    out = []
    for k, make in enumerate(examples.EXAMPLES.values()):
        plan = make()
        n_out = plan.controller_shape[1]
        out.append(EvalRequest(plan, examples.constant_output_params(plan, [1 - 2 * (i % 2) for i in range(n_out)]), k, task))
        out.append(EvalRequest(plan, np.full(n_params(*plan.controller_shape), 0.3), 10 + k, task))
    return out


def numpy_results(reqs: list[EvalRequest]) -> list[EvalResult]:
    """``kinematic.simulate`` in batches of one task and legged-ness (as its evaluator runs them)."""
    out: list[EvalResult] = [None] * len(reqs)  # type: ignore[list-item]
    groups: dict[tuple, list[int]] = {}
    for i, r in enumerate(reqs):
        groups.setdefault((r.task, r.body.n_legs > 0), []).append(i)
    for (task, _), idx in groups.items():
        res = simulate([reqs[i].body for i in idx], [np.asarray(reqs[i].params, dtype=np.float64) for i in idx],
                       [reqs[i].seed for i in idx], task)
        for i, r in zip(idx, res):
            out[i] = r
    return out


def jit_results(reqs: list[EvalRequest], arithmetic: str = "numpy") -> list[EvalResult]:
    """The kernel's results, one call per request (any tasks); numpy's arithmetic (the oracle's) unless told."""
    out = []
    for r in reqs:
        out += simulate_jit([r.body], [r.params], [r.seed], r.task, arithmetic=arithmetic)
    return out


def test_equal_to_the_numpy_evaluator_on_random_and_example_requests() -> None:
    reqs = random_requests(28, 1, seed=3) + random_requests(4, 3, seed=4) + example_requests()
    reqs += random_requests(6, 1, seed=5, task=TaskSettings(arena="empty"))
    reqs += random_requests(6, 1, seed=6, task=TaskSettings(still_moves=40, stop_if_still_after=5.0, duration=20.0))
    ref = numpy_results(reqs)
    got = jit_results(reqs)
    legs = [r.body.n_legs for r in reqs]
    assert any(n == 0 for n in legs) and any(n > 0 for n in legs) and max(legs) == 4
    assert any(not r.moved for r in ref) and any(r.moved for r in ref)
    bad = [i for i, (a, b) in enumerate(zip(ref, got)) if not same(a, b)]
    assert not bad, f"{len(bad)} of {len(reqs)} differ: {bad}"


def test_reference_leg_rule_zero_noise_and_step_count_equal_the_numpy_evaluator() -> None:
    task = TaskSettings(leg_rule="reference", sensor_noise=0.0, still_step=0.02)
    reqs = random_requests(16, 1, seed=7, task=task) + example_requests(task)
    ref = numpy_results(reqs)
    got = jit_results(reqs)
    assert max(r.body.n_legs for r in reqs) > 0
    assert any(not same(a, b) for a, b in zip(ref, numpy_results([EvalRequest(r.body, r.params, r.seed) for r in reqs])))
    bad = [i for i, (a, b) in enumerate(zip(ref, got)) if not same(a, b)]
    assert not bad, f"{len(bad)} of {len(reqs)} differ: {bad}"


def test_positions_are_those_of_the_numpy_evaluator() -> None:
    plan = examples.two_wheeler()
    params = examples.constant_output_params(plan, [1, -1])
    task = TaskSettings(stop_if_still_after=60.0)
    a: list[np.ndarray] = []
    b: list[np.ndarray] = []
    simulate([plan], [params], [0], task, positions=a)
    simulate_jit([plan], [params], [0], task, positions=b, arithmetic="numpy")
    assert a[0].shape == (601, 2) and np.array_equal(a[0], b[0])


@pytest.mark.parametrize("arithmetic", ARITHMETICS)
def test_one_request_alone_equals_it_inside_a_mixed_batch_of_300(arithmetic: str) -> None:
    reqs = random_requests(60, 5, seed=8)
    assert len(reqs) == 300
    batch = simulate_jit([r.body for r in reqs], [r.params for r in reqs], [r.seed for r in reqs], TaskSettings(),
                         arithmetic=arithmetic)
    for i in (0, 1, 77, 150, 299):
        alone = simulate_jit([reqs[i].body], [reqs[i].params], [reqs[i].seed], TaskSettings(), arithmetic=arithmetic)[0]
        assert same(alone, batch[i])
    assert sum(not r.moved for r in batch) > 0 and sum(r.moved for r in batch) > 0


@pytest.mark.parametrize("arithmetic", ARITHMETICS)
def test_repeated_calls_and_a_kept_model_cache_give_the_same_results(monkeypatch, arithmetic: str) -> None:
    reqs = random_requests(5, 2, seed=9)
    args = ([r.body for r in reqs], [r.params for r in reqs], [r.seed for r in reqs], TaskSettings())
    first = simulate_jit(*args, arithmetic=arithmetic)
    built = []
    build = kj._model
    monkeypatch.setattr(kj, "_model", lambda plan, arena: built.append(plan) or build(plan, arena))
    models: dict = {}
    again = simulate_jit(*args, models=models, arithmetic=arithmetic)
    cached = simulate_jit(*args, models=models, arithmetic=arithmetic)
    assert len(built) == 5  # once per body, kept across calls
    assert all(same(a, b) and same(a, c) for a, b, c in zip(first, again, cached))
    twin = BodyPlan(voxels=reqs[0].body.voxels.copy(), organs=reqs[0].body.organs)  # equal body, new object
    assert same(simulate_jit([twin], [reqs[0].params], [reqs[0].seed], TaskSettings(), models=models,
                             arithmetic=arithmetic)[0], first[0])
    assert len(built) == 5  # found by value
    assert len(models) == 5 + 6  # one entry per body, one per plan object (the fast path)


def _in_fresh_process(job: tuple[EvalRequest, str]) -> EvalResult:
    request, arithmetic = job
    return simulate_jit([request.body], [request.params], [request.seed], request.task, arithmetic=arithmetic)[0]


def test_same_request_in_a_fresh_process_is_identical() -> None:
    (req,) = random_requests(1, 1, seed=5)
    jobs = [(req, a) for a in ARITHMETICS]
    with mp.get_context("spawn").Pool(1) as pool:
        other = pool.map(_in_fresh_process, jobs)
    assert all(same(o, _in_fresh_process(j)) for o, j in zip(other, jobs))


def test_two_wheeler_driven_forward_moves_forward() -> None:
    plan = examples.two_wheeler()
    res = simulate_jit([plan], [examples.constant_output_params(plan, [1, -1])], [0], TaskSettings())[0]
    assert res.moved and res.sim_time == pytest.approx(60.0) and res.steps == 600
    five_s = res.trajectory[int(round(5 / (60 / 179)))]
    assert five_s[0] < 0.6 - 0.5 and abs(five_s[1] + 0.61) < 0.02  # body +x = world -x at heading 180 degrees
    assert res.descriptor.sum() > 1 and res.fitness == res.descriptor.sum() / 64


def test_zero_outputs_are_dropped_at_ten_seconds() -> None:
    plan = examples.two_wheeler()
    res = simulate_jit([plan], [np.zeros(n_params(*plan.controller_shape))], [1], TaskSettings())[0]
    assert not res.moved and res.sim_time == pytest.approx(10.0) and res.steps == 100 and res.fitness == 1 / 64
    assert np.all(res.trajectory == res.trajectory[0])


def test_the_kernel_takes_the_numpy_models_constants() -> None:
    from asyncevo.evaluators import kinematic

    assert kj.LEG_SUBSTEPS == kinematic.LEG_SUBSTEPS


def test_wrong_parameter_count_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="parameters"):
        simulate_jit([examples.two_wheeler()], [np.zeros(3)], [0], TaskSettings())
    plan = examples.two_wheeler()
    good = np.zeros(n_params(*plan.controller_shape))
    for bad in ([good, np.zeros(3)], [good, good[None]], [good[None], good[None]]):  # mixed, 2-D, all 2-D
        with pytest.raises(ValueError, match="parameters, got a vector of shape"):
            simulate_jit([plan, plan], bad, [0, 1], TaskSettings())


def test_start_pose_equals_the_arenas() -> None:
    reqs = random_requests(150, 1, seed=12)
    for name in ("side_obstacles", "empty"):
        arena = load_arena(name)
        for r in reqs:
            fp = footprint(r.body)
            assert kj.start_pose(arena, fp) == arena.start_pose(fp)


# numpy's own arithmetic, which the kernel reproduces (on a machine whose numpy uses other SIMD
# kernels these fail first, and tell which operation differs)

@pytest.mark.parametrize("lo, hi", [(-8.5, 8.5), (-1e-3, 1e-3), (-100.0, 100.0)])
def test_float32_sin_and_cos_are_numpys(lo: float, hi: float) -> None:
    x = np.random.default_rng(0).uniform(lo, hi, 20_000)
    x = np.concatenate([x, (np.arange(-12, 13) * (np.pi / 4))])  # the ties of the quadrant rounding
    s, c = np.array([km.sincos32(v) for v in x]).T
    assert np.array_equal(s, fsin(x)) and np.array_equal(c, fcos(x))
    assert np.array_equal(1.3962634015954636 * s, leg_target(x))


def test_float32_sin_and_cos_as_selects_are_the_same_bits() -> None:
    rng = np.random.default_rng(2)
    x = np.concatenate([rng.uniform(-8.5, 8.5, 20_000), rng.uniform(-1e4, 1e4, 2_000), np.arange(-12, 13) * (np.pi / 4),
                        [0.0, -0.0, 1e-30, -1e-30]])
    a = np.array([km.sincos32(v) for v in x])
    b = np.array([km.sincos32_sel(v) for v in x])
    assert np.array_equal(a.view(np.int64), b.view(np.int64))


def test_tanh_is_numpys() -> None:
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-8, 8, 20_000), np.exp(rng.uniform(-30, 3, 5_000)) * rng.choice([-1, 1], 5_000),
                        [0.0, -0.0, 30.0, -30.0, 1e300]])
    assert np.array_equal(np.array([km.tanh(v) for v in x]), np.tanh(x))
    assert np.array_equal(np.array([km.act(v) for v in x]), activation(x))


def test_dot_products_sum_in_einsums_order() -> None:
    rng = np.random.default_rng(2)
    for n, dot in ((6, km.dot6), (8, km.dot8), (16, km.dot16)):
        a, b = rng.normal(size=(500, 3, n)), rng.normal(size=(500, n))
        ref = np.einsum("bij,bj->bi", a, b)
        assert np.array_equal(np.array([[dot(a[k, i], b[k]) for i in range(3)] for k in range(500)]), ref)


def test_equal_to_the_numpy_evaluator_with_the_seed_sequence_noise_stream() -> None:
    task = TaskSettings(noise_stream="seed_sequence")
    reqs = random_requests(10, 1, seed=13, task=task) + example_requests(task)
    ref, got = numpy_results(reqs), jit_results(reqs)
    assert all(same(a, b) for a, b in zip(ref, got))
    counter = jit_results(random_requests(10, 1, seed=13))  # numpy's arithmetic, the counter stream
    assert any(not np.array_equal(a.trajectory, b.trajectory) for a, b in zip(got, counter))  # another stream


def test_mod_is_numpys_on_its_fast_paths_and_off_them() -> None:
    b = 2 * np.pi
    x = np.concatenate([np.random.default_rng(3).uniform(-20, 20, 20_000), [0.0, -0.0, b, 2 * b, -b, b - 1e-16,
                        np.nextafter(2 * b, 3 * b), 1e300, -1e-300, np.inf, np.nan]])
    with np.errstate(invalid="ignore"):
        got, ref = np.array([km.mod(v, b) for v in x]), np.mod(x, b)
    assert np.array_equal(got, ref, equal_nan=True) and np.array_equal(np.signbit(got), np.signbit(ref))


def test_fmin_and_fmax_ignore_nan_and_take_the_second_on_ties_bit_for_bit() -> None:
    from numba import njit

    @njit
    def both(a, b):
        return km.fmin(a, b), km.fmax(a, b)

    nan_a, nan_b = np.array([0x7FF8000000000001, 0xFFF8000000000002], dtype=np.uint64).view(np.float64)  # distinct NaNs
    special = [0.0, -0.0, 1.0, -1.0, np.inf, -np.inf, 5e-324, nan_a, nan_b]
    for a in special + list(np.random.default_rng(0).uniform(-2, 2, 30)):
        for b in special:
            lo, hi = both(a, b)
            # the rule: b if a is NaN, else a if b is NaN, else the smaller (larger), b on a tie
            want_lo = b if a != a else a if b != b else (a if a < b else b)
            want_hi = b if a != a else a if b != b else (a if a > b else b)
            assert np.float64(lo).view(np.int64) == np.float64(want_lo).view(np.int64), (a, b)
            assert np.float64(hi).view(np.int64) == np.float64(want_hi).view(np.int64), (a, b)
