"""PyBullet geometry: the arena as one static body, a body-plan as one multibody.

Robot (one ``createMultiBody``):

- base link: the skeleton voxels (merged into few boxes by greedy box merging, best of six axis orders,
  for the visual shapes), the head (0.084 x 0.084 x 0.11 m, 0.503 kg) and the sensor boards (0.01 m
  thick). Mass: 0.114 kg + 0.00116 kg per voxel spread over the boxes by voxel count, plus the
  head and 0.005 kg per sensor. The base frame sits at the base's centre of mass, axes parallel to the
  body frame; its inertia is the diagonal of the exact box-sum tensor about that point.
- wheel: a link on a revolute joint about the face's outward normal: a disc of radius 0.03 m and width
  0.01 m whose outer face is 0.03 m out (inside the wheel envelope; the motor housing between face and
  disc is not modelled), 0.05 kg; friction 1.0.
- leg: two links in a chain: a yaw joint at the face turning a 0.03 m segment (0.05 kg, the servo) about
  the rolled up axis, then a pitch joint turning a 0.04 m segment (0.04 kg) about the rolled across axis
  (positive = tip down). Cross-section 0.03 x 0.03 m, total reach 0.07 m (the leg envelope); friction 0.8.
- caster: a ball of radius 0.012 m whose centre is 0.016 m out of the face and 0.018 m below its centre
  (lowest point 0.03 m below the face centre, like a wheel's), 0.015 kg, on a *fixed* link with zero
  friction (``CASTER_MODE = "frictionless"``). A frictionless ball transmits no tangential force, which
  is what a free-rolling ball caster does (bar rolling resistance), and adds no degree of freedom.
  Measured (two-wheeler with two casters, both wheels at output 0.84 for 8 s; ideal path 1.21 m): the
  frictionless ball gives 1.21 m at 1/240 s steps and 1.07 m at 1/40 s; a ball with friction 1.0 on a
  spherical joint (``CASTER_MODE = "spherical"``) 1.14 m and 0.95 m, i.e. it drags; both were stable and
  cost about the same.
- the base collision shape is ONE convex hull of the skeleton voxels, head and sensor boards, not the
  merged boxes: random bodies merge into a median of ~30 boxes (up to ~110), and a compound of that many
  children costs a narrow-phase test per child against the floor plane at every step. Measured on 30
  random robots (60 s each, the two modes interleaved): median 0.31 CPU s per evaluation with the hull,
  0.35 s with the merged boxes (median per-robot ratio 1.25). Against this arena -- a floor plane and
  the faces of walls and blocks, all convex -- a convex body touches exactly where its hull does; only
  a concave recess fitting around a block's edge differs. Masses and inertia still come from the exact
  voxels; the merged boxes (``merge_voxels``) give the visual shapes, and ``COLLISION_MODE = "boxes"``
  makes them the collision shape instead.

Every robot link is in collision group 2 with mask 1|4 (it touches the arena, never itself); walls and
obstacles are group 1, the floor group 4, and sensor rays use mask 1: they see walls and obstacles, never
the floor (a tilted robot does not "see" the ground) nor the robot itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p
from scipy.spatial import ConvexHull

from asyncevo.body.geometry import (
    HALF,
    HEAD_CENTRE,
    HEAD_MASS,
    HEAD_SIZE,
    ORGAN_SPECS,
    SENSOR_RANGE,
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
    SENSOR_BOARD,
    WHEEL_OFFSET,
    WHEEL_RADIUS,
    WHEEL_WIDTH,
    ControllerLayout,
    organ_axes,
    sensor_rays,
)

ARENA_GROUP, ROBOT_GROUP, FLOOR_GROUP = 1, 2, 4  # rays use mask ARENA_GROUP: walls and obstacles only
CASTER_MODE = "frictionless"  # "frictionless": a fixed frictionless ball; "spherical": a ball on a spherical joint
VISUAL_CHUNK = 16  # shapes per createVisualShapeArray
COLLISION_MODE = "hull"  # base collision: "hull" (one convex hull) or "boxes" (the merged boxes, a compound)
LEG_MASSES = (0.05, 0.04)  # kg, yaw segment (servo) and pitch segment; sum = ORGAN_SPECS["leg"].mass
SENSOR_HALF = (SENSOR_BOARD / 2, 0.010, 0.008)  # metres, board half extents (normal, across, up)
FRICTION = {"chassis": 0.5, "wheel": 1.0, "leg": 0.8, "caster": 0.0, "floor": 1.0, "wall": 0.3}

COLOURS = {
    "skeleton": (0.85, 0.82, 0.72, 1.0), "head": (0.20, 0.45, 0.30, 1.0), "sensor": (0.10, 0.35, 0.95, 1.0),
    "wheel": (0.10, 0.10, 0.10, 1.0), "leg": (0.95, 0.55, 0.10, 1.0), "caster": (0.55, 0.55, 0.60, 1.0),
}


def merge_voxels(voxels: np.ndarray) -> list[tuple[tuple[int, int, int], tuple[int, int, int]]]:
    """Cover the filled cells exactly with few boxes: ``[(lo, hi), ...]`` array indices, inclusive.

    Greedy: take the first uncovered cell, grow along the first axis, then the second, then the third
    while every cell is filled and uncovered; repeat. All six axis orders are tried, the fewest boxes kept.
    """
    best: list[tuple[tuple[int, int, int], tuple[int, int, int]]] | None = None
    for order in ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)):
        boxes = _greedy(np.asarray(voxels, dtype=bool), order)
        if best is None or len(boxes) < len(best):
            best = boxes
    return best or []


def _greedy(voxels: np.ndarray, order: tuple[int, int, int]) -> list[tuple[tuple[int, int, int], tuple[int, int, int]]]:
    free = voxels.copy()
    boxes = []
    for start in np.argwhere(voxels):
        if not free[tuple(start)]:
            continue
        lo, hi = start.copy(), start.copy()
        for axis in order:
            while hi[axis] + 1 < voxels.shape[axis]:
                trial_lo, trial_hi = lo.copy(), hi.copy()
                trial_lo[axis] = trial_hi[axis] = hi[axis] + 1
                sl = tuple(slice(a, b + 1) for a, b in zip(trial_lo, trial_hi))
                if not free[sl].all():
                    break
                hi[axis] += 1
        free[tuple(slice(a, b + 1) for a, b in zip(lo, hi))] = False
        boxes.append((tuple(int(v) for v in lo), tuple(int(v) for v in hi)))
    return boxes


@dataclass(frozen=True)
class RobotModel:
    """A built robot: body id, joint indices in controller-output order, base offset, sensor rays."""

    body: int
    wheel_joints: tuple[int, ...]
    leg_joints: tuple[int, ...]  # (yaw, pitch) per leg, legs in organ order
    com: np.ndarray  # body-frame position (metres) of the base link frame (base centre of mass)
    ray_from: np.ndarray  # (n_sensors, 3) ray starts in the base link frame
    ray_to: np.ndarray

    @property
    def com_tuple(self) -> tuple[float, float, float]:
        return float(self.com[0]), float(self.com[1]), float(self.com[2])


def _quat_from_matrix(m: np.ndarray) -> list[float]:
    """Quaternion (x, y, z, w) of a rotation matrix whose columns are the frame's axes."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        return [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    i = int(np.argmax([m[0, 0], m[1, 1], m[2, 2]]))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k]) * 2
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = 0.25 * s
    q[j] = (m[j, i] + m[i, j]) / s
    q[k] = (m[k, i] + m[i, k]) / s
    q[3] = (m[k, j] - m[j, k]) / s
    return q


def base_boxes(plan: BodyPlan, layout: ControllerLayout, merged: bool
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """The base link's parts as boxes, body frame: centres (K, 3) and half extents (K, 3) in metres,
    masses (K,) in kg and colour keys: the skeleton (one box per voxel, or merged boxes when ``merged``),
    the head and the sensor boards. The skeleton's base mass is spread over its voxels."""
    n_vox = plan.n_voxels
    if merged:
        boxes = merge_voxels(plan.voxels)
        lo = np.array([b[0] for b in boxes], dtype=np.float64).reshape(-1, 3) - HALF
        hi = np.array([b[1] for b in boxes], dtype=np.float64).reshape(-1, 3) - HALF
    else:
        lo = hi = np.argwhere(plan.voxels).astype(np.float64) - HALF
    counts = np.prod(hi - lo + 1, axis=1)
    centres = [(lo + hi) / 2 * VOXEL_SIZE]
    halves = [(hi - lo + 1) / 2 * VOXEL_SIZE]
    masses = [counts * (VOXEL_MASS + SKELETON_BASE_MASS / max(n_vox, 1))]
    colours = ["skeleton"] * len(counts)
    head_mass = HEAD_MASS + (SKELETON_BASE_MASS if n_vox == 0 else 0.0)
    centres.append(np.array([HEAD_CENTRE])); halves.append(np.array([HEAD_SIZE]) / 2); masses.append(np.array([head_mass]))
    colours.append("head")
    for i in layout.sensors:
        n, a, u = organ_axes(plan.organs[i])
        centres.append((np.asarray(plan.organs[i].position) + SENSOR_HALF[0] * n)[None])
        halves.append((np.abs(n) * SENSOR_HALF[0] + np.abs(a) * SENSOR_HALF[1] + np.abs(u) * SENSOR_HALF[2])[None])
        masses.append(np.array([ORGAN_SPECS["sensor"].mass]))
        colours.append("sensor")
    return np.concatenate(centres), np.concatenate(halves), np.concatenate(masses), colours


def hull_points(centres: np.ndarray, halves: np.ndarray) -> np.ndarray:
    """Vertices (metres) of the convex hull of the corners of boxes (centres, half extents; (K, 3) each)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)
    corners = (centres[:, None, :] + signs[None] * halves[:, None, :]).reshape(-1, 3)
    # dedupe on a 0.1 mm lattice (voxel corners coincide exactly there) before the hull
    keys = np.round(corners * 1e4).astype(np.int64)
    _, first = np.unique(keys[:, 0] * 10**12 + keys[:, 1] * 10**6 + keys[:, 2], return_index=True)
    corners = corners[np.sort(first)]
    return corners[ConvexHull(corners).vertices]


def build_arena(arena: Arena, client: int, visual: bool = False) -> int:
    """The floor (a static plane, z = 0) and the walls and obstacles (one static compound of boxes), both
    static rigid bodies (maximal coordinates: a static multibody costs ~6 us per step, a rigid body ~0)."""
    floor_col = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    floor_vis = -1
    if visual:
        floor_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[arena.half, arena.half, 0.0005],
                                        visualFramePosition=[0, 0, -0.0005], rgbaColor=[0.93, 0.93, 0.90, 1],
                                        physicsClientId=client)
    floor = p.createMultiBody(0.0, floor_col, floor_vis, useMaximalCoordinates=True, physicsClientId=client)
    p.changeDynamics(floor, -1, lateralFriction=FRICTION["floor"], physicsClientId=client)
    p.setCollisionFilterGroupMask(floor, -1, FLOOR_GROUP, ROBOT_GROUP, physicsClientId=client)
    boxes = list(arena.wall_boxes()) + [(ob.centre, ob.half_extents) for ob in arena.obstacles]
    halves = [list(hx) for _, hx in boxes]
    centres = [list(c) for c, _ in boxes]
    col = p.createCollisionShapeArray([p.GEOM_BOX] * len(boxes), halfExtents=halves, collisionFramePositions=centres,
                                      physicsClientId=client)
    vis = -1
    if visual:
        colours = [[0.55, 0.55, 0.62, 1]] * 4 + [[0.70, 0.30, 0.25, 1]] * len(arena.obstacles)
        vis = p.createVisualShapeArray([p.GEOM_BOX] * len(boxes), halfExtents=halves, visualFramePositions=centres,
                                       rgbaColors=colours, physicsClientId=client)
    walls = p.createMultiBody(0.0, col, vis, useMaximalCoordinates=True, physicsClientId=client)
    p.changeDynamics(walls, -1, lateralFriction=FRICTION["wall"], physicsClientId=client)
    p.setCollisionFilterGroupMask(walls, -1, ARENA_GROUP, ARENA_GROUP | ROBOT_GROUP, physicsClientId=client)
    return walls


def _base(plan: BodyPlan, layout: ControllerLayout, client: int, visual: bool):
    """The chassis (voxels and head) as the multibody's base: its masses, centre of mass, inertia
    diagonal, collision shape and visual shapes (the first chunk is the base's, the rest go on links)."""
    centres, halves, masses, colours = base_boxes(plan, layout, merged=visual or COLLISION_MODE == "boxes")
    com = (masses[:, None] * centres).sum(axis=0) / masses.sum()
    d = centres - com
    s2 = (2 * halves) ** 2
    own = masses[:, None] / 12.0 * np.stack([s2[:, 1] + s2[:, 2], s2[:, 0] + s2[:, 2], s2[:, 0] + s2[:, 1]], axis=1)
    inertia = (own + masses[:, None] * ((d * d).sum(axis=1, keepdims=True) - d * d)).sum(axis=0)
    if COLLISION_MODE == "boxes":
        base_col = p.createCollisionShapeArray([p.GEOM_BOX] * len(masses), halfExtents=halves.tolist(),
                                               collisionFramePositions=(centres - com).tolist(), physicsClientId=client)
    else:
        base_col = p.createCollisionShape(p.GEOM_MESH, vertices=(hull_points(centres, halves) - com).tolist(),
                                          physicsClientId=client)
    base_vis, extra_vis = -1, []
    if visual:  # a visual shape array holds at most 16 shapes (more crash PyBullet): chunk them
        for start in range(0, len(masses), VISUAL_CHUNK):
            part = slice(start, start + VISUAL_CHUNK)
            extra_vis.append(p.createVisualShapeArray(
                [p.GEOM_BOX] * len(masses[part]), halfExtents=halves[part].tolist(),
                visualFramePositions=(centres[part] - com).tolist(),
                rgbaColors=[list(COLOURS[c]) for c in colours[part]], physicsClientId=client))
        base_vis = extra_vis.pop(0)
    return masses, com, inertia, base_col, base_vis, extra_vis


class _Links:
    """The multibody's links as PyBullet's parallel lists, plus each link's friction coefficient."""

    def __init__(self, client: int, visual: bool) -> None:
        self.client, self.visual = client, visual
        self.lists: dict[str, list] = {k: [] for k in ("mass", "col", "vis", "pos", "orn", "ipos", "parent", "type", "axis")}
        self.friction: list[float] = []

    def add(self, mass: float, col: int, vis: int, pos: np.ndarray, frame: np.ndarray, ipos: np.ndarray,
            parent: int, jtype: int, axis: tuple[float, float, float], mu: float) -> int:
        """One link (position in its parent's frame, metres; ``frame``: its rotation); returns its index."""
        links = self.lists
        links["mass"].append(mass); links["col"].append(col); links["vis"].append(vis)
        links["pos"].append(list(pos)); links["orn"].append(_quat_from_matrix(frame)); links["ipos"].append(list(ipos))
        links["parent"].append(parent); links["type"].append(jtype); links["axis"].append(list(axis))
        self.friction.append(mu)
        return len(links["mass"]) - 1

    def shape(self, geom: int, colour: str, **kw) -> tuple[int, int]:
        col = p.createCollisionShape(geom, physicsClientId=self.client, **kw)
        vis = p.createVisualShape(geom, rgbaColor=list(COLOURS[colour]), physicsClientId=self.client,
                                  **{("length" if k == "height" else k): v for k, v in kw.items()}) if self.visual else -1
        return col, vis


def _add_leg(links: _Links, face: np.ndarray, frame: np.ndarray, com: np.ndarray) -> tuple[int, int]:
    """A leg's two links (hip yaw, then knee pitch) at ``face``; returns their joint indices."""
    client = links.client
    # collision: a sphere (first segment) and a capsule (second), inside the 0.03 x 0.03 section
    col1 = p.createCollisionShape(p.GEOM_SPHERE, radius=LEG_HALF, collisionFramePosition=[LEG_SEG1 / 2, 0, 0],
                                  physicsClientId=client)
    col2 = p.createCollisionShape(p.GEOM_CAPSULE, radius=LEG_HALF, height=LEG_SEG2 - 2 * LEG_HALF,
                                  collisionFramePosition=[LEG_SEG2 / 2, 0, 0],
                                  collisionFrameOrientation=[0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5)],
                                  physicsClientId=client)
    vis1 = vis2 = -1
    if links.visual:
        vis1 = p.createVisualShape(p.GEOM_BOX, halfExtents=[LEG_SEG1 / 2, LEG_HALF, LEG_HALF],
                                   visualFramePosition=[LEG_SEG1 / 2, 0, 0], rgbaColor=list(COLOURS["leg"]), physicsClientId=client)
        vis2 = p.createVisualShape(p.GEOM_BOX, halfExtents=[LEG_SEG2 / 2, LEG_HALF * 0.8, LEG_HALF * 0.8],
                                   visualFramePosition=[LEG_SEG2 / 2, 0, 0], rgbaColor=list(COLOURS["wheel"]), physicsClientId=client)
    j1 = links.add(LEG_MASSES[0], col1, vis1, face - com, frame, np.array([LEG_SEG1 / 2, 0, 0]), 0,
                   p.JOINT_REVOLUTE, (0.0, 0.0, 1.0), FRICTION["leg"])
    j2 = links.add(LEG_MASSES[1], col2, vis2, np.array([LEG_SEG1, 0.0, 0.0]), np.eye(3), np.array([LEG_SEG2 / 2, 0, 0]),
                   j1 + 1, p.JOINT_REVOLUTE, (0.0, 1.0, 0.0), FRICTION["leg"])
    return j1, j2


def _add_organs(links: _Links, plan: BodyPlan, com: np.ndarray, lowest: float) -> tuple[list[int], list[int], float]:
    """Every organ's links; returns the wheel joints, the leg joints and the body's lowest point (m)."""
    wheel_joints: list[int] = []
    leg_joints: list[int] = []
    for organ in plan.organs:
        n, a, u = organ_axes(organ)
        face = np.asarray(organ.position, dtype=np.float64)
        if organ.kind == "wheel":
            col, vis = links.shape(p.GEOM_CYLINDER, "wheel", radius=WHEEL_RADIUS, height=WHEEL_WIDTH)
            j = links.add(ORGAN_SPECS["wheel"].mass, col, vis, face + WHEEL_OFFSET * n - com, np.column_stack([a, u, n]),
                          np.zeros(3), 0, p.JOINT_REVOLUTE, (0.0, 0.0, 1.0), FRICTION["wheel"])
            wheel_joints.append(j)
            lowest = min(lowest, face[2] - WHEEL_RADIUS)
        elif organ.kind == "caster":
            col, vis = links.shape(p.GEOM_SPHERE, "caster", radius=CASTER_RADIUS)
            centre = face + CASTER_OUT * n - np.array([0.0, 0.0, CASTER_DOWN])
            if CASTER_MODE == "spherical":  # the alternative measured in the module docstring
                links.add(ORGAN_SPECS["caster"].mass, col, vis, centre - com, np.eye(3), np.zeros(3), 0, p.JOINT_SPHERICAL,
                          (0.0, 0.0, 1.0), FRICTION["wheel"])
            else:
                links.add(ORGAN_SPECS["caster"].mass, col, vis, centre - com, np.eye(3), np.zeros(3), 0, p.JOINT_FIXED,
                          (0.0, 0.0, 1.0), FRICTION["caster"])
            lowest = min(lowest, centre[2] - CASTER_RADIUS)
        elif organ.kind == "leg":
            leg_joints.extend(_add_leg(links, face, np.column_stack([n, a, u]), com))
            lowest = min(lowest, face[2] - LEG_HALF * (abs(u[2]) + abs(a[2])))
    return wheel_joints, leg_joints, lowest


def build_robot(plan: BodyPlan, pose: tuple[float, float, float], client: int, visual: bool = False) -> RobotModel:
    """Create ``plan`` with its chassis centre at world (x, y) = ``pose[:2]``, yaw ``pose[2]`` (radians),
    its lowest point 1 mm above the floor."""
    layout = ControllerLayout.of(plan)
    masses, com, inertia, base_col, base_vis, extra_vis = _base(plan, layout, client, visual)
    links = _Links(client, visual)
    lowest = -(HALF + 0.5) * VOXEL_SIZE if plan.n_voxels else HEAD_CENTRE[2] - HEAD_SIZE[2] / 2
    wheel_joints, leg_joints, lowest = _add_organs(links, plan, com, lowest)
    for vis in extra_vis:  # further chunks of the base's visual boxes, on massless-ish fixed links
        links.add(1e-6, -1, vis, np.zeros(3), np.eye(3), np.zeros(3), 0, p.JOINT_FIXED, (0.0, 0.0, 1.0), FRICTION["chassis"])
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    origin = np.array([x, y, -lowest + 0.001])
    lists, friction = links.lists, links.friction
    body = p.createMultiBody(
        baseMass=float(masses.sum()), baseCollisionShapeIndex=base_col, baseVisualShapeIndex=base_vis,
        basePosition=list(origin + rot @ com), baseOrientation=[0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)],
        linkMasses=lists["mass"], linkCollisionShapeIndices=lists["col"], linkVisualShapeIndices=lists["vis"],
        linkPositions=lists["pos"], linkOrientations=lists["orn"], linkInertialFramePositions=lists["ipos"],
        linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]] * len(lists["mass"]), linkParentIndices=lists["parent"],
        linkJointTypes=lists["type"], linkJointAxis=lists["axis"], physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=FRICTION["chassis"], localInertiaDiagonal=list(inertia), physicsClientId=client)
    for link, mu in enumerate(friction):
        p.changeDynamics(body, link, lateralFriction=mu, physicsClientId=client)
    for link in range(-1, len(friction)):
        p.setCollisionFilterGroupMask(body, link, ROBOT_GROUP, ARENA_GROUP | FLOOR_GROUP, physicsClientId=client)
    origins, dirs = sensor_rays(plan, layout)
    return RobotModel(body, tuple(wheel_joints), tuple(leg_joints), com, origins - com, origins - com + SENSOR_RANGE * dirs)
