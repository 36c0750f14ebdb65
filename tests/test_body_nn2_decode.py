"""The reference decoder (asyncevo.body.nn2_decode): the stateful network, query order, organ rules, invariants."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from asyncevo.body.decode import BASE_RING_MASK, HEAD_COLUMN_MASK, hits_head, hits_voxels
from asyncevo.body.geometry import MAX_LEGS, MAX_ORGANS, MAX_ROLL
from asyncevo.body.nn2_decode import StatefulCPPN, _material, decode_nn2
from asyncevo.body.nn2_genome import NN2Genome, Node, mutate_nn2, nn2_from_json, nn2_to_json, random_nn2_genome

LINEAR = 3
OUT = {name: 4 + i for i, name in enumerate(("roll", "material", "wheel", "sensor", "leg", "caster"))}


def _linear_genome(edges: list[tuple[int, int, float]], hidden: int = 0) -> NN2Genome:
    """Every node linear with p0 = 1, p1 = 0 (output = clip(a, -3, 3) / 3)."""
    g = NN2Genome()
    g.nodes = [Node(i, "input", LINEAR, 1.0, 0.0) for i in range(4)] + [Node(4 + i, "output", LINEAR, 1.0, 0.0) for i in range(6)]
    g.nodes += [Node(10 + i, "hidden", LINEAR, 1.0, 0.0) for i in range(hidden)]
    g.next_id = 10 + hidden
    g.edges = [list(e) for e in edges]
    return g


def test_the_network_steps_synchronously_one_layer_per_query():
    direct = StatefulCPPN(_linear_genome([(0, OUT["material"], 1.0)]))
    out = direct.steps(np.array([[1, 0, 0], [2, 0, 0], [3, 0, 0]]))
    assert out[:, 1] == pytest.approx([1 / 3, 2 / 3, 1.0])  # input -> output: the current query
    delayed = StatefulCPPN(_linear_genome([(0, 10, 1.0), (10, OUT["material"], 1.0)], hidden=1))
    out = delayed.steps(np.array([[1, 0, 0], [2, 0, 0], [3, 0, 0]]))
    assert out[:, 1] == pytest.approx([0.0, 1 / 9, 2 / 9])  # through one hidden node: the previous query


def test_material_is_queried_z_slowest_x_fastest_with_integer_coordinates():
    net = StatefulCPPN(_linear_genome([(0, 10, 1.0), (10, OUT["material"], 1.0)], hidden=1))
    material = _material(net)  # each cell sees the previous cell's x (threshold 1e-5)
    x = np.arange(-5, 6)
    expected_x = x[np.r_[-1, 0 : 10]] > 0  # previous x in the scan: the row before ends at x = 5
    for xi in range(11):
        column = material[xi].copy()
        if xi == 0:
            assert not column[0, 0]  # the very first query sees the initial state 0
            column[0, 0] = True
        assert column.all() == expected_x[xi] and column.any() == expected_x[xi]


def test_every_site_proposes_an_organ_and_a_fifth_leg_is_skipped():
    # material = sin(x) > 1e-5: slabs x in {-5, -4} and {1, 2, 3}, with inner faces; legs from d: every proposal is a leg
    def genome(organ_output: str, extra=()):
        g = _linear_genome([(0, OUT["material"], 1.0), (3, OUT[organ_output], 1.0), *extra])
        g.nodes[OUT["material"]].activation = 0  # sine
        return g

    plan = decode_nn2(genome("leg"))
    assert plan.n_legs == MAX_LEGS and len(plan.organs) == MAX_LEGS
    assert all(o.roll == 0.0 for o in plan.organs)
    zs = [o.cell[2] for o in plan.organs]
    assert zs == sorted(zs) and zs[0] == -5  # bottom-up
    assert all(abs(c + n) <= 5 for o in plan.organs for c, n in zip(o.cell, o.normal))  # none on the grid's outer faces
    wheels = decode_nn2(genome("wheel", [(2, OUT["roll"], 1.0)]))
    assert wheels.n_wheels == len(wheels.organs) > MAX_LEGS and len(wheels.organs) <= MAX_ORGANS
    assert all(abs(o.roll) <= MAX_ROLL + 1e-12 for o in wheels.organs)
    assert any(o.roll != 0.0 for o in wheels.organs)  # the roll query: output 0 x 30 degrees


def _overlap(a, b) -> bool:
    return all(a[0][i] < b[1][i] - 1e-9 and b[0][i] < a[1][i] - 1e-9 for i in range(3))


def test_random_genomes_decode_to_bodies_within_the_limits():
    rng = np.random.default_rng(7)
    viable = 0
    n = 150
    for i in range(n):
        genome = random_nn2_genome(rng)
        if i % 2:
            genome = mutate_nn2(genome, rng)
        plan = decode_nn2(genome)
        v = plan.voxels
        assert (v & BASE_RING_MASK).sum() == BASE_RING_MASK.sum() and not (v & HEAD_COLUMN_MASK).any()
        assert ndimage.label(v, structure=np.ones((3, 3, 3)))[1] == 1
        assert len(plan.organs) <= MAX_ORGANS and plan.n_legs <= MAX_LEGS
        boxes = []
        for o in plan.organs:
            assert v[o.index] and o.normal[2] == 0 and abs(o.roll) <= MAX_ROLL + 1e-12
            nb = tuple(c + d for c, d in zip(o.index, o.normal))
            assert not (0 <= min(nb) and max(nb) < 11 and v[nb])
            box = o.envelope
            lo, hi = np.array([box[0]]), np.array([box[1]])
            assert not hits_voxels(v, lo, hi)[0] and not hits_head(lo, hi)[0]
            assert not any(_overlap(box, b) for b in boxes)
            boxes.append(box)
        assert decode_nn2(nn2_from_json(nn2_to_json(genome))).same_as(plan)
        viable += plan.viable
    assert viable / n > 0.3  # measured: 0.49 over 1000 random genomes (analysis/encoding_rates.py)
