"""CPPN genome: random genomes, the seven mutation operators, crossover, JSON, and RNG hygiene."""

from __future__ import annotations

import json
import random

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from asyncevo.body import crossover, genome_from_json, genome_to_json, genomes_equal, mutate, random_genome, validate_genome
from asyncevo.body import genome as G

SEEDS = st.integers(min_value=0, max_value=2**63 - 1)


def quick(max_examples: int) -> settings:
    return settings(deadline=None, max_examples=max_examples, suppress_health_check=[HealthCheck.too_slow])


def structure_ok(g: nx.DiGraph) -> None:
    validate_genome(g)
    assert nx.is_directed_acyclic_graph(g)
    assert [g.nodes[i]["name"] for i in range(5)] == ["x", "y", "z", "d", "bias"]
    assert [g.nodes[i]["name"] for i in range(5, 12)] == list(G.OUTPUT_NAMES)
    assert all(g.in_degree(i) == 0 for i in G.INPUT_IDS)
    assert all(g.out_degree(o) == 0 for o in G.OUTPUT_IDS)


@quick(60)
@given(seed=SEEDS)
def test_random_genome_shape(seed: int) -> None:
    g = random_genome(np.random.default_rng(seed))
    structure_ok(g)
    hidden = G.hidden_nodes(g)
    assert 0 <= len(hidden) <= 5
    possible = 5 * (len(hidden) + 7) + len(hidden) * (len(hidden) - 1) // 2 + 7 * len(hidden)
    assert 10 <= g.number_of_edges() <= min(100, possible)
    for n in G.computing_nodes(g):
        assert g.nodes[n]["activation"] in G.ACTIVATIONS


def test_random_genomes_cover_the_ranges() -> None:
    rng = np.random.default_rng(7)
    genomes = [random_genome(rng) for _ in range(300)]
    assert {len(G.hidden_nodes(g)) for g in genomes} == set(range(6))
    edges = [g.number_of_edges() for g in genomes]
    assert min(edges) <= 15 and max(edges) >= 90
    assert {g.nodes[n]["activation"] for g in genomes for n in G.computing_nodes(g)} == set(G.ACTIVATIONS)


def test_random_genome_is_reproducible_from_its_generator() -> None:
    a = random_genome(np.random.default_rng(3))
    b = random_genome(np.random.default_rng(3))
    assert genomes_equal(a, b)
    assert not genomes_equal(a, random_genome(np.random.default_rng(4)))


@quick(40)
@given(seed=SEEDS)
def test_mutate_returns_a_new_genome_and_leaves_its_argument_alone(seed: int) -> None:
    rng = np.random.default_rng(seed)
    parent = random_genome(rng)
    before = genome_to_json(parent)
    child = mutate(parent, rng, rate=1.0)
    assert child is not parent
    assert genome_to_json(parent) == before
    structure_ok(child)


@quick(25)
@given(seed=SEEDS, steps=st.integers(min_value=10, max_value=80))
def test_long_mutation_chains_stay_feed_forward(seed: int, steps: int) -> None:
    rng = np.random.default_rng(seed)
    g = random_genome(rng)
    for _ in range(steps):
        g = mutate(g, rng, rate=0.5)
    structure_ok(g)


def test_mutation_does_nothing_at_rate_zero_and_something_at_the_default_rate() -> None:
    rng = np.random.default_rng(11)
    g = random_genome(rng)
    assert genomes_equal(mutate(g, rng, rate=0.0), g)
    changed = sum(not genomes_equal(mutate(g, rng), g) for _ in range(400))
    # seven operators at p = 0.1: a child differs with probability about 1 - 0.9^7 = 0.52
    assert 0.4 < changed / 400 < 0.65


def _apply(op, seed: int):
    """A random genome (from ``seed``) with a third of its edges removed, so that every operator has
    room to act (random genomes are often complete), and a copy with operator ``op`` applied."""
    g = random_genome(np.random.default_rng(seed))
    g.remove_edges_from(sorted(g.edges)[::3])
    child = g.copy()
    op(child, np.random.default_rng(seed))
    structure_ok(child)
    return g, child


def _edge_weights(g):
    return {e: g.edges[e]["weight"] for e in g.edges}


def test_weight_perturbation_changes_weights_only_within_bounds() -> None:
    for seed in range(30):
        g, child = _apply(G._mutate_weights, seed)
        assert set(child.edges) == set(g.edges)
        before, after = _edge_weights(g), _edge_weights(child)
        changed = [e for e in before if before[e] != after[e]]
        assert changed, "at least one weight moves"
        assert all(G.WEIGHT_BOUNDS[0] <= w <= G.WEIGHT_BOUNDS[1] for w in after.values())
        assert dict(g.nodes(data=True)) == dict(child.nodes(data=True))


def test_polynomial_mutation_is_bounded_and_mostly_small() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(-3, 3, 20000)
    y = G.polynomial_mutation(x, -3.0, 3.0, rng)
    assert np.all((-3 <= y) & (y <= 3))
    assert np.median(np.abs(y - x)) < 0.2 * 6  # eta 15: perturbations are a small share of the range
    assert np.mean(y != x) > 0.99
    edge = G.polynomial_mutation(np.full(1000, 3.0), -3.0, 3.0, rng)
    assert np.all(edge <= 3.0) and np.any(edge < 3.0)


def test_rewire_moves_one_end_of_one_edge() -> None:
    moved = 0
    for seed in range(40):
        g, child = _apply(G._rewire_edge, seed)
        assert child.number_of_edges() == g.number_of_edges()
        gone, new = set(g.edges) - set(child.edges), set(child.edges) - set(g.edges)
        assert len(gone) == len(new) <= 1
        if gone:
            (u, v), (s, t) = gone.pop(), new.pop()
            assert u == s or v == t
            assert g.edges[u, v]["weight"] == child.edges[s, t]["weight"]
            moved += 1
    assert moved == 40


def test_activation_mutation_changes_one_node() -> None:
    switched = 0
    for seed in range(60):
        g, child = _apply(G._mutate_activation, seed)
        assert _edge_weights(g) == _edge_weights(child)
        diff = [n for n in g.nodes if g.nodes[n] != child.nodes[n]]
        assert len(diff) <= 1
        for n in diff:
            assert G.GAIN_BOUNDS[0] <= child.nodes[n]["gain"] <= G.GAIN_BOUNDS[1]
            assert G.BIAS_BOUNDS[0] <= child.nodes[n]["bias"] <= G.BIAS_BOUNDS[1]
            switched += g.nodes[n]["activation"] != child.nodes[n]["activation"]
    assert 5 <= switched <= 30  # p = 0.25 of also switching the function


def test_add_and_delete_connection() -> None:
    for seed in range(20):
        g, child = _apply(G._add_connection, seed)
        assert child.number_of_edges() == g.number_of_edges() + 1 and set(g.edges) < set(child.edges)
        g, child = _apply(G._delete_connection, seed)
        assert child.number_of_edges() == g.number_of_edges() - 1 and set(child.edges) < set(g.edges)


def test_add_connection_is_a_no_op_on_a_complete_network() -> None:
    g = random_genome(np.random.default_rng(0))
    for s in range(12):
        for t in range(5, 12):
            if not g.has_edge(s, t) and s < 5:
                g.add_edge(s, t, weight=0.5)
    for h in G.hidden_nodes(g):
        g.remove_node(h)
    child = g.copy()
    G._add_connection(child, np.random.default_rng(0))
    assert genomes_equal(child, g)


def test_add_node_splits_an_edge_with_an_innovation_id() -> None:
    for seed in range(20):
        g, child = _apply(G._add_node, seed)
        new = set(child.nodes) - set(g.nodes)
        assert len(new) == 1
        node = new.pop()
        (u, v), = set(g.edges) - set(child.edges)
        assert node in {G.split_node_id(u, v, k) for k in range(5)}
        assert child.edges[u, node]["weight"] == 1.0
        assert child.edges[node, v]["weight"] == g.edges[u, v]["weight"]
        # the same split in another copy of the genome gives the same id: crossover can match it
        _, twin = _apply(G._add_node, seed)
        assert set(twin.nodes) == set(child.nodes)


def test_split_ids_do_not_clash_when_an_edge_is_split_twice() -> None:
    g = random_genome(np.random.default_rng(0))
    u, v = sorted(g.edges)[0]
    g.remove_edge(u, v)
    g.add_node(G.split_node_id(u, v, 0), kind="hidden", activation="sine", gain=1.0, bias=0.0)
    g.add_edge(u, v, weight=0.1)  # the same edge exists again: a second split needs a new id
    assert G._new_split_id(g, u, v) == G.split_node_id(u, v, 1)


def test_delete_node_removes_a_hidden_node_and_its_edges() -> None:
    for seed in range(20):
        g, child = _apply(G._delete_node, seed)
        if not G.hidden_nodes(g):
            assert genomes_equal(g, child)
            continue
        gone = set(g.nodes) - set(child.nodes)
        assert len(gone) == 1 and gone <= set(G.hidden_nodes(g))
        assert child.number_of_edges() == g.number_of_edges() - g.degree(next(iter(gone)))


def test_crossover_copies_parent1_and_takes_matched_activations_half_the_time() -> None:
    rng = np.random.default_rng(5)
    a, b = random_genome(rng), random_genome(rng)
    for out in G.OUTPUT_IDS:  # make every output of b distinguishable
        b.nodes[out].update(gain=0.5 + out / 100)
    taken = 0
    for _ in range(200):
        child = crossover(a, b, rng)
        assert set(child.edges) == set(a.edges) and _edge_weights(child) == _edge_weights(a)
        for n in G.computing_nodes(child):
            attrs = {k: child.nodes[n][k] for k in ("activation", "gain", "bias")}
            from_a = {k: a.nodes[n][k] for k in attrs}
            if n in b:
                from_b = {k: b.nodes[n][k] for k in attrs}
                assert attrs in (from_a, from_b)
                taken += attrs == from_b
            else:
                assert attrs == from_a
    assert 0.4 < taken / (200 * len(G.OUTPUT_IDS)) < 0.6
    assert genome_to_json(a) != genome_to_json(b)


def _layout(g: nx.DiGraph) -> tuple:
    """Everything of a graph's iteration order an operator or a decoder may read."""
    return (list(g.nodes(data=True)), list(g.edges(data=True)), [list(g.pred[n]) for n in g], [list(g.succ[n]) for n in g])


@pytest.mark.parametrize("seed", range(30))
def test_offspring_is_mutate_of_crossover_with_one_copy_fewer(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b = random_genome(rng), random_genome(rng)
    for _ in range(seed % 4):  # older lineages: hidden nodes, rewired edges
        a, b = mutate(a, rng, rate=0.5), mutate(b, rng, rate=0.5)
    before = (_layout(a), _layout(b))
    r1, r2 = np.random.default_rng([seed, 1]), np.random.default_rng([seed, 1])
    expected = mutate(crossover(a, b, r1), r1, rate=0.5)
    got = G.offspring(a, b, r2, rate=0.5)
    assert _layout(got) == _layout(expected)  # the same genome, in the same iteration order
    assert r1.random() == r2.random()  # the same draws
    assert (_layout(a), _layout(b)) == before and got is not a and got is not b


def test_crossover_matches_hidden_nodes_made_by_the_same_split() -> None:
    rng = np.random.default_rng(9)
    base = random_genome(rng)
    a, b = base.copy(), base.copy()
    G._add_node(a, np.random.default_rng(1))
    G._add_node(b, np.random.default_rng(1))
    shared = set(G.hidden_nodes(a)) & set(G.hidden_nodes(b)) - set(G.hidden_nodes(base))
    assert shared
    node = shared.pop()
    b.nodes[node]["activation"] = next(x for x in G.ACTIVATIONS if x != a.nodes[node]["activation"])
    seen = {crossover(a, b, np.random.default_rng(s)).nodes[node]["activation"] for s in range(20)}
    assert seen == {a.nodes[node]["activation"], b.nodes[node]["activation"]}


def test_variation_never_touches_global_random_state() -> None:
    np.random.seed(123)
    random.seed(123)
    np_state, py_state = np.random.get_state(), random.getstate()
    rng = np.random.default_rng(0)
    a, b = random_genome(rng), random_genome(rng)
    for _ in range(50):
        a = mutate(crossover(a, b, rng), rng, rate=0.5)
    genome_from_json(genome_to_json(a))
    after = np.random.get_state()
    assert all(np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y for x, y in zip(np_state, after))
    assert random.getstate() == py_state


@quick(40)
@given(seed=SEEDS)
def test_json_round_trip_is_exact(seed: int) -> None:
    rng = np.random.default_rng(seed)
    g = mutate(mutate(random_genome(rng), rng, rate=0.5), rng, rate=0.5)
    back = genome_from_json(genome_to_json(g))
    assert genomes_equal(g, back)
    assert genome_to_json(back) == genome_to_json(g)
    # equal genomes vary identically, whatever their insertion order
    assert genomes_equal(mutate(g, np.random.default_rng(1), rate=0.5), mutate(back, np.random.default_rng(1), rate=0.5))


def _doc(seed: int = 0) -> dict:
    return json.loads(genome_to_json(random_genome(np.random.default_rng(seed))))


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda d: "{not json", "not valid JSON"),
        (lambda d: json.dumps([1, 2]), "format"),
        (lambda d: json.dumps({**d, "version": 99}), "version"),
        (lambda d: json.dumps({k: v for k, v in d.items() if k != "edges"}), "edges"),
        (lambda d: json.dumps({**d, "nodes": d["nodes"][1:], "edges": [e for e in d["edges"] if e["source"]]}), "input 'x'"),
        (lambda d: json.dumps({**d, "nodes": d["nodes"] + [d["nodes"][0]]}), "twice"),
        (lambda d: json.dumps({**d, "edges": d["edges"] + [{"source": 0, "target": 999, "weight": 1.0}]}), "missing node"),
        (lambda d: json.dumps({**d, "edges": d["edges"] + [{"source": 5, "target": 6, "weight": 1.0}]}), "leave an output"),
        (lambda d: json.dumps({**d, "edges": [{**d["edges"][0], "weight": 7.5}] + d["edges"][1:]}), "outside"),
        (lambda d: json.dumps({**d, "edges": [{**d["edges"][0], "weight": "x"}] + d["edges"][1:]}), "finite number"),
        (lambda d: json.dumps({**d, "nodes": [{**n, "activation": "relu"} if n["id"] == 5 else n for n in d["nodes"]]}), "activation"),
        (lambda d: json.dumps({**d, "nodes": [{**n, "colour": 1} if n["id"] == 5 else n for n in d["nodes"]]}), "unknown fields"),
    ],
)
def test_malformed_json_gives_a_clear_value_error(damage, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        genome_from_json(damage(_doc()))


def test_a_cycle_in_json_is_refused() -> None:
    rng = np.random.default_rng(0)
    g = random_genome(rng)
    while len(G.hidden_nodes(g)) < 2:
        G._add_node(g, rng)
    h1, h2 = G.hidden_nodes(g)[:2]
    g.add_edge(h1, h2, weight=0.5)
    g.add_edge(h2, h1, weight=0.5)
    with pytest.raises(ValueError, match="cycle"):
        genome_from_json(genome_to_json(g))
