"""The body genome: a CPPN held as a ``networkx.DiGraph`` (feed-forward), its variation and JSON form.

Nodes are keyed by integer *node ids* that never change once a node exists, so the same node can be
recognised in two related genomes (crossover matches nodes by id):

- inputs ``0..4``: ``x, y, z, d, bias`` (:data:`INPUT_NAMES`); coordinates are normalised to [-1, 1]
  by the decoder, ``d = sqrt(x^2 + y^2 + z^2)``, ``bias`` is the constant 1. Inputs pass their value
  through unchanged and carry no activation attributes.
- outputs ``5..11``: ``material, organ, wheel, sensor, leg, caster, roll`` (:data:`OUTPUT_NAMES`).
- hidden nodes: ids ``>= HIDDEN_ID_MIN``. A node created by splitting the edge ``u -> v`` gets the id
  ``split_node_id(u, v, k)``, a hash of ``(u, v, k)`` where ``k`` is the smallest number whose id is not
  taken yet, so the same structural innovation in two lineages gets the same id (innovation-style
  ids, without any global counter). Hidden nodes of a fresh random genome get random ids.

Node attributes: ``kind`` (``"input" | "hidden" | "output"``), ``name`` (inputs and outputs),
``activation`` (one of :data:`ACTIVATIONS`), ``gain`` and ``bias``; a hidden or output node computes
``activation(gain * sum_j(w_j * value_j) + bias)``. Edge attribute: ``weight``. Bounds: weights in
``[-3, 3]``, gain in ``[0.5, 2]``, bias in ``[-1, 1]``. Edges never leave an output and never enter an
input; the graph is acyclic.

Every random choice uses the ``numpy.random.Generator`` given by the caller; iteration is always over
sorted ids and edges so that equal genomes (e.g. after a JSON round trip) vary identically.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import networkx as nx
import numpy as np

INPUT_NAMES = ("x", "y", "z", "d", "bias")
OUTPUT_NAMES = ("material", "organ", "wheel", "sensor", "leg", "caster", "roll")
INPUT_IDS = tuple(range(len(INPUT_NAMES)))
OUTPUT_IDS = tuple(range(len(INPUT_NAMES), len(INPUT_NAMES) + len(OUTPUT_NAMES)))
OUTPUT_ID = dict(zip(OUTPUT_NAMES, OUTPUT_IDS))
HIDDEN_ID_MIN = 1 << 20
_ID_LIMIT = 1 << 53  # ids stay exact in any JSON reader

ACTIVATIONS = ("sine", "sigmoid", "gaussian", "linear")
WEIGHT_BOUNDS = (-3.0, 3.0)
GAIN_BOUNDS = (0.5, 2.0)
BIAS_BOUNDS = (-1.0, 1.0)
POLY_ETA = 15.0  # distribution index of the polynomial mutation
MUTATION_RATE = 0.1  # probability of each of the seven operators
ACTIVATION_SWITCH_P = 0.25  # "activation parameters": chance of also redrawing the function
CROSSOVER_TAKE_P = 0.5  # chance of taking a matched node's activation from parent 2
MAX_HIDDEN_INITIAL = 5
CONNECTIONS_INITIAL = (10, 100)
JSON_FORMAT = "asyncevo-cppn"
JSON_VERSION = 1

Genome = nx.DiGraph


# --------------------------------------------------------------------------------------------- ids
def split_node_id(source: int, target: int, k: int = 0) -> int:
    """Innovation-style id of the ``k``-th node made by splitting the edge ``source -> target``."""
    digest = hashlib.blake2b(f"{source}>{target}#{k}".encode(), digest_size=8).digest()
    return HIDDEN_ID_MIN + int.from_bytes(digest, "little") % (_ID_LIMIT - HIDDEN_ID_MIN)


def _new_split_id(genome: Genome, source: int, target: int) -> int:
    k = 0
    while (node := split_node_id(source, target, k)) in genome:
        k += 1
    return node


def _random_hidden_id(genome: Genome, rng: np.random.Generator) -> int:
    while (node := int(rng.integers(HIDDEN_ID_MIN, _ID_LIMIT))) in genome:
        pass
    return node


# --------------------------------------------------------------------------------------- structure
def _skeleton() -> Genome:
    g = nx.DiGraph()
    for node, name in zip(INPUT_IDS, INPUT_NAMES):
        g.add_node(node, kind="input", name=name)
    return g


def _random_activation(rng: np.random.Generator) -> str:
    return ACTIVATIONS[int(rng.integers(len(ACTIVATIONS)))]


def _random_weight(rng: np.random.Generator) -> float:
    return float(rng.uniform(*WEIGHT_BOUNDS))


def _add_computing_node(g: Genome, node: int, kind: str, rng: np.random.Generator, name: str | None = None) -> None:
    attrs: dict[str, Any] = {"kind": kind}
    if name is not None:
        attrs["name"] = name
    attrs.update(activation=_random_activation(rng), gain=1.0, bias=float(rng.uniform(*BIAS_BOUNDS)))
    g.add_node(node, **attrs)


def hidden_nodes(genome: Genome) -> list[int]:
    """Sorted ids of the hidden nodes."""
    return sorted(n for n, kind in genome.nodes(data="kind") if kind == "hidden")


def computing_nodes(genome: Genome) -> list[int]:
    """Sorted ids of the nodes that have an activation (hidden and output)."""
    return sorted(n for n, kind in genome.nodes(data="kind") if kind != "input")


def random_genome(rng: np.random.Generator) -> Genome:
    """A random feed-forward CPPN: 0-5 hidden nodes and 10-100 connections.

    The number of connections is drawn uniformly in 10..100 and capped by the number of distinct
    feed-forward connections possible with that many hidden nodes (35 with none, 105 with five).
    Weights are uniform in ``WEIGHT_BOUNDS``, gains 1, biases uniform in ``BIAS_BOUNDS``.
    """
    g = _skeleton()
    for node, name in zip(OUTPUT_IDS, OUTPUT_NAMES):
        _add_computing_node(g, node, "output", rng, name)
    hidden: list[int] = []
    for _ in range(int(rng.integers(0, MAX_HIDDEN_INITIAL + 1))):
        node = _random_hidden_id(g, rng)
        _add_computing_node(g, node, "hidden", rng)
        hidden.append(node)  # the draw order is the hidden nodes' topological order
    candidates = [(i, t) for i in INPUT_IDS for t in hidden + list(OUTPUT_IDS)]
    candidates += [(hidden[a], hidden[b]) for a in range(len(hidden)) for b in range(a + 1, len(hidden))]
    candidates += [(h, o) for h in hidden for o in OUTPUT_IDS]
    n_edges = min(int(rng.integers(CONNECTIONS_INITIAL[0], CONNECTIONS_INITIAL[1] + 1)), len(candidates))
    for pick in sorted(rng.choice(len(candidates), size=n_edges, replace=False).tolist()):
        g.add_edge(*candidates[pick], weight=_random_weight(rng))
    return g


# ---------------------------------------------------------------------------------------- mutation
def polynomial_mutation(x: np.ndarray, low: float, high: float, rng: np.random.Generator, eta: float = POLY_ETA) -> np.ndarray:
    """Deb's bounded polynomial mutation of every element of ``x`` (values stay in ``[low, high]``)."""
    x = np.clip(np.asarray(x, dtype=np.float64), low, high)
    span = high - low
    u = rng.random(x.shape)
    power = 1.0 / (eta + 1.0)
    below = (x - low) / span
    above = (high - x) / span
    with np.errstate(invalid="ignore"):
        left = (2.0 * u + (1.0 - 2.0 * u) * (1.0 - below) ** (eta + 1.0)) ** power - 1.0
        right = 1.0 - (2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - above) ** (eta + 1.0)) ** power
    delta = np.where(u < 0.5, left, right)
    return np.clip(x + delta * span, low, high)


def _creates_cycle(g: Genome, source: int, target: int) -> bool:
    return source == target or nx.has_path(g, target, source)


def _mutate_weights(g: Genome, rng: np.random.Generator) -> None:
    """Polynomial mutation of each weight with probability 1/E (at least one weight changes)."""
    edges = sorted(g.edges)
    if not edges:
        return
    chosen = rng.random(len(edges)) < 1.0 / len(edges)
    if not chosen.any():
        chosen[int(rng.integers(len(edges)))] = True
    picked = [e for e, c in zip(edges, chosen) if c]
    old = np.array([g.edges[e]["weight"] for e in picked])
    for e, w in zip(picked, polynomial_mutation(old, *WEIGHT_BOUNDS, rng).tolist()):
        g.edges[e]["weight"] = w


def _rewire_edge(g: Genome, rng: np.random.Generator) -> None:
    """Move one end (source or target, 50/50) of a random edge to another valid node, keeping its weight."""
    edges = sorted(g.edges)
    if not edges:
        return
    u, v = edges[int(rng.integers(len(edges)))]
    weight = g.edges[u, v]["weight"]
    g.remove_edge(u, v)
    nodes = sorted(g.nodes)
    move_source = bool(rng.random() < 0.5)
    for source_end in (move_source, not move_source):
        if source_end:  # s -> v must not close a cycle: s is not downstream of v
            blocked = nx.descendants(g, v) | {v, u}
            options = [(s, v) for s in nodes if g.nodes[s]["kind"] != "output" and s not in blocked and not g.has_edge(s, v)]
        else:  # u -> t must not close a cycle: t is not upstream of u
            blocked = nx.ancestors(g, u) | {u, v}
            options = [(u, t) for t in nodes if g.nodes[t]["kind"] != "input" and t not in blocked and not g.has_edge(u, t)]
        if options:
            g.add_edge(*options[int(rng.integers(len(options)))], weight=weight)
            return
    g.add_edge(u, v, weight=weight)  # nowhere to move it


def _mutate_activation(g: Genome, rng: np.random.Generator) -> None:
    """Polynomial mutation of one node's gain and bias; with p = 0.25 also a different activation function."""
    nodes = computing_nodes(g)
    node = g.nodes[nodes[int(rng.integers(len(nodes)))]]
    node["gain"] = float(polynomial_mutation(np.array([node["gain"]]), *GAIN_BOUNDS, rng)[0])
    node["bias"] = float(polynomial_mutation(np.array([node["bias"]]), *BIAS_BOUNDS, rng)[0])
    if rng.random() < ACTIVATION_SWITCH_P:
        others = [a for a in ACTIVATIONS if a != node["activation"]]
        node["activation"] = others[int(rng.integers(len(others)))]


def _add_connection(g: Genome, rng: np.random.Generator) -> None:
    """A new edge between two unconnected nodes, chosen uniformly among those keeping the graph acyclic."""
    nodes = sorted(g.nodes)
    options = []
    for s in nodes:
        if g.nodes[s]["kind"] == "output":
            continue
        blocked = nx.ancestors(g, s) | {s}
        options += [(s, t) for t in nodes if g.nodes[t]["kind"] != "input" and t not in blocked and not g.has_edge(s, t)]
    if options:
        g.add_edge(*options[int(rng.integers(len(options)))], weight=_random_weight(rng))


def _delete_connection(g: Genome, rng: np.random.Generator) -> None:
    edges = sorted(g.edges)
    if edges:
        g.remove_edge(*edges[int(rng.integers(len(edges)))])


def _add_node(g: Genome, rng: np.random.Generator) -> None:
    """Split a random edge ``u -> v`` (weight w) into ``u -> n`` (weight 1) and ``n -> v`` (weight w)."""
    edges = sorted(g.edges)
    if not edges:
        return
    u, v = edges[int(rng.integers(len(edges)))]
    weight = g.edges[u, v]["weight"]
    node = _new_split_id(g, u, v)
    g.remove_edge(u, v)
    g.add_node(node, kind="hidden", activation=_random_activation(rng), gain=1.0, bias=0.0)
    g.add_edge(u, node, weight=1.0)
    g.add_edge(node, v, weight=weight)


def _delete_node(g: Genome, rng: np.random.Generator) -> None:
    hidden = hidden_nodes(g)
    if hidden:
        g.remove_node(hidden[int(rng.integers(len(hidden)))])


MUTATION_OPERATORS = (
    _mutate_weights,
    _rewire_edge,
    _mutate_activation,
    _add_connection,
    _delete_connection,
    _add_node,
    _delete_node,
)


def mutate(genome: Genome, rng: np.random.Generator, rate: float = MUTATION_RATE) -> Genome:
    """A mutated copy of ``genome`` (the argument is not modified).

    The seven operators are tried in this order, each applied with probability ``rate``: weight
    perturbation, rewire an edge, activation parameters, add connection, delete connection, add node
    (split an edge), delete node. The result stays acyclic and keeps every input and output.
    """
    return mutate_in_place(genome.copy(), rng, rate)


def mutate_in_place(genome: Genome, rng: np.random.Generator, rate: float = MUTATION_RATE) -> Genome:
    """:func:`mutate` applied to ``genome`` itself (returned): for a genome nothing else refers to, such
    as a fresh :func:`crossover` child, it saves the copy (the same draws, the same result)."""
    for operator in MUTATION_OPERATORS:
        if rng.random() < rate:
            operator(genome, rng)
    return genome


def crossover(parent1: Genome, parent2: Genome, rng: np.random.Generator) -> Genome:
    """A copy of ``parent1`` whose nodes also present in ``parent2`` (same id) take its activation
    function, gain and bias with probability 0.5 each (one draw per matched node, in id order)."""
    child = parent1.copy()
    for node in computing_nodes(child):
        if node in parent2 and parent2.nodes[node]["kind"] != "input":
            if rng.random() < CROSSOVER_TAKE_P:
                donor = parent2.nodes[node]
                child.nodes[node].update(activation=donor["activation"], gain=donor["gain"], bias=donor["bias"])
    return child


def offspring(parent1: Genome, parent2: Genome, rng: np.random.Generator, rate: float = MUTATION_RATE) -> Genome:
    """``mutate(crossover(parent1, parent2, rng), rng, rate)`` with one copy of the graph instead of two
    (the crossover child is mutated in place: the same draws, the same genome); neither parent is modified."""
    return mutate_in_place(crossover(parent1, parent2, rng), rng, rate)


# -------------------------------------------------------------------------------------- validation
def validate_genome(genome: Genome) -> None:
    """Raise ``ValueError`` saying what is wrong unless ``genome`` is a well-formed body CPPN."""
    if not isinstance(genome, nx.DiGraph):
        raise ValueError(f"a genome is a networkx.DiGraph, got {type(genome).__name__}")
    for node, name in zip(INPUT_IDS, INPUT_NAMES):
        if node not in genome or genome.nodes[node].get("kind") != "input" or genome.nodes[node].get("name") != name:
            raise ValueError(f"node {node} must be the input {name!r}")
    for node, name in zip(OUTPUT_IDS, OUTPUT_NAMES):
        if node not in genome or genome.nodes[node].get("kind") != "output" or genome.nodes[node].get("name") != name:
            raise ValueError(f"node {node} must be the output {name!r}")
    for node, data in genome.nodes(data=True):
        if isinstance(node, bool) or not isinstance(node, int) or not 0 <= node < _ID_LIMIT:
            raise ValueError(f"node id {node!r} is not an integer in 0..2**53-1")
        kind = data.get("kind")
        if kind == "input":
            if node not in INPUT_IDS:
                raise ValueError(f"node {node}: only nodes 0..4 may be inputs")
            continue
        if kind == "output" and node not in OUTPUT_IDS or kind == "hidden" and node < HIDDEN_ID_MIN:
            raise ValueError(f"node {node}: a {kind} node may not have this id")
        if kind not in ("hidden", "output"):
            raise ValueError(f"node {node}: kind must be input, hidden or output, got {kind!r}")
        if data.get("activation") not in ACTIVATIONS:
            raise ValueError(f"node {node}: activation must be one of {', '.join(ACTIVATIONS)}, got {data.get('activation')!r}")
        for attr, (low, high) in (("gain", GAIN_BOUNDS), ("bias", BIAS_BOUNDS)):
            _check_number(data.get(attr), low, high, f"node {node}: {attr}")
    for u, v, w in genome.edges(data="weight"):
        if genome.nodes[u]["kind"] == "output" or genome.nodes[v]["kind"] == "input":
            raise ValueError(f"edge {u} -> {v}: edges may not leave an output or enter an input")
        _check_number(w, *WEIGHT_BOUNDS, f"edge {u} -> {v}: weight")
    if not nx.is_directed_acyclic_graph(genome):
        raise ValueError(f"the genome has a cycle: {nx.find_cycle(genome)}")


def _check_number(value: Any, low: float, high: float, what: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{what} = {value} outside [{low}, {high}]")


# -------------------------------------------------------------------------------------------- JSON
def genome_to_json(genome: Genome) -> str:
    """The genome as a JSON string (nodes sorted by id, edges by (source, target); floats exact)."""
    nodes = []
    node_data = dict(genome.nodes(data=True))  # one pass (networkx's views cost a call per look-up)
    for node in sorted(node_data):
        data = node_data[node]
        entry: dict[str, Any] = {"id": node, "kind": data["kind"]}
        if "name" in data:
            entry["name"] = data["name"]
        if data["kind"] != "input":
            entry.update(activation=data["activation"], gain=float(data["gain"]), bias=float(data["bias"]))
        nodes.append(entry)
    weights = {(u, v): w for u, v, w in genome.edges(data="weight")}
    edges = [{"source": u, "target": v, "weight": float(weights[u, v])} for u, v in sorted(weights)]
    return json.dumps({"format": JSON_FORMAT, "version": JSON_VERSION, "nodes": nodes, "edges": edges}, separators=(",", ":"))


def genome_from_json(text: str) -> Genome:
    """The genome written by :func:`genome_to_json`; ``ValueError`` with the reason if ``text`` is not one."""
    try:
        doc = json.loads(text)
    except (json.JSONDecodeError, TypeError) as exc:
        raise ValueError(f"genome JSON is not valid JSON: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("format") != JSON_FORMAT:
        raise ValueError(f"genome JSON must be an object with \"format\": \"{JSON_FORMAT}\"")
    if doc.get("version") != JSON_VERSION:
        raise ValueError(f"genome JSON version {doc.get('version')!r} is not supported (expected {JSON_VERSION})")
    nodes, edges = doc.get("nodes"), doc.get("edges")
    if not isinstance(nodes, list) or not isinstance(edges, list):
        raise ValueError("genome JSON needs the lists \"nodes\" and \"edges\"")
    g = nx.DiGraph()
    for i, entry in enumerate(nodes):
        if not isinstance(entry, dict) or "id" not in entry or "kind" not in entry:
            raise ValueError(f"genome JSON node #{i} must be an object with \"id\" and \"kind\"")
        node = entry["id"]
        if isinstance(node, bool) or not isinstance(node, int):
            raise ValueError(f"genome JSON node #{i}: id must be an integer, got {node!r}")
        if node in g:
            raise ValueError(f"genome JSON: node id {node} appears twice")
        unknown = set(entry) - {"id", "kind", "name", "activation", "gain", "bias"}
        if unknown:
            raise ValueError(f"genome JSON node {node}: unknown fields {sorted(unknown)}")
        g.add_node(node, **{k: v for k, v in entry.items() if k != "id"})
    for i, entry in enumerate(edges):
        if not isinstance(entry, dict) or set(entry) != {"source", "target", "weight"}:
            raise ValueError(f"genome JSON edge #{i} must be an object with exactly source, target, weight")
        u, v = entry["source"], entry["target"]
        if isinstance(u, bool) or isinstance(v, bool) or not isinstance(u, int) or not isinstance(v, int) or u not in g or v not in g:
            raise ValueError(f"genome JSON edge #{i}: {u!r} -> {v!r} refers to a missing node")
        if g.has_edge(u, v):
            raise ValueError(f"genome JSON: edge {u} -> {v} appears twice")
        g.add_edge(u, v, weight=entry["weight"])
    try:
        validate_genome(g)
    except ValueError as exc:
        raise ValueError(f"genome JSON describes an invalid genome: {exc}") from exc
    return g


def genomes_equal(a: Genome, b: Genome) -> bool:
    """Same nodes, edges and attributes (insertion order ignored)."""
    return nx.utils.graphs_equal(a, b)
