"""The planar model of one body used by the kinematic evaluator (precomputed once per body).

Ground contact (static, from the rest pose): the candidate contact points are the lowest points of
the wheels and casters (0.03 m below their face centre), of the legs at rest (``LEG_HALF`` below theirs)
and the corners of the chassis' bottom face. The body rests on the facet of their lower convex hull
that lies under its centre of mass (it tips onto that facet, however many features that takes); the
points within ``TOL`` of that plane touch. A leg is in stance while its tip (from its servo commands)
is at or below the rest plane under it + ``TOL``; the chassis also drags whenever the touching wheels,
casters and stance legs do not surround the centre of mass.

Motion: the body's planar twist ``(vx, vy, w)`` (body frame, about the chassis centre) is the weighted
least-squares solution of the contact constraints active at that instant:

- touching wheel: rolling speed along ``n x z`` equals ``radius * omega`` (weight ``W_ROLL``, the
  motor) and no side slip along ``n`` (weight ``W_LAT``, friction 1.0);
- stance leg: the body point at the foot moves opposite to the foot's velocity relative to the body
  (the foot sticks to the ground), weight ``W_LEG`` on x and y;
- dragging chassis: its bottom-layer points do not move (weight ``W_CHASSIS`` shared by the points);
- casters: no constraint (a free ball).

For each of the ``2**n_legs`` stance patterns the solution is a fixed matrix ``K`` (3 x R) applied to
the right-hand sides (wheel rolling speeds, then leg foot velocities), precomputed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from numba import njit
from scipy.spatial import ConvexHull, QhullError

from asyncevo.body.geometry import (
    HALF,
    HEAD_CENTRE,
    HEAD_MASS,
    HEAD_SIZE,
    ORGAN_SPECS,
    SKELETON_BASE_MASS,
    VOXEL_MASS,
    VOXEL_SIZE,
)
from asyncevo.body.plan import BodyPlan
from asyncevo.evaluators.kinematic_rest import (
    R_NRM,
    R_POS,
    centre_of_mass,
    footprint_of,
    leg_axes,
    organ_rows,
    voxel_indices,
)
from asyncevo.evaluators.kinematic_stance import ELL, W_CHASSIS, level_rest, stance_systems, supported
from asyncevo.task.arena import Arena
from asyncevo.task.robot_io import (
    CASTER_DOWN,
    CASTER_OUT,
    CASTER_RADIUS,
    LEG_HALF,
    LEG_SEG1,
    LEG_SEG2,
    WHEEL_OFFSET,
    WHEEL_RADIUS,
    ControllerLayout,
    SENSOR_BOARD,
)

TOL = 0.003  # metres: features this close to the ground level touch it


def fcos(x: np.ndarray) -> np.ndarray:
    """cos in float32 precision (about 1e-7), returned as float64: numpy's float64 sin/cos cost ~10x more
    here and dominate the model's run time; the model is an approximation, and this is deterministic."""
    return np.cos(np.asarray(x, dtype=np.float32)).astype(np.float64)


def fsin(x: np.ndarray) -> np.ndarray:
    """sin in float32 precision, returned as float64 (see :func:`fcos`)."""
    return np.sin(np.asarray(x, dtype=np.float32)).astype(np.float64)


def _support_plane(points: np.ndarray, com: np.ndarray) -> tuple[float, float, float]:
    """The plane ``z = a x + b y + c`` (body frame) the body rests on: the facet of the lower convex hull
    of the candidate contact points ``(N, 3)`` above the centre of mass ``com (2,)`` (small tilts: the
    vertical through the centre of mass), i.e. the highest of the lower facets' planes at ``com`` (the
    first of them on a tie); level rests are decided without Qhull (:func:`~asyncevo.evaluators.kinematic_stance.level_rest`)."""
    level = level_rest(points, float(com[0]), float(com[1]))
    if level == level:
        return 0.0, 0.0, float(level)
    try:
        hull = ConvexHull(points)
    except QhullError:  # all candidates in one plane (or too few): a level rest on the lowest points
        return 0.0, 0.0, float(points[:, 2].min())
    eq = hull.equations[hull.equations[:, 2] < -1e-9]  # the lower facets
    if not len(eq):
        return 0.0, 0.0, float(points[:, 2].min())
    a, b, c = -eq[:, 0] / eq[:, 2], -eq[:, 1] / eq[:, 2], -eq[:, 3] / eq[:, 2]
    k = int(np.argmax(a * com[0] + b * com[1] + c))
    return float(a[k]), float(b[k]), float(c[k])


@dataclass(frozen=True)
class KinematicBody:
    """Precomputed planar model of one body (body frame, metres)."""

    layout: ControllerLayout
    corners: np.ndarray  # (4, 2) footprint rectangle corners
    ray_origin: np.ndarray  # (S, 2)
    ray_dir: np.ndarray  # (S, 2)
    ray_height: np.ndarray  # (S,) metres above the floor at rest
    leg_face: np.ndarray  # (L, 3)
    leg_n: np.ndarray  # (L, 3) outward normal, across, up (rolled)
    leg_a: np.ndarray
    leg_u: np.ndarray
    ground_z: float  # body-frame z of the floor at rest, under the chassis centre
    leg_ground: np.ndarray  # (L,) body-frame z of the floor at rest under each leg's tip
    gains: np.ndarray  # (2**L, 3, R): scaled twist = gains[pattern] @ rhs
    wheel_contact: np.ndarray  # (W,) bool: wheels touching the floor
    ray_below: tuple[np.ndarray, ...]  # per arena obstacle, (S,) bool: sensors lower than it (they see it)

    @property
    def n_legs(self) -> int:
        return self.leg_face.shape[0]

    @cached_property
    def rect_centre(self) -> np.ndarray:
        """Centre (2,) of the footprint rectangle, body frame."""
        return (self.corners.min(axis=0) + self.corners.max(axis=0)) / 2

    @cached_property
    def rect_half(self) -> np.ndarray:
        """Half sizes (2,) of the footprint rectangle."""
        return (self.corners.max(axis=0) - self.corners.min(axis=0)) / 2

    @cached_property
    def radius(self) -> float:
        """Metres from the chassis centre to the farthest footprint corner."""
        return float(np.sqrt((self.corners ** 2).sum(axis=1)).max())


_KIND = {"wheel": 0, "caster": 1, "leg": 2}  # feature kinds (organs); the chassis' corners are 3
_CHASSIS = 3
_LEG = _KIND["leg"]
_HEAD_CORNERS = np.array([[sx * HEAD_SIZE[0] / 2, sy * HEAD_SIZE[1] / 2] for sx in (-1, 1) for sy in (-1, 1)])


@dataclass(frozen=True)
class _Features:
    """Candidate ground contacts at rest, organs (in organ order) then the chassis' bottom-face corners
    (ascending x, then y): ``kind (N,)`` (0 wheel, 1 caster, 2 leg, 3 chassis), ``organ (N,)`` (index into
    ``plan.organs``, -1 for the chassis), ``points (N, 3)`` (contact xy, lowest z at rest); and the
    chassis' drag points ``chassis (C, 2)`` (its bottom voxels, or the head's corners when there is no voxel)."""

    kind: np.ndarray
    organ: np.ndarray
    points: np.ndarray
    chassis: np.ndarray


@njit(cache=True)
def _features(vox, shape_x, shape_y, kind, pos, nrm, legs):
    """``(kind, organ, points, chassis)`` of :class:`_Features` (the chassis part only when there are
    voxels, ``vox (V, 3)``: their array indices; grid ``shape_x x shape_y`` cells in x and y), from the
    organs' ``kind`` codes (-1: no contact), faces ``pos``, normals ``nrm`` and the legs' axes ``legs
    (L, 3, 3)`` (a leg's tip is ``|u_z| + |a_z|`` half cross-sections low): the same float operations as
    the numpy expressions they replace."""
    n_o = 0
    for i in range(kind.shape[0]):
        n_o += kind[i] >= 0
    grid = np.zeros((2 * shape_x + 1, 2 * shape_y + 1), dtype=np.bool_)  # corners, in half voxels
    n_cells, zmin = 0, 1 << 30
    for v in range(vox.shape[0]):
        zmin = min(zmin, vox[v, 2])
    for v in range(vox.shape[0]):
        if vox[v, 2] == zmin:
            n_cells += 1
            for dx in (0, 2):
                for dy in (0, 2):
                    grid[2 * vox[v, 0] + dx, 2 * vox[v, 1] + dy] = True
    chassis = np.empty((n_cells, 2))
    c = 0
    for v in range(vox.shape[0]):
        if vox[v, 2] == zmin:
            chassis[c, 0], chassis[c, 1] = (vox[v, 0] - HALF) * VOXEL_SIZE, (vox[v, 1] - HALF) * VOXEL_SIZE
            c += 1
    n = n_o + grid.sum()
    kinds, organs, points = np.full(n, _CHASSIS), np.full(n, -1), np.empty((n, 3))
    f, q = 0, 0
    for i in range(kind.shape[0]):
        k = kind[i]
        if k < 0:
            continue
        if k == 0:
            off, z = WHEEL_OFFSET, pos[i, 2] - WHEEL_RADIUS
        elif k == 1:
            off, z = CASTER_OUT, pos[i, 2] - CASTER_DOWN - CASTER_RADIUS
        else:
            off, z = LEG_SEG1 + LEG_SEG2, pos[i, 2] - LEG_HALF * (abs(legs[q, 2, 2]) + abs(legs[q, 1, 2]))
            q += 1
        kinds[f], organs[f] = k, i
        points[f, 0], points[f, 1], points[f, 2] = pos[i, 0] + off * nrm[i, 0], pos[i, 1] + off * nrm[i, 1], z
        f += 1
    corner_z = ((zmin - HALF) - 0.5) * VOXEL_SIZE
    for a in range(grid.shape[0]):  # ascending x, then y, as np.unique sorts them
        for b in range(grid.shape[1]):
            if grid[a, b]:
                points[f, 0], points[f, 1] = ((a - 1) / 2 - HALF) * VOXEL_SIZE, ((b - 1) / 2 - HALF) * VOXEL_SIZE
                points[f, 2] = corner_z
                f += 1
    return kinds, organs, points, chassis


def _contact_features(plan: BodyPlan, vox: np.ndarray, pos: np.ndarray, nrm: np.ndarray, legs: np.ndarray) -> _Features:
    """The candidate contacts and drag points (:class:`_Features`) of ``plan`` (``vox``: its voxels'
    array indices; ``pos``, ``nrm``: its organs' faces and normals; ``legs (L, 3, 3)``: its legs' axes)."""
    kind = np.array([_KIND.get(o.kind, -1) for o in plan.organs], dtype=np.int64)
    kinds, organs, points, chassis = _features(vox, plan.voxels.shape[0], plan.voxels.shape[1], kind, pos, nrm, legs)
    if not len(vox):  # no chassis: the head's bottom corners
        points = np.concatenate([points, np.column_stack([_HEAD_CORNERS, np.full(4, HEAD_CENTRE[2] - HEAD_SIZE[2] / 2)])])
        kinds, organs, chassis = np.append(kinds, [_CHASSIS] * 4), np.append(organs, [-1] * 4), _HEAD_CORNERS
    return _Features(kinds, organs, points, chassis)


@njit(cache=True)
def _rest_contacts(points, kind, a, b, c, pos, nrm, wheels, legs, sensors, obstacle_heights):
    """What rests on the plane ``z = a x + b y + c`` (body frame): ``(heights (N,), touching (N,) bool,
    static (S, 2), chassis (C, 2), wheel_c (W, 2), tips (L, 2), leg_ground (L,), origins (S', 3),
    ray_height (S',), below (O, S'))``: the plane's z under the candidates ``points`` (kinds ``kind``),
    which touch it, the touching wheels' and casters' contact points, the touching chassis points, the
    wheels' contact points and the legs' tips at rest (organs ``wheels``, ``legs``), the plane under the
    legs' tips, and the sensors' ray origins, heights above the plane and whether they are below each
    obstacle; the float operations of the numpy expressions they replace."""
    n = points.shape[0]
    heights, touching = np.empty(n), np.empty(n, dtype=np.bool_)
    n_static, n_chassis = 0, 0
    for f in range(n):
        heights[f] = a * points[f, 0] + b * points[f, 1] + c
        touching[f] = points[f, 2] - heights[f] <= TOL
        n_static += touching[f] and kind[f] <= 1
        n_chassis += touching[f] and kind[f] == _CHASSIS
    static, chassis, leg_ground = np.empty((n_static, 2)), np.empty((n_chassis, 2)), np.empty(legs.shape[0])
    i_s, i_c, i_l = 0, 0, 0
    for f in range(n):
        if touching[f] and kind[f] <= 1:
            static[i_s, 0], static[i_s, 1] = points[f, 0], points[f, 1]
            i_s += 1
        if touching[f] and kind[f] == _CHASSIS:
            chassis[i_c, 0], chassis[i_c, 1] = points[f, 0], points[f, 1]
            i_c += 1
        if kind[f] == _LEG:
            leg_ground[i_l] = heights[f]
            i_l += 1
    wheel_c, tips = np.empty((wheels.shape[0], 2)), np.empty((legs.shape[0], 2))
    for q in range(wheels.shape[0]):
        for j in range(2):
            wheel_c[q, j] = pos[wheels[q], j] + WHEEL_OFFSET * nrm[wheels[q], j]
    for q in range(legs.shape[0]):
        for j in range(2):
            tips[q, j] = pos[legs[q], j] + (LEG_SEG1 + LEG_SEG2) * nrm[legs[q], j]
    origins, ray_height = np.empty((sensors.shape[0], 3)), np.empty(sensors.shape[0])
    below = np.empty((obstacle_heights.shape[0], sensors.shape[0]), dtype=np.bool_)
    for q in range(sensors.shape[0]):
        for j in range(3):
            origins[q, j] = pos[sensors[q], j] + SENSOR_BOARD * nrm[sensors[q], j]
        ray_height[q] = origins[q, 2] - (a * origins[q, 0] + b * origins[q, 1] + c)
        for o in range(obstacle_heights.shape[0]):
            below[o, q] = ray_height[q] < obstacle_heights[o]
    return heights, touching, static, chassis, wheel_c, tips, leg_ground, origins, ray_height, below


@lru_cache(maxsize=None)
def _stance(n_l: int) -> np.ndarray:
    """``(2**n_l, n_l)`` bool, read-only: leg ``j`` stands in pattern ``p`` when bit ``j`` of ``p`` is set."""
    stance = (np.arange(2 ** n_l)[:, None] >> np.arange(n_l)[None, :]) & 1 == 1
    stance.setflags(write=False)
    return stance


@njit(cache=True)
def _chassis_rows(cp):
    """``(2C, 3)``: the drag rows of the chassis points ``cp (C, 2)`` (x rows, then y rows)."""
    n = cp.shape[0]
    rows = np.empty((2 * n, 3))
    for i in range(n):
        rows[i, 0], rows[i, 1], rows[i, 2] = 1.0, 0.0, -cp[i, 1] / ELL
        rows[n + i, 0], rows[n + i, 1], rows[n + i, 2] = 0.0, 1.0, cp[i, 0] / ELL
    return rows


def _gains(wheel_c: np.ndarray, wheel_n: np.ndarray, tips: np.ndarray, com: np.ndarray, chassis_pts: np.ndarray,
           chassis_touch: bool, static_support: np.ndarray, wheel_contact: np.ndarray) -> np.ndarray:
    """The least-squares twist gains ``(2**L, 3, W + 2L)``, one matrix per stance pattern of the L legs:
    the body twist that best satisfies the rolling wheels (contact points ``wheel_c``, normals
    ``wheel_n``, (W, 2)), the standing legs (tips ``tips (L, 2)``) and the chassis' drag
    (``static_support (S, 2)``: the touching wheels and casters)."""
    n_l = len(tips)
    n_p = 2 ** n_l
    if chassis_touch:
        drag = np.ones(n_p, dtype=np.bool_)
    else:
        drag = ~supported(static_support, tips, _stance(n_l), com)
    chassis_normal = np.zeros((3, 3))
    if drag.any():
        rows = _chassis_rows(chassis_pts)
        chassis_normal = W_CHASSIS / max(len(chassis_pts), 1) * rows.T @ rows  # numpy's matmul: its bits
    a_mat, cols = stance_systems(wheel_c, wheel_n, wheel_contact, tips, drag, chassis_normal)
    return np.linalg.solve(a_mat, cols)  # one LAPACK solve per pattern, as one call each would do


def build_body(plan: BodyPlan, arena: Arena) -> KinematicBody:
    """The planar model of ``plan`` in ``arena`` (see the module docstring)."""
    layout = ControllerLayout.of(plan)
    vox = voxel_indices(plan.voxels)
    rows = organ_rows(plan)
    pos, nrm = rows[:, R_POS:R_POS + 3].copy(), rows[:, R_NRM:R_NRM + 3].copy()
    wheels, legs_i, sensors = (np.array(ix, dtype=np.int64) for ix in (layout.wheels, layout.legs, layout.sensors))
    legs = leg_axes(rows, legs_i)  # n, a, u
    com = centre_of_mass(vox, rows)
    feats = _contact_features(plan, vox, pos, nrm, legs)
    plane = _support_plane(feats.points, com)
    heights = np.array([ob.height for ob in arena.obstacles], dtype=np.float64)
    _, touching, static, chassis_on, wheel_c, tips, leg_ground, origins, ray_height, below = _rest_contacts(
        feats.points, feats.kind, *plane, pos, nrm, wheels, legs_i, sensors, heights)
    chassis_touch = len(chassis_on) > 0
    chassis_pts = chassis_on if chassis_touch else feats.chassis  # drag only where the chassis touches
    wheel_contact = touching[feats.kind == _KIND["wheel"]]  # wheels' features, in organ order
    gains = _gains(wheel_c, nrm[wheels, :2], tips, com, chassis_pts, chassis_touch, static, wheel_contact)
    fp = footprint_of(vox, rows)
    return KinematicBody(
        layout=layout,
        corners=np.array([[fp[0], fp[2]], [fp[1], fp[2]], [fp[1], fp[3]], [fp[0], fp[3]]]),
        ray_origin=origins[:, :2].copy(),
        ray_dir=nrm[sensors, :2],
        ray_height=ray_height,
        leg_face=pos[legs_i],
        leg_n=legs[:, 0].copy(),
        leg_a=legs[:, 1].copy(),
        leg_u=legs[:, 2].copy(),
        ground_z=float(plane[0] * 0.0 + plane[1] * 0.0 + plane[2]),
        leg_ground=leg_ground,
        gains=gains,
        wheel_contact=wheel_contact,
        ray_below=tuple(below),
    )


def advance(pose: np.ndarray, twist: np.ndarray, dt: float | np.ndarray) -> np.ndarray:
    """Poses ``(B, 3)`` (x, y, yaw) after moving ``dt`` seconds (scalar or ``(B,)``) with a constant
    body-frame twist ``(B, 3)`` (vx, vy in m/s, w in rad/s): the SE(2) exponential (series; relative
    error < 3e-6 for turns up to 1 radian per step)."""
    th = twist[:, 2] * dt
    t2 = th * th
    s = dt * (1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)))  # sin(th) / w, series to th^6
    c = dt * th * (0.5 - t2 / 24.0 * (1.0 - t2 / 30.0))  # (1 - cos(th)) / w, series to th^5
    dx = s * twist[:, 0] - c * twist[:, 1]
    dy = c * twist[:, 0] + s * twist[:, 1]
    cos, sin = fcos(pose[:, 2]), fsin(pose[:, 2])
    out = np.empty_like(pose)
    out[:, 0] = pose[:, 0] + cos * dx - sin * dy
    out[:, 1] = pose[:, 1] + sin * dx + cos * dy
    out[:, 2] = np.mod(pose[:, 2] + th + math.pi, 2 * math.pi) - math.pi
    return out
