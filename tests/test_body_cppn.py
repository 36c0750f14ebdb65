"""Compiled CPPN: equal to a point-by-point evaluation of the graph, one vectorised pass over points."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from asyncevo.body import compile_cppn, mutate, random_genome
from asyncevo.body import genome as G
from asyncevo.body.cppn import SUM_RULES, apply_activation

SEEDS = st.integers(min_value=0, max_value=2**63 - 1)


def graph_outputs(genome, x: float, y: float, z: float) -> list[float]:
    """Reference: evaluate the networkx graph at one point, by recursion, with ``math``."""
    values = {0: x, 1: y, 2: z, 3: math.sqrt(x * x + y * y + z * z), 4: 1.0}
    functions = {
        "sine": math.sin,
        "sigmoid": lambda a: 2.0 / (1.0 + math.exp(-a)) - 1.0 if a > -700 else -1.0,
        "gaussian": lambda a: 2.0 * math.exp(-a * a) - 1.0,
        "linear": lambda a: max(-1.0, min(1.0, a)),
    }

    def value(node: int) -> float:
        if node not in values:
            data = genome.nodes[node]
            total = sum(w * value(p) for p, _, w in genome.in_edges(node, data="weight"))
            values[node] = functions[data["activation"]](data["gain"] * total + data["bias"])
        return values[node]

    return [value(n) for n in G.OUTPUT_IDS]


@settings(deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow])
@given(seed=SEEDS)
def test_compiled_network_equals_the_graph(seed: int) -> None:
    rng = np.random.default_rng(seed)
    genome = random_genome(rng)
    for _ in range(int(rng.integers(0, 20))):
        genome = mutate(genome, rng, rate=0.4)
    points = rng.uniform(-1, 1, size=(64, 3))
    got = compile_cppn(genome).evaluate(points)
    assert got.shape == (7, 64)
    want = np.array([graph_outputs(genome, *p) for p in points]).T
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert np.all(np.abs(got) <= 1.0)


def test_one_pass_over_all_cells_equals_one_point_at_a_time() -> None:
    genome = random_genome(np.random.default_rng(4))
    cppn = compile_cppn(genome)
    c = np.arange(-5, 6) / 5.5
    points = np.stack(np.meshgrid(c, c, c, indexing="ij"), -1).reshape(-1, 3)
    batch = cppn.evaluate(points)
    assert batch.shape == (7, 1331)
    singles = np.concatenate([cppn.evaluate(points[i : i + 1]) for i in range(0, 1331, 97)], axis=1)
    np.testing.assert_allclose(batch[:, ::97], singles, rtol=0, atol=1e-12)


@settings(deadline=None, max_examples=25, suppress_health_check=[HealthCheck.too_slow])
@given(seed=SEEDS)
def test_ordered_sums_make_each_point_independent_of_the_batch(seed: int) -> None:
    # BLAS sums a point's terms by blocks of columns, so its last bits depend on where it sits in the
    # batch; the ordered rule gives every point the same bits alone, shifted or permuted
    rng = np.random.default_rng(seed)
    genome = random_genome(rng)
    for _ in range(int(rng.integers(0, 8))):
        genome = mutate(genome, rng, rate=0.5)
    cppn = compile_cppn(genome)
    points = rng.uniform(-1, 1, size=(311, 3))
    batch = cppn.evaluate(points)
    perm = rng.permutation(311)
    np.testing.assert_array_equal(cppn.evaluate(points[perm]), batch[:, perm])
    np.testing.assert_array_equal(cppn.evaluate(points[1:]), batch[:, 1:])
    for i in rng.choice(311, size=5, replace=False):
        np.testing.assert_array_equal(cppn.evaluate(points[i : i + 1])[:, 0], batch[:, i])
    np.testing.assert_allclose(cppn.evaluate(points, "blas"), batch, rtol=0, atol=1e-12)  # the same network


def test_mirror_image_points_tie_exactly_when_the_network_cannot_tell_them_apart() -> None:
    # x feeds nothing but the distance input: the outputs at (x, y, z) and (-x, y, z) are equal bit for bit
    found_blas_difference = False
    for seed in range(30):
        genome = random_genome(np.random.default_rng(seed))
        genome.remove_edges_from(list(genome.out_edges(0)))
        cppn = compile_cppn(genome)
        points = np.random.default_rng(seed).uniform(-1, 1, size=(157, 3))
        mirrored = np.concatenate([points, points * [-1, 1, 1]])
        out = cppn.evaluate(mirrored)
        np.testing.assert_array_equal(out[:, :157], out[:, 157:])
        blas = cppn.evaluate(mirrored, "blas")
        found_blas_difference |= not np.array_equal(blas[:, :157], blas[:, 157:])
    assert found_blas_difference, "the BLAS rule this replaces had the defect (if not, this test proves nothing)"


def test_an_unknown_sum_rule_is_refused() -> None:
    assert SUM_RULES == ("ordered", "blas")
    with pytest.raises(ValueError, match="ordered, blas"):
        compile_cppn(random_genome(np.random.default_rng(0))).evaluate(np.zeros((2, 3)), "pairwise")


def test_activations() -> None:
    a = np.linspace(-50, 50, 2001)
    names = list(G.ACTIVATIONS)
    np.testing.assert_allclose(apply_activation(names.index("sigmoid"), a), 2 / (1 + np.exp(-a)) - 1, atol=1e-12)
    np.testing.assert_allclose(apply_activation(names.index("sine"), a), np.sin(a))
    np.testing.assert_allclose(apply_activation(names.index("gaussian"), a), 2 * np.exp(-a * a) - 1)
    np.testing.assert_array_equal(apply_activation(names.index("linear"), a), np.clip(a, -1, 1))
    for code in range(4):
        assert np.all(np.abs(apply_activation(code, a)) <= 1.0)
    with pytest.raises(ValueError):
        apply_activation(7, a)


def test_nodes_that_reach_no_output_are_not_evaluated_and_change_nothing() -> None:
    genome = random_genome(np.random.default_rng(0))
    points = np.random.default_rng(1).uniform(-1, 1, (50, 3))
    first = compile_cppn(genome)
    before = first.evaluate(points)
    genome.add_node(G.HIDDEN_ID_MIN + 1, kind="hidden", activation="sine", gain=1.0, bias=0.0)
    genome.add_edge(0, G.HIDDEN_ID_MIN + 1, weight=2.0)
    compiled = compile_cppn(genome)
    assert len(compiled.steps) == len(first.steps)
    np.testing.assert_array_equal(compiled.evaluate(points), before)


@settings(deadline=None, max_examples=25, suppress_health_check=[HealthCheck.too_slow])
@given(seed=SEEDS)
def test_some_outputs_alone_are_their_rows_of_all_outputs_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    genome = random_genome(rng)
    for _ in range(int(rng.integers(0, 8))):
        genome = mutate(genome, rng, rate=0.5)
    cppn = compile_cppn(genome)
    points = rng.uniform(-1, 1, size=(97, 3))
    for sums in SUM_RULES:
        every = cppn.evaluate(points, sums)
        for outputs in ((0,), (1, 2, 3, 4, 5, 6), (6, 2), tuple(range(7))):
            np.testing.assert_array_equal(cppn.evaluate(points, sums, outputs), every[list(outputs)])


def test_nodes_that_feed_none_of_the_outputs_asked_for_are_skipped() -> None:
    genome = random_genome(np.random.default_rng(0))
    genome.remove_edges_from(list(genome.in_edges(5)))  # material: its bias only
    cppn = compile_cppn(genome)
    assert [step.feeds & 1 for step in cppn.steps].count(1) == 1  # the material output itself
    assert all(step.feeds for step in cppn.steps)


def test_an_unconnected_output_is_its_activated_bias() -> None:
    genome = random_genome(np.random.default_rng(0))
    genome.remove_edges_from(list(genome.in_edges(5)))
    genome.nodes[5].update(activation="sine", gain=1.5, bias=0.3)
    out = compile_cppn(genome).evaluate(np.zeros((3, 3)))
    np.testing.assert_allclose(out[0], math.sin(0.3))


def test_bad_inputs_are_refused() -> None:
    genome = random_genome(np.random.default_rng(0))
    with pytest.raises(ValueError, match="shape"):
        compile_cppn(genome).evaluate(np.zeros((4, 2)))
    hidden = G.hidden_nodes(genome)
    assert len(hidden) >= 2
    genome.add_edge(hidden[0], hidden[1], weight=0.1)
    genome.add_edge(hidden[1], hidden[0], weight=0.1)
    for h in hidden[:2]:
        genome.add_edge(h, 5, weight=0.1)
    with pytest.raises(ValueError, match="cycle"):
        compile_cppn(genome)
