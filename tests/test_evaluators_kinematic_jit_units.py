"""One member's network four units at a time and its twist over its own slots
(asyncevo.evaluators.kinematic_jit_units): the same bits as the scalar kernel's one-unit-at-a-time loop
and full dot products (the kernel itself is compared with the lanes in
test_evaluators_kinematic_jit_lanes.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import config

from asyncevo.body.geometry import MAX_ORGANS
from asyncevo.control.elman import N_CONTEXT, N_HIDDEN
from asyncevo.evaluators import kinematic_jit_fast as fast_math
from asyncevo.evaluators.kinematic_batch import N_SLOTS
from asyncevo.evaluators.kinematic_grid import ray_hit
from asyncevo.evaluators.kinematic_jit_math import dot6r, dot8r, dot16r, fmin
from asyncevo.evaluators.kinematic_jit_units import (
    UNITS_HIDDEN, network, whole_vectors, padded_rays, ray_distances, slp_call, transpose_controller, twist,
    twist_slots,
)


def _weights(rng: np.random.Generator, n_out: int, scale: float) -> tuple:
    w_in = np.zeros((N_HIDDEN, MAX_ORGANS))
    w_in[:, :5] = rng.normal(0, scale, (N_HIDDEN, 5))  # a body with 5 sensors: the rest of the row zero
    return (w_in, rng.normal(0, scale, (N_HIDDEN, N_CONTEXT)), rng.normal(0, scale, (n_out, N_HIDDEN)),
            rng.normal(0, scale, (4, N_HIDDEN)), rng.normal(0, scale, n_out))


def _one_by_one(w_in, w_ctx, w_out, ctrl_v, b_out, inputs, ctx):
    """``kinematic_jit._run_member``'s network loop with the fast arithmetic, unit by unit."""
    hidden = np.array([fast_math.act(dot8r(w_in, h, inputs) + ctrl_v[0, h] + dot6r(w_ctx, h, ctx)) for h in range(N_HIDDEN)])
    out = np.array([fast_math.act(dot6r(w_out, o, hidden) + b_out[o]) for o in range(w_out.shape[0])])
    new_ctx = np.array([fast_math.act(ctrl_v[1, c] * hidden[c] + ctrl_v[2, c] * ctx[c] + ctrl_v[3, c])
                        for c in range(N_CONTEXT)])
    return hidden, out, new_ctx


@pytest.mark.parametrize("n_out", [1, 2, 3, 4, 5, 8, 11, 16])
def test_the_network_four_units_at_a_time_is_the_unit_by_unit_loop_bit_for_bit(n_out: int) -> None:
    rng = np.random.default_rng(n_out)
    n4 = whole_vectors(n_out)
    for scale in (0.3, 1.0, 30.0):  # small, usual and saturating sums
        w_in, w_ctx, w_out, ctrl_v, b_out = _weights(rng, n_out, scale)
        t_in, t_ctx, t_out = np.ones((MAX_ORGANS, UNITS_HIDDEN)), np.ones((N_CONTEXT, UNITS_HIDDEN)), np.ones((N_HIDDEN, n4))
        t_v, t_b = np.ones((4, UNITS_HIDDEN)), np.ones(n4)  # not zeros: transpose_controller must clear the padding
        transpose_controller(n_out, w_in, w_ctx, w_out, ctrl_v, b_out, t_in, t_ctx, t_out, t_v, t_b)
        inputs, ctx = np.zeros(MAX_ORGANS), np.zeros(UNITS_HIDDEN)
        hidden, out = np.zeros(UNITS_HIDDEN), np.zeros(n4)
        ctx_ref = np.zeros(N_CONTEXT)
        for _ in range(25):  # steps: the context carries over
            inputs[:5] = rng.uniform(0.0, 0.3, 5) * (rng.random(5) < 0.7)
            want_hidden, want_out, ctx_ref = _one_by_one(w_in, w_ctx, w_out, ctrl_v, b_out, inputs, ctx_ref)
            slp_call(network, (t_in, t_ctx, t_out, t_v, t_b, n4, inputs, hidden, ctx, out))
            assert hidden[:N_HIDDEN].tobytes() == want_hidden.tobytes()
            assert out[:n_out].tobytes() == want_out.tobytes()
            assert ctx[:N_CONTEXT].tobytes() == ctx_ref.tobytes()
            assert not hidden[N_HIDDEN:].any() and not ctx[N_CONTEXT:].any() and not out[n_out:].any()  # padding: tanh(0)


def test_transpose_controller_puts_one_unit_per_column_and_zeros_in_the_padding() -> None:
    rng = np.random.default_rng(1)
    w_in, w_ctx, w_out, ctrl_v, b_out = _weights(rng, 5, 1.0)
    t_in, t_ctx, t_out = np.full((MAX_ORGANS, UNITS_HIDDEN), 9.0), np.full((N_CONTEXT, UNITS_HIDDEN), 9.0), np.full((N_HIDDEN, 8), 9.0)
    t_v, t_b = np.full((4, UNITS_HIDDEN), 9.0), np.full(8, 9.0)
    transpose_controller(5, w_in, w_ctx, w_out, ctrl_v, b_out, t_in, t_ctx, t_out, t_v, t_b)
    assert np.array_equal(t_in[:, :N_HIDDEN], w_in.T) and not t_in[:, N_HIDDEN:].any()
    assert np.array_equal(t_ctx[:, :N_HIDDEN], w_ctx.T) and not t_ctx[:, N_HIDDEN:].any()
    assert np.array_equal(t_out[:, :5], w_out.T) and not t_out[:, 5:].any()
    assert np.array_equal(t_v[:, :N_HIDDEN], ctrl_v) and not t_v[:, N_HIDDEN:].any()
    assert np.array_equal(t_b[:5], b_out) and not t_b[5:].any()


@pytest.mark.parametrize(("n_out", "padded"), [(0, 4), (1, 4), (4, 4), (5, 8), (8, 8), (9, 12), (16, 16)])
def test_the_outputs_are_padded_to_whole_vectors(n_out: int, padded: int) -> None:
    assert whole_vectors(n_out) == padded


def test_slp_call_sets_the_vectorizer_only_for_the_call_even_when_it_raises() -> None:
    before = config.SLP_VECTORIZE
    seen = []
    slp_call(lambda: seen.append(config.SLP_VECTORIZE), ())
    assert seen == [1] and config.SLP_VECTORIZE == before

    def fails() -> None:
        raise RuntimeError("kernel failed")

    with pytest.raises(RuntimeError, match="kernel failed"):
        slp_call(fails, ())
    assert config.SLP_VECTORIZE == before


@pytest.mark.parametrize("n_w", range(0, MAX_ORGANS + 1))
def test_the_twist_over_the_bodys_slots_is_the_full_dot_product_bit_for_bit(n_w: int) -> None:
    rng = np.random.default_rng(100 + n_w)
    for n_l in range(0, min(4, MAX_ORGANS - n_w) + 1):
        n_j = 2 * n_l
        slots = list(range(n_w)) + [MAX_ORGANS + k for k in range(n_j)]
        e0, o0, e1, o1 = twist_slots(n_w, n_j)
        for _ in range(40):
            gains = np.zeros((2 ** n_l * 3, N_SLOTS))  # as kinematic_body_arrays lays them out: zeros off the body's slots
            rhs = np.zeros(N_SLOTS)
            gains[:, slots] = rng.normal(0.0, 1.0, (gains.shape[0], len(slots))) * (rng.random((gains.shape[0], len(slots))) < 0.8)
            rhs[slots] = rng.normal(0.0, 0.05, len(slots)) * (rng.random(len(slots)) < 0.8)
            rhs[slots[:1]] = -0.0 if rng.random() < 0.2 else rhs[slots[:1]]  # signed zeros among the terms
            for pattern in range(2 ** n_l):
                r = 3 * pattern
                want = (dot16r(gains, r, rhs), dot16r(gains, r + 1, rhs), dot16r(gains, r + 2, rhs))
                got = twist(gains, r, rhs, e0, o0, e1, o1)
                assert np.array(got).tobytes() == np.array(want).tobytes(), (n_w, n_l, pattern)


def test_the_twist_skips_exactly_the_slots_off_the_body() -> None:
    """A gain on a slot the body has is never skipped (each slot of the body changes the sum when set)."""
    for n_w in range(0, MAX_ORGANS + 1):
        for n_l in range(0, min(4, MAX_ORGANS - n_w) + 1):
            e0, o0, e1, o1 = twist_slots(n_w, 2 * n_l)
            for q in list(range(n_w)) + [MAX_ORGANS + k for k in range(2 * n_l)]:
                gains, rhs = np.zeros((3, N_SLOTS)), np.zeros(N_SLOTS)
                gains[:, q], rhs[q] = (1.0, 2.0, 3.0), 0.5
                assert twist(gains, 0, rhs, e0, o0, e1, o1) == (0.5, 1.0, 1.5), (n_w, n_l, q)


def _ray_by_ray(px, py, sin, cos, rays, below, obs, half):
    """``_run_member``'s sensing without a tile grid, ray by ray: the walls, then ``ray_hit``."""
    out = []
    for s in range(rays.shape[0]):
        rox, roy, rdx, rdy = rays[s]
        ox, oy = px + cos * rox - sin * roy, py + sin * rox + cos * roy
        dx, dy = cos * rdx - sin * rdy, sin * rdx + cos * rdy
        with np.errstate(divide="ignore"):
            inv_x, inv_y = np.float64(1.0) / dx, np.float64(1.0) / dy
        best = fmin((math.copysign(half, dx) - ox) * inv_x, (math.copysign(half, dy) - oy) * inv_y)
        out.append(ray_hit(best, ox, oy, dx, dy, inv_x, inv_y, s, obs, below, np.zeros(1, dtype=np.int64),
                           np.zeros(0, dtype=np.int64), False, 1, 1.0, half))
    return np.array(out)


@pytest.mark.parametrize("n_s", [1, 3, 4, 6, 8])
def test_four_rays_at_a_time_are_the_ray_by_ray_distances_bit_for_bit(n_s: int) -> None:
    rng = np.random.default_rng(n_s)
    half = 2.0
    for n_obs in (0, 1, 2, 5):
        lo = rng.uniform(-1.8, 1.2, (n_obs, 2))
        size = rng.uniform(0.05, 0.6, (n_obs, 2))
        obs = np.zeros((n_obs, 8))
        obs[:, 0], obs[:, 1], obs[:, 2], obs[:, 3] = lo[:, 0], lo[:, 0] + size[:, 0], lo[:, 1], lo[:, 1] + size[:, 1]
        for _ in range(30):
            rays = np.zeros((n_s, 4))
            rays[:, :2] = rng.uniform(-0.1, 0.1, (n_s, 2))
            angle = rng.uniform(-np.pi, np.pi, n_s)
            rays[:, 2], rays[:, 3] = np.cos(angle), np.sin(angle)
            rays[0, 2:] = (1.0, 0.0)  # an axis-parallel ray: a zero component, an infinite reciprocal
            below = rng.random((n_obs, n_s)) < 0.6
            rays4, below4, seen = padded_rays(rays, below)
            assert list(seen) == [o for o in range(n_obs) if below[o].any()]
            px, py, yaw = rng.uniform(-1.9, 1.9), rng.uniform(-1.9, 1.9), rng.uniform(-np.pi, np.pi)
            sin, cos = fast_math.sincos(yaw)
            dist = np.zeros(rays4.shape[0])
            slp_call(ray_distances, (px, py, sin, cos, rays4, below4, seen, obs, half, dist))
            assert dist[:n_s].tobytes() == _ray_by_ray(px, py, sin, cos, rays, below, obs, half).tobytes()
