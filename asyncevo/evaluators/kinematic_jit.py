"""A compiled (numba) kernel of the kinematic evaluator: :func:`simulate_jit` is
:func:`asyncevo.evaluators.kinematic.simulate` with the per-step loop compiled.

Same model; with ``arithmetic = "numpy"`` the same arithmetic (:mod:`kinematic_jit_math`: what numpy
computes, not just the formulas, so the *same bits*), with ``"fast"`` (the default, :mod:`kinematic_jit_fast`)
float64 tanh, sin and cos within 3e-10. The per-body precomputation (``build_body``) and the start pose stay in
Python/numpy, once per body; compiled: the control loop, the controller's unpacking, the ``"counter"`` sensor
noise (:mod:`asyncevo.task.noise_stream`), the tiles' count and the trajectory's resampling. The members of one
body run in one kernel call (:func:`_run_body`); a single request takes :mod:`kinematic_one`'s shorter path to
the same call. Rays and footprints meet only the obstacles of the tiles they cross (:mod:`kinematic_grid`).

A member's result depends only on its request: the scalar loop (:func:`_run_member`) runs each member alone;
with ``"fast"``, groups of ``LANES_FROM`` members or more run four side by side in lanes (:mod:`kinematic_jit_lanes`),
each lane doing its member's operations in the scalar loop's order (bit for bit each member alone), and the scalar
loop computes its network's units four at a time (:mod:`kinematic_jit_units`, the same bits).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from asyncevo.body.geometry import LEG_MAX_ANGLE, MAX_ORGANS, SENSOR_RANGE
from asyncevo.body.plan import BodyPlan
from asyncevo.control.elman import N_CONTEXT, N_HIDDEN
from asyncevo.evaluators import kinematic_jit_fast as fast_math
from asyncevo.evaluators.kinematic_batch import N_SLOTS
from asyncevo.evaluators.kinematic_body_arrays import kernel_arrays
from asyncevo.evaluators.kinematic_grid import B_R, arena_grid, every_obstacle, move_pose, near_obstacles, start_pose
from asyncevo.evaluators.kinematic_jit_lanes import run_lanes
from asyncevo.evaluators.kinematic_jit_units import (
    network, ray_distances, slp_call, transpose_controller, twist, twist_slots,
)
from asyncevo.evaluators.kinematic_jit_math import (
    clip, counter_noise, dot6r, dot8r, dot16r, mod, sincos32, unpack_controller,
)
from asyncevo.evaluators.kinematic_jit_steps import (
    C_DT_LEG, C_HALF, C_LEG_REF, C_MOVE, C_NOISE_SD, C_PERIOD, C_PHASE_RATE, C_SERVO_STEP, C_TILE, C_TILES_HALF, INV_ELL,
    LEG_SUBSTEPS, N_CONSTS, TOUCH, WHEEL_GAIN, act, advance, close_members, leg_tips, ray_distance, scratch_arrays,
    sincos,
)
from asyncevo.evaluators.kinematic_model import ELL, build_body
from asyncevo.evaluators.kinematic_inputs import controller_matrix, stream_states
from asyncevo.evaluators.kinematic_settings import ARITHMETICS, DEFAULT_ARITHMETIC
from asyncevo.evaluators.protocol import N_TRAJECTORY_POINTS, EvalResult, TaskSettings
from asyncevo.task.arena import Arena, load_arena
from asyncevo.task.robot_io import LEG_BASE_FREQUENCY, LEG_HALF, LEG_MAX_VELOCITY, LEG_REFERENCE_GAIN, sensor_noise
from asyncevo.task.noise_stream import QUANTILES

assert N_HIDDEN == 6 and N_CONTEXT == 6 and MAX_ORGANS == 8 and N_SLOTS == 16  # the unrolled dot products

# --------------------------------------------------------------------------------------------------
# the model, one member

_TWO_PI = 2 * math.pi
# groups of this many members or more run in lanes (fast arithmetic; kinematic_jit_lanes): the same bits either
# way; a lane step costs ~2.1 scalar member steps (cpu us/eval, groups of 2: lanes 307, scalar 285; of 3: 181, 236)
LANES_FROM = 3


# Without reference counting (NRT off: the arrays are the caller's; numba counted every array an inlined
# helper takes, an atomic add and subtract each time: ~20 % of the kernel's time).
@njit(cache=True, error_model="numpy", _nrt=False)
def _run_member(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l,
                obs, grid_start, grid_obs, use_grid, ray_below, body_f, rays, legs, gains,
                params, n_in, noise_state, noise, quantiles, start, xy, visited, fast, scratch):
    """One member's whole evaluation (``kinematic.simulate`` for a batch of one). Fills ``xy``
    (n_ctrl + 1, 2) and ``visited`` (tiles, tiles); returns (recorded positions, dropped).
    ``params``: the controller's flat parameter vector; the sensor noise is the counter stream of
    ``noise_state`` (``noise_stream.stream_state``) when ``noise`` is empty, else ``noise[k, s]``.
    ``fast``: the ``"fast"`` arithmetic (:mod:`kinematic_jit_fast`) for tanh, sin and cos, else numpy's
    bits (``"numpy"``, :mod:`kinematic_jit_math`); ``scratch``: the arrays it works in
    (:func:`~asyncevo.evaluators.kinematic_jit_steps.scratch_arrays`).

    One function on purpose (the house's one exception to "no function over 80 lines", listed in
    tests/test_architecture.py): split into per-step njit functions (sense, network, legs, drive,
    move; inlined or not) the kernel took 543-687 us per evaluation instead of 452-509 (quiet 2-core
    machine, min of 9 batches of 150 bodies, interleaved runs), because every call passes a dozen
    arrays. The pose is three scalars and arrays are read by index, never sliced: a view made in the
    loop costs a reference count (an atomic operation) each time. Its steps are marked by comments in
    the order of ``kinematic.simulate``."""
    half, tile, tiles_half = consts[C_HALF], consts[C_TILE], consts[C_TILES_HALF]
    period, dt_leg, move_thr = consts[C_PERIOD], consts[C_DT_LEG], consts[C_MOVE]
    phase_rate, servo_step, leg_ref = consts[C_PHASE_RATE], consts[C_SERVO_STEP], consts[C_LEG_REF] != 0.0
    noise_sd = consts[C_NOISE_SD]
    inv_dt_leg = 1.0 / dt_leg
    n_s = rays.shape[0]
    n_out = n_w + 2 * n_l
    (w_in, w_ctx, w_out, ctrl_v, b_out, lut, near, mark, inputs, hidden, ctx, ctx_new, out, rhs, phase, command,
     targets, cmds, tips, patterns, t_in, t_ctx, t_out, t_v, t_b, rays4, below4, seen, dist, step_noise) = scratch
    w_in[:, :] = 0.0
    unpack_controller(params, n_in, n_out, w_in, w_ctx, w_out, ctrl_v, b_out)
    n_out4 = t_b.shape[0]
    if fast:  # the network four units at a time (kinematic_jit_units): its weights one column per unit
        transpose_controller(n_out, w_in, w_ctx, w_out, ctrl_v, b_out, t_in, t_ctx, t_out, t_v, t_b)
    counter_stream = noise.shape[0] == 0
    mark[:] = -1
    n_near = every_obstacle(near)  # near_obstacles' list without a grid, the same at every step
    radius = body_f[B_R]
    n_j = 2 * n_l
    legged = n_l > 0
    e0, o0, e1, o1 = twist_slots(n_w, n_j)
    rays_at_once = fast and not use_grid and n_s > 0
    g_rows = gains.reshape((gains.shape[0] * 3, N_SLOTS))  # pattern p's (vx, vy, w) gains: rows 3p .. 3p + 2
    px, py, pa = start[0], start[1], start[2]
    inputs[:] = 0.0
    ctx[:] = 0.0
    rhs[:] = 0.0
    phase[:] = 0.0
    command[:, :] = 0.0
    patterns[:] = 0
    max_tile = tiles - 1
    if legged:
        leg_tips(command, 0, legs, n_l, tips, 0, fast)

    xy[0, 0], xy[0, 1] = px, py
    ix = int(min(max(math.floor(px / tile + tiles_half), 0.0), max_tile))
    iy = int(min(max(math.floor(py / tile + tiles_half), 0.0), max_tile))
    visited[ix, iy] = True
    moves = 0
    for k in range(n_ctrl):
        # sensing (kinematic.ray_distances, robot_io.sensor_reading); the step's noise first: it waits for no pose
        for s in range(n_s if counter_stream else 0):  # (the same values, drawn even for a reading out of range)
            step_noise[s] = counter_noise(noise_state, k * MAX_ORGANS + s, quantiles, noise_sd)
        sin, cos = sincos(pa, fast)
        if rays_at_once:  # every obstacle tested: four rays at a time (kinematic_jit_units.ray_distances)
            ray_distances(px, py, sin, cos, rays4, below4, seen, obs, half, dist)
        for s in range(n_s):
            if rays_at_once:
                best = dist[s]
            else:
                best = ray_distance(px, py, sin, cos, rays, s, obs, ray_below, grid_start, grid_obs, use_grid, tiles, tile, half)
            if best <= SENSOR_RANGE:
                inputs[s] = clip(best + (step_noise[s] if counter_stream else noise[k, s]), 0.0, SENSOR_RANGE)
            else:
                inputs[s] = 0.0
        # the Elman network (elman.ElmanBatch.step)
        if fast:
            network(t_in, t_ctx, t_out, t_v, t_b, n_out4, inputs, hidden, ctx, out)
        else:
            for h in range(N_HIDDEN):
                hidden[h] = act(dot8r(w_in, h, inputs) + ctrl_v[0, h] + dot6r(w_ctx, h, ctx), lut, fast)
            for o in range(n_out):
                out[o] = act(dot6r(w_out, o, hidden) + b_out[o], lut, fast)
            for c in range(N_CONTEXT):
                ctx_new[c] = act(ctrl_v[1, c] * hidden[c] + ctrl_v[2, c] * ctx[c] + ctrl_v[3, c], lut, fast)
            for c in range(N_CONTEXT):
                ctx[c] = ctx_new[c]
        for i in range(n_w):
            rhs[i] = out[i] * WHEEL_GAIN
        # legs (robot_io.leg_commands, kinematic.leg_tips)
        if legged:
            for j in range(n_j):
                if leg_ref:  # robot_io.reference_leg_target: phase[j] holds the target
                    f = LEG_BASE_FREQUENCY * (out[n_w + j] + 1.0)
                    phase[j] = clip(phase[j] + LEG_MAX_ANGLE * f * LEG_REFERENCE_GAIN * sincos(f * (k * period), fast)[1],
                                    -LEG_MAX_ANGLE, LEG_MAX_ANGLE)
                    for s in range(LEG_SUBSTEPS):
                        targets[s, j] = phase[j]
                else:
                    step = LEG_BASE_FREQUENCY * (out[n_w + j] + 1.0) * phase_rate
                    for s in range(LEG_SUBSTEPS):
                        p = phase[j] + step * (s + 1.0)
                        targets[s, j] = LEG_MAX_ANGLE * (fast_math.sin(p) if fast else sincos32(p)[0])
                        if s == LEG_SUBSTEPS - 1:
                            phase[j] = mod(p, _TWO_PI)
                c = command[0, j]
                for s in range(LEG_SUBSTEPS):
                    if fast:  # finite: no NaN rules
                        c = c + min(max(targets[s, j] - c, -servo_step), servo_step)
                    else:
                        c = c + clip(targets[s, j] - c, -servo_step, servo_step)
                    cmds[s, j] = c
                command[0, j] = c
            for s in range(LEG_SUBSTEPS):
                leg_tips(cmds, s, legs, n_l, tips, s + 1, fast)
                pat = 0
                for j in range(n_l):
                    if tips[s + 1, j, 2] - LEG_HALF <= legs[j, 12] + TOUCH:
                        pat += 1 << j
                patterns[s] = pat
        # motion: the twist per model step, advance, then one collision check
        nx, ny, na = px, py, pa
        n_sub = LEG_SUBSTEPS if legged else 1
        dt = dt_leg if legged else period
        for s in range(n_sub):
            if legged and fast:
                for j in range(n_l):
                    rhs[MAX_ORGANS + 2 * j] = (tips[s, j, 0] - tips[s + 1, j, 0]) * inv_dt_leg
                    rhs[MAX_ORGANS + 2 * j + 1] = (tips[s, j, 1] - tips[s + 1, j, 1]) * inv_dt_leg
            elif legged:
                for j in range(n_l):
                    rhs[MAX_ORGANS + 2 * j] = -((tips[s + 1, j, 0] - tips[s, j, 0]) / dt_leg)
                    rhs[MAX_ORGANS + 2 * j + 1] = -((tips[s + 1, j, 1] - tips[s, j, 1]) / dt_leg)
            g = 3 * (patterns[s] if legged else 0)
            if fast:  # over the slots that can be non-zero (kinematic_jit_units.twist), the same bits
                vx, vy, w = twist(g_rows, g, rhs, e0, o0, e1, o1)
                w = w * INV_ELL
            else:
                vx, vy, w = dot16r(g_rows, g, rhs), dot16r(g_rows, g + 1, rhs), dot16r(g_rows, g + 2, rhs) / ELL
            nx, ny, na = advance(nx, ny, na, vx, vy, w, dt, fast)
        if legged:
            for j in range(n_l):
                for d in range(3):
                    tips[0, j, d] = tips[LEG_SUBSTEPS, j, d]
        # kinematic.move: the new pose where free, else slide (x+yaw, y+yaw, x, y, yaw), else stay
        if use_grid:  # else near lists every obstacle (filled before the loop)
            n_near = near_obstacles(min(px, nx) - radius, max(px, nx) + radius,
                                    min(py, ny) - radius, max(py, ny) + radius,
                                    grid_start, grid_obs, use_grid, tiles, tile, mark, k, near)
        px, py, pa = move_pose(px, py, pa, nx, ny, na, body_f, obs, near, n_near, half)
        # recording, tiles, the not-moved rule
        xy[k + 1, 0], xy[k + 1, 1] = px, py
        ix = int(min(max(math.floor(px / tile + tiles_half), 0.0), max_tile))
        iy = int(min(max(math.floor(py / tile + tiles_half), 0.0), max_tile))
        visited[ix, iy] = True
        if abs(xy[k + 1, 0] - xy[k, 0]) > move_thr or abs(xy[k + 1, 1] - xy[k, 1]) > move_thr:
            moves += 1
        if k + 1 == n_still and not moves > still_moves:
            return k + 2, True
    return n_ctrl + 1, False


@njit(cache=True, error_model="numpy")
def _run_body(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid,
              ray_below, body_f, rays, legs, gains, params, n_in, states, noises, quantiles, start, query,
              xy, visited, n_rec, dropped, n_visited, traj, fast):
    """:func:`_run_member` for each member ``i`` of one body (controller ``params[i]``, noise stream
    ``states[i]`` or noise ``noises[i]``): its positions ``xy[i]``, tiles ``visited[i]`` (and their
    number ``n_visited[i]``), ``n_rec[i]``, ``dropped[i]``, and the trajectory resampled at ``query``
    (seconds) into ``traj[i]``; ``fast``: the arithmetic (see :func:`_run_member`)."""
    scratch = scratch_arrays(n_w + 2 * n_l, n_l, rays, ray_below)
    for i in range(params.shape[0]):
        m, gone = _run_member(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l, obs, grid_start, grid_obs,
                              use_grid, ray_below, body_f, rays, legs, gains, params[i], n_in, states[i], noises[i],
                              quantiles, start, xy[i], visited[i], fast, scratch)
        n_rec[i], dropped[i] = m, gone
    close_members(xy, visited, n_rec, consts[C_PERIOD], query, n_visited, traj)


# ``fast`` a constant: each arithmetic's kernel compiled alone (when first used), the other's branches pruned
# (kernel cpu us per 60 s evaluation of one member alone, median of 20 random bodies, interleaved runs, load ~3.5
# on 2 cores: 306 and 306 with it a constant, 318 and 320 with it a flag)
@njit(cache=True, error_model="numpy")
def _run_body_fast(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid,
                   ray_below, body_f, rays, legs, gains, params, n_in, states, noises, quantiles, start, query,
                   xy, visited, n_rec, dropped, n_visited, traj):
    """:func:`_run_body` with the fast arithmetic (the same arguments but ``fast``)."""
    _run_body(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid, ray_below,
              body_f, rays, legs, gains, params, n_in, states, noises, quantiles, start, query, xy, visited, n_rec,
              dropped, n_visited, traj, True)


@njit(cache=True, error_model="numpy")
def _run_body_numpy(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid,
                    ray_below, body_f, rays, legs, gains, params, n_in, states, noises, quantiles, start, query,
                    xy, visited, n_rec, dropped, n_visited, traj):
    """:func:`_run_body` with numpy's arithmetic (the same arguments but ``fast``)."""
    _run_body(consts, n_ctrl, n_still, still_moves, tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid, ray_below,
              body_f, rays, legs, gains, params, n_in, states, noises, quantiles, start, query, xy, visited, n_rec,
              dropped, n_visited, traj, False)


# --------------------------------------------------------------------------------------------------
# Python side: per-body and per-task arrays, results


def _model(plan: BodyPlan, arena: Arena) -> tuple:
    """Everything the kernel needs of one body in one arena (built once per plan object)."""
    body = build_body(plan, arena)
    corners = body.corners  # footprint(plan): (xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)
    fp = (float(corners[0, 0]), float(corners[1, 0]), float(corners[0, 1]), float(corners[2, 1]))
    start = np.array(start_pose(arena, fp), dtype=np.float64)
    return body, start, kernel_arrays(body, len(arena.obstacles))


@lru_cache(maxsize=64)
def task_arrays(task: TaskSettings) -> tuple:
    """What the kernel takes of a task: its arena and the arena's grid (:func:`arena_grid`, looked up
    once per task, not once per body: hashing an arena costs ~2 us), ``consts``, control steps, the
    not-moved step and the resampling times (seconds)."""
    arena = load_arena(task.arena)
    n_ctrl = int(round(task.duration / task.control_period))
    n_still = int(round(task.stop_if_still_after / task.control_period))
    dt_leg = task.control_period / LEG_SUBSTEPS
    consts = np.zeros(N_CONSTS)
    consts[C_HALF], consts[C_TILE], consts[C_TILES_HALF] = arena.half, arena.tile_size, arena.tiles / 2
    consts[C_PERIOD], consts[C_DT_LEG], consts[C_MOVE] = task.control_period, dt_leg, task.still_rule()[0]
    consts[C_PHASE_RATE] = 2.0 * math.pi * dt_leg  # leg_frequency(out) * (2 pi dt)
    consts[C_SERVO_STEP] = LEG_MAX_VELOCITY * dt_leg
    consts[C_LEG_REF] = 1.0 if task.leg_rule == "reference" else 0.0
    consts[C_NOISE_SD] = task.sensor_noise  # metres
    query = np.linspace(0.0, task.duration, N_TRAJECTORY_POINTS)  # resample_trajectory's times
    return arena, arena_grid(arena), consts, n_ctrl, n_still, query


def simulate_jit(plans: list[BodyPlan], params: list[np.ndarray], seeds: list[int], task: TaskSettings,
                 positions: list[np.ndarray] | None = None, models: dict | None = None,
                 arithmetic: str = DEFAULT_ARITHMETIC) -> list[EvalResult]:
    """:func:`asyncevo.evaluators.kinematic.simulate`, compiled: the same results for the members
    ``(plans[i], params[i], seeds[i])``, each computed alone (a result never depends on the batch).

    ``positions``, if given, receives each member's recorded (x, y) positions (metres, at t = 0 and
    after every control step it ran). The body models (``build_body`` and the start pose, ~0.5 ms a
    body: more than the compiled evaluation) are built once per distinct body per call; ``models``, a
    dict the caller owns, keeps them across calls (keyed by the body's voxels and organs and the
    arena, so equal bodies decoded twice share one entry, and by the plan object itself, so a plan seen
    before is found without hashing it; the caller bounds its size). The members of one body run in
    one kernel call; the noise streams' states of all members are seeded in one compiled call.
    ``arithmetic``: ``"numpy"`` (numpy's bits, the results of ``kinematic.simulate``) or ``"fast"``
    (:mod:`kinematic_jit_fast`), ``[task.kinematic]``'s key."""
    if arithmetic not in ARITHMETICS:
        raise ValueError(f"arithmetic must be one of {', '.join(ARITHMETICS)}, got {arithmetic!r}")
    arena, grid, consts, n_ctrl, n_still, query = task_arrays(task)
    cache: dict = {} if models is None else models
    groups: dict[int, list[int]] = {}  # id(plan) -> members, each plan object keyed once per call
    for i, plan in enumerate(plans):
        members = groups.get(id(plan))
        if members is None:
            groups[id(plan)] = [i]
        else:
            members.append(i)
    states = stream_states(seeds) if task.noise_stream == "counter" else None
    results: list[EvalResult] = [None] * len(plans)  # type: ignore[list-item]
    xys: list[np.ndarray] | None = None if positions is None else [None] * len(plans)  # type: ignore[list-item]
    for members in groups.values():
        _run_group(body_entry(cache, plans[members[0]], arena), members, params, seeds, states, task, arena, grid, consts,
                   n_ctrl, n_still, query, results, xys, arithmetic == "fast")
    if positions is not None:
        positions.extend(xy.copy() for xy in xys)
    return results


def body_entry(cache: dict, plan: BodyPlan, arena: Arena) -> tuple:
    """``plan``'s model in ``arena`` from ``cache`` (built and kept there if missing): first by the plan
    and arena objects (their ids, the value holding both, so the ids stay theirs), then by value."""
    hit = cache.get((id(plan), id(arena)))
    if hit is not None and hit[0] is plan and hit[1] is arena:
        return hit[2]
    key = (plan.voxels.shape, plan.voxels.tobytes(), plan.organs, arena)  # what the model depends on
    entry = cache.get(key)
    if entry is None:
        entry = cache[key] = _model(plan, arena)
    cache[(id(plan), id(arena))] = (plan, arena, entry)
    return entry


def member_result(n_visited: int, visited: np.ndarray, traj: np.ndarray, dropped: bool, n_rec: int, task: TaskSettings,
                  arena: Arena, n_l: int) -> EvalResult:
    """A member's result from the kernel's outputs (its ``n_rec`` positions give its seconds and model steps)."""
    return EvalResult(n_visited / arena.n_tiles, visited, traj, not dropped, (n_rec - 1) * task.control_period,
                      (n_rec - 1) * (LEG_SUBSTEPS if n_l > 0 else 1))


def run_scalar(args: tuple, fast: bool) -> None:
    """The scalar kernel (:func:`_run_body` of each member alone) on ``args``, its arguments but ``fast``."""
    if fast:
        slp_call(_run_body_fast, args)
    else:
        _run_body_numpy(*args)


def _run_group(entry: tuple, members: list[int], params: list[np.ndarray], seeds: list[int], states: np.ndarray | None,
               task: TaskSettings, arena: Arena, grid: tuple, consts: np.ndarray, n_ctrl: int, n_still: int,
               query: np.ndarray, results: list, xys: list | None, fast: bool = False) -> None:
    """One body's members (indices into ``params``, ``seeds``, ``states``, ``results``) from one kernel call (in
    lanes with ``fast`` and ``LANES_FROM`` members or more): their results, and their positions into ``xys`` if given."""
    body, start, (body_f, rays, below, legs, gains, n_w, n_l) = entry
    n_in, n = body.layout.n_in, len(members)
    mat = controller_matrix(params, members, n_in, body.layout.n_out)
    if states is not None:
        group_states = states if n == len(states) else states[members]  # all of them: in order (simulate_jit)
        noises = np.empty((n, 0, n_in))
    else:
        group_states = np.zeros(n, dtype=np.uint64)
        noises = np.array([sensor_noise(seeds[i], n_ctrl, n_in, task.noise_stream, task.sensor_noise)
                           for i in members]).reshape(n, n_ctrl, n_in)
    xy = np.empty((n, n_ctrl + 1, 2))
    visited = np.zeros((n, arena.tiles, arena.tiles), dtype=np.bool_)
    n_rec, dropped, n_visited = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.int64)
    traj = np.empty((n, N_TRAJECTORY_POINTS, 2))
    obs, grid_start, grid_obs, use_grid = grid
    args = (consts, n_ctrl, n_still, task.still_rule()[1], arena.tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid,
            below, body_f, rays, legs, gains, mat, n_in, group_states, noises, QUANTILES, start, query,
            xy, visited, n_rec, dropped, n_visited, traj)
    if fast and n >= LANES_FROM and n_ctrl > 0:
        run_lanes(*args)
    else:
        run_scalar(args, fast)
    for i, m, gone, count, seen, path in zip(members, n_rec.tolist(), dropped.tolist(), n_visited.tolist(), visited, traj):
        results[i] = member_result(count, seen, path, gone, m, task, arena, n_l)
    if xys is not None:
        for k, (i, m) in enumerate(zip(members, n_rec.tolist())):
            xys[i] = xy[k, :m]
