"""Morphological descriptor, distance, features and variance of body-plans (evolution-level novelty).

The *descriptor* is an int8 (11, 11, 11) matrix indexed like ``BodyPlan.voxels``: 0 where no organ is
attached to the chassis voxel, else the organ's code (``geometry.ORGAN_CODE``: wheel 1, sensor 2,
leg 3, caster 4). When two organs sit on different faces of the same voxel, the cell holds the larger
code (a rule that does not depend on the order of ``plan.organs``).

Two *distances* work on descriptors (so they only see organs, not the chassis, as in the reference).
Both start alike: cells holding an organ in both bodies add 11 when the codes differ, 0 otherwise;
when one body has no organ left, each remaining organ of the other adds 11.

:func:`positional_distance` (the reference's ``Novelty::distance_fcts::positional``, the default):
the remaining organs of the body with more of them (A on a tie) are each matched to the *nearest*
remaining organ of the other (Manhattan grid distance; on a tie the first in the cell order:
``cell_order = "x_fastest"`` (x fastest, then y, then z) or ``"x_slowest"``, the order of the
reference's ``for x { for y { for z } }`` loop in ``Novelty::distance_fcts::positional``
(EAFramework/src/Novelty.cpp@4ef0f145)), adding that distance, +11 if the kinds differ. The matching is not
one-to-one: an organ of the smaller set can be the nearest of several, and organs of the smaller set
that are nobody's nearest add nothing. With equal counts the distance need not be symmetric.

:func:`morph_distance` (one-to-one matching, ``evolution.morph_distance = "matching"``):

1. cells holding an organ in both bodies are paired with each other: +11 if the codes differ, else 0;
2. the remaining organs of A and of B are paired greedily, globally, by increasing Manhattan grid
   distance between their cells; among equal distances a same-kind pair goes first, then the pair
   whose (smaller cell, larger cell) is lexicographically smallest. Since a remaining cell belongs to
   one body only, this order is total and does not change when A and B swap, so the distance is
   symmetric. A pair adds its Manhattan distance, +11 if the kinds differ;
3. every organ left without a partner adds 11.

The distance is 0 exactly when the descriptors are equal and >= 1 otherwise.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from asyncevo.body.geometry import GRID, HALF, VOXEL_SIZE
from asyncevo.body.plan import BodyPlan

MISMATCH_COST = 11  # a different organ kind, or an organ with nothing to pair with
COUNT_SCALE = 16.0  # organ counts (wheels, sensors, leg joints, casters) are divided by this
FEATURE_NAMES = ("width", "depth", "height", "voxels", "wheels", "sensors", "leg_joints", "casters")


def morph_descriptor(plan: BodyPlan) -> np.ndarray:
    """The organ matrix of ``plan`` (read-only int8 array (11, 11, 11), codes 0..4): ``plan.organ_matrix``,
    computed once per plan."""
    return plan.organ_matrix


def _as_descriptor(x: BodyPlan | np.ndarray) -> np.ndarray:
    if isinstance(x, BodyPlan):
        return morph_descriptor(x)
    desc = np.asarray(x)
    if desc.shape != (GRID, GRID, GRID):
        raise ValueError(f"a morphological descriptor has shape (11, 11, 11), got {desc.shape}")
    return desc


def morph_distance(a: BodyPlan | np.ndarray, b: BodyPlan | np.ndarray) -> float:
    """Distance between two bodies (or their descriptors); see the module docstring for the rule."""
    da, db = _as_descriptor(a), _as_descriptor(b)
    in_a, in_b = da != 0, db != 0
    both = in_a & in_b
    cost = MISMATCH_COST * int(np.count_nonzero(da[both] != db[both]))
    only_a = np.argwhere(in_a & ~in_b)
    only_b = np.argwhere(in_b & ~in_a)
    if only_a.size == 0 or only_b.size == 0:
        return float(cost + MISMATCH_COST * (len(only_a) + len(only_b)))
    code_a = da[tuple(only_a.T)].astype(np.int64)
    code_b = db[tuple(only_b.T)].astype(np.int64)
    manhattan = np.abs(only_a[:, None, :] - only_b[None, :, :]).sum(axis=2)
    mismatch = code_a[:, None] != code_b[None, :]
    pairs = []
    cells_a, cells_b = [tuple(c) for c in only_a.tolist()], [tuple(c) for c in only_b.tolist()]
    for i, ca in enumerate(cells_a):
        for j, cb in enumerate(cells_b):
            pairs.append((int(manhattan[i, j]), bool(mismatch[i, j]), min(ca, cb), max(ca, cb), i, j))
    pairs.sort()
    used_a: set[int] = set()
    used_b: set[int] = set()
    for dist, differ, _, _, i, j in pairs:
        if i in used_a or j in used_b:
            continue
        used_a.add(i)
        used_b.add(j)
        cost += dist + MISMATCH_COST * differ
    unpaired = len(cells_a) + len(cells_b) - 2 * len(used_a)
    return float(cost + MISMATCH_COST * unpaired)


CELL_ORDERS = ("x_fastest", "x_slowest")


def _remaining_cells(desc: np.ndarray, mask: np.ndarray, cell_order: str = "x_fastest") -> tuple[np.ndarray, np.ndarray]:
    """Cells of ``mask`` in ``cell_order`` (x fastest: (z, y, x) rows; x slowest: (x, y, z) rows; the
    Manhattan distance does not depend on the axis order of a row), and their organ codes."""
    if cell_order == "x_slowest":
        return np.argwhere(mask), desc[mask].astype(np.int64)  # C order over (x, y, z): x varies slowest
    if cell_order != "x_fastest":
        raise ValueError(f"cell_order must be one of {', '.join(CELL_ORDERS)}, got {cell_order!r}")
    cells = np.argwhere(mask.transpose(2, 1, 0))  # C order over (z, y, x): x varies fastest
    return cells, desc.transpose(2, 1, 0)[mask.transpose(2, 1, 0)].astype(np.int64)


def positional_distance(a: BodyPlan | np.ndarray, b: BodyPlan | np.ndarray, cell_order: str = "x_fastest") -> float:
    """The reference's positional distance from ``a`` to ``b`` (see the module docstring)."""
    da, db = _as_descriptor(a), _as_descriptor(b)
    in_a, in_b = da != 0, db != 0
    both = in_a & in_b
    cost = MISMATCH_COST * int(np.count_nonzero(da[both] != db[both]))
    cells_a, code_a = _remaining_cells(da, in_a & ~in_b, cell_order)
    cells_b, code_b = _remaining_cells(db, in_b & ~in_a, cell_order)
    if len(cells_a) == 0 or len(cells_b) == 0:
        return float(cost + MISMATCH_COST * (len(cells_a) + len(cells_b)))
    if len(cells_a) < len(cells_b):
        cells_a, code_a, cells_b, code_b = cells_b, code_b, cells_a, code_a
    manhattan = np.abs(cells_a[:, None, :] - cells_b[None, :, :]).sum(axis=2)
    nearest = np.argmin(manhattan, axis=1)  # the first minimum: the reference's strict "<" scan
    rows = np.arange(len(cells_a))
    cost += int(manhattan[rows, nearest].sum()) + MISMATCH_COST * int(np.count_nonzero(code_a != code_b[nearest]))
    return float(cost)


MORPH_DISTANCES = {"positional": positional_distance, "matching": morph_distance}


CONNECTOR_SCALE = 0.55  # metres: the reference's morph_const::dimension_limit (skeleton 0.23 m + legs)
MORPH_EXTENTS = ("voxels", "connectors")


def connector_extent(plan: BodyPlan) -> tuple[float, float, float]:
    """Width, depth, height (metres) of the bounding box of the organs' connectors *and the origin*
    (the reference's ``getRobotDimensions``: its min / max start at 0).

    A connector is the organ's mounting-face centre (``Organ.position``) with z measured from the
    reference's origin height, the centre of the bottom layer (``generateOrgans`` adds 5 voxels to z).
    The reference reads V-REP's connector model after ``Organ::createOrgan`` moved it by per-kind
    offsets; that model is not reproduced, so the point is the face centre.
    """
    lo, hi = np.zeros(3), np.zeros(3)
    for organ in plan.organs:
        p = np.array(organ.position) + (0.0, 0.0, HALF * VOXEL_SIZE)
        lo, hi = np.minimum(lo, p), np.maximum(hi, p)
    w, d, h = (hi - lo).tolist()
    return w, d, h


def _dimensions(plan: BodyPlan, extent: str) -> tuple[float, float, float]:
    if extent == "voxels":
        w, d, h = plan.extent()
        return w / GRID, d / GRID, h / GRID
    if extent == "connectors":
        w, d, h = connector_extent(plan)
        return w / CONNECTOR_SCALE, d / CONNECTOR_SCALE, h / CONNECTOR_SCALE
    raise ValueError(f"unknown morph_extent {extent!r}; choose from {', '.join(MORPH_EXTENTS)}")


def morph_features(plan: BodyPlan, extent: str = "voxels") -> np.ndarray:
    """Feature vector (8,) in :data:`FEATURE_NAMES` order: width, depth, height (``extent``: ``voxels``
    = chassis voxel extent / 11, ``connectors`` = :func:`connector_extent` / 0.55, the reference's
    ``CartDesc::getCartDesc``), voxels / 1331, and the numbers of wheels, sensors, leg joints, casters / 16."""
    width, depth, height = _dimensions(plan, extent)
    return np.array(
        [
            width,
            depth,
            height,
            plan.n_voxels / GRID**3,
            plan.n_wheels / COUNT_SCALE,
            plan.n_sensors / COUNT_SCALE,
            plan.n_leg_joints / COUNT_SCALE,
            plan.n_casters / COUNT_SCALE,
        ]
    )


def morph_variance_value(plan: BodyPlan, extent: str = "voxels") -> float:
    """One number per robot for the study's morphological variance: the three dimensions (see
    :func:`morph_features`) + (wheels + sensors + leg joints + casters)/16, i.e. the feature vector
    without the voxel count, summed (legs are counted by their joints, as in the feature vector)."""
    f = morph_features(plan, extent)
    return float(f[[0, 1, 2, 4, 5, 6, 7]].sum())


def morph_variance(plans: Iterable[BodyPlan], extent: str = "voxels") -> float:
    """Population variance (ddof 0) of :func:`morph_variance_value` over ``plans`` (e.g. the parents' pool)."""
    values = np.array([morph_variance_value(p, extent) for p in plans])
    if values.size == 0:
        raise ValueError("morph_variance needs at least one body-plan")
    return float(values.var())
