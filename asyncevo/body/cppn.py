"""A body CPPN compiled to numpy arrays and evaluated over many query points at once.

:func:`compile_cppn` sorts the nodes that feed an output topologically (ties broken by node id) and
stores, for every such node, the slots of its predecessors (sorted by id), the weights of those edges,
its activation code, gain, bias and the outputs it feeds. :meth:`CompiledCPPN.evaluate` then runs one pass over the nodes,
each step a vectorised operation over all query points (no loop over points). Nodes that reach no
output are not evaluated, nor, when only some outputs are asked for, the nodes that feed none of them
(the decoder asks for ``material`` alone at the cells and for the organ outputs at the faces).

A node's weighted input sum is formed as :data:`SUM_RULES` says (``evolution.cppn_sums``):
``ordered`` (the default) adds the terms ``weight * value`` elementwise, one predecessor after the
other in id order, starting from 0, so every point's outputs are the same bits whichever other points
share the batch (mirror-image faces of a body that the network cannot tell apart tie exactly); ``blas``
is one matrix-vector product per node, as recorded before issue 23: BLAS accumulates columns in blocks,
so a point's last bits depend on its place in the batch.

Activations (every one maps onto [-1, 1], so the decoder's thresholds at 0 suit all of them):
``sine`` sin(a); ``sigmoid`` 2/(1+e^-a)-1; ``gaussian`` 2 e^(-a^2) - 1; ``linear`` a clamped to [-1, 1];
where ``a = gain * (sum of weighted inputs) + bias``.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from asyncevo.body.genome import ACTIVATIONS, INPUT_IDS, OUTPUT_IDS, Genome

SUM_RULES = ("ordered", "blas")
_SINE, _SIGMOID, _GAUSSIAN, _LINEAR = (ACTIVATIONS.index(a) for a in ("sine", "sigmoid", "gaussian", "linear"))


def apply_activation(code: int, a: np.ndarray) -> np.ndarray:
    """The activation with index ``code`` in :data:`ACTIVATIONS`, elementwise."""
    if code == _SINE:
        return np.sin(a)
    if code == _SIGMOID:
        return np.tanh(0.5 * a)  # equals 2 / (1 + e^-a) - 1, without overflow
    if code == _GAUSSIAN:
        return 2.0 * np.exp(-a * a) - 1.0
    if code == _LINEAR:
        return np.clip(a, -1.0, 1.0)
    raise ValueError(f"unknown activation code {code}")


@dataclass(frozen=True)
class _Step:
    slot: int
    sources: np.ndarray  # int slots of the predecessors
    weights: np.ndarray  # float, aligned with ``sources`` (predecessor-id order)
    column_weights: np.ndarray  # ``weights`` as a column (k, 1): one weight per term row
    activation: int
    gain: float
    bias: float
    feeds: int  # bit k set: the node feeds output k (of OUTPUT_NAMES), through some path or itself


@dataclass(frozen=True)
class CompiledCPPN:
    """A genome's network as arrays. Slots 0..4 hold the inputs; ``output_slots`` the 7 outputs in
    :data:`~asyncevo.body.genome.OUTPUT_NAMES` order."""

    n_slots: int
    steps: tuple[_Step, ...]
    output_slots: np.ndarray

    def evaluate(self, points: np.ndarray, sums: str = "ordered", outputs: Sequence[int] | None = None) -> np.ndarray:
        """Outputs (7, n) at ``points`` (n, 3): normalised coordinates x, y, z in [-1, 1]; ``sums`` one
        of :data:`SUM_RULES` (module docstring). ``outputs`` (indices into
        :data:`~asyncevo.body.genome.OUTPUT_NAMES`): only those rows, in that order, (len(outputs), n),
        computing only the nodes that feed them (a node's values are the same bits either way)."""
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3), got {points.shape}")
        if sums not in SUM_RULES:
            raise ValueError(f"unknown CPPN sum rule {sums!r}; choose from {', '.join(SUM_RULES)}")
        n = points.shape[0]
        values = np.zeros((self.n_slots, n))
        values[0:3] = points.T
        if sums == "blas":
            values[3] = np.sqrt(np.einsum("ij,ij->i", points, points))
        else:
            values[3] = np.sqrt(values[0] * values[0] + values[1] * values[1] + values[2] * values[2])
        values[4] = 1.0
        wanted = (1 << len(self.output_slots)) - 1 if outputs is None else sum(1 << k for k in set(outputs))
        for step in self.steps:
            if not step.feeds & wanted:
                continue
            total = np.zeros(n)
            if sums == "blas":
                if step.sources.size:
                    total = step.weights @ values[step.sources]
            elif step.sources.size:
                terms = values[step.sources]  # every term weight * value in one multiply (the same products)
                terms *= step.column_weights
                for term in terms:  # added one after the other, in predecessor-id order
                    total += term
            values[step.slot] = apply_activation(step.activation, step.gain * total + step.bias)
        return values[self.output_slots if outputs is None else self.output_slots[list(outputs)]]


def _adjacency(genome: Genome) -> tuple[dict[int, dict[int, float]], dict[int, list[int]]]:
    """(predecessor -> edge weight of every node, successors of every node) as plain dicts, read in one
    pass over the edges (networkx's views cost a call per look-up)."""
    pred: dict[int, dict[int, float]] = {n: {} for n in genome}
    succ: dict[int, list[int]] = {n: [] for n in genome}
    for u, v, w in genome.edges(data="weight"):
        pred[v][u] = w
        succ[u].append(v)
    return pred, succ


def _evaluation_order(genome: Genome, adjacency: tuple[dict, dict] | None = None) -> list[int]:
    """Non-input nodes that feed an output, in topological order (ready nodes taken by smallest id);
    ``adjacency``: :func:`_adjacency` of the genome, if made already."""
    pred, succ = adjacency if adjacency is not None else _adjacency(genome)
    needed: set[int] = set()
    stack = list(OUTPUT_IDS)
    while stack:
        node = stack.pop()
        if node not in needed:
            needed.add(node)
            stack.extend(pred[node])
    waiting = {n: len(pred[n]) for n in needed}
    ready = [n for n, k in waiting.items() if k == 0]
    heapq.heapify(ready)
    order = []
    while ready:
        node = heapq.heappop(ready)
        order.append(node)
        for nxt in succ[node]:
            if nxt in waiting:
                waiting[nxt] -= 1
                if waiting[nxt] == 0:
                    heapq.heappush(ready, nxt)
    if len(order) != len(needed):
        raise ValueError("the genome has a cycle; a body CPPN must be feed-forward")
    return [n for n in order if n not in INPUT_IDS]


def _outputs_fed(order: list[int], succ: dict[int, list[int]]) -> dict[int, int]:
    """For each node of ``order`` (topological), the bit set of the outputs it feeds."""
    feeds = {out: 1 << k for k, out in enumerate(OUTPUT_IDS)}
    for node in reversed(order):
        bits = feeds.get(node, 0)
        for nxt in succ[node]:
            bits |= feeds.get(nxt, 0)
        feeds[node] = bits
    return feeds


def compile_cppn(genome: Genome) -> CompiledCPPN:
    """Compile ``genome`` (a valid body CPPN, see :func:`~asyncevo.body.genome.validate_genome`)."""
    adjacency = _adjacency(genome)
    order = _evaluation_order(genome, adjacency)
    slot = {n: n for n in INPUT_IDS}
    for n in order:
        slot[n] = len(slot)
    feeds = _outputs_fed(order, adjacency[1])
    steps = []
    nodes, pred = dict(genome.nodes(data=True)), adjacency[0]
    for n in order:
        data = nodes[n]
        into = pred[n]
        preds = sorted(into)
        weights = np.array([into[p] for p in preds], dtype=np.float64)
        steps.append(
            _Step(
                slot=slot[n],
                sources=np.array([slot[p] for p in preds], dtype=np.intp),
                weights=weights,
                column_weights=weights.reshape(-1, 1),
                activation=ACTIVATIONS.index(data["activation"]),
                gain=float(data["gain"]),
                bias=float(data["bias"]),
                feeds=feeds[n],
            )
        )
    return CompiledCPPN(
        n_slots=len(slot),
        steps=tuple(steps),
        output_slots=np.array([slot[o] for o in OUTPUT_IDS], dtype=np.intp),
    )
