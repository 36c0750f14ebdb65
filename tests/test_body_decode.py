"""The decoder against an independent checker and an independent reference implementation.

Nothing here reuses the decoder's helpers: the CPPN is evaluated point by point with ``math`` from the
genome graph, the chassis repair and organ placement are re-derived from the written specification
with Python sets, and every invariant is checked with plain loops.
"""

from __future__ import annotations

import math
import sys
from collections import deque

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from asyncevo.body import crossover, decode, genome_from_json, genome_to_json, mutate, random_genome
from asyncevo.body.geometry import HEAD_CENTRE, HEAD_SIZE, MAX_ROLL, ORGAN_KINDS, ORGAN_SPECS, VOXEL_SIZE
from asyncevo.body.plan import BodyPlan

SEEDS = st.integers(min_value=0, max_value=2**63 - 1)
NORMALS = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)]  # the decoder's documented site order
R = range(-5, 6)
EPS = 1e-9


def body_settings(max_examples: int) -> settings:
    return settings(deadline=None, max_examples=max_examples, suppress_health_check=[HealthCheck.too_slow])


# ------------------------------------------------------------------------- independent evaluation
def scalar_outputs(genome, point: tuple[float, float, float]) -> list[float]:
    """The 7 CPPN outputs at one normalised point, by recursion over the graph."""
    x, y, z = point
    values = {0: x, 1: y, 2: z, 3: math.sqrt(x * x + y * y + z * z), 4: 1.0}

    def value(node: int) -> float:
        if node not in values:
            data = genome.nodes[node]
            total = sum(genome.edges[p, node]["weight"] * value(p) for p in sorted(genome.predecessors(node)))
            a = data["gain"] * total + data["bias"]
            act = data["activation"]
            if act == "sine":
                values[node] = math.sin(a)
            elif act == "sigmoid":
                values[node] = -1.0 if a < -700 else 2.0 / (1.0 + math.exp(-a)) - 1.0
            elif act == "gaussian":
                values[node] = 2.0 * math.exp(-a * a) - 1.0
            else:
                values[node] = max(-1.0, min(1.0, a))
        return values[node]

    return [value(n) for n in range(5, 12)]


def filled_set(plan: BodyPlan) -> set[tuple[int, int, int]]:
    return {(x, y, z) for x in R for y in R for z in R if plan.voxels[x + 5, y + 5, z + 5]}


def in_grid(c) -> bool:
    return all(-5 <= v <= 5 for v in c)


def in_head_column(c) -> bool:
    return abs(c[0]) <= 2 and abs(c[1]) <= 2


OFFSETS_26 = [(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1) if dx or dy or dz]
RING = {(x, y, -5) for x in R for y in R if max(abs(x), abs(y)) == 3}


def reachable_from_ring(cells: set) -> set:
    """Cells of ``cells`` joined to the base ring through 26-neighbours (breadth-first search)."""
    seen = {c for c in RING if c in cells}
    queue = deque(seen)
    while queue:
        x, y, z = queue.popleft()
        for dx, dy, dz in OFFSETS_26:
            nb = (x + dx, y + dy, z + dz)
            if nb in cells and nb not in seen:
                seen.add(nb)
                queue.append(nb)
    return seen


def envelope(kind: str, position, normal, roll: float):
    spec = ORGAN_SPECS[kind]
    across = spec.half_width * abs(math.cos(roll)) + spec.half_height * abs(math.sin(roll))
    up = spec.half_width * abs(math.sin(roll)) + spec.half_height * abs(math.cos(roll))
    lo, hi = [], []
    for axis in range(3):
        if normal[axis]:
            ends = (position[axis], position[axis] + normal[axis] * spec.reach)
            lo.append(min(ends))
            hi.append(max(ends))
        else:
            half = up if axis == 2 else across
            lo.append(position[axis] - half)
            hi.append(position[axis] + half)
    return lo, hi


def boxes_overlap(a, b) -> bool:
    return all(a[0][i] < b[1][i] - EPS and b[0][i] < a[1][i] - EPS for i in range(3))


def voxel_box(c):
    return [(v - 0.5) * VOXEL_SIZE for v in c], [(v + 0.5) * VOXEL_SIZE for v in c]


HEAD_BOX = ([HEAD_CENTRE[i] - HEAD_SIZE[i] / 2 for i in range(3)], [HEAD_CENTRE[i] + HEAD_SIZE[i] / 2 for i in range(3)])


def box_hits_voxels(box, cells: set) -> bool:
    lo_i = [math.floor(box[0][i] / VOXEL_SIZE) - 1 for i in range(3)]
    hi_i = [math.ceil(box[1][i] / VOXEL_SIZE) + 1 for i in range(3)]
    for x in range(max(lo_i[0], -5), min(hi_i[0], 5) + 1):
        for y in range(max(lo_i[1], -5), min(hi_i[1], 5) + 1):
            for z in range(max(lo_i[2], -5), min(hi_i[2], 5) + 1):
                if (x, y, z) in cells and boxes_overlap(box, voxel_box((x, y, z))):
                    return True
    return False


# ------------------------------------------------------------------------------- invariant checker
def check_plan(plan: BodyPlan) -> None:
    cells = filled_set(plan)
    assert RING <= cells, "the base ring is always filled"
    assert not any(in_head_column(c) for c in cells), "the head column is empty"
    assert reachable_from_ring(cells) == cells, "every voxel is 26-connected to the base"
    for x, y, z in cells:
        if z > -5:
            assert any((x + dx, y + dy, z - 1) in cells for dx in (-1, 0, 1) for dy in (-1, 0, 1)), f"overhang at {(x, y, z)}"
    assert len(plan.organs) <= 8
    assert sum(o.kind == "leg" for o in plan.organs) <= 4
    assert len({(o.cell, o.normal) for o in plan.organs}) == len(plan.organs), "one organ per face"
    boxes = []
    for o in plan.organs:
        assert o.kind in ORGAN_KINDS
        assert o.normal in NORMALS, "organs face outward along +-x or +-y"
        assert o.cell in cells, "an organ sits on a chassis voxel"
        front = tuple(c + n for c, n in zip(o.cell, o.normal))
        assert not in_grid(front) or front not in cells, "the face is on the surface"
        assert not (in_grid(front) and in_head_column(front)), "no organ faces into the head column"
        expected = [(c + 0.5 * n) * VOXEL_SIZE for c, n in zip(o.cell, o.normal)]
        assert o.position == pytest.approx(expected, abs=1e-12), "position is the mounting face centre"
        assert abs(o.roll) <= MAX_ROLL + 1e-12
        box = envelope(o.kind, o.position, o.normal, o.roll)
        assert not box_hits_voxels(box, cells), f"{o.kind} at {o.cell} reaches into the chassis"
        assert not boxes_overlap(box, HEAD_BOX), f"{o.kind} at {o.cell} collides with the head"
        for other in boxes:
            assert not boxes_overlap(box, other), "organs do not collide"
        boxes.append(box)
        assert o.envelope[0] == pytest.approx(box[0], abs=1e-12) and o.envelope[1] == pytest.approx(box[1], abs=1e-12)


# -------------------------------------------------------------------------- reference decoder
def reference_decode(genome):
    """(cells, organs as (kind, cell, normal, roll)) from the specification, or None on a close call."""
    close_call = False
    material = set()
    for c in ((x, y, z) for x in R for y in R for z in R):
        m = scalar_outputs(genome, tuple(v / 5.5 for v in c))[0]
        close_call |= abs(m) < 1e-9
        if m > 0:
            material.add(c)
    cells = (material | RING) - {c for c in material if in_head_column(c)}
    cells = reachable_from_ring(cells)
    for z in range(-4, 6):
        for c in sorted(c for c in cells if c[2] == z):
            if not any((c[0] + dx, c[1] + dy, z - 1) in cells for dx in (-1, 0, 1) for dy in (-1, 0, 1)):
                cells.discard(c)
    cells = reachable_from_ring(cells)
    proposals = []
    for rank, n in enumerate(NORMALS):
        for c in sorted(cells):  # sorted tuples = the array's C order
            front = tuple(a + b for a, b in zip(c, n))
            if (in_grid(front) and front in cells) or (in_grid(front) and in_head_column(front)):
                continue
            face = [a + 0.5 * b for a, b in zip(c, n)]
            out = scalar_outputs(genome, tuple(f / 5.5 for f in face))
            presence, types, roll_out = out[1], out[2:6], out[6]
            close_call |= abs(presence) < 1e-9
            if presence <= 0:
                continue
            best = 0
            for i in range(1, 4):
                if types[i] > types[best]:
                    best = i
            # a near-tie may go either way in floating point; a tie of two clamped outputs at +-1 is exact
            close_call |= any(
                i != best and abs(types[i] - types[best]) < 1e-9 and not (types[i] == types[best] and abs(types[i]) == 1.0)
                for i in range(4)
            )
            kind = ORGAN_KINDS[best]
            roll = max(-1.0, min(1.0, roll_out)) * MAX_ROLL
            position = [f * VOXEL_SIZE for f in face]
            box = envelope(kind, position, n, roll)
            if box_hits_voxels(box, cells) or boxes_overlap(box, HEAD_BOX):
                continue
            proposals.append((presence, rank, c, n, kind, roll, box))
    proposals.sort(key=lambda p: (-p[0], p[1], p[2]))
    values = [p[0] for p in proposals]
    close_call |= any(0 < abs(a - b) < 1e-9 for a, b in zip(values, values[1:]))
    kept = []
    for p in proposals:
        if p[4] == "leg" and sum(k[4] == "leg" for k in kept) >= 4:
            continue
        if any(boxes_overlap(p[6], k[6]) for k in kept):
            continue
        kept.append(p)
        if len(kept) == 8:
            break
    return None if close_call else (cells, [(k[4], k[2], k[3], k[5]) for k in kept])


# ---------------------------------------------------------------------------------------- tests
@body_settings(150)
@given(seed=SEEDS)
def test_random_bodies_satisfy_every_invariant(seed: int) -> None:
    check_plan(decode(random_genome(np.random.default_rng(seed))))


def seeded_genome(seed: int):
    genome = random_genome(np.random.default_rng(seed))
    for _ in range(seed % 4):  # some mutated genomes too (hidden nodes from splits)
        genome = mutate(genome, np.random.default_rng(seed + 1), rate=0.5)
    return genome


def assert_matches_the_reference(genome, reference) -> None:
    cells, organs = reference
    plan = decode(genome)
    assert filled_set(plan) == cells
    assert [(o.kind, o.cell, o.normal) for o in plan.organs] == [o[:3] for o in organs]
    assert [o.roll for o in plan.organs] == pytest.approx([o[3] for o in organs], abs=1e-9)


@body_settings(15)
@given(seed=SEEDS)
def test_decoder_matches_the_reference(seed: int) -> None:
    genome = seeded_genome(seed)
    reference = reference_decode(genome)
    assume(reference is not None)
    assert_matches_the_reference(genome, reference)


# Seeds whose organ presences tie exactly between mirror-image faces (the organ output reads x only
# through the distance input): the cppn_sums = "blas" decoder broke the tie by the faces' places in
# the BLAS batch, not by site order (found by scanning seeds 0..19999; 7565 is a close call elsewhere)
MIRROR_TIE_SEEDS = [243, 3594]


@pytest.mark.parametrize("seed", MIRROR_TIE_SEEDS)
def test_decoder_matches_the_reference_on_mirror_image_ties(seed: int) -> None:
    genome = seeded_genome(seed)
    reference = reference_decode(genome)
    assert reference is not None
    assert_matches_the_reference(genome, reference)
    old = decode(genome, "blas")  # as recorded before: kept, so that recorded runs re-decode as they ran
    assert [(o.kind, o.cell, o.normal) for o in old.organs] != [o[:3] for o in reference[1]]


def test_the_blas_sums_decode_seed_243_as_recorded_runs_did() -> None:
    organs = decode(seeded_genome(243), "blas").organs
    assert (organs[6].kind, organs[6].cell, organs[6].normal) == ("leg", (5, -5, 5), (0, -1, 0))
    assert decode(seeded_genome(243)).organs[6].cell == (-5, -5, 5)  # the site order's first face


@body_settings(12)
@given(seed=SEEDS, steps=st.integers(min_value=5, max_value=30))
def test_long_chains_of_mutation_and_crossover_stay_valid(seed: int, steps: int) -> None:
    rng = np.random.default_rng(seed)
    population = [random_genome(rng) for _ in range(4)]
    for _ in range(steps):
        i, j = rng.choice(len(population), size=2, replace=False)
        child = mutate(crossover(population[i], population[j], rng), rng, rate=0.3)
        plan = decode(child)
        check_plan(plan)
        assert decode(genome_from_json(genome_to_json(child))).same_as(plan)
        population[int(rng.integers(len(population)))] = child


@body_settings(40)
@given(seed=SEEDS)
def test_decoding_is_deterministic_and_survives_json(seed: int) -> None:
    genome = mutate(random_genome(np.random.default_rng(seed)), np.random.default_rng(seed), rate=0.5)
    first, second = decode(genome), decode(genome)
    assert first.same_as(second)
    assert first.organs == second.organs
    again = decode(genome_from_json(genome_to_json(genome)))
    assert again.same_as(first)


def test_a_meaningful_share_of_random_genomes_is_viable(capsys: pytest.CaptureFixture[str]) -> None:
    rng = np.random.default_rng(2024)
    plans = [decode(random_genome(rng)) for _ in range(300)]
    share = float(np.mean([p.viable for p in plans]))
    with capsys.disabled():
        print(f"\nviable share of 300 random genomes: {share:.2f}")
    assert share >= 0.2
    assert np.mean([p.n_voxels > 24 for p in plans]) >= 0.5, "most bodies are more than the base ring"
    assert len({p.n_voxels for p in plans}) > 50, "bodies vary"


def test_empty_material_gives_the_base_ring_with_its_organs() -> None:
    genome = random_genome(np.random.default_rng(0))
    genome.remove_edges_from(list(genome.in_edges(5)))  # material output: constant
    genome.nodes[5].update(activation="linear", gain=1.0, bias=-1.0)
    plan = decode(genome)
    assert filled_set(plan) == RING
    check_plan(plan)


def test_full_material_fills_everything_outside_the_head_column() -> None:
    genome = random_genome(np.random.default_rng(1))
    genome.remove_edges_from(list(genome.in_edges(5)))
    genome.nodes[5].update(activation="linear", gain=1.0, bias=1.0)
    plan = decode(genome)
    assert plan.n_voxels == 11**3 - 5 * 5 * 11
    check_plan(plan)


def test_organ_limits_hold_when_every_site_wants_a_small_leg() -> None:
    genome = random_genome(np.random.default_rng(2))
    for out, bias in ((6, 1.0), (7, -1.0), (8, -1.0), (9, 1.0), (10, -1.0), (11, 0.0)):  # organ, leg wins
        genome.remove_edges_from(list(genome.in_edges(out)))
        genome.nodes[out].update(activation="linear", gain=1.0, bias=bias)
    plan = decode(genome)
    assert plan.n_legs == 4
    assert len(plan.organs) == 4, "every other proposal is a leg too, and a fifth leg is refused"
    check_plan(plan)


def test_benchmark_reports_its_figures() -> None:
    from asyncevo import benchmarks

    figures = benchmarks.get("decode")(True)
    assert figures["median_ms"] > 0
    assert 0.0 <= figures["viable_share"] <= 1.0


def test_decode_module_is_reachable_despite_the_function_of_the_same_name() -> None:
    module = sys.modules["asyncevo.body.decode"]
    assert callable(module.decode)
