"""The kinematic evaluator: a fast planar *approximation* of the exploration task.

Same request, same arena, same controller I/O (:mod:`asyncevo.task.robot_io`), same sensor noise and
same scoring as the PyBullet evaluator, but no dynamics: the robot is a rigid footprint sliding on the
floor, its velocity fixed at each instant by its ground contacts (:mod:`kinematic_model`):

- the body rests (static, from its rest pose) on the lower-hull facet of its wheels, casters, legs
  and chassis corners under its centre of mass, so a lopsided body leans onto its chassis;
- wheels that touch the floor give a differential drive (rolling at the commanded speed, no side slip;
  several wheels that disagree give their weighted least-squares compromise); wheels mounted higher
  spin in the air;
- legs whose tip reaches the floor push the body by the foot's velocity relative to the body (the foot
  sticks while in stance) -- an oscillating thrust;
- casters do nothing; a chassis on the floor drags;
- sensors are 2D rays (from the rest-pose sensor height: a ray above an obstacle's height misses it)
  against the walls and obstacles;
- collisions: the rest-pose footprint rectangle never crosses a wall or enters an obstacle; checked once
  per control period (at most ~2 cm of motion, far less than any wall or block is thick), a blocked
  move keeps the part of it that is free (x only, y only, turn only: sliding), or else stops.

What it leaves out (where it disagrees with PyBullet): masses, inertia and motor torque limits (speeds
are reached at once), wheel slip and the Coulomb-friction "jamming" of wheels that fight each other
(PyBullet's many-wheeled bodies often stand still where the model moves), the body tipping or bouncing
during motion, legs lifting the body, joint tracking lag, the legs' swing beyond the footprint, contact
with the walls by anything but the footprint, and friction against walls (a blocked body slides
freely). The not-moved rule counts moves in x and y only (the model has no z). Trigonometry runs in float32
(~1e-7 relative; deterministic) here; the kernel's default ``"fast"`` arithmetic (``[task.kinematic]``,
:mod:`kinematic_settings`) computes tanh, sin and cos in float64 within 3e-10 instead (a new version of
the model; ``"numpy"`` is this code's bits). Legged bodies take 3 model steps per control period, others one.

The evaluator runs the compiled kernel (:mod:`kinematic_jit`, numba): each member alone through one
compiled control loop, 0.2-0.6 ms per 60 s evaluation, so a single request costs what a batch member
does. :func:`simulate` below is the same model as numpy batches of up to ``batch_size`` members --
controllers of one body, or of many bodies (:mod:`kinematic_batch` pads every member to the same fixed
shapes); it is kept as the readable definition of the model and the kernel's test oracle (the kernel
with ``arithmetic = "numpy"`` reproduces its arithmetic bit for bit). Either way a result equals that of a single evaluation bit for
bit, whatever the batch.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from asyncevo.body.geometry import MAX_ORGANS, WHEEL_MAX_SPEED
from asyncevo.body.plan import BodyPlan
from asyncevo.evaluators.kinematic_batch import N_SLOTS, Batch, assemble, padded_controllers, take_controllers
from asyncevo.evaluators.kinematic_settings import KinematicSettings
from asyncevo.evaluators.kinematic_model import ELL, TOL, KinematicBody, advance, build_body, fcos, fsin
from asyncevo.evaluators.protocol import EvalRequest, EvalResult, TaskSettings
from asyncevo.task.arena import Arena, load_arena
from asyncevo.task.robot_io import (
    LEG_HALF,
    LEG_SEG1,
    LEG_SEG2,
    WHEEL_RADIUS,
    as_plan,
    footprint,
    leg_commands,
    sensor_noise,
    sensor_reading,
)
from asyncevo.task.scoring import mark_visited, resample_trajectory, tile_index

LEG_SUBSTEPS = 3  # model steps per control period for bodies with legs (1/30 s); wheels need one


@lru_cache(maxsize=16)
def _obstacle_arrays(arena: Arena) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Obstacle centres and half sizes as (1, O) arrays: cx, cy, hx, hy (metres)."""
    obs = arena.obstacles
    return (np.array([[o.centre[0] for o in obs]]), np.array([[o.centre[1] for o in obs]]),
            np.array([[o.half_extents[0] for o in obs]]), np.array([[o.half_extents[1] for o in obs]]))


def collides(arena: Arena, bt: Batch, pose: np.ndarray, members: np.ndarray) -> np.ndarray:
    """Bool per row: member ``members[i]``'s footprint at ``pose[i]`` crosses a wall or overlaps an
    obstacle. Poses farther than the footprint's radius from everything are cleared at once."""
    r = bt.radius[members]
    x, y = pose[:, 0], pose[:, 1]
    near = (np.abs(x) > arena.half - r) | (np.abs(y) > arena.half - r)
    if arena.obstacles:
        ocx, ocy, ohx, ohy = _obstacle_arrays(arena)
        rr = r[:, None]
        near |= ((np.abs(x[:, None] - ocx) < ohx + rr) & (np.abs(y[:, None] - ocy) < ohy + rr)).any(axis=1)
    if not near.any():
        return near
    hit = np.zeros(pose.shape[0], dtype=bool)
    idx = np.flatnonzero(near)
    hit[idx] = collides_exact(arena, bt, pose[idx], members[idx])
    return hit


def collides_exact(arena: Arena, bt: Batch, pose: np.ndarray, members: np.ndarray) -> np.ndarray:
    """Separating-axis test of each footprint rectangle (centre ``c0``, half sizes ``h``, body frame)
    against the walls (its world bounding box) and the obstacle boxes (world and body axes)."""
    cos, sin = fcos(pose[:, 2]), fsin(pose[:, 2])
    ac, as_ = np.abs(cos), np.abs(sin)
    c0, h = bt.rect_centre[members], bt.rect_half[members]
    cx = pose[:, 0] + cos * c0[:, 0] - sin * c0[:, 1]  # rectangle centre, world frame
    cy = pose[:, 1] + sin * c0[:, 0] + cos * c0[:, 1]
    ex, ey = ac * h[:, 0] + as_ * h[:, 1], as_ * h[:, 0] + ac * h[:, 1]  # world half extents
    hit = (np.abs(cx) + ex > arena.half) | (np.abs(cy) + ey > arena.half)
    if arena.obstacles:
        ocx, ocy, ohx, ohy = _obstacle_arrays(arena)
        dx, dy = ocx - cx[:, None], ocy - cy[:, None]  # (n, O)
        c, s_, a, b = cos[:, None], sin[:, None], ac[:, None], as_[:, None]
        overlap = (np.abs(dx) < ex[:, None] + ohx) & (np.abs(dy) < ey[:, None] + ohy)
        overlap &= np.abs(c * dx + s_ * dy) < h[:, 0:1] + a * ohx + b * ohy  # along the body axes
        overlap &= np.abs(c * dy - s_ * dx) < h[:, 1:2] + b * ohx + a * ohy
        hit |= overlap.any(axis=1)
    return hit


_SLIDES = np.array([(1, 0, 1), (0, 1, 1), (1, 0, 0), (0, 1, 0), (0, 0, 1)], dtype=bool)


def move(arena: Arena, bt: Batch, pose: np.ndarray, new: np.ndarray, members: np.ndarray) -> np.ndarray:
    """``new`` where it is free, else the first free of: x and yaw, y and yaw, x, y, yaw alone (the
    body slides along what blocks it); else ``pose`` (it stops)."""
    blocked = collides(arena, bt, new, members)
    if not blocked.any():
        return new
    idx = np.flatnonzero(blocked)
    old, want = pose[idx], new[idx]
    cand = np.where(_SLIDES[:, None, :], want[None], old[None])  # (5, n, 3)
    rows = np.tile(members[idx], len(_SLIDES))
    ok = ~collides_exact(arena, bt, cand.reshape(-1, 3), rows).reshape(len(_SLIDES), idx.size)
    first = np.argmax(ok, axis=0)
    out = new.copy()
    out[idx] = np.where(ok.any(axis=0)[:, None], cand[first, np.arange(idx.size)], old)
    return out


def ray_distances(arena: Arena, bt: Batch, pose: np.ndarray) -> np.ndarray:
    """Distance (m) along each sensor ray to the first wall or obstacle, ``(B, S)`` (inf: none).

    Slab method with IEEE infinities for rays parallel to an axis (no branches)."""
    cos, sin = fcos(pose[:, 2])[:, None], fsin(pose[:, 2])[:, None]
    ro, rd = bt.ray_origin, bt.ray_dir
    ox = pose[:, 0:1] + cos * ro[:, :, 0] - sin * ro[:, :, 1]
    oy = pose[:, 1:2] + sin * ro[:, :, 0] + cos * ro[:, :, 1]
    dx = cos * rd[:, :, 0] - sin * rd[:, :, 1]
    dy = sin * rd[:, :, 0] + cos * rd[:, :, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_x, inv_y = 1.0 / dx, 1.0 / dy
        # walls, from inside: the exit through the square (copysign keeps -0.0 rays finite-signed)
        best = np.fmin((np.copysign(arena.half, dx) - ox) * inv_x, (np.copysign(arena.half, dy) - oy) * inv_y)
        for ob, low in zip(arena.obstacles, bt.ray_below):
            t1, t2 = (ob.x[0] - ox) * inv_x, (ob.x[1] - ox) * inv_x
            t3, t4 = (ob.y[0] - oy) * inv_y, (ob.y[1] - oy) * inv_y
            t_in = np.fmax(np.fmin(t1, t2), np.fmin(t3, t4))
            t_out = np.fmin(np.fmax(t1, t2), np.fmax(t3, t4))
            seen = (t_out >= t_in) & (t_in >= 0.0) & low
            best = np.where(seen, np.fmin(best, t_in), best)
    return np.where(bt.ray_valid, best, np.inf)


def leg_tips(bt: Batch, commands: np.ndarray) -> np.ndarray:
    """Body-frame tips ``(B, K, L, 3)`` for joint commands ``(B, K, 2L)`` (yaw, pitch per leg):
    ``face + (S1 + S2 cos pitch)(cos yaw n + sin yaw a) - S2 sin pitch u``."""
    yaw, pitch = commands[..., 0::2, None], commands[..., 1::2, None]
    reach = LEG_SEG1 + LEG_SEG2 * fcos(pitch)
    face, n, a, u = (x[:, None] for x in (bt.leg_face, bt.leg_n, bt.leg_a, bt.leg_u))
    return face + reach * (fcos(yaw) * n + fsin(yaw) * a) - LEG_SEG2 * fsin(pitch) * u


def _members(plans: list[BodyPlan], params: list[np.ndarray], seeds: list[int], task: TaskSettings, arena: Arena):
    """The batch's per-member set-up: body models, their stacked arrays, the controllers, the sensor
    noise of every control step and the start poses."""
    models: dict[int, tuple[KinematicBody, tuple[float, float, float]]] = {}
    for pl in plans:
        if id(pl) not in models:
            models[id(pl)] = (build_body(pl, arena), arena.start_pose(footprint(pl)))
    bodies = [models[id(pl)][0] for pl in plans]
    bt = assemble(bodies)
    net = padded_controllers(params, bodies)
    n_ctrl = int(round(task.duration / task.control_period))
    noise = np.zeros((bt.size, n_ctrl, bt.ray_origin.shape[1]))
    for b, (s, body) in enumerate(zip(seeds, bodies)):
        noise[b, :, : body.layout.n_in] = sensor_noise(s, n_ctrl, body.layout.n_in, task.noise_stream, task.sensor_noise)
    pose = np.array([models[id(pl)][1] for pl in plans], dtype=np.float64).reshape(bt.size, 3)
    return bodies, bt, net, noise, pose


def _motion(bt: Batch, out: np.ndarray, pose: np.ndarray, phase: np.ndarray, command: np.ndarray, steps_per_ctrl: np.ndarray,
            task: TaskSettings, time: float = 0.0):
    """One control period's motion from the network outputs ``out``: the wheels' and the legs' twist
    per model step, advanced from ``pose`` (before collisions). Returns (new pose, phase, command)."""
    dt_leg = task.control_period / LEG_SUBSTEPS
    rows = np.arange(bt.size)
    rhs = np.zeros((bt.size, N_SLOTS))
    rhs[:, :MAX_ORGANS] = np.take_along_axis(out, bt.wheel_src, axis=1) * (WHEEL_MAX_SPEED * WHEEL_RADIUS)
    n_sub = LEG_SUBSTEPS if bt.legged.any() else 1
    if n_sub > 1:
        legs_out = np.take_along_axis(out, bt.leg_src, axis=1)
        cmds, phase, new_command = leg_commands(phase, command, legs_out, LEG_SUBSTEPS, dt_leg, task.leg_rule, time)
        tips = leg_tips(bt, np.concatenate([command[:, None], cmds], axis=1))  # (B, 4, L, 3)
        foot_v = (tips[:, 1:, :, :2] - tips[:, :-1, :, :2]) / dt_leg
        on = (tips[:, 1:, :, 2] - LEG_HALF <= bt.leg_ground[:, None] + TOL) & bt.leg_valid[:, None]
        bits = 1 << np.arange(on.shape[2])
        command = new_command
    wheel_dt = np.where(bt.legged, dt_leg, task.control_period)
    new = pose
    for s in range(n_sub):
        if n_sub > 1:
            rhs[:, MAX_ORGANS : MAX_ORGANS + foot_v.shape[2] * 2] = -foot_v[:, s].reshape(bt.size, -1)
            pattern = (on[:, s] * bits).sum(axis=1)
        else:
            pattern = np.zeros(bt.size, dtype=np.int64)
        twist = np.einsum("bij,bj->bi", bt.gains[rows, pattern], rhs)
        twist[:, 2] /= ELL
        stepping = s < steps_per_ctrl
        if stepping.all():
            new = advance(new, twist, wheel_dt)
        else:
            idx = np.flatnonzero(stepping)
            new = new.copy()
            new[idx] = advance(new[idx], twist[idx], wheel_dt[idx])
    return new, phase, command


def _results(bodies: list[KinematicBody], xy: np.ndarray, n_rec: np.ndarray, visited: np.ndarray, dropped: np.ndarray,
             task: TaskSettings, positions: list[np.ndarray] | None) -> list[EvalResult]:
    steps = np.where(np.array([b.n_legs > 0 for b in bodies]), LEG_SUBSTEPS, 1)
    results = []
    for b in range(len(bodies)):
        m = int(n_rec[b])
        if positions is not None:
            positions.append(xy[b, :m].copy())
        results.append(EvalResult(
            fitness=float(visited[b].sum()) / visited[b].size,
            descriptor=visited[b].copy(),
            trajectory=resample_trajectory(np.arange(m) * task.control_period, xy[b, :m], task.duration),
            moved=not bool(dropped[b]),
            sim_time=(m - 1) * task.control_period,
            steps=(m - 1) * int(steps[b]),
        ))
    return results


def simulate(plans: list[BodyPlan], params: list[np.ndarray], seeds: list[int], task: TaskSettings,
             positions: list[np.ndarray] | None = None) -> list[EvalResult]:
    """Evaluate members ``(plans[i], params[i], seeds[i])`` as one batch (see the module docstring).

    Members stopped by the not-moved rule leave the batch at that point (the others go on unchanged).
    ``positions``, if given, receives each member's recorded (x, y) positions (metres, at t = 0 and
    after every control step it ran)."""
    arena = load_arena(task.arena)
    bodies, bt, net, noise, pose = _members(plans, params, seeds, task, arena)
    n_b = bt.size
    n_ctrl = noise.shape[1]
    n_still = int(round(task.stop_if_still_after / task.control_period))
    move_threshold, still_moves = task.still_rule()
    xy = np.empty((n_b, n_ctrl + 1, 2))
    xy[:, 0] = pose[:, :2]
    visited = np.zeros((n_b, arena.tiles, arena.tiles), dtype=bool)
    mark_visited(visited, pose[:, :2], arena)
    moves = np.zeros(n_b, dtype=np.int64)  # control steps that moved the body
    n_rec = np.full(n_b, n_ctrl + 1)
    dropped = np.zeros(n_b, dtype=bool)
    alive = np.arange(n_b)  # original index of each row still in the batch
    phase = np.zeros((n_b, bt.leg_src.shape[1]))
    command = np.zeros_like(phase)
    steps_per_ctrl = np.where(bt.legged, LEG_SUBSTEPS, 1)
    for k in range(n_ctrl):
        inputs = np.zeros((bt.size, MAX_ORGANS))
        inputs[:, : bt.ray_origin.shape[1]] = sensor_reading(ray_distances(arena, bt, pose), noise[:, k])
        out = np.concatenate([net.step(inputs), np.zeros((bt.size, 1))], axis=1)  # column MAX_OUT: "none"
        new, phase, command = _motion(bt, out, pose, phase, command, steps_per_ctrl, task, k * task.control_period)
        # one collision check per control step (at most ~2 cm of motion: nothing can be jumped over)
        pose = move(arena, bt, pose, new, np.arange(bt.size))
        xy[alive, k + 1] = pose[:, :2]
        visited[alive, tile_index(pose[:, 0], arena), tile_index(pose[:, 1], arena)] = True
        moves[alive] += (np.abs(xy[alive, k + 1] - xy[alive, k]) > move_threshold).any(axis=1)
        if k + 1 == n_still and not (moves[alive] > still_moves).all():
            keep = moves[alive] > still_moves
            n_rec[alive[~keep]] = k + 2
            dropped[alive[~keep]] = True
            if not keep.any():
                break
            alive, bt, net = alive[keep], bt.take(keep), take_controllers(net, keep)
            pose, phase, command, noise = pose[keep], phase[keep], command[keep], noise[keep]
            steps_per_ctrl = steps_per_ctrl[keep]
    return _results(bodies, xy, n_rec, visited, dropped, task, positions)


class KinematicEvaluator:
    """``evaluate(request)``; ``evaluate_many(requests)`` (any number, any mix of bodies and tasks)
    through the compiled kernel. Body models (~0.5 ms to build, more than an evaluation) are kept
    across calls; past ``MODEL_CACHE`` entries (two per body: by value and by plan object) the cache is
    emptied and starts again. ``settings``: the
    ``[task.kinematic]`` table (:class:`~asyncevo.evaluators.kinematic_settings.KinematicSettings`: the
    arithmetic; None: its defaults)."""

    name = "kinematic"
    batch_size = 256  # executors hand it requests in chunks of this size
    MODEL_CACHE = 8192  # entries: 4096 bodies

    def __init__(self, settings: KinematicSettings | None = None) -> None:
        self._models: dict = {}
        self.settings = KinematicSettings() if settings is None else settings

    def _bounded_models(self) -> dict:
        """The model cache, emptied first if it holds more than ``MODEL_CACHE`` entries."""
        if len(self._models) > self.MODEL_CACHE:
            self._models.clear()
        return self._models

    def evaluate(self, request: EvalRequest) -> EvalResult:
        """``evaluate_many([request])[0]``, without its grouping (:mod:`kinematic_one`)."""
        return _single_path()(as_plan(request.body), request.params, request.seed, request.task, self._bounded_models(),
                              self.settings.arithmetic)

    def evaluate_many(self, requests: list[EvalRequest]) -> list[EvalResult]:
        """Results in request order. A body given as a genome is decoded once per object."""
        from asyncevo.evaluators.kinematic_jit import simulate_jit

        if len(requests) == 1:  # what an executor sends when one request is ready: the single request's path
            return [self.evaluate(requests[0])]
        decoded: dict[int, BodyPlan] = {}
        by_object: dict[int, list[int]] = {}  # id(task) -> members: one hash per task object, not per request
        for i, r in enumerate(requests):
            if id(r.body) not in decoded:
                decoded[id(r.body)] = as_plan(r.body)
            by_object.setdefault(id(r.task), []).append(i)
        groups: dict[TaskSettings, list[int]] = {}  # equal tasks (distinct objects) run as one group
        for members in by_object.values():
            groups.setdefault(requests[members[0]].task, []).extend(members)
        models = self._bounded_models()
        out: list[EvalResult] = [None] * len(requests)  # type: ignore[list-item]
        for task, members in groups.items():
            group = [requests[i] for i in members]
            # parameter vectors as given: the kernel's controller matrix converts them to float64 at once
            results = simulate_jit([decoded[id(r.body)] for r in group], [r.params for r in group],
                                   [r.seed for r in group], task, models=models, arithmetic=self.settings.arithmetic)
            for i, res in zip(members, results):
                out[i] = res
        return out


@lru_cache(maxsize=1)
def _single_path():
    """:func:`~asyncevo.evaluators.kinematic_one.evaluate_one`, imported at the first request (it loads the
    compiled kernel, numba, which the numpy model does not need); an import statement per request cost ~1 us."""
    from asyncevo.evaluators.kinematic_one import evaluate_one

    return evaluate_one
