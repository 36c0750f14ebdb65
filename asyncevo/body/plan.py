"""The decoded body-plan: chassis voxels and organs (a plain, immutable value)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from asyncevo.body.geometry import (
    GRID,
    HALF,
    HEAD_MASS,
    JOINTS_PER_LEG,
    ORGAN_CODE,
    ORGAN_KINDS,
    ORGAN_SPECS,
    SKELETON_BASE_MASS,
    VOXEL_MASS,
)


@dataclass(frozen=True)
class Organ:
    """One organ on the chassis surface.

    ``cell``: grid coordinates (-5..5 each) of the chassis voxel it is attached to;
    ``normal``: the outward face normal, one of (+-1, 0, 0), (0, +-1, 0); the cell ``cell + normal`` is
    empty or outside the grid; ``position``: metres, body frame, centre of the mounting face;
    ``roll``: radians about the normal, within +-30 degrees.
    """

    kind: str
    cell: tuple[int, int, int]
    normal: tuple[int, int, int]
    position: tuple[float, float, float]
    roll: float

    @property
    def index(self) -> tuple[int, int, int]:
        """Array index of ``cell`` into ``BodyPlan.voxels``."""
        return (self.cell[0] + HALF, self.cell[1] + HALF, self.cell[2] + HALF)

    @property
    def axes(self) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]:
        """Unit vectors (normal, across, up) of the organ's frame, body frame, after its roll.

        Before roll, ``across`` is horizontal with ``z x normal = across`` and ``up`` is +z (a
        right-handed frame ``normal x across = up``); roll turns ``across`` towards ``up`` by ``roll``
        radians about the normal.
        """
        n = tuple(float(c) for c in self.normal)
        a0 = (-n[1], n[0], 0.0)  # z x normal
        c, s = math.cos(self.roll), math.sin(self.roll)
        across = (c * a0[0], c * a0[1], s)
        up = (-s * a0[0], -s * a0[1], c)
        return n, across, up  # type: ignore[return-value]

    @property
    def envelope(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(lo, hi) corners, metres, body frame, of the axis-aligned box around the rolled envelope.

        The envelope (``ORGAN_SPECS[kind]``) runs from the mounting face ``reach`` metres along the
        normal; its ``half_width`` x ``half_height`` rectangle turned by ``roll`` is bounded by
        ``half_width |cos| + half_height |sin|`` across and ``half_width |sin| + half_height |cos|`` up.
        """
        spec = ORGAN_SPECS[self.kind]
        c, s = abs(math.cos(self.roll)), abs(math.sin(self.roll))
        across = spec.half_width * c + spec.half_height * s
        vertical = spec.half_width * s + spec.half_height * c
        half = [0.0, 0.0, vertical]
        half[1 if self.normal[0] else 0] = across
        far = [p + n * spec.reach for p, n in zip(self.position, self.normal)]
        lo = tuple(min(p, f) - h for p, f, h in zip(self.position, far, half))
        hi = tuple(max(p, f) + h for p, f, h in zip(self.position, far, half))
        return lo, hi  # type: ignore[return-value]


@dataclass(frozen=True, eq=False)
class BodyPlan:
    """A decoded body: ``voxels`` bool (11, 11, 11) indexed ``[x+5, y+5, z+5]`` (z up), ``organs``.

    Derived arrays that other parts read often (``organ_matrix``, ``organ_counts``) are computed once
    per plan (``functools.cached_property``: the plan is immutable, so they never go stale)."""

    voxels: np.ndarray
    organs: tuple[Organ, ...]

    def __post_init__(self) -> None:
        if self.voxels.shape != (GRID, GRID, GRID) or self.voxels.dtype != np.bool_:
            raise ValueError(f"voxels must be a bool array of shape (11, 11, 11), got {self.voxels.dtype} {self.voxels.shape}")
        self.voxels.setflags(write=False)

    def same_as(self, other: "BodyPlan") -> bool:
        """Equal voxels and equal organs (in the same order)."""
        return bool(np.array_equal(self.voxels, other.voxels)) and self.organs == other.organs

    @cached_property
    def organ_matrix(self) -> np.ndarray:
        """Read-only int8 (11, 11, 11), indexed like ``voxels``: 0 where no organ is attached to the
        voxel, else the organ's code (``geometry.ORGAN_CODE``: wheel 1, sensor 2, leg 3, caster 4; the
        larger code when two organs share a voxel). The morphological descriptor."""
        matrix = np.zeros((GRID, GRID, GRID), dtype=np.int8)
        for organ in self.organs:
            matrix[organ.index] = max(int(matrix[organ.index]), ORGAN_CODE[organ.kind])
        matrix.setflags(write=False)
        return matrix

    @cached_property
    def organ_counts(self) -> np.ndarray:
        """Read-only int64 (4,): how many organs of each kind, in ``geometry.ORGAN_KINDS`` order
        (wheel, sensor, leg, caster)."""
        counts = np.array([self.count(kind) for kind in ORGAN_KINDS], dtype=np.int64)
        counts.setflags(write=False)
        return counts

    def count(self, kind: str) -> int:
        return sum(1 for o in self.organs if o.kind == kind)

    @property
    def n_wheels(self) -> int:
        return self.count("wheel")

    @property
    def n_sensors(self) -> int:
        return self.count("sensor")

    @property
    def n_legs(self) -> int:
        return self.count("leg")

    @property
    def n_leg_joints(self) -> int:
        return JOINTS_PER_LEG * self.n_legs

    @property
    def n_casters(self) -> int:
        return self.count("caster")

    @property
    def n_voxels(self) -> int:
        return int(self.voxels.sum())

    @property
    def viable(self) -> bool:
        """A body is viable when it can act: at least one wheel or one leg joint."""
        return self.n_wheels + self.n_leg_joints > 0

    @property
    def controller_shape(self) -> tuple[int, int]:
        """(n_in, n_out) of its Elman controller: one input per sensor; one output per wheel and leg joint."""
        return self.n_sensors, self.n_wheels + self.n_leg_joints

    @property
    def archive_key(self) -> tuple[int, int, int]:
        """Index into the controller archive: (wheels, leg joints, sensors)."""
        return self.n_wheels, self.n_leg_joints, self.n_sensors

    @property
    def mass(self) -> float:
        """kg: skeleton (per voxel + base), head and organs."""
        organs = sum(ORGAN_SPECS[o.kind].mass for o in self.organs)
        return VOXEL_MASS * self.n_voxels + SKELETON_BASE_MASS + HEAD_MASS + organs

    def extent(self) -> tuple[int, int, int]:
        """Chassis width, depth, height in voxels (x, y, z spans of the occupied cells; 0 when empty)."""
        spans = []
        for axis in range(3):
            other = tuple(a for a in range(3) if a != axis)
            occupied = np.flatnonzero(self.voxels.any(axis=other))
            spans.append(int(occupied[-1] - occupied[0] + 1) if occupied.size else 0)
        return spans[0], spans[1], spans[2]
