"""Tests of asyncevo.evaluators.kinematic_rest: each compiled rest-pose fact has the bits of the
Python/numpy computation it replaces (kept here as the oracle) on the model cases' bodies."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.body.geometry import HALF, HEAD_CENTRE, HEAD_MASS, ORGAN_SPECS, SKELETON_BASE_MASS, VOXEL_MASS, VOXEL_SIZE
from asyncevo.evaluators.kinematic_rest import _pairwise_sum, centre_of_mass, footprint_of, leg_axes, organ_rows
from asyncevo.task.robot_io import ControllerLayout, footprint
from kinematic_model_cases import bodies


def _numpy_centre_of_mass(plan) -> np.ndarray:
    """main b83e320's ``kinematic_model._centre_of_mass`` of a plan."""
    organs = plan.organs
    idx = np.argwhere(plan.voxels).astype(np.float64) - HALF
    pos = np.array([o.position for o in organs], dtype=np.float64).reshape(-1, 3)
    nrm = np.array([o.normal for o in organs], dtype=np.float64).reshape(-1, 3)
    specs = [ORGAN_SPECS[o.kind] for o in organs]
    n_v, n_o = len(idx), len(specs)
    m, pts = np.empty(n_v + 1 + n_o), np.empty((n_v + 1 + n_o, 3))
    m[:n_v], m[n_v] = VOXEL_MASS + SKELETON_BASE_MASS / max(n_v, 1), HEAD_MASS
    pts[:n_v], pts[n_v] = idx * VOXEL_SIZE, HEAD_CENTRE
    m[n_v + 1:] = [s.mass for s in specs]
    pts[n_v + 1:] = pos + np.array([s.reach / 2 for s in specs]).reshape(-1, 1) * nrm
    return (m[:, None] * pts).sum(axis=0)[:2] / m.sum()


@pytest.fixture(scope="module")
def plans() -> list:
    return list(bodies())


def test_centre_of_mass_has_numpys_bits(plans: list) -> None:
    for plan in plans:
        got = centre_of_mass(np.argwhere(plan.voxels), organ_rows(plan))
        assert got.tobytes() == _numpy_centre_of_mass(plan).tobytes()


def test_footprint_has_robot_ios_bits(plans: list) -> None:
    for plan in plans:
        got = footprint_of(np.argwhere(plan.voxels), organ_rows(plan))
        assert np.array(footprint(plan)).tobytes() == got.tobytes()


def test_leg_axes_are_the_organs_axes(plans: list) -> None:
    for plan in plans:
        legs = ControllerLayout.of(plan).legs
        want = np.array([plan.organs[i].axes for i in legs], dtype=np.float64).reshape(-1, 3, 3)
        assert leg_axes(organ_rows(plan), np.array(legs, dtype=np.int64)).tobytes() == want.tobytes()


def test_pairwise_sum_adds_as_numpy_does() -> None:
    rng = np.random.default_rng(7)
    for n in [*range(1, 300), 511, 1024, 1337, 1500, 2049]:
        a = rng.uniform(0.0, 1.0, n) * 10.0 ** rng.uniform(-4, 4, n)
        assert _pairwise_sum(a) == a.sum(), n
    assert _pairwise_sum(np.full(1000, 0.1)) != sum([0.1] * 1000)  # not the plain running sum
