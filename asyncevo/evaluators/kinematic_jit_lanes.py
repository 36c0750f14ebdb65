"""The ``"fast"`` kinematic kernel with ``LANES`` members of one body side by side (structure of arrays).

:func:`run_lanes` is :func:`asyncevo.evaluators.kinematic_jit._run_body` for the ``"fast"`` arithmetic:
every per-member value of ``_run_member`` is a row of ``LANES`` values here (the lane the last index of
every scratch array). Each part of a step is spelled out for lanes 0..3 (:mod:`kinematic_jit_lane_steps`:
a lane's loads and arithmetic; then the four results stored at once), so LLVM's SLP vectorizer, which
:func:`run_lanes` turns on while this kernel compiles, packs the four like trees into AVX2 instructions
(a loop over the lanes that stores as it goes cannot be packed: the compiler cannot tell the arrays
apart). Vectorized (``vfmadd...pd``/``vdivpd`` on ``ymm`` in the assembly): the network's dot products
and tanh, the servo and the leg tips, the twist's advance with its sin/cos, the rays' setup and slab
tests when every obstacle is tested, the oscillators' sines (their targets stored before the servo reads
them: one tree from the sines' inputs to the servo's stores was too deep for the vectorizer); partly: the
phases' and headings' ``mod``;
not: the twist's gain rows (a lane's own stance pattern), the sensor noise, the tile walk, the collision
test and slide rule, tiles and the not-moved rule, which run lane by lane. When a lane's member ends
(the not-moved rule drops most members early), the lane takes the group's next member at that member's
step 0, so the lanes stay busy.

Every lane does the IEEE operations ``_run_member`` does for its member, in the same order (the fma
intrinsic, the same selects; SLP does not reassociate, and there is no fast-math): a member's result is
bit for bit the one it gets alone (tests/test_evaluators_kinematic_jit_lanes.py), whatever the group
and the lane. Measured (20 random bodies x 20 members, 60 s each, cpu us/eval, median over the bodies,
load ~5 on 2 cores): 180 in lanes, 369 scalar; with the not-moved stop (most members stop at 10 s):
119 and 217. Compiling it takes ~70 s (load ~1; the scalar kernel ~25 s then, ~90 s since kinematic_jit_units) in a process with an empty numba
cache, once: later processes load it (0.3 s). Its helpers inlined by LLVM instead of numba compile in
44 s but run at 160 us/eval instead of 119.

Careful: numba's cache tracks a compiled function's own file only; after editing the helpers this
kernel inlines (kinematic_jit_lane_steps, kinematic_jit_steps, kinematic_jit_fast, kinematic_jit_math,
kinematic_grid) delete ``asyncevo/evaluators/__pycache__/*.nb*``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asyncevo.body.geometry import MAX_ORGANS, SENSOR_RANGE
from asyncevo.control.elman import N_CONTEXT, N_HIDDEN
from asyncevo.evaluators import kinematic_jit_fast as fast_math
from asyncevo.evaluators.kinematic_batch import N_SLOTS
from asyncevo.evaluators.kinematic_grid import B_R, every_obstacle, move_pose_sc, near_obstacles, ray_hit, slab
from asyncevo.evaluators.kinematic_jit_lane_steps import (
    context_value, hidden_value, joint, joint_ref, mod4, moved, output_value, put, put3, put4, ray_start, target, tip,
    touch,
)
from asyncevo.evaluators.kinematic_jit_math import clip, counter_noise, sincos32_sel, unpack_controller
from asyncevo.evaluators.kinematic_jit_units import slp_call
from asyncevo.evaluators.kinematic_jit_steps import (
    C_DT_LEG, C_HALF, C_LEG_REF, C_MOVE, C_NOISE_SD, C_PERIOD, C_PHASE_RATE, C_SERVO_STEP, C_TILE, C_TILES_HALF,
    LEG_SUBSTEPS, WHEEL_GAIN, close_members, leg_tips,
)

LANES = 4  # members side by side: four float64 lanes fill one AVX2 register (the kernel spells out four)
_TWO_PI = 2 * math.pi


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
     command, cmds, tips, tips0, patterns, pose, nps, sc, near, mark, lane_i, kl, moves, targets, sc32) = scratch
    counter_stream = noises.shape[1] == 0
    radius = body_f[B_R]
    n_j = 2 * n_l
    legged = n_l > 0
    g_rows = gains.reshape((gains.shape[0] * 3, N_SLOTS))
    max_tile = tiles - 1
    n_sub = LEG_SUBSTEPS if legged else 1
    dt = dt_leg if legged else period
    mark[:] = -1
    n_near = every_obstacle(near)  # near_obstacles' list without a grid, the same at every step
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
        # sensing: the rays' distances (with few obstacles, every one tested, the rays of every lane at
        # once; else lane by lane: the tile walk branches), then the readings lane by lane
        s0, c0 = fast_math.sincos(pose[2, 0])
        s1, c1 = fast_math.sincos(pose[2, 1])
        s2, c2 = fast_math.sincos(pose[2, 2])
        s3, c3 = fast_math.sincos(pose[2, 3])
        put(sc, 0, s0, s1, s2, s3)
        put(sc, 1, c0, c1, c2, c3)
        if not use_grid:
            for s in range(n_s):
                ox0, oy0, _, _, ix0, iy0, b0 = ray_start(pose, sc, rays, s, half, 0)
                ox1, oy1, _, _, ix1, iy1, b1 = ray_start(pose, sc, rays, s, half, 1)
                ox2, oy2, _, _, ix2, iy2, b2 = ray_start(pose, sc, rays, s, half, 2)
                ox3, oy3, _, _, ix3, iy3, b3 = ray_start(pose, sc, rays, s, half, 3)
                for o in range(obs.shape[0]):
                    if ray_below[o, s]:
                        b0 = slab(b0, o, ox0, oy0, ix0, iy0, obs)
                        b1 = slab(b1, o, ox1, oy1, ix1, iy1, obs)
                        b2 = slab(b2, o, ox2, oy2, ix2, iy2, obs)
                        b3 = slab(b3, o, ox3, oy3, ix3, iy3, obs)
                put(inputs, s, b0, b1, b2, b3)  # the distances, read below
        else:
            for l in range(LANES):
                if lane_i[l] < 0:
                    continue
                for s in range(n_s):
                    ox, oy, dx, dy, inv_x, inv_y, best = ray_start(pose, sc, rays, s, half, l)
                    inputs[s, l] = ray_hit(best, ox, oy, dx, dy, inv_x, inv_y, s, obs, ray_below, grid_start, grid_obs,
                                           use_grid, tiles, tile, half)
        for l in range(LANES):
            i = lane_i[l]
            if i < 0:
                continue
            k = kl[l]
            for s in range(n_s):
                best = inputs[s, l]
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
            put(hidden, h, hidden_value(w_in, h, inputs, ctrl_v, w_ctx, ctx, 0), hidden_value(w_in, h, inputs, ctrl_v, w_ctx, ctx, 1),
                 hidden_value(w_in, h, inputs, ctrl_v, w_ctx, ctx, 2), hidden_value(w_in, h, inputs, ctrl_v, w_ctx, ctx, 3))
        for o in range(n_out):
            put(out, o, output_value(w_out, o, hidden, b_out, 0), output_value(w_out, o, hidden, b_out, 1),
                 output_value(w_out, o, hidden, b_out, 2), output_value(w_out, o, hidden, b_out, 3))
        for c in range(N_CONTEXT):
            put(ctx, c, context_value(ctrl_v, hidden, ctx, c, 0), context_value(ctrl_v, hidden, ctx, c, 1),
                 context_value(ctrl_v, hidden, ctx, c, 2), context_value(ctrl_v, hidden, ctx, c, 3))
        for o in range(n_w):
            put(rhs, o, out[o, 0] * WHEEL_GAIN, out[o, 1] * WHEEL_GAIN, out[o, 2] * WHEEL_GAIN, out[o, 3] * WHEEL_GAIN)
        # legs, every lane: targets and servo per joint, then the tips and stance pattern per substep
        if legged:
            for j in range(n_j):
                if leg_ref:
                    a00, a01, a02, q0 = joint_ref(out, phase, command, n_w, j, 0, kl, period, servo_step)
                    a10, a11, a12, q1 = joint_ref(out, phase, command, n_w, j, 1, kl, period, servo_step)
                    a20, a21, a22, q2 = joint_ref(out, phase, command, n_w, j, 2, kl, period, servo_step)
                    a30, a31, a32, q3 = joint_ref(out, phase, command, n_w, j, 3, kl, period, servo_step)
                else:
                    for m in range(LEG_SUBSTEPS):
                        f = m + 1.0
                        put(targets, m, target(out, phase, n_w, j, 0, phase_rate, f), target(out, phase, n_w, j, 1, phase_rate, f),
                            target(out, phase, n_w, j, 2, phase_rate, f), target(out, phase, n_w, j, 3, phase_rate, f))
                    a00, a01, a02, q0 = joint(targets, out, phase, command, n_w, j, 0, phase_rate, servo_step)
                    a10, a11, a12, q1 = joint(targets, out, phase, command, n_w, j, 1, phase_rate, servo_step)
                    a20, a21, a22, q2 = joint(targets, out, phase, command, n_w, j, 2, phase_rate, servo_step)
                    a30, a31, a32, q3 = joint(targets, out, phase, command, n_w, j, 3, phase_rate, servo_step)
                put3(cmds, 0, j, a00, a10, a20, a30)
                put3(cmds, 1, j, a01, a11, a21, a31)
                put3(cmds, 2, j, a02, a12, a22, a32)
                put(command, j, a02, a12, a22, a32)
                if leg_ref:
                    put(phase, j, q0, q1, q2, q3)
                else:
                    q0, q1, q2, q3 = mod4(q0, q1, q2, q3, _TWO_PI)
                    put(phase, j, q0, q1, q2, q3)
            for s in range(LEG_SUBSTEPS):
                pat0, pat1, pat2, pat3 = 0, 0, 0, 0
                for j in range(n_l):
                    x0, y0, z0 = tip(cmds, s, legs, j, 0)
                    x1, y1, z1 = tip(cmds, s, legs, j, 1)
                    x2, y2, z2 = tip(cmds, s, legs, j, 2)
                    x3, y3, z3 = tip(cmds, s, legs, j, 3)
                    put4(tips, s + 1, j, 0, x0, x1, x2, x3)
                    put4(tips, s + 1, j, 1, y0, y1, y2, y3)
                    put4(tips, s + 1, j, 2, z0, z1, z2, z3)
                    pat0 += touch(z0, legs, j)
                    pat1 += touch(z1, legs, j)
                    pat2 += touch(z2, legs, j)
                    pat3 += touch(z3, legs, j)
                put(patterns, s, pat0, pat1, pat2, pat3)
        # motion, every lane: the twist per model step, advance
        for d in range(3):
            put(nps, d, pose[d, 0], pose[d, 1], pose[d, 2], pose[d, 3])
        for s in range(n_sub):
            if legged:
                for j in range(n_l):
                    for d in range(2):
                        put(rhs, MAX_ORGANS + 2 * j + d, (tips[s, j, d, 0] - tips[s + 1, j, d, 0]) * inv_dt_leg,
                             (tips[s, j, d, 1] - tips[s + 1, j, d, 1]) * inv_dt_leg,
                             (tips[s, j, d, 2] - tips[s + 1, j, d, 2]) * inv_dt_leg,
                             (tips[s, j, d, 3] - tips[s + 1, j, d, 3]) * inv_dt_leg)
            g0 = 3 * patterns[s, 0] if legged else 0
            g1 = 3 * patterns[s, 1] if legged else 0
            g2 = 3 * patterns[s, 2] if legged else 0
            g3 = 3 * patterns[s, 3] if legged else 0
            x0, y0, t0 = moved(g_rows, g0, rhs, nps, 0, dt)
            x1, y1, t1 = moved(g_rows, g1, rhs, nps, 1, dt)
            x2, y2, t2 = moved(g_rows, g2, rhs, nps, 2, dt)
            x3, y3, t3 = moved(g_rows, g3, rhs, nps, 3, dt)
            put(nps, 0, x0, x1, x2, x3)
            put(nps, 1, y0, y1, y2, y3)
            t0, t1, t2, t3 = mod4(t0, t1, t2, t3, _TWO_PI)  # kinematic_jit_steps.wrap_yaw's mod, then its - pi
            put(nps, 2, t0 - math.pi, t1 - math.pi, t2 - math.pi, t3 - math.pi)
        if legged:
            for j in range(n_l):
                for d in range(3):
                    put4(tips, 0, j, d, tips[LEG_SUBSTEPS, j, d, 0], tips[LEG_SUBSTEPS, j, d, 1],
                          tips[LEG_SUBSTEPS, j, d, 2], tips[LEG_SUBSTEPS, j, d, 3])
        # move (free, else slide, else stay), record, tiles, the not-moved rule: lane by lane, the new
        # headings' float32 sine and cosine (move_pose's, needed once a pose is close) first, every lane at once
        s0, c0 = sincos32_sel(nps[2, 0])
        s1, c1 = sincos32_sel(nps[2, 1])
        s2, c2 = sincos32_sel(nps[2, 2])
        s3, c3 = sincos32_sel(nps[2, 3])
        put(sc32, 0, s0, s1, s2, s3)
        put(sc32, 1, c0, c1, c2, c3)
        for l in range(LANES):
            i = lane_i[l]
            if i < 0:
                continue
            px, py, pa = pose[0, l], pose[1, l], pose[2, l]
            nx, ny, na = nps[0, l], nps[1, l], nps[2, l]
            if use_grid:  # else near lists every obstacle (filled before the loop)
                n_near = near_obstacles(min(px, nx) - radius, max(px, nx) + radius,
                                        min(py, ny) - radius, max(py, ny) + radius,
                                        grid_start, grid_obs, use_grid, tiles, tile, mark, stamp, near)
                stamp += 1
            px, py, pa = move_pose_sc(px, py, pa, nx, ny, na, sc32[0, l], sc32[1, l], body_f, obs, near, n_near, half)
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
            np.zeros((LEG_SUBSTEPS, w), dtype=np.int64), np.zeros((3, w)), np.zeros((3, w)), np.zeros((2, w)),
            np.empty(n_obs, dtype=np.int64), np.full(n_obs, -1, dtype=np.int64),
            np.full(w, -1, dtype=np.int64), np.zeros(w, dtype=np.int64), np.zeros(w, dtype=np.int64),
            np.zeros((LEG_SUBSTEPS, w)), np.zeros((2, w)))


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
    close_members(xy, visited, n_rec, consts[C_PERIOD], query, n_visited, traj)


def run_lanes(*args) -> None:
    """``kinematic_jit._run_body``'s arguments but ``fast`` (``n_ctrl >= 1``): the same results, bit for
    bit, the members in lanes; compiled with the SLP vectorizer on (:func:`kinematic_jit_units.slp_call`),
    which packs the four lanes' like operations into vector instructions."""
    slp_call(_run_lanes, args)
