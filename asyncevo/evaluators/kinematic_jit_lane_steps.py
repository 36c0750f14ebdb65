"""One lane's part of a step of the lane kernel (:mod:`asyncevo.evaluators.kinematic_jit_lanes`), ``"fast"``
arithmetic: each function reads lane ``l``'s values (the lane the last index of the kernel's arrays) and
returns its results, computed as ``kinematic_jit._run_member`` computes them for one member (the same
operations in the same order); :func:`put` and the like store four lanes' results at once.

Careful: numba's cache tracks a compiled function's own file only; after editing this module delete
``asyncevo/evaluators/__pycache__/*.nb*`` (the kernel that inlines these helpers is cached elsewhere).
"""

from __future__ import annotations

import math

from numba import njit

from asyncevo.body.geometry import LEG_MAX_ANGLE
from asyncevo.evaluators import kinematic_jit_fast as fast_math
from asyncevo.evaluators.kinematic_jit_math import clip, mod
from asyncevo.evaluators.kinematic_jit_steps import INV_ELL, TOUCH, advance_open
from asyncevo.evaluators.kinematic_jit_units import ray_setup
from asyncevo.task.robot_io import LEG_BASE_FREQUENCY, LEG_HALF, LEG_REFERENCE_GAIN, LEG_SEG1, LEG_SEG2


# the kernel's dot products (kinematic_jit_math.dot6r/dot8r/dot16r: the same sums in the same order) over
# ``a[i, :, l]`` and ``b[:, l]`` (lane ``l``'s weights and inputs)
@njit(cache=True, inline="always")
def _dot6l(a, i, b, l):
    l0 = a[i, 0, l] * b[0, l] + 0.0
    l1 = a[i, 1, l] * b[1, l] + 0.0
    l0 = a[i, 2, l] * b[2, l] + l0
    l1 = a[i, 3, l] * b[3, l] + l1
    l0 = a[i, 4, l] * b[4, l] + l0
    l1 = a[i, 5, l] * b[5, l] + l1
    return 0.0 + (l0 + l1)


@njit(cache=True, inline="always")
def _dot8l(a, i, b, l):
    l0 = a[i, 0, l] * b[0, l] + (a[i, 2, l] * b[2, l] + (a[i, 4, l] * b[4, l] + (a[i, 6, l] * b[6, l] + 0.0)))
    l1 = a[i, 1, l] * b[1, l] + (a[i, 3, l] * b[3, l] + (a[i, 5, l] * b[5, l] + (a[i, 7, l] * b[7, l] + 0.0)))
    return 0.0 + (l0 + l1)


@njit(cache=True, inline="always")
def _dot16g(g, r, b, l):
    """``dot16r(g, r, b[:, l])``: gain row ``r`` (a lane's own pattern) times lane ``l``'s right-hand side."""
    l0 = g[r, 0] * b[0, l] + (g[r, 2] * b[2, l] + (g[r, 4] * b[4, l] + (g[r, 6] * b[6, l] + 0.0)))
    l1 = g[r, 1] * b[1, l] + (g[r, 3] * b[3, l] + (g[r, 5] * b[5, l] + (g[r, 7] * b[7, l] + 0.0)))
    l0 = g[r, 8] * b[8, l] + (g[r, 10] * b[10, l] + (g[r, 12] * b[12, l] + (g[r, 14] * b[14, l] + l0)))
    l1 = g[r, 9] * b[9, l] + (g[r, 11] * b[11, l] + (g[r, 13] * b[13, l] + (g[r, 15] * b[15, l] + l1)))
    return 0.0 + (l0 + l1)


# One lane's values of one step's part (all loads, then arithmetic): the kernel calls each for lanes 0..3
# and then stores the four results, so the compiler sees four like trees with no store between their loads
# (it cannot tell the arrays apart) and packs them into vector instructions.
@njit(cache=True, inline="always")
def hidden_value(w_in, h, inputs, ctrl_v, w_ctx, ctx, l):
    return fast_math.act(_dot8l(w_in, h, inputs, l) + ctrl_v[0, h, l] + _dot6l(w_ctx, h, ctx, l))


@njit(cache=True, inline="always")
def output_value(w_out, o, hidden, b_out, l):
    return fast_math.act(_dot6l(w_out, o, hidden, l) + b_out[o, l])


@njit(cache=True, inline="always")
def context_value(ctrl_v, hidden, ctx, c, l):
    return fast_math.act(ctrl_v[1, c, l] * hidden[c, l] + ctrl_v[2, c, l] * ctx[c, l] + ctrl_v[3, c, l])


@njit(cache=True, inline="always")
def _servo(c, t0, t1, t2, servo_step):
    """The joint command after each substep's servo move toward the targets ``t0, t1, t2``."""
    c0 = c + min(max(t0 - c, -servo_step), servo_step)
    c1 = c0 + min(max(t1 - c0, -servo_step), servo_step)
    return c0, c1, c1 + min(max(t2 - c1, -servo_step), servo_step)


@njit(cache=True, inline="always")
def target(out, phase, n_w, j, l, phase_rate, m):
    """Joint ``j``'s oscillator target at substep ``m - 1`` (``m``: 1.0, 2.0 or 3.0; ``LEG_SUBSTEPS`` = 3).
    The kernel stores the four lanes' targets before the servo reads them: a tree from the sine's inputs
    to the servo's stores was too deep for the SLP vectorizer, which left the sines scalar."""
    return LEG_MAX_ANGLE * fast_math.sin(phase[j, l] + LEG_BASE_FREQUENCY * (out[n_w + j, l] + 1.0) * phase_rate * m)


@njit(cache=True, inline="always")
def joint(targets, out, phase, command, n_w, j, l, phase_rate, servo_step):
    """Joint ``j``'s servo commands toward :func:`target`'s ``targets[:, l]`` and its last phase (not yet
    wrapped: ``mod`` branches)."""
    c0, c1, c2 = _servo(command[j, l], targets[0, l], targets[1, l], targets[2, l], servo_step)
    return c0, c1, c2, phase[j, l] + LEG_BASE_FREQUENCY * (out[n_w + j, l] + 1.0) * phase_rate * 3.0


@njit(cache=True, inline="always")
def joint_ref(out, phase, command, n_w, j, l, kl, period, servo_step):
    """:func:`joint` under the ``"reference"`` leg rule (``robot_io.reference_leg_target``): the new
    target (``phase``'s row holds it) for all three substeps."""
    f = LEG_BASE_FREQUENCY * (out[n_w + j, l] + 1.0)
    t = clip(phase[j, l] + LEG_MAX_ANGLE * f * LEG_REFERENCE_GAIN * fast_math.sincos(f * (kl[l] * period))[1],
             -LEG_MAX_ANGLE, LEG_MAX_ANGLE)
    c0, c1, c2 = _servo(command[j, l], t, t, t, servo_step)
    return c0, c1, c2, t


@njit(cache=True, inline="always")
def tip(cmds, row, legs, j, l):
    """``kinematic_jit_steps.leg_tips`` (fast) of leg ``j``: its tip (x, y, z) for the commands ``cmds[row, :, l]``."""
    sy, cy = fast_math.sincos_leg(cmds[row, 2 * j, l])
    sp, cp = fast_math.sincos_leg(cmds[row, 2 * j + 1, l])
    reach = LEG_SEG1 + LEG_SEG2 * cp
    down = LEG_SEG2 * sp
    return (legs[j, 0] + reach * (cy * legs[j, 3] + sy * legs[j, 6]) - down * legs[j, 9],
            legs[j, 1] + reach * (cy * legs[j, 4] + sy * legs[j, 7]) - down * legs[j, 10],
            legs[j, 2] + reach * (cy * legs[j, 5] + sy * legs[j, 8]) - down * legs[j, 11])


@njit(cache=True, inline="always")
def touch(z, legs, j):
    """Leg ``j``'s bit of the stance pattern if its tip at height ``z`` touches the ground."""
    return (1 << j) if z - LEG_HALF <= legs[j, 12] + TOUCH else 0


@njit(cache=True, inline="always")
def moved(g_rows, g, rhs, nps, l, dt):
    """Lane ``l``'s pose ``nps[:, l]`` after one model step of the twist ``gains[g] @ rhs[:, l]``
    (:func:`~asyncevo.evaluators.kinematic_jit_steps.advance_open`: the heading not yet wrapped)."""
    vx = _dot16g(g_rows, g, rhs, l)
    vy = _dot16g(g_rows, g + 1, rhs, l)
    w = _dot16g(g_rows, g + 2, rhs, l) * INV_ELL
    return advance_open(nps[0, l], nps[1, l], nps[2, l], vx, vy, w, dt, True)


@njit(cache=True, inline="always")
def _mod_near(a, b):
    """``kinematic_jit_math.mod(a, b)`` for ``0 <= a < 2 b`` (its two fast paths), as selects."""
    m = a if a < b else a - b
    fixed = m + b if (b < 0.0) != (m < 0.0) else m
    return fixed if m != 0.0 else math.copysign(0.0, b)


@njit(cache=True, inline="always")
def mod4(a0, a1, a2, a3, b):
    """``kinematic_jit_math.mod(a, b)`` of four lanes' values (the same results): branch-free where all
    four lie in ``[0, 2 b)`` (phases and headings nearly always do), else value by value."""
    b2 = 2.0 * b
    if (a0 >= 0.0) & (a0 < b2) & (a1 >= 0.0) & (a1 < b2) & (a2 >= 0.0) & (a2 < b2) & (a3 >= 0.0) & (a3 < b2):
        return _mod_near(a0, b), _mod_near(a1, b), _mod_near(a2, b), _mod_near(a3, b)
    return mod(a0, b), mod(a1, b), mod(a2, b), mod(a3, b)


@njit(cache=True, inline="always")
def ray_start(pose, sc, rays, s, half, l):
    """Lane ``l``'s ray of sensor ``s`` (``sc[:, l]``: the sine and cosine of its heading): the origin, the
    direction, its reciprocals and the walls' distance (``_run_member``'s sensing)."""
    return ray_setup(pose[0, l], pose[1, l], sc[0, l], sc[1, l], rays, s, half)


@njit(cache=True, inline="always")
def put(a, i, v0, v1, v2, v3):
    a[i, 0], a[i, 1], a[i, 2], a[i, 3] = v0, v1, v2, v3


@njit(cache=True, inline="always")
def put3(a, i, j, v0, v1, v2, v3):
    a[i, j, 0], a[i, j, 1], a[i, j, 2], a[i, j, 3] = v0, v1, v2, v3


@njit(cache=True, inline="always")
def put4(a, i, j, k, v0, v1, v2, v3):
    a[i, j, k, 0], a[i, j, k, 1], a[i, j, k, 2], a[i, j, k, 3] = v0, v1, v2, v3
