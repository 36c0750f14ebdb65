"""Measured operator rates and viability of both body encodings (issue 19, items 9-10).

    python analysis/encoding_rates.py [MUTATIONS] [GENOMES]

For each encoding: MUTATIONS (default 10 000) mutations of random genomes (one fresh random parent per
mutation, seeded), counting how often each operator fired (its effect for the per-weight and
per-parameter rates, a counting wrapper around each structural operator), and the share of GENOMES
(default 1000) random genomes that decode into a viable body, with their mean organ and voxel counts.
"""

from __future__ import annotations

import sys

import numpy as np

from asyncevo.body import genome as cppn_genome
from asyncevo.body import nn2_genome
from asyncevo.body.encoding import encoding


def _counting(table: dict[str, int], name: str, op):
    def wrapped(g, rng):
        table[name] = table.get(name, 0) + 1
        return op(g, rng)

    return wrapped


def asyncevo_rates(n: int, seed: int = 1) -> dict[str, float]:
    """Operator rates of asyncevo's encoding over ``n`` mutations."""
    rng = np.random.default_rng(seed)
    fired: dict[str, int] = {}
    original = cppn_genome.MUTATION_OPERATORS
    cppn_genome.MUTATION_OPERATORS = tuple(_counting(fired, op.__name__.strip("_"), op) for op in original)
    weights_changed = weights = switched = 0
    try:
        for _ in range(n):
            parent = cppn_genome.random_genome(rng)
            child = cppn_genome.mutate(parent, rng)
            common = [e for e in parent.edges if child.has_edge(*e)]
            weights += len(common)
            weights_changed += sum(parent.edges[e]["weight"] != child.edges[e]["weight"] for e in common)
            switched += sum(parent.nodes[v]["activation"] != child.nodes[v]["activation"] for v in cppn_genome.computing_nodes(parent) if v in child)
    finally:
        cppn_genome.MUTATION_OPERATORS = original
    out = {name: count / n for name, count in fired.items()}
    out["weight changed (per weight)"] = weights_changed / weights
    out["activation function changed (per mutation)"] = switched / n
    return out


def reference_rates(n: int, seed: int = 1) -> dict[str, float]:
    """Operator rates of the reference encoding over ``n`` mutations."""
    rng = np.random.default_rng(seed)
    trace: dict[str, int] = {}
    expected_rewire = 0.0
    weights = weights_changed = params = params_changed = types_changed = 0
    for _ in range(n):
        parent = nn2_genome.random_nn2_genome(rng)
        g = parent.copy()
        edges = list(g.edges)
        before = [e[2] for e in edges]
        rewired = nn2_genome.change_connections(g, rng)
        trace["rewire"] = trace.get("rewire", 0) + int(rewired)
        expected_rewire += 1.0 - 0.9 ** len(edges)
        weights += len(edges)
        weights_changed += sum(b != e[2] for b, e in zip(before, edges))
        child = nn2_genome.mutate_nn2(parent, rng, trace)
        by_id = {v.nid: v for v in child.nodes}
        for v in parent.nodes:
            if v.nid in by_id:
                params += 2
                params_changed += (v.p0 != by_id[v.nid].p0) + (v.p1 != by_id[v.nid].p1)
                types_changed += v.activation != by_id[v.nid].activation
    out = {name: count / n for name, count in trace.items() if name != "change_conn"}
    out["rewire expected (1 - 0.9^E, mean)"] = expected_rewire / n
    out["weight changed (per weight)"] = weights_changed / weights
    out["p0/p1 changed (per parameter)"] = params_changed / params
    out["activation type changed (per node)"] = types_changed / max(params // 2, 1)
    return out


def viability(name: str, n: int, seed: int = 2) -> dict[str, float]:
    enc = encoding(name)
    rng = np.random.default_rng(seed)
    plans = [enc.decode(enc.random(rng)) for _ in range(n)]
    return {"viable": float(np.mean([p.viable for p in plans])), "organs": float(np.mean([len(p.organs) for p in plans])),
            "legs": float(np.mean([p.n_legs for p in plans])), "voxels": float(np.mean([p.n_voxels for p in plans]))}


if __name__ == "__main__":
    n_mut = int(sys.argv[1]) if len(sys.argv) > 1 else 10_000
    n_gen = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    for label, rates in (("asyncevo", asyncevo_rates(n_mut)), ("reference", reference_rates(n_mut))):
        print(f"{label}: operator rates over {n_mut} mutations")
        for key, value in rates.items():
            print(f"  {key:45s} {value:.4f}")
    for name in ("asyncevo", "reference"):
        v = viability(name, n_gen)
        print(f"{name}: {n_gen} random genomes: viable {v['viable']:.3f}, organs {v['organs']:.2f}, legs {v['legs']:.2f}, voxels {v['voxels']:.0f}")
