"""Bodies and arenas whose kinematic models (every array ``kinematic_jit._model`` gives: the
``KinematicBody`` the numpy model reads, the start pose and the kernel's per-body arrays) are pinned by
``tests/data/kinematic_models.npz``, written by main b83e320's code before ``build_body`` was reworked:

    PYTHONPATH=<checkout of b83e320> python tests/kinematic_model_cases.py tests/data/kinematic_models.npz

(it imports whichever ``asyncevo`` the interpreter sees, so any commit's models can be written). The
cases: random viable bodies of the ``asyncevo`` and ``reference`` encodings, mutants of some of them
(evolved-looking bodies), in the packaged arenas and in one with many obstacles of several heights (the
tile grid's arena, sensors below some obstacles and not others). Used by
``tests/test_evaluators_kinematic_model.py``.
"""

from __future__ import annotations

import sys
from typing import Iterator

import numpy as np

from asyncevo.body.encoding import encoding, random_viable_with
from asyncevo.body.plan import BodyPlan
from asyncevo.seeding import SeedTree
from asyncevo.task.arena import Arena, arena_from_dict, load_arena

N_RANDOM, N_REFERENCE, N_MUTANTS = 160, 60, 80
FIELDS = ("corners", "ray_origin", "ray_dir", "ray_height", "leg_face", "leg_n", "leg_a", "leg_u", "ground_z",
          "leg_ground", "gains", "wheel_contact", "ray_below")
KERNEL = ("body_f", "rays", "below", "legs", "kernel_gains", "n_w", "n_l")


def _many_obstacles() -> Arena:
    """A 2 m arena with 12 small blocks 0.02 to 0.2 m high (at least ``GRID_MIN_OBSTACLES``)."""
    blocks = [{"x": [-0.9 + 0.15 * i, -0.85 + 0.15 * i], "y": [0.3 + 0.05 * (i % 3), 0.4 + 0.05 * (i % 3)],
               "height": 0.02 + 0.0165 * i} for i in range(12)]
    return arena_from_dict({"name": "many", "size": 2.0, "tiles": 8, "start": {"x": 0.0, "y": -0.5},
                            "obstacles": blocks})


def arenas() -> list[Arena]:
    """The arenas of the cases."""
    return [load_arena("side_obstacles"), load_arena("empty"), _many_obstacles()]


def bodies() -> Iterator[BodyPlan]:
    """The cases' bodies, always the same ones (one seed tree)."""
    tree = SeedTree(24)
    own, ref = encoding("asyncevo"), encoding("reference")
    rng = tree.rng("model-cases", "asyncevo")
    genomes = []
    for _ in range(N_RANDOM):
        genome, plan, _tries = random_viable_with(own, rng)
        genomes.append(genome)
        yield plan
    rng = tree.rng("model-cases", "reference")
    for _ in range(N_REFERENCE):
        yield random_viable_with(ref, rng)[1]
    rng = tree.rng("model-cases", "mutants")
    made = 0
    while made < N_MUTANTS:
        genome = genomes[made % len(genomes)]
        for _ in range(1 + made % 5):
            genome = own.mutate(genome, rng)
        plan = own.decode(genome)
        if plan.viable:
            made += 1
            yield plan


def model_arrays(plan: BodyPlan, arena: Arena) -> dict[str, np.ndarray]:
    """Every array of ``plan``'s model in ``arena`` (``KinematicBody`` fields, ``start``, the kernel's)."""
    from asyncevo.evaluators.kinematic_jit import _model

    body, start, kernel = _model(plan, arena)
    out = {f: np.asarray(getattr(body, f)) for f in FIELDS}
    out["layout"] = np.array([len(body.layout.sensors), len(body.layout.wheels), len(body.layout.legs),
                              *body.layout.sensors, *body.layout.wheels, *body.layout.legs])
    out["start"] = np.asarray(start)
    out.update({k: np.asarray(v) for k, v in zip(KERNEL, kernel)})
    return out


def all_arrays() -> dict[str, np.ndarray]:
    """``model_arrays`` of every case (body-major, then arena) and each body's voxels, packed: per name,
    the values of all cases raveled end to end (``name``) and each case's shape (``name:shape``, rows
    padded with -1)."""
    parts: dict[str, list[np.ndarray]] = {}
    for plan in bodies():
        parts.setdefault("voxels", []).append(plan.voxels)
        for arena in arenas():
            for k, v in model_arrays(plan, arena).items():
                parts.setdefault(k, []).append(v)
    out = {}
    for k, vs in parts.items():
        out[k] = np.concatenate([v.ravel() for v in vs])
        shapes = np.full((len(vs), 3), -1, dtype=np.int64)
        for i, v in enumerate(vs):
            shapes[i, :v.ndim] = v.shape
        out[k + ":shape"] = shapes
    return out


def unpack(data: dict, name: str) -> list[np.ndarray]:
    """The arrays of ``name`` packed by :func:`all_arrays`, one per case."""
    flat, out, at = data[name], [], 0
    for row in data[name + ":shape"]:
        shape = tuple(int(d) for d in row if d >= 0)
        size = int(np.prod(shape)) if shape else 1
        out.append(flat[at:at + size].reshape(shape))
        at += size
    return out


if __name__ == "__main__":
    np.savez_compressed(sys.argv[1], **all_arrays())
