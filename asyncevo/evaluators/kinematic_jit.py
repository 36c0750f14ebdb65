"""A compiled (numba) kernel of the kinematic evaluator: :func:`simulate_jit` is
:func:`asyncevo.evaluators.kinematic.simulate` with the per-step loop compiled, one member at a time.

Same model, same arithmetic. The per-body precomputation (``build_body``: rest pose, gains, rays,
footprint, legs), the start pose, the controller weights (``unpack``), the sensor noise and the final
resampling stay in Python/numpy, done exactly as ``kinematic.simulate`` does them; only the control
loop runs compiled. To give the *same bits* as the numpy code, the kernel computes what numpy computes, not just the
formulas: the scalar arithmetic is :mod:`asyncevo.evaluators.kinematic_jit_math`.

A member's result depends only on its request: the compiled loop runs each member alone, with scalar
code, so a batch is just a loop over its members (bit for bit the same as each member run alone).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asyncevo.body.geometry import LEG_MAX_ANGLE, MAX_ORGANS, SENSOR_RANGE, WHEEL_MAX_SPEED
from asyncevo.body.plan import BodyPlan
from asyncevo.control.elman import N_CONTEXT, N_HIDDEN, unpack
from asyncevo.evaluators.kinematic_batch import N_SLOTS
from asyncevo.evaluators.kinematic_jit_math import act, clip, dot6, dot8, dot16, fmax, fmin, mod, resample, sincos32
from asyncevo.evaluators.kinematic_model import ELL, TOL, KinematicBody, build_body
from asyncevo.evaluators.protocol import N_TRAJECTORY_POINTS, EvalResult, TaskSettings
from asyncevo.task.arena import START_CLEARANCE, Arena, start_offsets, load_arena
from asyncevo.task.robot_io import (
    LEG_BASE_FREQUENCY,
    LEG_HALF,
    LEG_MAX_VELOCITY,
    LEG_REFERENCE_GAIN,
    LEG_SEG1,
    LEG_SEG2,
    WHEEL_RADIUS,
    footprint,
    sensor_noise,
)

LEG_SUBSTEPS = 3  # model steps per control period for legged bodies: kinematic.LEG_SUBSTEPS (not imported,
# so that kinematic.py can import this module)
assert N_HIDDEN == 6 and N_CONTEXT == 6 and MAX_ORGANS == 8 and N_SLOTS == 16  # the unrolled dot products

# --------------------------------------------------------------------------------------------------
# the model, one member

# scalar parameters, in this order, of ``consts``
_C_HALF, _C_TILE, _C_TILES_HALF, _C_PERIOD, _C_DT_LEG, _C_MOVE, _C_PHASE_RATE, _C_SERVO_STEP, _C_LEG_REF = range(9)
_N_CONSTS = 9
# ``body_f``: footprint rectangle centre, half sizes and radius
_B_CX, _B_CY, _B_HX, _B_HY, _B_R = range(5)
_TWO_PI = 2 * math.pi
_WHEEL_GAIN = WHEEL_MAX_SPEED * WHEEL_RADIUS
_TOUCH = TOL  # a stance leg: tip z - LEG_HALF <= ground + TOL


@njit(cache=True)
def _collides_exact(x, y, yaw, body_f, obs, half):
    """``kinematic.collides_exact`` for one pose."""
    sin, cos = sincos32(yaw)
    ac, as_ = abs(cos), abs(sin)
    c0x, c0y, hx, hy = body_f[_B_CX], body_f[_B_CY], body_f[_B_HX], body_f[_B_HY]
    cx = x + cos * c0x - sin * c0y
    cy = y + sin * c0x + cos * c0y
    ex, ey = ac * hx + as_ * hy, as_ * hx + ac * hy
    if abs(cx) + ex > half or abs(cy) + ey > half:
        return True
    for o in range(obs.shape[0]):
        ocx, ocy, ohx, ohy = obs[o, 4], obs[o, 5], obs[o, 6], obs[o, 7]
        dx, dy = ocx - cx, ocy - cy
        if (abs(dx) < ex + ohx and abs(dy) < ey + ohy
                and abs(cos * dx + sin * dy) < hx + ac * ohx + as_ * ohy
                and abs(cos * dy - sin * dx) < hy + as_ * ohx + ac * ohy):
            return True
    return False


@njit(cache=True)
def _collides(x, y, yaw, body_f, obs, half):
    """``kinematic.collides`` for one pose: the radius pre-check, then the exact test."""
    r = body_f[_B_R]
    near = abs(x) > half - r or abs(y) > half - r
    if not near:
        for o in range(obs.shape[0]):
            if abs(x - obs[o, 4]) < obs[o, 6] + r and abs(y - obs[o, 5]) < obs[o, 7] + r:
                near = True
                break
    return near and _collides_exact(x, y, yaw, body_f, obs, half)


@njit(cache=True)
def _advance(pose, vx, vy, w, dt):
    """``kinematic_model.advance`` in place on ``pose`` (3,)."""
    th = w * dt
    t2 = th * th
    s = dt * (1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)))
    c = dt * th * (0.5 - t2 / 24.0 * (1.0 - t2 / 30.0))
    dx = s * vx - c * vy
    dy = c * vx + s * vy
    sin, cos = sincos32(pose[2])
    pose[0] = pose[0] + cos * dx - sin * dy
    pose[1] = pose[1] + sin * dx + cos * dy
    pose[2] = mod(pose[2] + th + math.pi, _TWO_PI) - math.pi


@njit(cache=True)
def _leg_tips(cmd, legs, n_l, tips):
    """``kinematic.leg_tips`` for one set of joint commands ``cmd`` (2L,) into ``tips`` (L, 3)."""
    for j in range(n_l):
        sy, cy = sincos32(cmd[2 * j])
        sp, cp = sincos32(cmd[2 * j + 1])
        reach = LEG_SEG1 + LEG_SEG2 * cp
        down = LEG_SEG2 * sp
        for d in range(3):
            tips[j, d] = legs[j, d] + reach * (cy * legs[j, 3 + d] + sy * legs[j, 6 + d]) - down * legs[j, 9 + d]


@njit(cache=True, error_model="numpy")
def _run_member(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l,
                obs, ray_below, body_f, rays, legs, gains,
                w_in, w_ctx, w_out, ctrl_v, b_out, noise, start, xy, visited):
    """One member's whole evaluation (``kinematic.simulate`` for a batch of one). Fills ``xy``
    (n_ctrl + 1, 2) and ``visited`` (tiles, tiles); returns (recorded positions, dropped).

    One function on purpose (the house's one exception to "no function over 80 lines", listed in
    tests/test_architecture.py): split into per-step njit functions (sense, network, legs, drive,
    move; inlined or not) the kernel took 543-687 us per evaluation instead of 452-509 (quiet 2-core
    machine, min of 9 batches of 150 bodies, interleaved runs), because every call passes a dozen
    arrays. Its steps are marked by comments in the order of ``kinematic.simulate``."""
    half, tile, tiles_half = consts[_C_HALF], consts[_C_TILE], consts[_C_TILES_HALF]
    period, dt_leg, move_thr = consts[_C_PERIOD], consts[_C_DT_LEG], consts[_C_MOVE]
    phase_rate, servo_step, leg_ref = consts[_C_PHASE_RATE], consts[_C_SERVO_STEP], consts[_C_LEG_REF] != 0.0
    n_s = rays.shape[0]
    n_out = w_out.shape[0]
    n_j = 2 * n_l
    legged = n_l > 0
    pose = start.copy()
    new = np.empty(3)
    cand = np.empty(3)
    inputs = np.zeros(MAX_ORGANS)
    hidden = np.empty(N_HIDDEN)
    ctx = np.zeros(N_CONTEXT)
    ctx_new = np.empty(N_CONTEXT)
    out = np.empty(n_out)
    rhs = np.zeros(N_SLOTS)
    phase = np.zeros(max(n_j, 1))
    command = np.zeros(max(n_j, 1))
    targets = np.empty((LEG_SUBSTEPS, max(n_j, 1)))
    cmds = np.empty((LEG_SUBSTEPS, max(n_j, 1)))
    tips = np.empty((LEG_SUBSTEPS + 1, max(n_l, 1), 3))
    patterns = np.zeros(LEG_SUBSTEPS, dtype=np.int64)
    max_tile = tiles - 1
    if legged:
        _leg_tips(command, legs, n_l, tips[0])

    xy[0, 0], xy[0, 1] = pose[0], pose[1]
    ix = int(min(max(math.floor(pose[0] / tile + tiles_half), 0.0), max_tile))
    iy = int(min(max(math.floor(pose[1] / tile + tiles_half), 0.0), max_tile))
    visited[ix, iy] = True
    moves = 0
    for k in range(n_ctrl):
        # sensing (kinematic.ray_distances, robot_io.sensor_reading)
        sin, cos = sincos32(pose[2])
        for s in range(n_s):
            rox, roy, rdx, rdy = rays[s, 0], rays[s, 1], rays[s, 2], rays[s, 3]
            ox = pose[0] + cos * rox - sin * roy
            oy = pose[1] + sin * rox + cos * roy
            dx = cos * rdx - sin * rdy
            dy = sin * rdx + cos * rdy
            inv_x, inv_y = 1.0 / dx, 1.0 / dy
            best = fmin((math.copysign(half, dx) - ox) * inv_x, (math.copysign(half, dy) - oy) * inv_y)
            for o in range(obs.shape[0]):
                t1, t2 = (obs[o, 0] - ox) * inv_x, (obs[o, 1] - ox) * inv_x
                t3, t4 = (obs[o, 2] - oy) * inv_y, (obs[o, 3] - oy) * inv_y
                t_in = fmax(fmin(t1, t2), fmin(t3, t4))
                t_out = fmin(fmax(t1, t2), fmax(t3, t4))
                if t_out >= t_in and t_in >= 0.0 and ray_below[o, s]:
                    best = fmin(best, t_in)
            if best <= SENSOR_RANGE:
                inputs[s] = clip(best + noise[k, s], 0.0, SENSOR_RANGE)
            else:
                inputs[s] = 0.0
        # the Elman network (elman.ElmanBatch.step)
        for h in range(N_HIDDEN):
            hidden[h] = act(dot8(w_in[h], inputs) + ctrl_v[0, h] + dot6(w_ctx[h], ctx))
        for o in range(n_out):
            out[o] = act(dot6(w_out[o], hidden) + b_out[o])
        for c in range(N_CONTEXT):
            ctx_new[c] = act(ctrl_v[1, c] * hidden[c] + ctrl_v[2, c] * ctx[c] + ctrl_v[3, c])
        ctx[:] = ctx_new
        for i in range(n_w):
            rhs[i] = out[i] * _WHEEL_GAIN
        # legs (robot_io.leg_commands, kinematic.leg_tips)
        if legged:
            for j in range(n_j):
                if leg_ref:  # robot_io.reference_leg_target: phase[j] holds the target
                    f = LEG_BASE_FREQUENCY * (out[n_w + j] + 1.0)
                    phase[j] = clip(phase[j] + LEG_MAX_ANGLE * f * LEG_REFERENCE_GAIN * sincos32(f * (k * period))[1],
                                    -LEG_MAX_ANGLE, LEG_MAX_ANGLE)
                    for s in range(LEG_SUBSTEPS):
                        targets[s, j] = phase[j]
                else:
                    step = LEG_BASE_FREQUENCY * (out[n_w + j] + 1.0) * phase_rate
                    for s in range(LEG_SUBSTEPS):
                        p = phase[j] + step * (s + 1.0)
                        targets[s, j] = LEG_MAX_ANGLE * sincos32(p)[0]
                        if s == LEG_SUBSTEPS - 1:
                            phase[j] = mod(p, _TWO_PI)
                c = command[j]
                for s in range(LEG_SUBSTEPS):
                    c = c + clip(targets[s, j] - c, -servo_step, servo_step)
                    cmds[s, j] = c
                command[j] = c
            for s in range(LEG_SUBSTEPS):
                _leg_tips(cmds[s], legs, n_l, tips[s + 1])
                pat = 0
                for j in range(n_l):
                    if tips[s + 1, j, 2] - LEG_HALF <= legs[j, 12] + _TOUCH:
                        pat += 1 << j
                patterns[s] = pat
        # motion: the twist per model step, advance, then one collision check
        new[:] = pose
        n_sub = LEG_SUBSTEPS if legged else 1
        dt = dt_leg if legged else period
        for s in range(n_sub):
            if legged:
                for j in range(n_l):
                    rhs[MAX_ORGANS + 2 * j] = -((tips[s + 1, j, 0] - tips[s, j, 0]) / dt_leg)
                    rhs[MAX_ORGANS + 2 * j + 1] = -((tips[s + 1, j, 1] - tips[s, j, 1]) / dt_leg)
            g = gains[patterns[s] if legged else 0]
            vx = dot16(g[0], rhs)
            vy = dot16(g[1], rhs)
            w = dot16(g[2], rhs) / ELL
            _advance(new, vx, vy, w, dt)
        if legged:
            tips[0] = tips[LEG_SUBSTEPS]
        # kinematic.move: the new pose where free, else slide (x+yaw, y+yaw, x, y, yaw), else stay
        if _collides(new[0], new[1], new[2], body_f, obs, half):
            for m in range(5):  # blocked everywhere: the pose stays
                cand[0] = new[0] if (m == 0 or m == 2) else pose[0]
                cand[1] = new[1] if (m == 1 or m == 3) else pose[1]
                cand[2] = new[2] if (m == 0 or m == 1 or m == 4) else pose[2]
                if not _collides_exact(cand[0], cand[1], cand[2], body_f, obs, half):
                    pose[:] = cand
                    break
        else:
            pose[:] = new
        # recording, tiles, the not-moved rule
        xy[k + 1, 0], xy[k + 1, 1] = pose[0], pose[1]
        ix = int(min(max(math.floor(pose[0] / tile + tiles_half), 0.0), max_tile))
        iy = int(min(max(math.floor(pose[1] / tile + tiles_half), 0.0), max_tile))
        visited[ix, iy] = True
        if abs(xy[k + 1, 0] - xy[k, 0]) > move_thr or abs(xy[k + 1, 1] - xy[k, 1]) > move_thr:
            moves += 1
        if k + 1 == n_still and not moves > still_moves:
            return k + 2, True
    return n_ctrl + 1, False


# --------------------------------------------------------------------------------------------------
# Python side: per-body and per-member arrays, results


def _obstacles(arena: Arena) -> np.ndarray:
    """(O, 8): x0, x1, y0, y1, centre x, y, half sizes x, y (as ``kinematic._obstacle_arrays``)."""
    rows = [(o.x[0], o.x[1], o.y[0], o.y[1], o.centre[0], o.centre[1], o.half_extents[0], o.half_extents[1])
            for o in arena.obstacles]
    return np.array(rows, dtype=np.float64).reshape(-1, 8)


def _body_arrays(body: KinematicBody, n_obs: int) -> tuple:
    """The kernel's per-body arrays: footprint (5,), rays (S, 4), sensors below each obstacle (O, S),
    legs (L, 13: face, n, a, u, floor z under the tip), gains (2**L, 3, N_SLOTS) in the padded slots."""
    rc, rh = body.rect_centre, body.rect_half
    body_f = np.array([rc[0], rc[1], rh[0], rh[1], body.radius], dtype=np.float64)
    rays = np.ascontiguousarray(np.concatenate([body.ray_origin, body.ray_dir], axis=1), dtype=np.float64).reshape(-1, 4)
    below = np.array(body.ray_below, dtype=np.bool_).reshape(n_obs, rays.shape[0])
    legs = np.concatenate([body.leg_face, body.leg_n, body.leg_a, body.leg_u, body.leg_ground[:, None]], axis=1)
    legs = np.ascontiguousarray(legs, dtype=np.float64).reshape(-1, 13)
    n_w, n_l = len(body.layout.wheels), body.n_legs
    gains = np.zeros((2 ** n_l, 3, N_SLOTS))
    gains[:, :, :n_w] = body.gains[:, :, :n_w]
    gains[:, :, MAX_ORGANS : MAX_ORGANS + 2 * n_l] = body.gains[:, :, n_w:]
    return body_f, rays, below, legs, gains, n_w, n_l


def _controller_arrays(params: np.ndarray, n_in: int, n_out: int) -> tuple:
    """w_in padded to MAX_ORGANS inputs (6, 8), w_context (6, 6), w_out (n_out, 6), the vectors
    (b_hidden, w_copy, w_self, b_context) as (4, 6), b_out (n_out,) -- as ``padded_controllers``."""
    w = unpack(params, n_in, n_out)
    w_in = np.zeros((N_HIDDEN, MAX_ORGANS))
    w_in[:, :n_in] = w.w_in
    ctrl_v = np.ascontiguousarray(np.stack([w.b_hidden, w.w_copy, w.w_self, w.b_context]))
    return (w_in, np.ascontiguousarray(w.w_context), np.ascontiguousarray(w.w_out).reshape(n_out, N_HIDDEN),
            ctrl_v, np.ascontiguousarray(w.b_out).reshape(n_out))


def start_pose(arena: Arena, fp: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """``arena.start_pose(fp)`` with the candidate offsets tested all at once (the same float
    operations, so the same pose; the Python loop costs ~1 ms for big bodies that need a nudge)."""
    corners = np.array([[fp[0], fp[2]], [fp[0], fp[3]], [fp[1], fp[2]], [fp[1], fp[3]]])
    c, s = math.cos(arena.start_heading), math.sin(arena.start_heading)
    world = corners @ np.array([[c, s], [-s, c]])
    lo, hi = world.min(axis=0), world.max(axis=0)
    all_off = start_offsets()
    m, h = START_CLEARANCE, arena.half
    for off in (all_off[:256], all_off[256:4096], all_off[4096:]):  # nearest first: the few nearest usually do
        x, y = arena.start_xy[0] + off[:, 0], arena.start_xy[1] + off[:, 1]
        lo_x, lo_y, hi_x, hi_y = lo[0] + x, lo[1] + y, hi[0] + x, hi[1] + y
        ok = ~((lo_x - m < -h) | (lo_y - m < -h) | (hi_x + m > h) | (hi_y + m > h))
        for ob in arena.obstacles:
            ok &= ~((lo_x - m < ob.x[1]) & (hi_x + m > ob.x[0]) & (lo_y - m < ob.y[1]) & (hi_y + m > ob.y[0]))
        if ok.any():
            i = int(np.argmax(ok))
            return float(x[i]), float(y[i]), arena.start_heading
    return arena.start_pose(fp)  # nowhere: the arena's own error


def _model(plan: BodyPlan, arena: Arena) -> tuple:
    """Everything the kernel needs of one body in one arena (built once per plan object)."""
    body = build_body(plan, arena)
    start = np.array(start_pose(arena, footprint(plan)), dtype=np.float64)
    return body, start, _body_arrays(body, len(arena.obstacles))


def simulate_jit(plans: list[BodyPlan], params: list[np.ndarray], seeds: list[int], task: TaskSettings,
                 positions: list[np.ndarray] | None = None, models: dict | None = None) -> list[EvalResult]:
    """:func:`asyncevo.evaluators.kinematic.simulate`, compiled: the same results for the members
    ``(plans[i], params[i], seeds[i])``, each computed alone (a result never depends on the batch).

    ``positions``, if given, receives each member's recorded (x, y) positions (metres, at t = 0 and
    after every control step it ran). The body models (``build_body`` and the start pose, ~1.5 ms a
    body: more than the compiled evaluation) are built once per distinct body per call; ``models``, a
    dict the caller owns, keeps them across calls (keyed by the body's voxels and organs and the
    arena, so equal bodies decoded twice share one entry; the caller bounds its size)."""
    arena = load_arena(task.arena)
    obs = _obstacles(arena)
    n_ctrl = int(round(task.duration / task.control_period))
    n_still = int(round(task.stop_if_still_after / task.control_period))
    dt_leg = task.control_period / LEG_SUBSTEPS
    consts = np.zeros(_N_CONSTS)
    consts[_C_HALF], consts[_C_TILE], consts[_C_TILES_HALF] = arena.half, arena.tile_size, arena.tiles / 2
    consts[_C_PERIOD], consts[_C_DT_LEG], consts[_C_MOVE] = task.control_period, dt_leg, task.still_rule()[0]
    consts[_C_PHASE_RATE] = 2.0 * math.pi * dt_leg  # leg_frequency(out) * (2 pi dt)
    consts[_C_SERVO_STEP] = LEG_MAX_VELOCITY * dt_leg
    consts[_C_LEG_REF] = 1.0 if task.leg_rule == "reference" else 0.0
    cache: dict = {} if models is None else models
    query = np.linspace(0.0, task.duration, N_TRAJECTORY_POINTS)  # resample_trajectory's times
    this_call: dict[int, tuple] = {}  # id(plan) -> model, so each plan object is keyed once per call
    results = []
    for plan, p, seed in zip(plans, params, seeds):
        entry = this_call.get(id(plan))
        if entry is None:
            key = (plan.voxels.shape, plan.voxels.tobytes(), plan.organs, arena)  # what the model depends on
            entry = cache.get(key)
            if entry is None:
                entry = cache[key] = _model(plan, arena)
            this_call[id(plan)] = entry
        body, start, (body_f, rays, below, legs, gains, n_w, n_l) = entry
        n_in, n_out = body.layout.n_in, body.layout.n_out
        w_in, w_ctx, w_out, ctrl_v, b_out = _controller_arrays(np.asarray(p, dtype=np.float64), n_in, n_out)
        noise = np.ascontiguousarray(sensor_noise(seed, n_ctrl, n_in, task.sensor_noise)).reshape(n_ctrl, n_in)
        xy = np.empty((n_ctrl + 1, 2))
        visited = np.zeros((arena.tiles, arena.tiles), dtype=np.bool_)
        m, dropped = _run_member(consts, n_ctrl, n_still, task.still_rule()[1], arena.tiles, n_w, n_l,
                                 obs, below, body_f, rays, legs, gains,
                                 w_in, w_ctx, w_out, ctrl_v, b_out, noise, start, xy, visited)
        if positions is not None:
            positions.append(xy[:m].copy())
        results.append(EvalResult(
            fitness=float(visited.sum()) / visited.size,
            descriptor=visited,
            trajectory=resample(xy, m, task.control_period, query, np.empty((N_TRAJECTORY_POINTS, 2))),
            moved=not dropped,
            sim_time=(m - 1) * task.control_period,
            steps=(m - 1) * (LEG_SUBSTEPS if n_l > 0 else 1),
        ))
    return results
