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
from functools import cached_property

import numpy as np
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
    footprint,
    organ_axes,
    sensor_rays,
)

TOL = 0.003  # metres: features this close to the ground level touch it
W_ROLL, W_LAT, W_LEG, W_CHASSIS = 4.0, 1.0, 0.8, 0.5  # constraint weights (motor, friction coefficients)
EPS = 1e-4  # regularisation of the least-squares twist
ELL = 0.1  # metres: length scale turning the yaw rate into a velocity in the least squares


def fcos(x: np.ndarray) -> np.ndarray:
    """cos in float32 precision (about 1e-7), returned as float64: numpy's float64 sin/cos cost ~10x more
    here and dominate the model's run time; the model is an approximation, and this is deterministic."""
    return np.cos(np.asarray(x, dtype=np.float32)).astype(np.float64)


def fsin(x: np.ndarray) -> np.ndarray:
    """sin in float32 precision, returned as float64 (see :func:`fcos`)."""
    return np.sin(np.asarray(x, dtype=np.float32)).astype(np.float64)


def _row(point: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Row mapping the scaled twist (vx, vy, w * ELL) to the velocity of ``point`` along ``direction``."""
    return np.array([direction[0], direction[1], (point[0] * direction[1] - point[1] * direction[0]) / ELL])


def _inside(points: list[np.ndarray], q: np.ndarray) -> bool:
    """Whether ``q`` (2,) lies in the convex hull of ``points`` (False when they span no area)."""
    if len(points) < 3:
        return False
    try:
        hull = ConvexHull(np.array(points))
    except QhullError:  # collinear or coincident points: no support area
        return False
    return bool(np.all(hull.equations[:, :2] @ q + hull.equations[:, 2] <= 1e-12))


def _support_plane(points: np.ndarray, com: np.ndarray) -> tuple[float, float, float]:
    """The plane ``z = a x + b y + c`` (body frame) the body rests on: the facet of the lower convex hull
    of the candidate contact points ``(N, 3)`` above the centre of mass ``com (2,)`` (small tilts: the
    vertical through the centre of mass), i.e. the highest of the lower facets' planes at ``com``."""
    try:
        hull = ConvexHull(points)
    except QhullError:  # all candidates in one plane (or too few): a level rest on the lowest points
        return 0.0, 0.0, float(points[:, 2].min())
    best: tuple[float, float, float] | None = None
    for nx, ny, nz, d in hull.equations:
        if nz >= -1e-9:
            continue
        a, b, c = -nx / nz, -ny / nz, -d / nz
        if best is None or a * com[0] + b * com[1] + c > best[0] * com[0] + best[1] * com[1] + best[2]:
            best = (float(a), float(b), float(c))
    return best if best is not None else (0.0, 0.0, float(points[:, 2].min()))


def _height(plane: tuple[float, float, float], xy: np.ndarray) -> float:
    return float(plane[0] * xy[0] + plane[1] * xy[1] + plane[2])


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


Feature = tuple[str, int, np.ndarray, float]  # (kind, organ index or -1, contact xy, lowest z at rest)


def _centre_of_mass(plan: BodyPlan, idx: np.ndarray) -> np.ndarray:
    """The xy centre of mass of voxels (``idx``: voxel indices about the centre), head and organs (m)."""
    masses = [np.full(len(idx), VOXEL_MASS + SKELETON_BASE_MASS / max(len(idx), 1)), np.array([HEAD_MASS])]
    points = [idx * VOXEL_SIZE, np.array([HEAD_CENTRE])]
    for o in plan.organs:
        masses.append(np.array([ORGAN_SPECS[o.kind].mass]))
        points.append(np.asarray(o.position)[None] + ORGAN_SPECS[o.kind].reach / 2 * np.asarray(o.normal)[None])
    m, pts = np.concatenate(masses), np.concatenate(points)
    return (m[:, None] * pts).sum(axis=0)[:2] / m.sum()


def _contact_features(plan: BodyPlan, idx: np.ndarray) -> tuple[list[Feature], np.ndarray]:
    """Candidate ground contacts at rest (organs, and the chassis' bottom-face corners) and the chassis'
    drag points (its bottom voxels, or the head's corners when there is no voxel)."""
    features: list[Feature] = []
    for i, o in enumerate(plan.organs):
        n, a, u = organ_axes(o)
        face = np.asarray(o.position, dtype=np.float64)
        if o.kind == "wheel":
            features.append(("wheel", i, (face + WHEEL_OFFSET * n)[:2], face[2] - WHEEL_RADIUS))
        elif o.kind == "caster":
            features.append(("caster", i, (face + CASTER_OUT * n)[:2], face[2] - CASTER_DOWN - CASTER_RADIUS))
        elif o.kind == "leg":
            features.append(("leg", i, (face + (LEG_SEG1 + LEG_SEG2) * n)[:2], face[2] - LEG_HALF * (abs(u[2]) + abs(a[2]))))
    if len(idx):
        zmin = idx[:, 2].min()
        bottom = idx[idx[:, 2] == zmin][:, :2]
        chassis_pts = bottom * VOXEL_SIZE
        corners = np.unique((bottom[:, None, :] + np.array([[-0.5, -0.5], [-0.5, 0.5], [0.5, -0.5], [0.5, 0.5]])).reshape(-1, 2), axis=0)
        chassis_z = (zmin - 0.5) * VOXEL_SIZE
        features += [("chassis", -1, c * VOXEL_SIZE, chassis_z) for c in corners]
    else:
        chassis_pts = np.array([[sx * HEAD_SIZE[0] / 2, sy * HEAD_SIZE[1] / 2] for sx in (-1, 1) for sy in (-1, 1)])
        features += [("chassis", -1, c, HEAD_CENTRE[2] - HEAD_SIZE[2] / 2) for c in chassis_pts]
    return features, chassis_pts


def _gains(plan: BodyPlan, layout: ControllerLayout, com: np.ndarray, chassis_pts: np.ndarray, chassis_touch: bool,
           static_support: list[np.ndarray], wheel_contact: np.ndarray) -> np.ndarray:
    """The least-squares twist gains ``(2**L, 3, W + 2L)``, one matrix per stance pattern of the L legs:
    the body twist that best satisfies the rolling wheels, the standing legs and the chassis' drag."""
    organs = plan.organs
    n_w, n_l = len(layout.wheels), len(layout.legs)
    cp = np.asarray(chassis_pts, dtype=np.float64).reshape(-1, 2)
    rows = np.concatenate([np.stack([np.ones(len(cp)), np.zeros(len(cp)), -cp[:, 1] / ELL], axis=1),   # x
                           np.stack([np.zeros(len(cp)), np.ones(len(cp)), cp[:, 0] / ELL], axis=1)])   # y
    chassis_normal = W_CHASSIS / max(len(cp), 1) * rows.T @ rows
    base = EPS * np.eye(3)
    rhs_cols = np.zeros((3, n_w + 2 * n_l))
    for k, i in enumerate(layout.wheels):
        if not wheel_contact[k]:
            continue
        n = np.asarray(organs[i].normal, dtype=np.float64)[:2]
        c = (np.asarray(organs[i].position)[:2] + WHEEL_OFFSET * n)
        roll, lat = _row(c, np.array([n[1], -n[0]])), _row(c, n)  # rolling direction n x z
        base = base + W_ROLL * np.outer(roll, roll) + W_LAT * np.outer(lat, lat)
        rhs_cols[:, k] = W_ROLL * roll
    leg_rows = []
    for j, i in enumerate(layout.legs):
        n = np.asarray(organs[i].normal, dtype=np.float64)[:2]
        tip = np.asarray(organs[i].position)[:2] + (LEG_SEG1 + LEG_SEG2) * n
        leg_rows.append((tip, _row(tip, np.array([1.0, 0.0])), _row(tip, np.array([0.0, 1.0]))))
    gains = np.zeros((2 ** n_l, 3, n_w + 2 * n_l))
    for pattern in range(2 ** n_l):
        a_mat, cols = base.copy(), rhs_cols.copy()
        support = list(static_support)
        for j, (tip, rx, ry) in enumerate(leg_rows):
            if pattern >> j & 1:
                a_mat += W_LEG * (np.outer(rx, rx) + np.outer(ry, ry))
                cols[:, n_w + 2 * j] = W_LEG * rx
                cols[:, n_w + 2 * j + 1] = W_LEG * ry
                support.append(tip)
        if chassis_touch or not _inside(support, com):
            a_mat += chassis_normal
        gains[pattern] = np.linalg.solve(a_mat, cols)
    return gains


def build_body(plan: BodyPlan, arena: Arena) -> KinematicBody:
    """The planar model of ``plan`` in ``arena`` (see the module docstring)."""
    layout = ControllerLayout.of(plan)
    organs = plan.organs
    idx = np.argwhere(plan.voxels).astype(np.float64) - HALF
    com = _centre_of_mass(plan, idx)
    features, chassis_pts = _contact_features(plan, idx)
    plane = _support_plane(np.array([[*f[2], f[3]] for f in features]), com)
    touching = [f for f in features if f[3] - _height(plane, f[2]) <= TOL]
    static = [f for f in touching if f[0] in ("wheel", "caster")]
    chassis_touch = any(f[0] == "chassis" for f in touching)
    if chassis_touch:  # drag only where the chassis touches
        chassis_pts = np.array([f[2] for f in touching if f[0] == "chassis"])
    ground = _height(plane, np.zeros(2))
    leg_ground = np.array([_height(plane, f[2]) for f in features if f[0] == "leg"])
    wheel_contact = np.array([any(f[1] == i for f in static) for i in layout.wheels], dtype=bool)
    gains = _gains(plan, layout, com, chassis_pts, chassis_touch, [f[2] for f in static], wheel_contact)
    legs = [organ_axes(organs[i]) for i in layout.legs]
    origins, dirs = sensor_rays(plan, layout)
    fp = footprint(plan)
    ray_height = origins[:, 2] - np.array([_height(plane, o[:2]) for o in origins]).reshape(-1)
    return KinematicBody(
        layout=layout,
        corners=np.array([[fp[0], fp[2]], [fp[1], fp[2]], [fp[1], fp[3]], [fp[0], fp[3]]]),
        ray_origin=origins[:, :2].copy(),
        ray_dir=dirs[:, :2].copy(),
        ray_height=ray_height,
        leg_face=np.array([organs[i].position for i in layout.legs], dtype=np.float64).reshape(-1, 3),
        leg_n=np.array([x[0] for x in legs]).reshape(-1, 3),
        leg_a=np.array([x[1] for x in legs]).reshape(-1, 3),
        leg_u=np.array([x[2] for x in legs]).reshape(-1, 3),
        ground_z=float(ground),
        leg_ground=leg_ground,
        gains=gains,
        wheel_contact=wheel_contact,
        ray_below=tuple(ray_height < ob.height for ob in arena.obstacles),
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
