"""The ``"fast"`` kinematic kernel with ``LANES`` members of one body side by side (structure of arrays).

:func:`run_lanes` is :func:`asyncevo.evaluators.kinematic_jit._run_body` for the ``"fast"`` arithmetic:
every per-member value of ``_run_member`` is a row of ``LANES`` values here (the lane the last index of
every scratch array), and each step runs as short loops over the lanes, so the compiler can put the
branch-free parts (the network's dot products and tanh, the legs' oscillators, servos and tips, the
twist and the pose's advance) in vector registers, and where it does not, the lanes' independent
chains overlap. The branchy parts (rays, the collision test and slide rule, tiles, the not-moved rule)
run lane by lane. When a lane's member ends (the not-moved rule drops most members early), the lane
takes the group's next member at that member's step 0, so the lanes stay busy.

Every lane does the IEEE operations ``_run_member`` does for its member, in the same order (no
reassociation, no fast-math): a member's result is bit for bit the one it gets alone
(tests/test_evaluators_kinematic_jit_lanes.py), whatever the group and the lane.

Careful: numba's cache tracks a compiled function's own file only; after editing the helpers this
kernel inlines (kinematic_jit_steps, kinematic_jit_fast, kinematic_grid) delete
``asyncevo/evaluators/__pycache__/*.nb*``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import config, njit

from asyncevo.body.geometry import LEG_MAX_ANGLE, MAX_ORGANS, SENSOR_RANGE
from asyncevo.control.elman import N_CONTEXT, N_HIDDEN
from asyncevo.evaluators import kinematic_jit_fast as fast_math
from asyncevo.evaluators.kinematic_batch import N_SLOTS
from asyncevo.evaluators.kinematic_grid import B_R, collides, collides_exact, near_obstacles, ray_hit
from asyncevo.evaluators.kinematic_jit_math import clip, counter_noise, fmin, mod, resample, unpack_controller
from asyncevo.evaluators.kinematic_jit_steps import (
    C_DT_LEG, C_HALF, C_LEG_REF, C_MOVE, C_NOISE_SD, C_PERIOD, C_PHASE_RATE, C_SERVO_STEP, C_TILE, C_TILES_HALF, INV_ELL,
    LEG_SUBSTEPS, TOUCH, WHEEL_GAIN, advance_open, leg_tips, wrap_yaw,
)
from asyncevo.task.robot_io import LEG_BASE_FREQUENCY, LEG_HALF, LEG_REFERENCE_GAIN, LEG_SEG1, LEG_SEG2

LANES = 4  # members side by side: four float64 lanes fill one AVX2 register (the kernel spells out four)
_TWO_PI = 2 * math.pi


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
def _hidden(w_in, h, inputs, ctrl_v, w_ctx, ctx, l):
    return fast_math.act(_dot8l(w_in, h, inputs, l) + ctrl_v[0, h, l] + _dot6l(w_ctx, h, ctx, l))


@njit(cache=True, inline="always")
def _output(w_out, o, hidden, b_out, l):
    return fast_math.act(_dot6l(w_out, o, hidden, l) + b_out[o, l])


@njit(cache=True, inline="always")
def _context(ctrl_v, hidden, ctx, c, l):
    return fast_math.act(ctrl_v[1, c, l] * hidden[c, l] + ctrl_v[2, c, l] * ctx[c, l] + ctrl_v[3, c, l])


@njit(cache=True, inline="always")
def _servo(c, t0, t1, t2, servo_step):
    """The joint command after each substep's servo move toward the targets ``t0, t1, t2``."""
    c0 = c + min(max(t0 - c, -servo_step), servo_step)
    c1 = c0 + min(max(t1 - c0, -servo_step), servo_step)
    return c0, c1, c1 + min(max(t2 - c1, -servo_step), servo_step)


@njit(cache=True, inline="always")
def _joint(out, phase, command, n_w, j, l, phase_rate, servo_step):
    """Joint ``j``'s oscillator targets and servo commands (``LEG_SUBSTEPS`` = 3) and its last phase
    (not yet wrapped: ``mod`` branches)."""
    step = LEG_BASE_FREQUENCY * (out[n_w + j, l] + 1.0) * phase_rate
    p0 = phase[j, l] + step * 1.0
    p1 = phase[j, l] + step * 2.0
    p2 = phase[j, l] + step * 3.0
    c0, c1, c2 = _servo(command[j, l], LEG_MAX_ANGLE * fast_math.sin(p0), LEG_MAX_ANGLE * fast_math.sin(p1),
                        LEG_MAX_ANGLE * fast_math.sin(p2), servo_step)
    return c0, c1, c2, p2


@njit(cache=True, inline="always")
def _joint_ref(out, phase, command, n_w, j, l, kl, period, servo_step):
    """:func:`_joint` under the ``"reference"`` leg rule (``robot_io.reference_leg_target``): the new
    target (``phase``'s row holds it) for all three substeps."""
    f = LEG_BASE_FREQUENCY * (out[n_w + j, l] + 1.0)
    t = clip(phase[j, l] + LEG_MAX_ANGLE * f * LEG_REFERENCE_GAIN * fast_math.sincos(f * (kl[l] * period))[1],
             -LEG_MAX_ANGLE, LEG_MAX_ANGLE)
    c0, c1, c2 = _servo(command[j, l], t, t, t, servo_step)
    return c0, c1, c2, t


@njit(cache=True, inline="always")
def _tip(cmds, row, legs, j, l):
    """``kinematic_jit_steps.leg_tips`` (fast) of leg ``j``: its tip (x, y, z) for the commands ``cmds[row, :, l]``."""
    sy, cy = fast_math.sincos_leg(cmds[row, 2 * j, l])
    sp, cp = fast_math.sincos_leg(cmds[row, 2 * j + 1, l])
    reach = LEG_SEG1 + LEG_SEG2 * cp
    down = LEG_SEG2 * sp
    return (legs[j, 0] + reach * (cy * legs[j, 3] + sy * legs[j, 6]) - down * legs[j, 9],
            legs[j, 1] + reach * (cy * legs[j, 4] + sy * legs[j, 7]) - down * legs[j, 10],
            legs[j, 2] + reach * (cy * legs[j, 5] + sy * legs[j, 8]) - down * legs[j, 11])


@njit(cache=True, inline="always")
def _touch(z, legs, j):
    """Leg ``j``'s bit of the stance pattern if its tip at height ``z`` touches the ground."""
    return (1 << j) if z - LEG_HALF <= legs[j, 12] + TOUCH else 0


@njit(cache=True, inline="always")
def _moved(g_rows, g, rhs, nps, l, dt):
    """Lane ``l``'s pose ``nps[:, l]`` after one model step of the twist ``gains[g] @ rhs[:, l]``
    (:func:`~asyncevo.evaluators.kinematic_jit_steps.advance_open`: the heading not yet wrapped)."""
    vx = _dot16g(g_rows, g, rhs, l)
    vy = _dot16g(g_rows, g + 1, rhs, l)
    w = _dot16g(g_rows, g + 2, rhs, l) * INV_ELL
    return advance_open(nps[0, l], nps[1, l], nps[2, l], vx, vy, w, dt, True)


@njit(cache=True, inline="always")
def _put(a, i, v0, v1, v2, v3):
    a[i, 0], a[i, 1], a[i, 2], a[i, 3] = v0, v1, v2, v3


@njit(cache=True, inline="always")
def _put3(a, i, j, v0, v1, v2, v3):
    a[i, j, 0], a[i, j, 1], a[i, j, 2], a[i, j, 3] = v0, v1, v2, v3


@njit(cache=True, inline="always")
def _put4(a, i, j, k, v0, v1, v2, v3):
    a[i, j, k, 0], a[i, j, k, 1], a[i, j, k, 2], a[i, j, k, 3] = v0, v1, v2, v3


@njit(cache=True, error_model="numpy", _nrt=False)
def _lanes(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid, ray_below,
           body_f, rays, legs, gains, params, n_in, states, noises, quantiles, start, xy, visited, n_rec, dropped, scratch):
    """The group's members (``params[i]``, ``states[i]`` or ``noises[i]``) through ``LANES`` lanes: fills
    ``xy[i]``, ``visited[i]``, ``n_rec[i]`` and ``dropped[i]`` as ``_run_member`` does for each member
    alone; ``scratch``: :func:`lane_scratch`'s arrays.

    One function on purpose (listed in tests/test_architecture.py, as ``_run_member``): the step's parts
    share two dozen lane arrays, and a call passing them costs what ``_run_member``'s docstring measured.
    Its parts are marked by comments in ``_run_member``'s order."""
    half, tile, tiles_half = consts[C_HALF], consts[C_TILE], consts[C_TILES_HALF]
    period, dt_leg, move_thr = consts[C_PERIOD], consts[C_DT_LEG], consts[C_MOVE]
    phase_rate, servo_step, leg_ref = consts[C_PHASE_RATE], consts[C_SERVO_STEP], consts[C_LEG_REF] != 0.0
    noise_sd = consts[C_NOISE_SD]
    inv_dt_leg = 1.0 / dt_leg
    n_s, n_members = rays.shape[0], params.shape[0]
    n_out = n_w + 2 * n_l
    (t_in, t_ctx, t_out, t_v, t_b, w_in, w_ctx, w_out, ctrl_v, b_out, inputs, hidden, ctx, out, rhs, phase,
     command, cmds, tips, tips0, patterns, pose, nps, near, mark, lane_i, kl, moves) = scratch
    counter_stream = noises.shape[1] == 0
    radius = body_f[B_R]
    n_j = 2 * n_l
    legged = n_l > 0
    g_rows = gains.reshape((gains.shape[0] * 3, N_SLOTS))
    max_tile = tiles - 1
    n_sub = LEG_SUBSTEPS if legged else 1
    dt = dt_leg if legged else period
    mark[:] = -1
    lane_i[:] = -1
    stamp = 0
    nxt = 0
    while True:
        # a free lane takes the next member: its controller, a fresh state, the start pose
        busy = 0
        for l in range(LANES):
            if lane_i[l] < 0 and nxt < n_members:
                i = nxt
                nxt += 1
                lane_i[l] = i
                t_in[:, :] = 0.0
                unpack_controller(params[i], n_in, n_out, t_in, t_ctx, t_out, t_v, t_b)
                for h in range(N_HIDDEN):
                    for j in range(MAX_ORGANS):
                        w_in[h, j, l] = t_in[h, j]
                    for c in range(N_CONTEXT):
                        w_ctx[h, c, l] = t_ctx[h, c]
                for r in range(4):
                    for h in range(N_HIDDEN):
                        ctrl_v[r, h, l] = t_v[r, h]
                for o in range(n_out):
                    b_out[o, l] = t_b[o]
                    for h in range(N_HIDDEN):
                        w_out[o, h, l] = t_out[o, h]
                inputs[:, l] = 0.0
                ctx[:, l] = 0.0
                rhs[:, l] = 0.0
                phase[:, l] = 0.0
                command[:, l] = 0.0
                patterns[:, l] = 0
                for j in range(n_l):
                    for d in range(3):
                        tips[0, j, d, l] = tips0[0, j, d]
                px, py = start[0], start[1]
                pose[0, l], pose[1, l], pose[2, l] = px, py, start[2]
                kl[l] = 0
                moves[l] = 0
                xy[i, 0, 0], xy[i, 0, 1] = px, py
                ix = int(min(max(math.floor(px / tile + tiles_half), 0.0), max_tile))
                iy = int(min(max(math.floor(py / tile + tiles_half), 0.0), max_tile))
                visited[i, ix, iy] = True
            if lane_i[l] >= 0:
                busy += 1
        if busy == 0:
            return
        # sensing, lane by lane
        for l in range(LANES):
            i = lane_i[l]
            if i < 0:
                continue
            k = kl[l]
            px, py = pose[0, l], pose[1, l]
            sin, cos = fast_math.sincos(pose[2, l])
            for s in range(n_s):
                rox, roy, rdx, rdy = rays[s, 0], rays[s, 1], rays[s, 2], rays[s, 3]
                ox = px + cos * rox - sin * roy
                oy = py + sin * rox + cos * roy
                dx = cos * rdx - sin * rdy
                dy = sin * rdx + cos * rdy
                inv_x, inv_y = 1.0 / dx, 1.0 / dy
                best = fmin((math.copysign(half, dx) - ox) * inv_x, (math.copysign(half, dy) - oy) * inv_y)
                best = ray_hit(best, ox, oy, dx, dy, inv_x, inv_y, s, obs, ray_below, grid_start, grid_obs, use_grid,
                               tiles, tile, half)
                if best <= SENSOR_RANGE:
                    if counter_stream:
                        nz = counter_noise(states[i], k * MAX_ORGANS + s, quantiles, noise_sd)
                    else:
                        nz = noises[i, k, s]
                    inputs[s, l] = clip(best + nz, 0.0, SENSOR_RANGE)
                else:
                    inputs[s, l] = 0.0
        # the Elman network, every lane (a context unit needs only its own hidden unit and old value)
        for h in range(N_HIDDEN):
            _put(hidden, h, _hidden(w_in, h, inputs, ctrl_v, w_ctx, ctx, 0), _hidden(w_in, h, inputs, ctrl_v, w_ctx, ctx, 1),
                 _hidden(w_in, h, inputs, ctrl_v, w_ctx, ctx, 2), _hidden(w_in, h, inputs, ctrl_v, w_ctx, ctx, 3))
        for o in range(n_out):
            _put(out, o, _output(w_out, o, hidden, b_out, 0), _output(w_out, o, hidden, b_out, 1),
                 _output(w_out, o, hidden, b_out, 2), _output(w_out, o, hidden, b_out, 3))
        for c in range(N_CONTEXT):
            _put(ctx, c, _context(ctrl_v, hidden, ctx, c, 0), _context(ctrl_v, hidden, ctx, c, 1),
                 _context(ctrl_v, hidden, ctx, c, 2), _context(ctrl_v, hidden, ctx, c, 3))
        for o in range(n_w):
            _put(rhs, o, out[o, 0] * WHEEL_GAIN, out[o, 1] * WHEEL_GAIN, out[o, 2] * WHEEL_GAIN, out[o, 3] * WHEEL_GAIN)
        # legs, every lane: targets and servo per joint, then the tips and stance pattern per substep
        if legged:
            for j in range(n_j):
                if leg_ref:
                    a00, a01, a02, q0 = _joint_ref(out, phase, command, n_w, j, 0, kl, period, servo_step)
                    a10, a11, a12, q1 = _joint_ref(out, phase, command, n_w, j, 1, kl, period, servo_step)
                    a20, a21, a22, q2 = _joint_ref(out, phase, command, n_w, j, 2, kl, period, servo_step)
                    a30, a31, a32, q3 = _joint_ref(out, phase, command, n_w, j, 3, kl, period, servo_step)
                else:
                    a00, a01, a02, q0 = _joint(out, phase, command, n_w, j, 0, phase_rate, servo_step)
                    a10, a11, a12, q1 = _joint(out, phase, command, n_w, j, 1, phase_rate, servo_step)
                    a20, a21, a22, q2 = _joint(out, phase, command, n_w, j, 2, phase_rate, servo_step)
                    a30, a31, a32, q3 = _joint(out, phase, command, n_w, j, 3, phase_rate, servo_step)
                _put3(cmds, 0, j, a00, a10, a20, a30)
                _put3(cmds, 1, j, a01, a11, a21, a31)
                _put3(cmds, 2, j, a02, a12, a22, a32)
                _put(command, j, a02, a12, a22, a32)
                if leg_ref:
                    _put(phase, j, q0, q1, q2, q3)
                else:
                    _put(phase, j, mod(q0, _TWO_PI), mod(q1, _TWO_PI), mod(q2, _TWO_PI), mod(q3, _TWO_PI))
            for s in range(LEG_SUBSTEPS):
                pat0, pat1, pat2, pat3 = 0, 0, 0, 0
                for j in range(n_l):
                    x0, y0, z0 = _tip(cmds, s, legs, j, 0)
                    x1, y1, z1 = _tip(cmds, s, legs, j, 1)
                    x2, y2, z2 = _tip(cmds, s, legs, j, 2)
                    x3, y3, z3 = _tip(cmds, s, legs, j, 3)
                    _put4(tips, s + 1, j, 0, x0, x1, x2, x3)
                    _put4(tips, s + 1, j, 1, y0, y1, y2, y3)
                    _put4(tips, s + 1, j, 2, z0, z1, z2, z3)
                    pat0 += _touch(z0, legs, j)
                    pat1 += _touch(z1, legs, j)
                    pat2 += _touch(z2, legs, j)
                    pat3 += _touch(z3, legs, j)
                _put(patterns, s, pat0, pat1, pat2, pat3)
        # motion, every lane: the twist per model step, advance
        for d in range(3):
            _put(nps, d, pose[d, 0], pose[d, 1], pose[d, 2], pose[d, 3])
        for s in range(n_sub):
            if legged:
                for j in range(n_l):
                    for d in range(2):
                        _put(rhs, MAX_ORGANS + 2 * j + d, (tips[s, j, d, 0] - tips[s + 1, j, d, 0]) * inv_dt_leg,
                             (tips[s, j, d, 1] - tips[s + 1, j, d, 1]) * inv_dt_leg,
                             (tips[s, j, d, 2] - tips[s + 1, j, d, 2]) * inv_dt_leg,
                             (tips[s, j, d, 3] - tips[s + 1, j, d, 3]) * inv_dt_leg)
            g0 = 3 * patterns[s, 0] if legged else 0
            g1 = 3 * patterns[s, 1] if legged else 0
            g2 = 3 * patterns[s, 2] if legged else 0
            g3 = 3 * patterns[s, 3] if legged else 0
            x0, y0, t0 = _moved(g_rows, g0, rhs, nps, 0, dt)
            x1, y1, t1 = _moved(g_rows, g1, rhs, nps, 1, dt)
            x2, y2, t2 = _moved(g_rows, g2, rhs, nps, 2, dt)
            x3, y3, t3 = _moved(g_rows, g3, rhs, nps, 3, dt)
            _put(nps, 0, x0, x1, x2, x3)
            _put(nps, 1, y0, y1, y2, y3)
            _put(nps, 2, wrap_yaw(t0), wrap_yaw(t1), wrap_yaw(t2), wrap_yaw(t3))
        if legged:
            for j in range(n_l):
                for d in range(3):
                    _put4(tips, 0, j, d, tips[LEG_SUBSTEPS, j, d, 0], tips[LEG_SUBSTEPS, j, d, 1],
                          tips[LEG_SUBSTEPS, j, d, 2], tips[LEG_SUBSTEPS, j, d, 3])
        # move (free, else slide, else stay), record, tiles, the not-moved rule: lane by lane
        for l in range(LANES):
            i = lane_i[l]
            if i < 0:
                continue
            px, py, pa = pose[0, l], pose[1, l], pose[2, l]
            nx, ny, na = nps[0, l], nps[1, l], nps[2, l]
            n_near = near_obstacles(min(px, nx) - radius, max(px, nx) + radius,
                                    min(py, ny) - radius, max(py, ny) + radius,
                                    grid_start, grid_obs, use_grid, tiles, tile, mark, stamp, near)
            stamp += 1
            if collides(nx, ny, na, body_f, obs, near, n_near, half):
                for m in range(5):
                    cx = nx if (m == 0 or m == 2) else px
                    cy = ny if (m == 1 or m == 3) else py
                    ca = na if (m == 0 or m == 1 or m == 4) else pa
                    if not collides_exact(cx, cy, ca, body_f, obs, near, n_near, half):
                        px, py, pa = cx, cy, ca
                        break
            else:
                px, py, pa = nx, ny, na
            pose[0, l], pose[1, l], pose[2, l] = px, py, pa
            k = kl[l]
            xy[i, k + 1, 0], xy[i, k + 1, 1] = px, py
            ix = int(min(max(math.floor(px / tile + tiles_half), 0.0), max_tile))
            iy = int(min(max(math.floor(py / tile + tiles_half), 0.0), max_tile))
            visited[i, ix, iy] = True
            if abs(xy[i, k + 1, 0] - xy[i, k, 0]) > move_thr or abs(xy[i, k + 1, 1] - xy[i, k, 1]) > move_thr:
                moves[l] += 1
            kl[l] = k + 1
            if k + 1 == n_still and not moves[l] > still_moves:
                n_rec[i], dropped[i], lane_i[l] = k + 2, True, -1
            elif k + 1 == n_ctrl:
                n_rec[i], dropped[i], lane_i[l] = n_ctrl + 1, False, -1


@njit(cache=True)
def lane_scratch(n_out, n_l, n_obs):
    """The arrays :func:`_lanes` works in, for a body with ``n_out`` outputs and ``n_l`` legs in an arena
    of ``n_obs`` obstacles (lanes last; zeros, so a lane never given a member computes finite values)."""
    n_j, n_lg, w = max(2 * n_l, 1), max(n_l, 1), LANES
    return (np.zeros((N_HIDDEN, MAX_ORGANS)), np.zeros((N_HIDDEN, N_CONTEXT)), np.zeros((n_out, N_HIDDEN)),
            np.zeros((4, N_HIDDEN)), np.zeros(n_out),
            np.zeros((N_HIDDEN, MAX_ORGANS, w)), np.zeros((N_HIDDEN, N_CONTEXT, w)), np.zeros((n_out, N_HIDDEN, w)),
            np.zeros((4, N_HIDDEN, w)), np.zeros((n_out, w)),
            np.zeros((MAX_ORGANS, w)), np.zeros((N_HIDDEN, w)), np.zeros((N_CONTEXT, w)),
            np.zeros((n_out, w)), np.zeros((N_SLOTS, w)), np.zeros((n_j, w)), np.zeros((n_j, w)),
            np.zeros((LEG_SUBSTEPS, n_j, w)), np.zeros((LEG_SUBSTEPS + 1, n_lg, 3, w)), np.zeros((1, n_lg, 3)),
            np.zeros((LEG_SUBSTEPS, w), dtype=np.int64), np.zeros((3, w)), np.zeros((3, w)),
            np.empty(n_obs, dtype=np.int64), np.full(n_obs, -1, dtype=np.int64),
            np.full(w, -1, dtype=np.int64), np.zeros(w, dtype=np.int64), np.zeros(w, dtype=np.int64))


@njit(cache=True, error_model="numpy")
def _run_lanes(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid,
              ray_below, body_f, rays, legs, gains, params, n_in, states, noises, quantiles, start, query,
              xy, visited, n_rec, dropped, n_visited, traj):
    """``kinematic_jit._run_body`` with the ``"fast"`` arithmetic, the members in lanes (the same
    arguments but ``fast``, the same results bit for bit; ``n_ctrl >= 1``)."""
    scratch = lane_scratch(n_w + 2 * n_l, n_l, obs.shape[0])
    if n_l > 0:  # the rest pose's tips (every member starts from zero commands), as _run_member has them
        leg_tips(np.zeros((1, 2 * n_l)), 0, legs, n_l, scratch[19], 0, True)
    _lanes(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid, ray_below,
           body_f, rays, legs, gains, params, n_in, states, noises, quantiles, start, xy, visited, n_rec, dropped, scratch)
    for i in range(params.shape[0]):
        count = 0
        for a in range(tiles):
            for b in range(tiles):
                count += visited[i, a, b]
        n_visited[i] = count
        resample(xy[i], n_rec[i], consts[C_PERIOD], query, traj[i])


def run_lanes(*args) -> None:
    """``kinematic_jit._run_body``'s arguments but ``fast`` (``n_ctrl >= 1``): the same results, bit for
    bit, the members in lanes. Compiled with LLVM's SLP vectorizer on (numba leaves it off; it is what packs
    the four lanes' like operations into vector instructions, and it keeps IEEE semantics: no
    reassociation), set only while this kernel compiles (or is loaded from numba's cache)."""
    slp = config.SLP_VECTORIZE
    config.SLP_VECTORIZE = 1
    try:
        _run_lanes(*args)
    finally:
        config.SLP_VECTORIZE = slp
