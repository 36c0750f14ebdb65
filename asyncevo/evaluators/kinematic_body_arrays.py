"""A body's arrays for the compiled kinematic kernel (:mod:`kinematic_jit`), in one compiled call:
the values ``kinematic_jit._body_arrays`` gave before it (b83e320; the same bits, pinned by ``tests/``), without its dozen small
numpy calls and the model's cached properties (~40 us a new body, now ~5).

The arrays: footprint ``(5,)`` (``B_CX, B_CY, B_HX, B_HY, B_R`` of :mod:`kinematic_grid`: the footprint
rectangle's centre and half sizes, the farthest corner's distance), rays ``(S, 4)`` (origin, direction),
sensors below each obstacle ``(O, S)``, legs ``(L, 13)`` (face, n, a, u, floor z under the tip) and gains
``(2**L, 3, N_SLOTS)`` (the wheels' columns first, the legs' from ``MAX_ORGANS``, zeros elsewhere).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asyncevo.body.geometry import MAX_ORGANS
from asyncevo.evaluators.kinematic_batch import N_SLOTS
from asyncevo.evaluators.kinematic_model import KinematicBody


@njit(cache=True)
def _arrays(corners, ray_origin, ray_dir, leg_face, leg_n, leg_a, leg_u, leg_ground, gains, n_w):
    """``(body_f, rays, legs, gains)`` of :func:`kernel_arrays`."""
    body_f = np.empty(5)
    for j in range(2):
        lo, hi = min(corners[0, j], corners[1, j]), max(corners[0, j], corners[1, j])
        for i in range(2, 4):
            lo, hi = min(lo, corners[i, j]), max(hi, corners[i, j])
        body_f[j], body_f[2 + j] = (lo + hi) / 2, (hi - lo) / 2
    r = -np.inf
    for i in range(4):
        r = max(r, math.sqrt(corners[i, 0] * corners[i, 0] + corners[i, 1] * corners[i, 1]))
    body_f[4] = r
    n_s, n_l = ray_origin.shape[0], leg_face.shape[0]
    rays = np.empty((n_s, 4))
    for s in range(n_s):
        rays[s, 0], rays[s, 1], rays[s, 2], rays[s, 3] = ray_origin[s, 0], ray_origin[s, 1], ray_dir[s, 0], ray_dir[s, 1]
    legs = np.empty((n_l, 13))
    for q in range(n_l):
        for j in range(3):
            legs[q, j], legs[q, 3 + j], legs[q, 6 + j], legs[q, 9 + j] = leg_face[q, j], leg_n[q, j], leg_a[q, j], leg_u[q, j]
        legs[q, 12] = leg_ground[q]
    out = np.zeros((gains.shape[0], 3, N_SLOTS))
    for p in range(gains.shape[0]):
        for i in range(3):
            for k in range(n_w):
                out[p, i, k] = gains[p, i, k]
            for k in range(2 * n_l):
                out[p, i, MAX_ORGANS + k] = gains[p, i, n_w + k]
    return body_f, rays, legs, out


def kernel_arrays(body: KinematicBody, n_obs: int) -> tuple:
    """``(body_f, rays, below, legs, gains, n_w, n_l)``: the kernel's per-body arrays of ``body`` (as
    :func:`~asyncevo.evaluators.kinematic_model.build_body` makes it: float64 arrays of its shapes) in an
    arena of ``n_obs`` obstacles (the former ``kinematic_jit._body_arrays``'s values)."""
    n_s, n_w, n_l = body.ray_origin.shape[0], len(body.layout.wheels), body.n_legs
    below = np.array(body.ray_below, dtype=np.bool_).reshape(n_obs, n_s)
    body_f, rays, legs, gains = _arrays(body.corners, body.ray_origin, body.ray_dir, body.leg_face, body.leg_n,
                                        body.leg_a, body.leg_u, body.leg_ground, body.gains, n_w)
    return body_f, rays, below, legs, gains, n_w, n_l
