"""The compiled kinematic kernel's per-step helpers (:mod:`asyncevo.evaluators.kinematic_jit`), each in
both arithmetics (``fast``: :mod:`kinematic_jit_fast`, else numpy's bits, :mod:`kinematic_jit_math`),
inlined into the control loop where ``fast`` is a constant, and the loop's scratch arrays.

Careful: numba's cache tracks a compiled function's own file only; after editing this module delete
``asyncevo/evaluators/__pycache__/*.nb*`` (the kernel that inlines these helpers is cached elsewhere).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asyncevo.body.geometry import MAX_ORGANS, WHEEL_MAX_SPEED
from asyncevo.control.elman import N_CONTEXT, N_HIDDEN
from asyncevo.evaluators import kinematic_jit_fast as fast_math
from asyncevo.evaluators.kinematic_batch import N_SLOTS
from asyncevo.evaluators.kinematic_grid import ray_hit
from asyncevo.evaluators.kinematic_jit_math import TANH_TABLE, act_t, mod, resample, sincos32
from asyncevo.evaluators.kinematic_jit_units import UNITS_HIDDEN, whole_vectors, padded_rays, ray_setup
from asyncevo.evaluators.kinematic_model import ELL, TOL
from asyncevo.task.robot_io import LEG_SEG1, LEG_SEG2, WHEEL_RADIUS

LEG_SUBSTEPS = 3  # model steps per control period for legged bodies: kinematic.LEG_SUBSTEPS (not imported,
# so that kinematic.py can import the kernel)
_TWO_PI = 2 * math.pi
# scalar parameters, in this order, of the kernels' ``consts`` (kinematic_jit.task_arrays fills them)
C_HALF, C_TILE, C_TILES_HALF, C_PERIOD, C_DT_LEG, C_MOVE, C_PHASE_RATE, C_SERVO_STEP, C_LEG_REF, C_NOISE_SD = range(10)
N_CONSTS = 10
WHEEL_GAIN = WHEEL_MAX_SPEED * WHEEL_RADIUS
TOUCH = TOL  # a stance leg: tip z - LEG_HALF <= ground + TOL
INV_ELL = 1.0 / ELL
_SIXTH, _TWENTIETH, _FORTY_SECOND, _TWENTY_FOURTH, _THIRTIETH = 1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 24.0, 1.0 / 30.0


@njit(cache=True, inline="always")
def sincos(x, fast):
    """``(sin x, cos x)`` of a heading or phase: numpy's float32 bits, or the fast arithmetic's."""
    if fast:
        return fast_math.sincos(x)
    return sincos32(x)


@njit(cache=True, inline="always")
def act(x, lut, fast):
    """The Elman activation ``tanh(0.5 x)``: numpy's bits (``lut``: its table), or the fast arithmetic's."""
    if fast:
        return fast_math.act(x)
    return act_t(x, lut)


@njit(cache=True, inline="always")
def advance(x, y, yaw, vx, vy, w, dt, fast):
    """``kinematic_model.advance`` of the pose ``(x, y, yaw)``: the new pose."""
    nx, ny, turned = advance_open(x, y, yaw, vx, vy, w, dt, fast)
    return nx, ny, wrap_yaw(turned)


@njit(cache=True, inline="always")
def wrap_yaw(turned):
    """The heading in ``[-pi, pi)`` of :func:`advance_open`'s ``turned`` (radians)."""
    return mod(turned, _TWO_PI) - math.pi


@njit(cache=True, inline="always")
def advance_open(x, y, yaw, vx, vy, w, dt, fast):
    """:func:`advance` without the heading's wrap, branch-free: ``(x, y, yaw + turn + pi)``, the last
    for :func:`wrap_yaw`."""
    th = w * dt
    t2 = th * th
    if fast:  # the same series, multiplying by the reciprocals (a division is ~4x a multiplication's latency)
        s = dt * (1.0 - t2 * _SIXTH * (1.0 - t2 * _TWENTIETH * (1.0 - t2 * _FORTY_SECOND)))
        c = dt * th * (0.5 - t2 * _TWENTY_FOURTH * (1.0 - t2 * _THIRTIETH))
    else:
        s = dt * (1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)))
        c = dt * th * (0.5 - t2 / 24.0 * (1.0 - t2 / 30.0))
    dx = s * vx - c * vy
    dy = c * vx + s * vy
    sin, cos = sincos(yaw, fast)
    return x + cos * dx - sin * dy, y + sin * dx + cos * dy, yaw + th + math.pi


@njit(cache=True, error_model="numpy", inline="always")
def ray_distance(px, py, sin, cos, rays, s, obs, below, grid_start, grid_obs, use_grid, tiles, tile, half):
    """Sensor ``s``'s ray from the pose ``(px, py)`` (its heading's ``sin, cos``): the walls' distance, then
    the obstacles it can meet (:func:`~asyncevo.evaluators.kinematic_grid.ray_hit`), metres
    (``kinematic.ray_distances``)."""
    ox, oy, dx, dy, inv_x, inv_y, best = ray_setup(px, py, sin, cos, rays, s, half)
    return ray_hit(best, ox, oy, dx, dy, inv_x, inv_y, s, obs, below, grid_start, grid_obs, use_grid, tiles, tile, half)


@njit(cache=True, inline="always")
def leg_tips(cmds, row, legs, n_l, tips, at, fast):
    """``kinematic.leg_tips`` for the joint commands ``cmds[row]`` (2L,) into ``tips[at]`` (L, 3) (rows by
    index: no array views in the control loop)."""
    for j in range(n_l):
        if fast:  # the commands are within LEG_MAX_ANGLE: no range reduction
            sy, cy = fast_math.sincos_leg(cmds[row, 2 * j])
            sp, cp = fast_math.sincos_leg(cmds[row, 2 * j + 1])
        else:
            sy, cy = sincos32(cmds[row, 2 * j])
            sp, cp = sincos32(cmds[row, 2 * j + 1])
        reach = LEG_SEG1 + LEG_SEG2 * cp
        down = LEG_SEG2 * sp
        for d in range(3):
            tips[at, j, d] = legs[j, d] + reach * (cy * legs[j, 3 + d] + sy * legs[j, 6 + d]) - down * legs[j, 9 + d]


@njit(cache=True, inline="always")
def close_members(xy, visited, n_rec, period, query, n_visited, traj):
    """After the members' runs (both kernels): each member ``i``'s number of tiles visited
    ``n_visited[i]`` and its trajectory ``xy[i, :n_rec[i]]`` (one point per control period, ``period``
    seconds) resampled at the times ``query`` (seconds) into ``traj[i]``."""
    for i in range(xy.shape[0]):
        count = 0
        for a in range(visited.shape[1]):
            for b in range(visited.shape[2]):
                count += visited[i, a, b]
        n_visited[i] = count
        resample(xy[i], n_rec[i], period, query, traj[i])


@njit(cache=True)
def scratch_arrays(n_out, n_l, rays, below):
    """The arrays :func:`~asyncevo.evaluators.kinematic_jit._run_member` works in (``scratch``), for a body with ``n_out`` outputs, ``n_l``
    legs, sensors' ``rays`` (S, 4) and ``below`` (O, S) in an arena of O obstacles: made once per body, set afresh by each
    member (the rays padded once, :func:`~asyncevo.evaluators.kinematic_jit_units.padded_rays`)."""
    n_obs = below.shape[0]
    n_j, n_out4 = max(2 * n_l, 1), whole_vectors(n_out)  # the layers padded for kinematic_jit_units.network
    rays4, below4, seen = padded_rays(rays, below)
    return (np.zeros((N_HIDDEN, MAX_ORGANS)), np.empty((N_HIDDEN, N_CONTEXT)), np.empty((n_out, N_HIDDEN)),
            np.empty((4, N_HIDDEN)), np.empty(n_out),
            TANH_TABLE.copy(),  # a table in memory, not compiled-in constants (see kinematic_jit_math.tanh_t)
            np.empty(n_obs, dtype=np.int64), np.full(n_obs, -1, dtype=np.int64),
            np.zeros(MAX_ORGANS), np.zeros(UNITS_HIDDEN), np.zeros(UNITS_HIDDEN), np.empty(N_CONTEXT), np.zeros(n_out4),
            np.zeros(N_SLOTS), np.zeros(n_j), np.zeros((1, n_j)), np.empty((LEG_SUBSTEPS, n_j)),
            np.empty((LEG_SUBSTEPS, n_j)), np.empty((LEG_SUBSTEPS + 1, max(n_l, 1), 3)), np.zeros(LEG_SUBSTEPS, dtype=np.int64),
            np.zeros((MAX_ORGANS, UNITS_HIDDEN)), np.zeros((N_CONTEXT, UNITS_HIDDEN)), np.zeros((N_HIDDEN, n_out4)),
            np.zeros((4, UNITS_HIDDEN)), np.zeros(n_out4), rays4, below4, seen, np.zeros(rays4.shape[0]),
            np.zeros(max(rays.shape[0], 1)))
