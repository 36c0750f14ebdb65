"""The reference body genome (asyncevo.body.nn2_genome): operator rates, the EvoFloat rule, crossover, JSON."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from asyncevo.body import nn2_genome as ng
from asyncevo.body.nn2_genome import NN2Genome, Node

N_MUTATIONS = 10_000


def _bounds(n: int, p: float) -> tuple[float, float]:
    """Share of successes in ``n`` trials of probability ``p`` outside which a seeded run fails (1e-6 tails)."""
    lo, hi = stats.binom.interval(1 - 1e-6, n, p)
    return lo / n, hi / n


def _fixed_genome() -> NN2Genome:
    """A genome with 2 hidden nodes and 12 edges, all values strictly inside (0, 1)."""
    g = NN2Genome()
    g.nodes = [Node(i, "input", i % 4, 0.3, 0.6) for i in range(4)] + [Node(4 + i, "output", i % 4, 0.4, 0.5) for i in range(6)]
    g.nodes += [Node(10, "hidden", 0, 0.2, 0.7), Node(11, "hidden", 2, 0.8, 0.1)]
    g.next_id = 12
    pairs = [(0, 10), (1, 10), (2, 11), (3, 11), (10, 4), (10, 5), (11, 6), (11, 7), (0, 8), (1, 9), (10, 11), (2, 5)]
    g.edges = [[s, t, 0.05 + 0.07 * k] for k, (s, t) in enumerate(pairs)]
    return g


def test_operator_rates_over_10000_mutations_are_the_references():
    rng = np.random.default_rng(19)
    parent = _fixed_genome()
    n_edges, n_nodes = len(parent.edges), len(parent.nodes)
    trace: dict[str, int] = {}
    weights_changed = params_changed = types_changed = params_seen = 0
    for _ in range(N_MUTATIONS):
        g = parent.copy()
        edges = list(g.edges)
        ng.change_connections(g, rng)
        weights_changed += sum(abs(e[2] - p[2]) > 0 for e, p in zip(edges, parent.edges))
        child = ng.mutate_nn2(parent, rng, trace)
        by_id = {v.nid: v for v in child.nodes}
        for v in parent.nodes:
            if v.nid in by_id:
                params_seen += 2
                params_changed += (v.p0 != by_id[v.nid].p0) + (v.p1 != by_id[v.nid].p1)
                types_changed += v.activation != by_id[v.nid].activation
    lo, hi = _bounds(N_MUTATIONS * n_edges, 0.1)
    assert lo <= weights_changed / (N_MUTATIONS * n_edges) <= hi  # every weight, p = 0.1
    rewire = 1 - 0.9 ** n_edges  # the first edge drawing < 0.1 is rewired, then the scan stops
    lo, hi = _bounds(N_MUTATIONS, rewire)
    assert lo <= trace["change_conn"] / N_MUTATIONS <= hi
    for name in ("add_conn", "del_conn", "add_neuron", "del_neuron"):
        lo, hi = _bounds(N_MUTATIONS, 0.1)
        assert lo <= trace[name] / N_MUTATIONS <= hi, name
    # every node's p0 and p1 (p = 0.1 each), over the nodes del_neuron left in place
    assert params_seen > 2 * N_MUTATIONS * (n_nodes - 1)
    lo, hi = _bounds(params_seen, 0.1)
    assert lo <= params_changed / params_seen <= hi
    assert types_changed == 0  # the activation type never changes


def test_evofloat_polynomial_mutation_maps_below_zero_to_minus_one():
    rng = np.random.default_rng(3)
    values = [ng.evo_mutate(0.01, rng) for _ in range(2000)]
    assert all(v == -1.0 or 0.0 <= v <= 1.0 for v in values)
    assert any(v == -1.0 for v in values) and any(0.01 < v < 1.0 for v in values)
    ups = [ng.evo_mutate(0.999, np.random.default_rng(s)) for s in range(200)]
    assert 1.0 in ups and max(ups) == 1.0
    assert all(ng.evo_random(rng) < 1.0 for _ in range(100))


def test_crossover_copies_activations_between_nodes_of_equal_degree_with_p_half():
    a, b = _fixed_genome(), _fixed_genome()
    for v in b.nodes:
        v.activation, v.p0, v.p1 = 3, 0.99, 0.01
    b.edges = b.edges[:4]  # degrees: inputs 1, hidden 10 and 11: 2, outputs 0
    deg_a, deg_b = a.degree(), b.degree()
    takers = [v.nid for v in a.nodes if any(deg_a[v.nid] == d for d in deg_b.values())]
    others = [v.nid for v in a.nodes if v.nid not in takers]
    assert takers and others
    took = 0
    for seed in range(400):
        child = ng.crossover_nn2(a, b, np.random.default_rng(seed))
        by_id = {v.nid: v for v in child.nodes}
        for nid in others:
            assert (by_id[nid].activation, by_id[nid].p0) == (a.nodes[[v.nid for v in a.nodes].index(nid)].activation, a.nodes[[v.nid for v in a.nodes].index(nid)].p0)
        node = by_id[takers[0]]
        took += node.activation == 3
        assert child.edges == a.edges  # structure is parent 1's
    # the first taker has k >= 1 equal-degree partners in b; it ends with b's activation unless all k draws fail
    k = sum(deg_a[takers[0]] == d for d in deg_b.values())
    lo, hi = _bounds(400, 1 - 0.5 ** k)
    assert lo <= took / 400 <= hi


def test_random_genome_follows_nn2_random():
    rng = np.random.default_rng(5)
    for _ in range(200):
        g = ng.random_nn2_genome(rng)
        ng.validate_nn2(g)
        assert len(g.nodes) - 10 <= 5
        assert all(0.0 <= v.p0 < 1.0 and 0.0 <= v.p1 < 1.0 for v in g.nodes)
        assert all(0.0 <= e[2] < 1.0 for e in g.edges)
        reach = {v.nid for v in g.nodes if v.kind == "output"}
        changed = True
        while changed:  # every hidden node reaches an output (simplify)
            changed = False
            for s, t, _ in g.edges:
                if t in reach and s not in reach:
                    reach.add(s)
                    changed = True
        assert all(v.nid in reach for v in g.nodes if v.kind == "hidden")


def test_json_round_trip_keeps_order_and_rejects_bad_genomes():
    rng = np.random.default_rng(8)
    g = ng.mutate_nn2(ng.random_nn2_genome(rng), rng)
    back = ng.nn2_from_json(ng.nn2_to_json(g))
    assert ng.nn2_equal(g, back) and back.edges == g.edges and [v.nid for v in back.nodes] == [v.nid for v in g.nodes]
    rng_a, rng_b = np.random.default_rng(1), np.random.default_rng(1)
    assert ng.nn2_equal(ng.mutate_nn2(g, rng_a), ng.mutate_nn2(back, rng_b))
    bad = ng.nn2_to_json(g).replace('"kind":"output"', '"kind":"input"', 1)
    with pytest.raises(ValueError, match="nodes must be"):
        ng.nn2_from_json(bad)
    with pytest.raises(ValueError, match="format"):
        ng.nn2_from_json('{"format": "asyncevo-cppn", "version": 1}')
    g.edges.append([4, 10 if len(g.nodes) > 10 else 5, 0.5])
    with pytest.raises(ValueError, match="leaves an output"):
        ng.validate_nn2(g)
