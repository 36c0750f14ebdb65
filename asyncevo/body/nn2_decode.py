"""Reference genome -> :class:`~asyncevo.body.plan.BodyPlan`, and the ``reference`` body encoding.

Sources (paper era): AREFramework ``simulation/src/GenomeDecoder.cpp`` @4ef0f145
(``decodeGenome(..., nn2_cppn_t&)``, ``findSkeletonSurface``), ``simulation/src/Morphology_CPPNMatrix.cpp``
@4ef0f145 (``create``, ``generateOrgans``, ``get_organ_from_cppn``, ``setOrganOrientation``) and nn2
``nn.hpp`` @fc144f1 (``NN::_step``), ``cppn.hpp`` @a3a2efb (``AfCppn``).

**The network is stateful.** nn2's ``step`` updates every node *synchronously* from the outputs its
sources had after the previous step (only the inputs are current), and the decoder calls ``step``
once per query, never resetting the state in between. So an output reached through k hidden nodes
reflects the query made k steps earlier, and a body depends on the order of the queries. We keep
that: :class:`StatefulCPPN` starts at 0 (``Individual::init``, ``EAFramework/include/ARE/Individual.h``
@4ef0f145, calls the genome's ``init``, i.e. ``NN::init``, before every decoding) and the queries run in
the reference's order:

1. **Material**, one step per cell, z slowest, then y, x fastest, inputs the integer cell
   coordinates -5..5 and d = sqrt(x^2 + y^2 + z^2) (no normalisation, no bias input); a cell is
   chassis when output 1 > 1e-5. NaN outputs read as 0 (as in the reference).
2. **Repair**: asyncevo's :func:`~asyncevo.body.decode.repair_chassis` (the existing invariant; it
   follows ``generateSkeleton`` / ``createSkeletonBase`` / ``emptySpaceForHead`` /
   ``removeSkeletonRegions`` / ``removeOverhangs``).
3. **Organ types**: one step per organ site -- every +-x / +-y face whose neighbour is an empty cell
   of the grid (``exploreSkeleton`` never looks beyond it, so the grid's outer faces carry no organ)
   and not the head column -- taken bottom-up (sorted by z; within a layer in asyncevo's site order:
   the reference's is a depth-first walk, 6-connected and seeded on every second cell, through an
   unstable ``std::sort``, which we do not reproduce), inputs the cell's integer coordinates; the
   kind is the argmax of outputs 2..5 (wheel, sensor, leg, caster; first wins). There is no presence
   output: every site proposes an organ.
4. **Placement** in that order: a fifth leg is skipped (no query); otherwise one more step at the same
   cell gives the roll, output 0 x 30 degrees (clipped to +-30 degrees, our organ invariant; the
   reference does not clip, and its gaussian can exceed 1); the organ is kept unless its envelope
   overlaps the chassis, the head or a kept organ (our rule in place of V-REP's ``testOrgan``
   collision and gripper-access tests, which need the V-REP scene); placement stops at 8 organs (the
   reference stops once *more than* 8 are good; 8 is the organ limit every evaluator relies on).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from asyncevo.body.decode import hits_head, hits_voxels, boxes_overlap, envelope_boxes, repair_chassis, surface_sites
from asyncevo.body.geometry import GRID, HALF, MAX_LEGS, MAX_ORGANS, MAX_ROLL, ORGAN_KINDS, VOXEL_SIZE
from asyncevo.body.nn2_genome import (
    JSON_FORMAT,
    N_IN,
    NN2Genome,
    crossover_as_run,
    crossover_nn2,
    mutate_nn2,
    nn2_equal,
    nn2_from_json,
    nn2_to_json,
    random_nn2_genome,
)
from asyncevo.body.plan import BodyPlan, Organ

MATERIAL_THRESHOLD = 1e-5
ROLL_SCALE = 0.523599  # radians per unit of output 0 (the reference's constant)
_SINE, _SIGMOID, _GAUSSIAN, _LINEAR = range(4)


@njit(cache=True)
def _run(src, tgt, w, p0, p1, act, state, queries, out_slots):  # pragma: no cover - compiled
    """Step the network once per row of ``queries`` (n, 4), updating ``state``; outputs (n, 6).
    Only real edges are summed (a missing edge is not a zero weight: 0 x inf would be NaN)."""
    n = state.shape[0]
    result = np.zeros((queries.shape[0], out_slots.shape[0]))
    new = np.empty(n)
    total = np.empty(n)
    for q in range(queries.shape[0]):
        for i in range(N_IN):
            state[i] = queries[q, i]
        total[:] = 0.0
        for e in range(src.shape[0]):
            total[tgt[e]] += w[e] * state[src[e]]
        for i in range(n):
            if i < N_IN:
                new[i] = state[i]
                continue
            a = total[i]
            k = act[i]
            if k == _SINE:
                new[i] = np.sin(p0[i] * a + p1[i])
            elif k == _SIGMOID:
                new[i] = (1.0 / (1.0 + np.exp(-p0[i] * a + p1[i])) - 0.5) * 2.0
            elif k == _GAUSSIAN:
                new[i] = np.exp(-p0[i] * a * a + p1[i])
            else:
                new[i] = min(max(p0[i] * a + p1[i], -3.0), 3.0) / 3.0
        for i in range(n):
            state[i] = new[i]
        for o in range(out_slots.shape[0]):
            v = state[out_slots[o]]
            result[q, o] = 0.0 if np.isnan(v) else v
    return result


class StatefulCPPN:
    """nn2's CPPN stepped one query at a time (see the module docstring). Slots 0..3: inputs."""

    def __init__(self, genome: NN2Genome) -> None:
        pos = genome.position()
        edges = genome.ordered_edges()
        self.src = np.array([pos[e[0]] for e in edges], dtype=np.int64)
        self.tgt = np.array([pos[e[1]] for e in edges], dtype=np.int64)
        self.w = np.array([e[2] for e in edges], dtype=np.float64)
        self.p0 = np.array([nd.p0 for nd in genome.nodes])
        self.p1 = np.array([nd.p1 for nd in genome.nodes])
        self.act = np.array([nd.activation for nd in genome.nodes], dtype=np.int64)
        self.outputs = np.array([pos[i] for i in range(N_IN, N_IN + 6)], dtype=np.int64)
        self.state = np.zeros(len(genome.nodes))  # NN::init: every output 0

    def steps(self, cells: np.ndarray) -> np.ndarray:
        """One synchronous update per integer cell (rows x, y, z; d is added); outputs (n, 6), NaN read as 0."""
        cells = np.asarray(cells, dtype=np.float64).reshape(-1, 3)
        queries = np.concatenate([cells, np.sqrt((cells * cells).sum(axis=1))[:, None]], axis=1)
        return _run(self.src, self.tgt, self.w, self.p0, self.p1, self.act, self.state, queries, self.outputs)


_AXIS = np.arange(-HALF, HALF + 1)
_SCAN = np.stack(np.meshgrid(_AXIS, _AXIS, _AXIS, indexing="ij"), axis=-1).transpose(2, 1, 0, 3).reshape(-1, 3)  # z slowest, x fastest


def _material(net: StatefulCPPN) -> np.ndarray:
    material = np.zeros((GRID, GRID, GRID), dtype=bool)
    hit = net.steps(_SCAN)[:, 1] > MATERIAL_THRESHOLD
    material[_SCAN[:, 0] + HALF, _SCAN[:, 1] + HALF, _SCAN[:, 2] + HALF] = hit
    return material


def _place(voxels: np.ndarray, net: StatefulCPPN) -> tuple[Organ, ...]:
    cells, normals = surface_sites(voxels)
    inside = np.all(np.abs(cells + normals) <= HALF, axis=1)  # exploreSkeleton looks at neighbours inside the grid only
    cells, normals = cells[inside], normals[inside]
    order = np.argsort(cells[:, 2], kind="stable")
    cells, normals = cells[order], normals[order]
    kinds = np.argmax(net.steps(cells)[:, 2:6], axis=1).tolist() if len(cells) else []
    leg = ORGAN_KINDS.index("leg")
    kept: list[Organ] = []
    boxes: list[tuple[list[float], list[float]]] = []
    for cell, normal, kind in zip(cells, normals, kinds):
        if kind == leg and sum(o.kind == "leg" for o in kept) >= MAX_LEGS:
            continue
        roll = float(np.clip(net.steps(cell)[0, 0] * ROLL_SCALE, -MAX_ROLL, MAX_ROLL))
        face = (cell + 0.5 * normal) * VOXEL_SIZE
        lo, hi = envelope_boxes(face[None, :], normal[None, :], np.array([kind]), np.array([roll]))
        if hits_voxels(voxels, lo, hi)[0] or hits_head(lo, hi)[0]:
            continue
        box = (lo[0].tolist(), hi[0].tolist())
        if any(boxes_overlap(box[0], box[1], b[0], b[1]) for b in boxes):
            continue
        boxes.append(box)
        kept.append(Organ(kind=ORGAN_KINDS[kind], cell=tuple(int(c) for c in cell), normal=tuple(int(c) for c in normal),
                          position=tuple(float(p) for p in face), roll=roll))
        if len(kept) == MAX_ORGANS:
            break
    return tuple(kept)


def decode_nn2(genome: NN2Genome) -> BodyPlan:
    """The body-plan a reference genome encodes (see the module docstring for every step)."""
    net = StatefulCPPN(genome)
    voxels = repair_chassis(_material(net))
    return BodyPlan(voxels=voxels, organs=_place(voxels, net))


class ReferenceEncoding:
    """The reference framework's nn2 CPPN body genome (``evolution.body_encoding = "reference"``)."""

    name = "reference"
    genome_type = NN2Genome
    json_format = JSON_FORMAT

    def random(self, rng: np.random.Generator) -> NN2Genome:
        return random_nn2_genome(rng)

    def decode(self, genome: NN2Genome) -> BodyPlan:
        return decode_nn2(genome)

    def mutate(self, genome: NN2Genome, rng: np.random.Generator) -> NN2Genome:
        return mutate_nn2(genome, rng)

    def crossover(self, parent1: NN2Genome, parent2: NN2Genome, rng: np.random.Generator) -> NN2Genome:
        """As it ran: the child is parent 1 (``nn2_genome.crossover_as_run``)."""
        return crossover_as_run(parent1, parent2, rng)

    def offspring(self, parent1: NN2Genome, parent2: NN2Genome, rng: np.random.Generator) -> NN2Genome:
        """``mutate(crossover(parent1, parent2, rng), rng)`` (this encoding's own crossover)."""
        return self.mutate(self.crossover(parent1, parent2, rng), rng)

    def to_json(self, genome: NN2Genome) -> str:
        return nn2_to_json(genome)

    def from_json(self, text: str) -> NN2Genome:
        return nn2_from_json(text)

    def equal(self, a: Any, b: Any) -> bool:
        return nn2_equal(a, b)


class ReferenceCrossoverEncoding(ReferenceEncoding):
    """The reference encoding with nn2's crossover rule as written (``nn2_genome.crossover_nn2``):
    ``evolution.body_encoding = "reference_crossover"``."""

    name = "reference_crossover"

    def crossover(self, parent1: NN2Genome, parent2: NN2Genome, rng: np.random.Generator) -> NN2Genome:
        return crossover_nn2(parent1, parent2, rng)
