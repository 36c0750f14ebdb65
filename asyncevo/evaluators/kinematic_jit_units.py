"""One member's like units side by side: the scalar kernel's (:func:`kinematic_jit._run_member`) Elman
network with the ``"fast"`` arithmetic, four units at a time; its rays four at a time where every obstacle
is tested (:func:`ray_distances`); and its twist over the body's own slots.

A single request has no other members to fill vector lanes with (:mod:`kinematic_jit_lanes` does that for
a group), but within one member the six hidden units, the outputs and the six context units of a step are
each independent of the others of their layer. So the kernel computes them four at a time: the weights
stored transposed, one column per unit (:func:`transpose_controller`), each unit's value a tree of the
same operations in the same order as ``kinematic_jit_math.dot8r``/``dot6r`` and ``act`` give it, four
trees then one store of the four (:func:`put4`), which the SLP vectorizer packs into vector
instructions. Each unit's result is the same bits as the one-unit-at-a-time loop's: the arithmetic of a
unit is unchanged, only which units share an instruction.

The layers are padded to a multiple of four units (:data:`UNITS_HIDDEN`; the outputs to
:func:`whole_vectors`) with zero weights: a padded unit's value is ``tanh(0) = 0`` and nothing reads it.

The twist (:func:`twist`) is the gains' dot products over the 16 slots (8 wheels, 8 joints) of which a
body fills ``n_w + 2 n_l``: it sums only those, in the full sums' order, which gives the same bits.

Careful: numba's cache tracks a compiled function's own file only; after editing this module delete
``asyncevo/evaluators/__pycache__/*.nb*`` (the kernel that inlines these helpers is cached elsewhere).
"""

from __future__ import annotations

import math

import numpy as np
from numba import config, njit

from asyncevo.body.geometry import MAX_ORGANS
from asyncevo.control.elman import N_CONTEXT, N_HIDDEN
from asyncevo.evaluators import kinematic_jit_fast as fast_math
from asyncevo.evaluators.kinematic_grid import slab
from asyncevo.evaluators.kinematic_jit_math import fmin

WIDTH = 4  # units per vector: four float64 (AVX2)
UNITS_HIDDEN = 8  # the hidden and context layers (6 units) padded to two vectors


@njit(cache=True, inline="always")
def whole_vectors(n):
    """``n`` units (the outputs, the rays) padded to a whole number of vectors (at least one)."""
    return max((n + WIDTH - 1) // WIDTH, 1) * WIDTH


@njit(cache=True, inline="always")
def transpose_controller(n_out, w_in, w_ctx, w_out, ctrl_v, b_out, t_in, t_ctx, t_out, t_v, t_b):
    """``unpack_controller``'s arrays, one column per unit: ``t_in[i, h] = w_in[h, i]`` (8, 8),
    ``t_ctx[c, h] = w_ctx[h, c]`` (6, 8), ``t_out[h, o] = w_out[o, h]`` (6, padded outputs),
    ``t_v[r, h] = ctrl_v[r, h]`` (4, 8), ``t_b[o] = b_out[o]``; the padded units' columns zero."""
    t_in[:, :] = 0.0
    t_ctx[:, :] = 0.0
    t_out[:, :] = 0.0
    t_v[:, :] = 0.0
    t_b[:] = 0.0
    for h in range(N_HIDDEN):
        for i in range(w_in.shape[1]):
            t_in[i, h] = w_in[h, i]
        for c in range(N_CONTEXT):
            t_ctx[c, h] = w_ctx[h, c]
        for r in range(4):
            t_v[r, h] = ctrl_v[r, h]
    for o in range(n_out):
        t_b[o] = b_out[o]
        for h in range(N_HIDDEN):
            t_out[h, o] = w_out[o, h]


# kinematic_jit_math.dot8r / dot6r (the same sums in the same order) over column ``u`` of ``a`` and ``b``
@njit(cache=True, inline="always")
def _dot8c(a, u, b):
    l0 = a[0, u] * b[0] + (a[2, u] * b[2] + (a[4, u] * b[4] + (a[6, u] * b[6] + 0.0)))
    l1 = a[1, u] * b[1] + (a[3, u] * b[3] + (a[5, u] * b[5] + (a[7, u] * b[7] + 0.0)))
    return 0.0 + (l0 + l1)


@njit(cache=True, inline="always")
def _dot6c(a, u, b):
    l0 = a[0, u] * b[0] + 0.0
    l1 = a[1, u] * b[1] + 0.0
    l0 = a[2, u] * b[2] + l0
    l1 = a[3, u] * b[3] + l1
    l0 = a[4, u] * b[4] + l0
    l1 = a[5, u] * b[5] + l1
    return 0.0 + (l0 + l1)


@njit(cache=True, inline="always")
def _hidden(t_in, u, inputs, t_v, t_ctx, ctx):
    return fast_math.act(_dot8c(t_in, u, inputs) + t_v[0, u] + _dot6c(t_ctx, u, ctx))


@njit(cache=True, inline="always")
def _output(t_out, u, hidden, t_b):
    return fast_math.act(_dot6c(t_out, u, hidden) + t_b[u])


@njit(cache=True, inline="always")
def _context(t_v, hidden, ctx, u):
    return fast_math.act(t_v[1, u] * hidden[u] + t_v[2, u] * ctx[u] + t_v[3, u])


@njit(cache=True, inline="always")
def put4(a, i, v0, v1, v2, v3):
    """``a[i:i + 4] = v0, v1, v2, v3``."""
    a[i], a[i + 1], a[i + 2], a[i + 3] = v0, v1, v2, v3


@njit(cache=True, inline="always")
def network(t_in, t_ctx, t_out, t_v, t_b, n_out4, inputs, hidden, ctx, out):
    """One step of the Elman network (``elman.ElmanBatch.step``) on the transposed weights: ``hidden``
    (8) from ``inputs`` (8) and the old ``ctx`` (8), ``out`` (``n_out4``: :func:`whole_vectors`) and
    the new ``ctx`` from ``hidden``; four units at a time."""
    for g in range(0, UNITS_HIDDEN, WIDTH):
        put4(hidden, g, _hidden(t_in, g, inputs, t_v, t_ctx, ctx), _hidden(t_in, g + 1, inputs, t_v, t_ctx, ctx),
             _hidden(t_in, g + 2, inputs, t_v, t_ctx, ctx), _hidden(t_in, g + 3, inputs, t_v, t_ctx, ctx))
    for g in range(0, n_out4, WIDTH):
        put4(out, g, _output(t_out, g, hidden, t_b), _output(t_out, g + 1, hidden, t_b),
             _output(t_out, g + 2, hidden, t_b), _output(t_out, g + 3, hidden, t_b))
    for g in range(0, UNITS_HIDDEN, WIDTH):
        put4(ctx, g, _context(t_v, hidden, ctx, g), _context(t_v, hidden, ctx, g + 1),
             _context(t_v, hidden, ctx, g + 2), _context(t_v, hidden, ctx, g + 3))


def slp_call(kernel, args: tuple) -> None:
    """``kernel(*args)`` compiled (or loaded from numba's cache) with LLVM's SLP vectorizer on: numba leaves
    it off, and it is what packs like trees of operations into vector instructions (it keeps IEEE
    semantics: no reassociation, no contraction, so the same bits)."""
    slp = config.SLP_VECTORIZE
    config.SLP_VECTORIZE = 1
    try:
        kernel(*args)
    finally:
        config.SLP_VECTORIZE = slp


@njit(cache=True, inline="always")
def twist_slots(n_w, n_j):
    """The first slot of each of :func:`twist`'s four chains for a body with ``n_w`` wheels and ``n_j`` leg
    joints (the gains' columns that can be non-zero: wheels from 0, joints from ``MAX_ORGANS``): the
    even and odd wheel slots below ``n_w``, the even and odd joint slots below ``MAX_ORGANS + n_j``,
    each the largest (a chain runs down by 2; an empty one starts below its end)."""
    return ((n_w - 1) // 2) * 2, ((n_w - 2) // 2) * 2 + 1, MAX_ORGANS + ((n_j - 1) // 2) * 2, MAX_ORGANS + ((n_j - 2) // 2) * 2 + 1


@njit(cache=True, inline="always")
def twist(g, r, b, e0, o0, e1, o1):
    """``(dot16r(g, r, b), dot16r(g, r + 1, b), dot16r(g, r + 2, b))`` (kinematic_jit_math), the pattern's
    twist before the turn's ``1 / ELL``, over the slots that can be non-zero only (:func:`twist_slots`'
    chains' starts ``e0, o0, e1, o1``): the same sums in the same order, so the same bits -- a skipped
    term is ``0 * b = +-0``, and adding +-0 to a partial sum that started at +0.0 leaves it unchanged
    (such a sum is never -0: that needs both addends -0)."""
    x0, y0, w0 = 0.0, 0.0, 0.0
    x1, y1, w1 = 0.0, 0.0, 0.0
    for q in range(e0, -1, -2):
        x0, y0, w0 = g[r, q] * b[q] + x0, g[r + 1, q] * b[q] + y0, g[r + 2, q] * b[q] + w0
    for q in range(o0, 0, -2):
        x1, y1, w1 = g[r, q] * b[q] + x1, g[r + 1, q] * b[q] + y1, g[r + 2, q] * b[q] + w1
    for q in range(e1, MAX_ORGANS - 1, -2):
        x0, y0, w0 = g[r, q] * b[q] + x0, g[r + 1, q] * b[q] + y0, g[r + 2, q] * b[q] + w0
    for q in range(o1, MAX_ORGANS, -2):
        x1, y1, w1 = g[r, q] * b[q] + x1, g[r + 1, q] * b[q] + y1, g[r + 2, q] * b[q] + w1
    return 0.0 + (x0 + x1), 0.0 + (y0 + y1), 0.0 + (w0 + w1)


@njit(cache=True)
def padded_rays(rays, below):
    """The sensors' rays ``(S, 4)`` (origin, direction) and ``below`` ``(O, S)`` padded to whole vectors of
    rays for :func:`ray_distances` (a padded ray points along x from the body's origin and sees no
    obstacle), and the obstacles some sensor is below, ascending (the others no ray of the body sees)."""
    n_s = rays.shape[0]
    n_s4 = whole_vectors(n_s)
    rays4 = np.zeros((n_s4, 4))
    below4 = np.zeros((below.shape[0], n_s4), dtype=np.bool_)
    for s in range(n_s4):
        rays4[s, 2] = 1.0
    for s in range(n_s):
        for d in range(4):
            rays4[s, d] = rays[s, d]
        for o in range(below.shape[0]):
            below4[o, s] = below[o, s]
    n_seen = 0
    seen = np.empty(below.shape[0], dtype=np.int64)
    for o in range(below.shape[0]):
        if below[o, :].any():
            seen[n_seen] = o
            n_seen += 1
    return rays4, below4, seen[:n_seen]


@njit(cache=True, error_model="numpy", inline="always")
def ray_setup(px, py, sin, cos, rays, s, half):
    """Sensor ``s``'s ray from the pose ``(px, py)`` (its heading's ``sin, cos``) in an arena of walls at
    ``+-half`` metres: ``(ox, oy, dx, dy, 1 / dx, 1 / dy, the walls' distance)``, as ``kinematic.ray_distances``
    (every kernel's rays: the scalar loop's, these four at a time, the lanes')."""
    rox, roy, rdx, rdy = rays[s, 0], rays[s, 1], rays[s, 2], rays[s, 3]
    ox = px + cos * rox - sin * roy
    oy = py + sin * rox + cos * roy
    dx = cos * rdx - sin * rdy
    dy = sin * rdx + cos * rdy
    inv_x, inv_y = 1.0 / dx, 1.0 / dy
    return ox, oy, dx, dy, inv_x, inv_y, fmin((math.copysign(half, dx) - ox) * inv_x, (math.copysign(half, dy) - oy) * inv_y)


@njit(cache=True, error_model="numpy", inline="always")
def _seen(best, o, ox, oy, inv_x, inv_y, obs, below):
    """``kinematic_grid.slab`` where the sensor is below obstacle ``o`` (``below``), else ``best``: a select."""
    hit = slab(best, o, ox, oy, inv_x, inv_y, obs)
    return hit if below else best


@njit(cache=True, error_model="numpy", inline="always")
def ray_distances(px, py, sin, cos, rays4, below4, seen, obs, half, dist):
    """Every ray's distance into ``dist`` where every obstacle is tested (no tile grid:
    ``kinematic_grid.ray_hit``'s first branch), four rays at a time (:func:`padded_rays`' rays and the
    obstacles ``seen``): the walls' distance, then the slab test of each obstacle the sensor is below, in
    ascending order, the same operations as ``_run_member``'s ray by ray, so the same bits."""
    for g in range(0, rays4.shape[0], WIDTH):
        ox0, oy0, _, _, ix0, iy0, b0 = ray_setup(px, py, sin, cos, rays4, g, half)
        ox1, oy1, _, _, ix1, iy1, b1 = ray_setup(px, py, sin, cos, rays4, g + 1, half)
        ox2, oy2, _, _, ix2, iy2, b2 = ray_setup(px, py, sin, cos, rays4, g + 2, half)
        ox3, oy3, _, _, ix3, iy3, b3 = ray_setup(px, py, sin, cos, rays4, g + 3, half)
        for q in range(seen.shape[0]):
            o = seen[q]
            b0 = _seen(b0, o, ox0, oy0, ix0, iy0, obs, below4[o, g])
            b1 = _seen(b1, o, ox1, oy1, ix1, iy1, obs, below4[o, g + 1])
            b2 = _seen(b2, o, ox2, oy2, ix2, iy2, obs, below4[o, g + 2])
            b3 = _seen(b3, o, ox3, oy3, ix3, iy3, obs, below4[o, g + 3])
        put4(dist, g, b0, b1, b2, b3)
