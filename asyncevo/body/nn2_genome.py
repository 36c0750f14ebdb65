"""The reference body genome: nn2's CPPN as the reference framework used it for the paper.

Sources (paper era, Feb 2023): AREFramework ``EAFramework/src/NN2CPPNGenome.cpp`` @4ef0f145 (the
rates), ``EAFramework/include/ARE/nn2/NN2CPPNGenome.hpp`` @4ef0f145 (``cppn_params``), and
LeniLeGoff/nn2 ``cppn.hpp`` @a3a2efb / ``evo_float.hpp`` @fc144f1 / ``nn.hpp`` @fc144f1 (unchanged
from March 2022 until 697131f, 2024-10-30). Our own code; the rules:

- **Graph.** 4 inputs (x, y, z, d), 6 outputs (roll, material, wheel, sensor, leg, caster), hidden
  nodes; a *multigraph* in which cycles, self-loops and parallel edges are allowed (nn2 stores edges in
  a ``boost::adjacency_list<listS, listS>`` and its "no duplicate" test is joined with ``&&``, so it
  almost never rejects anything). Edges never enter an input or leave an output. Node order is
  creation order (deleting a node keeps the others' order); edges are iterated by source node order,
  then insertion order (``BGL_FORALL_EDGES``).
- **Parameters.** Every node (inputs too, although theirs are never used) has an activation type
  ``sine | sigmoid | gaussian | linear`` (uniform at creation, *never mutated*), and ``p0`` (gain),
  ``p1`` (offset); every edge a weight. All are nn2 ``EvoFloat``s: drawn uniform in [0, 1); the
  polynomial mutation (eta = 15) adds a delta in [-1, 1] *not scaled by the range* and then maps
  ``f < 0`` to -1 and ``f > 1`` to 1 (``Mutation_f<polynomial>``), so values live in [0, 1] U {-1}
  and -1 is almost absorbing. Biases are 0.
- **Random genome** (``CPPN::random``): random parameters for inputs and outputs, 0..5 hidden nodes,
  10..100 connection attempts (source uniform among non-output nodes, target among non-input nodes),
  then ``simplify``: hidden nodes from which no output is reachable are removed.
- **Mutation** (``mutate_uniform``, ``_mutation_type`` 0): every weight mutated with p = 0.1; then the
  edges are scanned in order and the *first* one drawing < 0.1 is rewired (one end, 50/50, moved to a
  random node) and the scan stops -- so at most one rewire, with probability 1 - 0.9^E; every node's
  p0 and p1 mutated, each with p = 0.1; then add connection, delete connection, add node (on a random
  edge: both halves keep its weight), delete node (a random hidden one), each with p = 0.1.
- **Crossover as written** (``CPPN::crossover``, :func:`crossover_nn2`): a copy of parent 1; for every
  pair (node of parent 1, node of parent 2) of equal degree (in + out, in node order), with p = 0.5
  the child's node takes parent 2's activation (type, p0, p1); later pairs overwrite earlier ones.
- **Crossover as it ran**: the copy is made first (``offspring = *this``), and the candidate pairs hold
  vertex descriptors of parent 1's graph; with ``listS`` vertex storage a descriptor is a pointer to
  the vertex itself, so ``offspring.get_graph()[c.first].get_af() = ...`` writes into *parent 1* (in
  ``SelectionFunctions::two_best_of_subset``, M_NIPES.cpp@4ef0f145, a local copy that is then
  dropped) and the child is parent 1 unchanged. The ``reference`` encoding does that (the child of
  a crossover is a copy of the tournament's best); ``reference_crossover`` applies the written rule.

Every random choice draws from the caller's ``numpy.random.Generator`` (distributions as in nn2; the
stream itself cannot be nn2's ``std::mt19937``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

ACTIVATIONS = ("sine", "sigmoid", "gaussian", "linear")  # nn2's enum order at the paper's time
INPUT_NAMES = ("x", "y", "z", "d")
OUTPUT_NAMES = ("roll", "material", "wheel", "sensor", "leg", "caster")
N_IN, N_OUT = len(INPUT_NAMES), len(OUTPUT_NAMES)
VALUE_MIN, VALUE_MAX = -1.0, 1.0  # cppn_params::evo_float min / max
POLY_ETA = 15.0
PARAM_RATE = 0.1  # cppn_params::evo_float::mutation_rate: per weight, per p0, per p1
RATES = {"change_conn": 0.1, "add_conn": 0.1, "del_conn": 0.1, "add_neuron": 0.1, "del_neuron": 0.1}
CROSSOVER_RATE = 0.5  # _rate_crossover
HIDDEN_INITIAL = (0, 5)
CONNECTIONS_INITIAL = (10, 100)
JSON_FORMAT = "asyncevo-nn2-cppn"
JSON_VERSION = 1


@dataclass
class Node:
    """One node: ``kind`` input | output | hidden; ``activation`` index into :data:`ACTIVATIONS`."""

    nid: int
    kind: str
    activation: int
    p0: float
    p1: float


@dataclass
class NN2Genome:
    """Nodes in creation order (inputs 0..3, outputs 4..9, then hidden), edges ``[source, target,
    weight]`` in insertion order; ``next_id`` is the id the next hidden node gets."""

    nodes: list[Node] = field(default_factory=list)
    edges: list[list[Any]] = field(default_factory=list)
    next_id: int = N_IN + N_OUT

    def copy(self) -> "NN2Genome":
        return NN2Genome([Node(n.nid, n.kind, n.activation, n.p0, n.p1) for n in self.nodes],
                         [list(e) for e in self.edges], self.next_id)

    def position(self) -> dict[int, int]:
        return {n.nid: i for i, n in enumerate(self.nodes)}

    def ordered_edges(self) -> list[list[Any]]:
        """Edges in nn2's iteration order: by source node order, then insertion order."""
        pos = self.position()
        return sorted(self.edges, key=lambda e: pos[e[0]])

    def degree(self) -> dict[int, int]:
        deg = {n.nid: 0 for n in self.nodes}
        for s, t, _ in self.edges:
            deg[s] += 1
            deg[t] += 1
        return deg

    def kind_of(self, nid: int) -> str:
        return next(n.kind for n in self.nodes if n.nid == nid)


# ------------------------------------------------------------------------------------- EvoFloat
def evo_random(rng: np.random.Generator) -> float:
    """``EvoFloat::random``: uniform in [0, 1)."""
    return float(rng.random())


def evo_mutate(value: float, rng: np.random.Generator) -> float:
    """``Mutation_f<polynomial>`` (eta 15): value + delta, delta in [-1, 1]; below 0 -> -1, above 1 -> 1."""
    u = float(rng.random())
    power = 1.0 / (POLY_ETA + 1.0)
    delta = (2.0 * u) ** power - 1.0 if u < 0.5 else 1.0 - (2.0 * (1.0 - u)) ** power
    f = value + delta
    return VALUE_MIN if f < 0 else VALUE_MAX if f > 1 else f


def _maybe_mutate(value: float, rng: np.random.Generator) -> float:
    """``EvoFloat::mutate``: the polynomial mutation with probability :data:`PARAM_RATE`."""
    return evo_mutate(value, rng) if rng.random() < PARAM_RATE else value


def _random_node(nid: int, kind: str, rng: np.random.Generator) -> Node:
    activation = int(rng.integers(len(ACTIVATIONS)))
    return Node(nid, kind, activation, evo_random(rng), evo_random(rng))


# ------------------------------------------------------------------------------------ structure
def _random_source(g: NN2Genome, rng: np.random.Generator) -> int:
    nodes = [n.nid for n in g.nodes if n.kind != "output"]
    return nodes[int(rng.integers(len(nodes)))]


def _random_target(g: NN2Genome, rng: np.random.Generator) -> int:
    nodes = [n.nid for n in g.nodes if n.kind != "input"]
    return nodes[int(rng.integers(len(nodes)))]


def _adjacent(g: NN2Genome, s: int, t: int) -> bool:
    return any(e[0] == s and e[1] == t for e in g.edges)


def add_connection(g: NN2Genome, rng: np.random.Generator) -> None:
    """``_add_conn_nodup``: a random source and target; redrawn only while it is an existing self-loop."""
    max_tries, tries = len(g.nodes) ** 2, 0
    while True:
        s, t = _random_source(g, rng), _random_target(g, rng)
        if not (s == t and _adjacent(g, s, t)):
            break
        tries += 1  # nn2 counts a try only when both tests held (short-circuit ``&&``)
        if tries >= max_tries:
            break
    if tries < max_tries:
        g.edges.append([s, t, evo_random(rng)])


def add_hidden(g: NN2Genome, rng: np.random.Generator) -> int:
    """A new hidden node with random parameters, last in node order; its id."""
    nid = g.next_id
    g.next_id += 1
    g.nodes.append(_random_node(nid, "hidden", rng))
    return nid


def _simplify(g: NN2Genome) -> None:
    """``NN::simplify``: drop hidden nodes that reach no output."""
    pred: dict[int, list[int]] = {n.nid: [] for n in g.nodes}
    for s, t, _ in g.edges:
        pred[t].append(s)
    keep, stack = set(), [n.nid for n in g.nodes if n.kind == "output"]
    while stack:
        v = stack.pop()
        if v not in keep:
            keep.add(v)
            stack.extend(pred[v])
    gone = {n.nid for n in g.nodes if n.kind == "hidden" and n.nid not in keep}
    g.nodes = [n for n in g.nodes if n.nid not in gone]
    g.edges = [e for e in g.edges if e[0] not in gone and e[1] not in gone]


def random_nn2_genome(rng: np.random.Generator) -> NN2Genome:
    """``CPPN::random``: see the module docstring."""
    g = NN2Genome()
    g.nodes = [_random_node(i, "input", rng) for i in range(N_IN)]
    g.nodes += [_random_node(N_IN + i, "output", rng) for i in range(N_OUT)]
    for _ in range(int(rng.integers(HIDDEN_INITIAL[0], HIDDEN_INITIAL[1] + 1))):
        add_hidden(g, rng)
    for _ in range(int(rng.integers(CONNECTIONS_INITIAL[0], CONNECTIONS_INITIAL[1] + 1))):
        add_connection(g, rng)
    _simplify(g)
    return g


# ------------------------------------------------------------------------------------- mutation
def _rewire(g: NN2Genome, edge: list[Any], rng: np.random.Generator) -> None:
    """Move one end of ``edge`` (source when the coin says 1), redrawn only in nn2's rare case."""
    g.edges.remove(edge)
    s, t, w = edge
    max_tries, tries = len(g.nodes) ** 2, 0
    move_source = bool(rng.integers(2))
    while True:
        if move_source:
            s = _random_source(g, rng)
        else:
            t = _random_target(g, rng)
        tries += 1
        again = tries < max_tries and _adjacent(g, s, t) and g.kind_of(s) == "input" and g.kind_of(t) == "output"
        if not again:
            break
    if tries < max_tries:
        g.edges.append([s, t, w])


def change_connections(g: NN2Genome, rng: np.random.Generator) -> bool:
    """``_change_connections_noio``: every weight mutated (p 0.1 each), then at most one rewire;
    True when an edge was rewired."""
    for edge in g.ordered_edges():
        edge[2] = _maybe_mutate(edge[2], rng)
    for edge in g.ordered_edges():
        if rng.random() < RATES["change_conn"]:
            _rewire(g, edge, rng)
            return True
    return False


def change_neurons(g: NN2Genome, rng: np.random.Generator) -> None:
    """``_change_neurons``: p0 then p1 of every node mutated, each with p 0.1; the type never changes."""
    for node in g.nodes:
        node.p0 = _maybe_mutate(node.p0, rng)
        node.p1 = _maybe_mutate(node.p1, rng)


def delete_connection(g: NN2Genome, rng: np.random.Generator) -> None:
    if g.edges:
        g.edges.remove(g.ordered_edges()[int(rng.integers(len(g.edges)))])


def add_node_on_connection(g: NN2Genome, rng: np.random.Generator) -> None:
    """``_add_neuron_on_conn``: split a random edge; both halves keep its weight."""
    if not g.edges:
        return
    edge = g.ordered_edges()[int(rng.integers(len(g.edges)))]
    nid = add_hidden(g, rng)
    g.edges.remove(edge)
    g.edges += [[edge[0], nid, edge[2]], [nid, edge[1], edge[2]]]


def delete_node(g: NN2Genome, rng: np.random.Generator) -> None:
    hidden = [n.nid for n in g.nodes if n.kind == "hidden"]
    if hidden:
        gone = hidden[int(rng.integers(len(hidden)))]
        g.nodes = [n for n in g.nodes if n.nid != gone]
        g.edges = [e for e in g.edges if gone not in (e[0], e[1])]


STRUCTURAL = (("add_conn", add_connection), ("del_conn", delete_connection),
              ("add_neuron", add_node_on_connection), ("del_neuron", delete_node))


def mutate_nn2(genome: NN2Genome, rng: np.random.Generator, trace: dict[str, int] | None = None) -> NN2Genome:
    """``mutate_uniform`` on a copy (see the module docstring); ``trace`` counts the operators fired."""
    g = genome.copy()
    rewired = change_connections(g, rng)
    change_neurons(g, rng)
    fired = {"change_conn": rewired}
    for name, op in STRUCTURAL:
        fired[name] = bool(rng.random() < RATES[name])
        if fired[name]:
            op(g, rng)
    if trace is not None:
        for name, hit in fired.items():
            trace[name] = trace.get(name, 0) + int(hit)
    return g


def crossover_nn2(parent1: NN2Genome, parent2: NN2Genome, rng: np.random.Generator) -> NN2Genome:
    """``CPPN::crossover`` as written (see the module docstring); neither parent is modified."""
    child = parent1.copy()
    deg1, deg2 = parent1.degree(), parent2.degree()
    for node in child.nodes:
        for donor in parent2.nodes:
            if deg1[node.nid] == deg2[donor.nid] and rng.random() < CROSSOVER_RATE:
                node.activation, node.p0, node.p1 = donor.activation, donor.p0, donor.p1
    return child


def crossover_as_run(parent1: NN2Genome, parent2: NN2Genome, rng: np.random.Generator) -> NN2Genome:
    """``CPPN::crossover`` as it ran in the reference (see the module docstring): a copy of parent 1."""
    return parent1.copy()


# ------------------------------------------------------------------------------------------ JSON
def nn2_to_json(g: NN2Genome) -> str:
    """The genome as JSON text (node and edge order kept: they matter to every operator)."""
    nodes = [{"id": n.nid, "kind": n.kind, "activation": ACTIVATIONS[n.activation], "p0": float(n.p0), "p1": float(n.p1)} for n in g.nodes]
    edges = [{"source": s, "target": t, "weight": float(w)} for s, t, w in g.edges]
    return json.dumps({"format": JSON_FORMAT, "version": JSON_VERSION, "next_id": g.next_id, "nodes": nodes, "edges": edges},
                      separators=(",", ":"))


def nn2_from_json(text: str) -> NN2Genome:
    """The genome written by :func:`nn2_to_json`; ValueError with the reason otherwise."""
    try:
        doc = json.loads(text)
    except (json.JSONDecodeError, TypeError) as exc:
        raise ValueError(f"genome JSON is not valid JSON: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("format") != JSON_FORMAT or doc.get("version") != JSON_VERSION:
        raise ValueError(f"genome JSON must be an object with \"format\": \"{JSON_FORMAT}\", \"version\": {JSON_VERSION}"
                         " (is evolution.body_encoding the one the run used?)")
    try:
        g = NN2Genome(next_id=int(doc["next_id"]))
        for e in doc["nodes"]:
            g.nodes.append(Node(int(e["id"]), str(e["kind"]), ACTIVATIONS.index(e["activation"]), float(e["p0"]), float(e["p1"])))
        g.edges = [[int(e["source"]), int(e["target"]), float(e["weight"])] for e in doc["edges"]]
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"genome JSON has a malformed node or edge: {exc}") from exc
    validate_nn2(g)
    return g


def validate_nn2(g: NN2Genome) -> None:
    """ValueError naming the problem unless ``g`` is a well-formed reference genome."""
    kinds = [n.kind for n in g.nodes]
    if [n.nid for n in g.nodes[: N_IN + N_OUT]] != list(range(N_IN + N_OUT)) or kinds[:N_IN] != ["input"] * N_IN \
            or kinds[N_IN : N_IN + N_OUT] != ["output"] * N_OUT or any(k != "hidden" for k in kinds[N_IN + N_OUT :]):
        raise ValueError("nodes must be the 4 inputs (ids 0-3), the 6 outputs (ids 4-9), then hidden nodes")
    ids = [n.nid for n in g.nodes]
    if len(set(ids)) != len(ids) or max(ids) >= g.next_id:
        raise ValueError("node ids must be distinct and below next_id")
    kind = dict(zip(ids, kinds))
    values = [v for n in g.nodes for v in (n.p0, n.p1)] + [e[2] for e in g.edges]
    if any(not math.isfinite(v) or not VALUE_MIN <= v <= VALUE_MAX for v in values):
        raise ValueError("p0, p1 and weights must be finite numbers in [-1, 1]")
    for s, t, _ in g.edges:
        if s not in kind or t not in kind or kind[s] == "output" or kind[t] == "input":
            raise ValueError(f"edge {s} -> {t}: refers to a missing node, leaves an output or enters an input")


def nn2_equal(a: NN2Genome, b: NN2Genome) -> bool:
    """Same nodes, edges (in order) and next id."""
    return nn2_to_json(a) == nn2_to_json(b)
