"""Hand-built body-plans for tests, examples and benchmarks that must not depend on the CPPN decoder.

All stand on a two-layer chassis ring around the head column (``max(|x|, |y|) == 3``, z = -5 and -4);
organs are mounted on that ring's outer faces.
"""

from __future__ import annotations

import numpy as np

from asyncevo.body.geometry import GRID, HALF, VOXEL_SIZE
from asyncevo.body.plan import BodyPlan, Organ
from asyncevo.control.elman import N_CONTEXT, N_HIDDEN, n_params


def ring_voxels(layers: tuple[int, ...] = (-5, -4), radius: int = 3) -> np.ndarray:
    """Bool (11, 11, 11): a square ring ``max(|x|, |y|) == radius`` on each z in ``layers``."""
    vox = np.zeros((GRID, GRID, GRID), dtype=bool)
    r = np.arange(-HALF, HALF + 1)
    gx, gy = np.meshgrid(r, r, indexing="ij")
    ring = np.maximum(np.abs(gx), np.abs(gy)) == radius
    for z in layers:
        vox[:, :, z + HALF] = ring
    return vox


def organ(kind: str, cell: tuple[int, int, int], normal: tuple[int, int, int], roll: float = 0.0) -> Organ:
    """An organ on the face of ``cell`` with outward ``normal`` (position = face centre, metres)."""
    pos = tuple(float((c + 0.5 * n) * VOXEL_SIZE) for c, n in zip(cell, normal))
    return Organ(kind=kind, cell=cell, normal=normal, position=pos, roll=roll)  # type: ignore[arg-type]


def two_wheeler(sensors: bool = True) -> BodyPlan:
    """Wheels on the +y and -y faces (axes along y: it drives along body x), casters front and back
    (+x, -x) and, optionally, two sensors looking along +x and -x."""
    organs = [
        organ("wheel", (0, 3, -5), (0, 1, 0)),
        organ("wheel", (0, -3, -5), (0, -1, 0)),
        organ("caster", (3, 0, -5), (1, 0, 0)),
        organ("caster", (-3, 0, -5), (-1, 0, 0)),
    ]
    if sensors:
        organs += [organ("sensor", (3, 2, -4), (1, 0, 0)), organ("sensor", (-3, -2, -4), (-1, 0, 0))]
    return BodyPlan(voxels=ring_voxels(), organs=tuple(organs))


def one_wheeler() -> BodyPlan:
    """A single wheel on the +y face and a caster on +x: it drags its chassis and turns."""
    organs = (organ("wheel", (0, 3, -5), (0, 1, 0)), organ("caster", (3, 0, -5), (1, 0, 0)))
    return BodyPlan(voxels=ring_voxels(), organs=organs)


def quadruped() -> BodyPlan:
    """Four legs, one on each side face of the bottom layer, and a sensor looking along +x."""
    organs = (
        organ("leg", (3, 0, -5), (1, 0, 0)),
        organ("leg", (-3, 0, -5), (-1, 0, 0)),
        organ("leg", (0, 3, -5), (0, 1, 0)),
        organ("leg", (0, -3, -5), (0, -1, 0)),
        organ("sensor", (3, 2, -4), (1, 0, 0)),
    )
    return BodyPlan(voxels=ring_voxels(), organs=organs)


def wheeled_legged() -> BodyPlan:
    """Two wheels (on +y, -y), one leg on -x, a caster on +x, sensors on +x and +y (rolled organs)."""
    organs = (
        organ("wheel", (1, 3, -5), (0, 1, 0)),
        organ("wheel", (1, -3, -5), (0, -1, 0)),
        organ("leg", (-3, 0, -5), (-1, 0, 0), roll=0.3),
        organ("caster", (3, 0, -5), (1, 0, 0)),
        organ("sensor", (3, -2, -4), (1, 0, 0), roll=-0.2),
        organ("sensor", (-2, 3, -4), (0, 1, 0)),
    )
    return BodyPlan(voxels=ring_voxels(), organs=organs)


EXAMPLES = {"two_wheeler": two_wheeler, "one_wheeler": one_wheeler, "quadruped": quadruped, "wheeled_legged": wheeled_legged}


def constant_output_params(plan: BodyPlan, signs: list[float]) -> np.ndarray:
    """Controller parameters (within [-1, 1]) whose outputs are constant: about ``0.84 * sign`` for
    each output (``signs`` in controller-output order, each -1, 0 or 1), whatever the inputs."""
    n_in, n_out = plan.controller_shape
    if len(signs) != n_out:
        raise ValueError(f"the body has {n_out} controller outputs, got {len(signs)} signs")
    params = np.zeros(n_params(n_in, n_out))
    h = N_HIDDEN
    at = h * n_in
    params[at : at + h] = 1.0  # hidden biases: every hidden unit at tanh(tanh(1) / 2) ~ 0.36
    at += h + h * N_CONTEXT
    params[at : at + n_out * h] = np.repeat(np.asarray(signs, dtype=np.float64), h)  # hidden -> output
    at += n_out * h
    params[at : at + n_out] = signs  # output biases
    return params
