"""The lane kernel (members of one body side by side, ``"fast"`` arithmetic) equals the scalar fast
kernel bit for bit, whatever the group size, the lane a member gets and the step it ends at."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_evaluators_kinematic_grid import crowded_arena
from test_evaluators_kinematic_jit import random_requests

from asyncevo.evaluators import EvalRequest, EvalResult, TaskSettings
from asyncevo.evaluators import kinematic_jit as kj
from asyncevo.evaluators import kinematic_jit_lanes as kl
from asyncevo.evaluators.kinematic_jit import simulate_jit

SIZES = (1, 3, 4, 5, 10, 20)


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def identical(a: EvalResult, b: EvalResult) -> bool:
    """Equal to the bit (so -0.0 differs from 0.0)."""
    return (
        bits(np.array([a.fitness, a.sim_time])).tolist() == bits(np.array([b.fitness, b.sim_time])).tolist()
        and a.moved == b.moved and a.steps == b.steps and np.array_equal(a.descriptor, b.descriptor)
        and np.array_equal(bits(a.trajectory), bits(b.trajectory))
    )


def run(reqs: list[EvalRequest], lanes: bool, monkeypatch) -> tuple[list[EvalResult], list[np.ndarray]]:
    """``simulate_jit`` (fast) of ``reqs`` (one task), every group in lanes (even of one) or none."""
    monkeypatch.setattr(kj, "LANES_FROM", 1 if lanes else 10**9)
    positions: list[np.ndarray] = []
    res = simulate_jit([r.body for r in reqs], [r.params for r in reqs], [r.seed for r in reqs], reqs[0].task,
                       positions=positions, arithmetic="fast")
    return res, positions


def groups(task: TaskSettings, seed: int) -> list[EvalRequest]:
    """Bodies with groups of every size in ``SIZES`` (each body's members share its plan object)."""
    out: list[EvalRequest] = []
    for k, size in enumerate(SIZES):
        out += random_requests(3, size, seed=seed + k, task=task)
    return out


def assert_lanes_equal_scalar(reqs: list[EvalRequest], monkeypatch) -> list[EvalResult]:
    lane, lane_xy = run(reqs, True, monkeypatch)
    ref, ref_xy = run(reqs, False, monkeypatch)
    bad = [i for i, (a, b) in enumerate(zip(lane, ref)) if not identical(a, b)]
    assert not bad, f"{len(bad)} of {len(reqs)} differ: {bad}"
    assert all(np.array_equal(bits(a), bits(b)) for a, b in zip(lane_xy, ref_xy))
    return ref


@pytest.mark.parametrize("seed", [0, 1])
def test_lanes_equal_the_scalar_kernel_with_members_dropped_at_different_steps(monkeypatch, seed: int) -> None:
    task = TaskSettings(still_moves=30, stop_if_still_after=4.0, duration=12.0)
    reqs = groups(task, 100 * seed)
    ref = assert_lanes_equal_scalar(reqs, monkeypatch)
    legs = {r.body.n_legs for r in reqs}
    assert 0 in legs and len(legs) >= 3
    assert any(r.moved for r in ref) and any(not r.moved for r in ref)
    ends = {r.steps for r in ref}
    assert len(ends) >= 2  # members end at different steps, so lanes are refilled mid-run


def test_lanes_equal_the_scalar_kernel_on_the_default_task_and_every_leg_count(monkeypatch) -> None:
    reqs = groups(TaskSettings(duration=20.0), 7)
    while {r.body.n_legs for r in reqs} != {0, 1, 2, 3, 4}:  # bodies of every leg count
        reqs += random_requests(1, 5, seed=len(reqs), task=reqs[0].task)
    assert_lanes_equal_scalar(reqs, monkeypatch)


@pytest.mark.parametrize("task", [
    TaskSettings(arena="empty", duration=10.0),
    TaskSettings(leg_rule="reference", sensor_noise=0.0, duration=10.0),
    TaskSettings(noise_stream="seed_sequence", duration=10.0, stop_if_still_after=3.0, still_moves=20),
], ids=["empty", "reference_legs", "seed_sequence_noise"])
def test_lanes_equal_the_scalar_kernel_on_other_tasks(monkeypatch, task: TaskSettings) -> None:
    assert_lanes_equal_scalar(groups(task, 30), monkeypatch)


def test_lanes_equal_the_scalar_kernel_on_a_crowded_arena(monkeypatch, tmp_path: Path) -> None:
    task = TaskSettings(arena=crowded_arena(tmp_path, 3), duration=15.0, stop_if_still_after=5.0, still_moves=20)
    assert_lanes_equal_scalar(groups(task, 50), monkeypatch)


def test_a_member_gets_the_same_result_in_any_lane_and_order(monkeypatch) -> None:
    task = TaskSettings(still_moves=30, stop_if_still_after=4.0, duration=12.0)
    reqs = random_requests(2, 9, seed=11, task=task)
    first, _ = run(reqs, True, monkeypatch)
    order = np.random.default_rng(0).permutation(len(reqs))
    again, _ = run([reqs[i] for i in order], True, monkeypatch)
    assert all(identical(first[i], again[k]) for k, i in enumerate(order))


def test_groups_from_lanes_from_members_run_in_lanes_and_the_numpy_arithmetic_never(monkeypatch) -> None:
    calls: list[int] = []
    lanes = kl.run_lanes
    monkeypatch.setattr(kj, "run_lanes", lambda *args: calls.append(args[16].shape[0]) or lanes(*args))
    reqs = random_requests(1, kj.LANES_FROM, seed=2) + random_requests(1, 1, seed=3)
    for arithmetic in ("fast", "numpy"):
        simulate_jit([r.body for r in reqs], [r.params for r in reqs], [r.seed for r in reqs], TaskSettings(),
                     arithmetic=arithmetic)
    assert calls == [kj.LANES_FROM]  # the group of LANES_FROM, fast; not the lone member, not numpy's
    assert kl.LANES == 4


def test_mod4_is_mod_on_and_off_its_branch_free_path() -> None:
    from numba import njit

    from asyncevo.evaluators import kinematic_jit_math as km
    from asyncevo.evaluators.kinematic_jit_lane_steps import mod4

    @njit
    def both(v, b):
        return mod4(v[0], v[1], v[2], v[3], b), (km.mod(v[0], b), km.mod(v[1], b), km.mod(v[2], b), km.mod(v[3], b))

    b = 2 * np.pi
    edges = [0.0, -0.0, b, np.nextafter(b, 0.0), 2 * b, np.nextafter(2 * b, 0.0), -1e-300, 1e300, np.inf, np.nan]
    values = np.concatenate([np.random.default_rng(1).uniform(-1.0, 3 * b, 4000), edges * 4])
    for start in range(0, len(values) - 3):
        got, want = both(values[start:start + 4], b)
        assert np.array_equal(bits(np.array(got)), bits(np.array(want))), values[start:start + 4]
