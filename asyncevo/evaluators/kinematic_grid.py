"""The arena for the compiled kinematic kernel (:mod:`kinematic_jit`): its obstacles on its tile grid,
the collision and ray tests against them, and a body's start pose.

The floor is ``tiles x tiles`` square tiles; each tile lists the obstacles that touch it (grown by
``SLACK`` metres, far more than any rounding of the kernel's arithmetic and far less than anything in
an arena). So a sensor ray needs only the obstacles of the tiles it crosses (:func:`ray_hit`: a DDA
walk from its origin's tile, stopping once the nearest hit found, or the sensor's range, lies before
the next tile) and a footprint only those of the tiles under its bounding circle
(:func:`near_obstacles`). Each obstacle found is tested with the same arithmetic as before, and an
obstacle the ray or footprint can touch is always found, so the kernel's results stay those of the numpy
model bit for bit: the nearest hit is the same minimum (``fmin`` is order-free over the hits, and a
hit beyond the range reads 0 whichever it is), a collision the same ``any``.

Arenas with few obstacles (fewer than ``GRID_MIN_OBSTACLES``) are tested against all of them, which is
cheaper there than walking tiles (the packaged ``side_obstacles`` has two blocks): the kernels list them
once per member (:func:`every_obstacle`), not at every step.

The move with its slide rule (:func:`move_pose`, shared by both kernels) makes the same tests in the same
order as one :func:`collides_exact` per candidate pose, but takes the float32 sine and cosine of each of
its two headings once (:func:`collides_at`): in ``bench study`` half the steps are blocked, and a blocked
step tests up to six poses.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from asyncevo.body.geometry import SENSOR_RANGE
from asyncevo.evaluators.kinematic_jit_math import fmax, fmin, sincos32
from asyncevo.task.arena import START_CLEARANCE, Arena, start_offsets

SLACK = 1e-6  # metres: tiles list the obstacles within this of them; walks and boxes reach this further
GRID_MIN_OBSTACLES = 8  # arenas with fewer obstacles are tested against all of them
B_CX, B_CY, B_HX, B_HY, B_R = range(5)  # a body's ``body_f``: footprint rectangle centre, half sizes, radius


def obstacle_rows(arena: Arena) -> np.ndarray:
    """(O, 8): x0, x1, y0, y1, centre x, y, half sizes x, y (as ``kinematic._obstacle_arrays``)."""
    rows = [(o.x[0], o.x[1], o.y[0], o.y[1], o.centre[0], o.centre[1], o.half_extents[0], o.half_extents[1])
            for o in arena.obstacles]
    return np.array(rows, dtype=np.float64).reshape(-1, 8)


def _tile_range(lo: float, hi: float, arena: Arena) -> range:
    """Tile indices (one axis) touched by ``[lo - SLACK, hi + SLACK]``: ``floor(x / tile + tiles / 2)``."""
    t, n = arena.tile_size, arena.tiles
    first = min(max(math.floor((lo - SLACK) / t + n / 2), 0), n - 1)
    last = min(max(math.floor((hi + SLACK) / t + n / 2), 0), n - 1)
    return range(first, last + 1)


@lru_cache(maxsize=32)
def arena_grid(arena: Arena) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """``(obstacles (O, 8), start (tiles**2 + 1,), listed (K,), use_grid)``: tile ``ix * tiles + iy``
    lists the obstacles ``listed[start[c]:start[c + 1]]`` (ascending); ``use_grid`` says whether the
    kernel should walk tiles (``GRID_MIN_OBSTACLES`` or more obstacles) or test them all."""
    lists: list[list[int]] = [[] for _ in range(arena.tiles * arena.tiles)]
    for o, ob in enumerate(arena.obstacles):
        for ix in _tile_range(ob.x[0], ob.x[1], arena):
            for iy in _tile_range(ob.y[0], ob.y[1], arena):
                lists[ix * arena.tiles + iy].append(o)
    start = np.zeros(len(lists) + 1, dtype=np.int64)
    start[1:] = np.cumsum([len(x) for x in lists])
    listed = np.array([o for x in lists for o in x], dtype=np.int64)
    return obstacle_rows(arena), start, listed, len(arena.obstacles) >= GRID_MIN_OBSTACLES


def start_pose(arena: Arena, fp: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """``arena.start_pose(fp)`` with the candidate offsets tested by a compiled loop (the same float
    operations, so the same pose; the Python loop costs ~1 ms for big bodies that need a nudge)."""
    corners = np.array([[fp[0], fp[2]], [fp[0], fp[3]], [fp[1], fp[2]], [fp[1], fp[3]]])
    c, s = math.cos(arena.start_heading), math.sin(arena.start_heading)
    world = corners @ np.array([[c, s], [-s, c]])
    lo, hi = world.min(axis=0), world.max(axis=0)
    off = start_offsets()
    x0, y0 = float(arena.start_xy[0]), float(arena.start_xy[1])
    i = _first_clear(off, x0, y0, float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]), START_CLEARANCE,
                     float(arena.half), arena_grid(arena)[0])
    if i < 0:
        return arena.start_pose(fp)  # nowhere: the arena's own error
    return float(x0 + off[i, 0]), float(y0 + off[i, 1]), arena.start_heading


@njit(cache=True)
def _first_clear(off, x0, y0, lo_x0, lo_y0, hi_x0, hi_y0, m, h, obs):
    """The first of the offsets ``off (N, 2)`` (metres) at which the footprint's world box
    ``lo + (x0, y0) + off .. hi + ...`` stays ``m`` metres clear of the walls (``+-h``) and of every
    obstacle row of ``obs`` (``obstacle_rows``); -1 if none (``Arena.rect_clear``'s tests)."""
    for i in range(off.shape[0]):
        x, y = x0 + off[i, 0], y0 + off[i, 1]
        lo_x, lo_y, hi_x, hi_y = lo_x0 + x, lo_y0 + y, hi_x0 + x, hi_y0 + y
        if lo_x - m < -h or lo_y - m < -h or hi_x + m > h or hi_y + m > h:
            continue
        clear = True
        for o in range(obs.shape[0]):
            if lo_x - m < obs[o, 1] and hi_x + m > obs[o, 0] and lo_y - m < obs[o, 3] and hi_y + m > obs[o, 2]:
                clear = False
                break
        if clear:
            return i
    return -1


@njit(cache=True, error_model="numpy", inline="always")
def slab(best, o, ox, oy, inv_x, inv_y, obs):
    """``fmin(best, t_in)`` if the ray enters obstacle ``o`` ahead (``kinematic.ray_distances``)."""
    t1, t2 = (obs[o, 0] - ox) * inv_x, (obs[o, 1] - ox) * inv_x
    t3, t4 = (obs[o, 2] - oy) * inv_y, (obs[o, 3] - oy) * inv_y
    t_in = fmax(fmin(t1, t2), fmin(t3, t4))
    t_out = fmin(fmax(t1, t2), fmax(t3, t4))
    near = fmin(best, t_in)
    return near if (t_out >= t_in) & (t_in >= 0.0) else best  # a select: the lane kernel vectorizes it


@njit(cache=True, error_model="numpy", inline="always")
def ray_hit(best, ox, oy, dx, dy, inv_x, inv_y, s, obs, below, start, listed, use_grid, tiles, tile, half):
    """The nearest of ``best`` (the walls' distance, metres) and the obstacles sensor ``s`` sees (``below``)
    along the ray from ``(ox, oy)`` in direction ``(dx, dy)`` -- exactly where that is within
    ``SENSOR_RANGE``; beyond, a distance beyond it (the reading is 0 either way)."""
    if not use_grid or not (-half < ox < half and -half < oy < half):  # few obstacles, or off the floor: all
        for o in range(obs.shape[0]):
            if below[o, s]:
                best = slab(best, o, ox, oy, inv_x, inv_y, obs)
        return best
    ix = min(max(int(math.floor(ox / tile + tiles / 2)), 0), tiles - 1)
    iy = min(max(int(math.floor(oy / tile + tiles / 2)), 0), tiles - 1)
    inf = math.inf
    step_x, step_y = (1 if dx > 0.0 else -1), (1 if dy > 0.0 else -1)
    t_x = (((ix + 1 if dx > 0.0 else ix) * tile - half) - ox) * inv_x if dx != 0.0 else inf  # next x edge
    t_y = (((iy + 1 if dy > 0.0 else iy) * tile - half) - oy) * inv_y if dy != 0.0 else inf
    dt_x = tile * abs(inv_x) if dx != 0.0 else inf
    dt_y = tile * abs(inv_y) if dy != 0.0 else inf
    while True:
        c = ix * tiles + iy
        for q in range(start[c], start[c + 1]):
            o = listed[q]
            if below[o, s]:
                best = slab(best, o, ox, oy, inv_x, inv_y, obs)
        reach = best if best <= SENSOR_RANGE else SENSOR_RANGE  # NaN or farther: the range
        if t_x < t_y:
            if t_x > reach + SLACK:
                return best
            ix += step_x
            t_x += dt_x
        else:
            if t_y > reach + SLACK:
                return best
            iy += step_y
            t_y += dt_y
        if ix < 0 or ix >= tiles or iy < 0 or iy >= tiles:
            return best


@njit(cache=True, inline="always")
def every_obstacle(out):
    """Fill ``out`` with every obstacle ``0 .. O - 1``; returns ``O``. Without a grid the kernels do this
    once per member: :func:`near_obstacles` would give the same list at every step."""
    for o in range(out.shape[0]):
        out[o] = o
    return out.shape[0]


@njit(cache=True, inline="always")
def near_obstacles(x0, x1, y0, y1, start, listed, use_grid, tiles, tile, mark, stamp, out):
    """Fill ``out`` with the obstacles (each once) listed in the tiles under the box ``x0..x1, y0..y1``
    (metres; every obstacle when not ``use_grid``); returns how many. ``mark[o] == stamp`` marks those
    already taken (``stamp``: a number used once per call)."""
    if not use_grid:
        return every_obstacle(out)
    n = 0
    i0 = min(max(int(math.floor((x0 - SLACK) / tile + tiles / 2)), 0), tiles - 1)
    i1 = min(max(int(math.floor((x1 + SLACK) / tile + tiles / 2)), 0), tiles - 1)
    j0 = min(max(int(math.floor((y0 - SLACK) / tile + tiles / 2)), 0), tiles - 1)
    j1 = min(max(int(math.floor((y1 + SLACK) / tile + tiles / 2)), 0), tiles - 1)
    for ix in range(i0, i1 + 1):
        for iy in range(j0, j1 + 1):
            c = ix * tiles + iy
            for q in range(start[c], start[c + 1]):
                o = listed[q]
                if mark[o] != stamp:
                    mark[o] = stamp
                    out[n] = o
                    n += 1
    return n


@njit(cache=True, inline="always")
def collides_at(x, y, sin, cos, body_f, obs, near, n_near, half):
    """``kinematic.collides_exact`` for one pose ``(x, y)`` (metres) whose heading has the float32 sine
    and cosine ``sin, cos`` (:func:`sincos32`'s), against the obstacles ``near[:n_near]`` (all that can
    touch it)."""
    ac, as_ = abs(cos), abs(sin)
    c0x, c0y, hx, hy = body_f[B_CX], body_f[B_CY], body_f[B_HX], body_f[B_HY]
    cx = x + cos * c0x - sin * c0y
    cy = y + sin * c0x + cos * c0y
    ex, ey = ac * hx + as_ * hy, as_ * hx + ac * hy
    if abs(cx) + ex > half or abs(cy) + ey > half:
        return True
    for q in range(n_near):
        o = near[q]
        ocx, ocy, ohx, ohy = obs[o, 4], obs[o, 5], obs[o, 6], obs[o, 7]
        dx, dy = ocx - cx, ocy - cy
        if (abs(dx) < ex + ohx and abs(dy) < ey + ohy
                and abs(cos * dx + sin * dy) < hx + ac * ohx + as_ * ohy
                and abs(cos * dy - sin * dx) < hy + as_ * ohx + ac * ohy):
            return True
    return False


@njit(cache=True, inline="always")
def collides_exact(x, y, yaw, body_f, obs, near, n_near, half):
    """``kinematic.collides_exact`` for one pose (:func:`collides_at` at heading ``yaw``, radians)."""
    sin, cos = sincos32(yaw)
    return collides_at(x, y, sin, cos, body_f, obs, near, n_near, half)


@njit(cache=True, inline="always")
def close_to_any(x, y, body_f, obs, near, n_near, half):
    """``kinematic.collides``' radius pre-check for one position ``(x, y)``: the footprint's bounding
    circle reaches a wall or one of the obstacles ``near[:n_near]`` (only then can it collide)."""
    r = body_f[B_R]
    if abs(x) > half - r or abs(y) > half - r:
        return True
    for q in range(n_near):
        o = near[q]
        if abs(x - obs[o, 4]) < obs[o, 6] + r and abs(y - obs[o, 5]) < obs[o, 7] + r:
            return True
    return False


@njit(cache=True, inline="always")
def collides(x, y, yaw, body_f, obs, near, n_near, half):
    """``kinematic.collides`` for one pose: the radius pre-check, then the exact test (obstacles
    ``near[:n_near]``)."""
    return close_to_any(x, y, body_f, obs, near, n_near, half) and collides_exact(x, y, yaw, body_f, obs, near, n_near, half)


@njit(cache=True, inline="always")
def move_pose(px, py, pa, nx, ny, na, body_f, obs, near, n_near, half):
    """``kinematic.move`` for one member from ``(px, py, pa)`` toward ``(nx, ny, na)`` (metres, radians):
    the new pose where it is free (:func:`collides`), else the first free (:func:`collides_exact`) of
    ``(nx, py, na)``, ``(px, ny, na)``, ``(nx, py, pa)``, ``(px, ny, pa)``, ``(px, py, na)``; else the old
    pose. The same tests in the same order as one call per pose, but each heading's float32 sine and
    cosine computed once (``na``'s only once a pose is close, ``pa``'s only once it is needed)."""
    if not close_to_any(nx, ny, body_f, obs, near, n_near, half):
        return nx, ny, na
    sn, cn = sincos32(na)
    return _slide(px, py, pa, nx, ny, na, sn, cn, body_f, obs, near, n_near, half)


@njit(cache=True, inline="always")
def move_pose_sc(px, py, pa, nx, ny, na, sn, cn, body_f, obs, near, n_near, half):
    """:func:`move_pose` given ``na``'s float32 sine and cosine ``sn, cn`` (:func:`sincos32`'s bits: the lane
    kernel computes the four lanes' at once)."""
    if not close_to_any(nx, ny, body_f, obs, near, n_near, half):
        return nx, ny, na
    return _slide(px, py, pa, nx, ny, na, sn, cn, body_f, obs, near, n_near, half)


@njit(cache=True, inline="always")
def _slide(px, py, pa, nx, ny, na, sn, cn, body_f, obs, near, n_near, half):
    """:func:`move_pose` once the new pose is close (``sn, cn``: ``na``'s float32 sine and cosine)."""
    if not collides_at(nx, ny, sn, cn, body_f, obs, near, n_near, half):
        return nx, ny, na
    if not collides_at(nx, py, sn, cn, body_f, obs, near, n_near, half):
        return nx, py, na
    if not collides_at(px, ny, sn, cn, body_f, obs, near, n_near, half):
        return px, ny, na
    sp, cp = sincos32(pa)
    if not collides_at(nx, py, sp, cp, body_f, obs, near, n_near, half):
        return nx, py, pa
    if not collides_at(px, ny, sp, cp, body_f, obs, near, n_near, half):
        return px, ny, pa
    if not collides_at(px, py, sn, cn, body_f, obs, near, n_near, half):
        return px, py, na
    return px, py, pa
