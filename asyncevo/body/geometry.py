"""Physical constants of body-plans shared by the decoder and every evaluator.

Body frame: origin at the centre of the 11x11x11 grid, z up, metres. Grid coordinates run -5..5 on
each axis; the voxel with grid coordinates ``(x, y, z)`` has its centre at ``(x, y, z) * VOXEL_SIZE``
and is stored at ``voxels[x + 5, y + 5, z + 5]``. The chassis rests on its bottom layer (z = -5).

Organ *envelopes* are the boxes the decoder uses to drop colliding organs; each evaluator builds its
organ geometry inside these envelopes (rest pose). An envelope starts at the face the organ is mounted
on and extends ``reach`` metres along the outward normal, ``half_width`` metres either side in the
horizontal direction across the face and ``half_height`` metres up and down. Roll (rotation about the
normal, within +-30 degrees) turns the width/height rectangle; the decoder uses its rotated bounding box.
"""

from __future__ import annotations

from dataclasses import dataclass

GRID = 11
HALF = 5  # grid coordinates run -HALF..HALF
VOXEL_SIZE = 0.0198  # metres per voxel edge
VOXEL_MASS = 0.00116  # kg per skeleton voxel
SKELETON_BASE_MASS = 0.114  # kg, added once to the skeleton
HEAD_SIZE = (0.084, 0.084, 0.11)  # metres (x, y, z): the embedded computer
HEAD_MASS = 0.503  # kg
HEAD_COLUMN = 2  # |x| <= 2 and |y| <= 2, all z: kept free of voxels
GRID_BOTTOM_Z = -(HALF + 0.5) * VOXEL_SIZE  # metres: bottom face of the bottom layer
HEAD_CENTRE = (0.0, 0.0, GRID_BOTTOM_Z + HEAD_SIZE[2] / 2)  # the head stands on the ground plane of the chassis

MAX_ORGANS = 8
MAX_LEGS = 4
JOINTS_PER_LEG = 2
MAX_ROLL = 0.5235987755982988  # radians (30 degrees)

ORGAN_KINDS = ("wheel", "sensor", "leg", "caster")  # descriptor codes 1..4 in this order
ORGAN_CODE = {kind: i + 1 for i, kind in enumerate(ORGAN_KINDS)}

WHEEL_TORQUE = 0.183  # N m, wheel motor
LEG_TORQUES = (0.122, 0.385, 0.742)  # N m, the three servo sizes
WHEEL_MAX_SPEED = 6.0  # rad/s at controller output 1
LEG_MAX_ANGLE = 1.3962634015954636  # radians (80 degrees)


@dataclass(frozen=True)
class OrganSpec:
    """Mass (kg) and rest-pose envelope (metres) of one organ kind."""

    kind: str
    mass: float
    reach: float
    half_width: float
    half_height: float


# Masses are not published for the organs; these are our estimates of the reference hardware
# (a geared DC motor + 60 mm wheel; a time-of-flight board; two hobby servos + links; a ball caster).
ORGAN_SPECS: dict[str, OrganSpec] = {
    # wheel: 0.02 m motor housing then a 0.01 m wide disc of radius 0.03 m, axis along the normal
    "wheel": OrganSpec("wheel", mass=0.050, reach=0.030, half_width=0.030, half_height=0.030),
    # proximity sensor: a small board looking along the normal
    "sensor": OrganSpec("sensor", mass=0.005, reach=0.010, half_width=0.010, half_height=0.008),
    # leg: two joints (yaw at the face, pitch 0.03 m out) and links reaching 0.07 m at rest
    "leg": OrganSpec("leg", mass=0.090, reach=0.070, half_width=0.015, half_height=0.015),
    # caster: a 0.012 m ball under a short arm; its lowest point matches a wheel's (0.03 m below the face centre)
    "caster": OrganSpec("caster", mass=0.015, reach=0.028, half_width=0.012, half_height=0.030),
}

SENSOR_RANGE = 1.2  # metres, time-of-flight range; beyond it (or nothing hit) the reading is 0
