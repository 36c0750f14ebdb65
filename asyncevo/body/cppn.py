"""A body CPPN compiled to numpy arrays and evaluated over many query points at once.

:func:`compile_cppn` sorts the nodes that feed an output topologically (ties broken by node id) and
stores, for every such node, the slots of its predecessors (sorted by id), the weights of those edges,
its activation code, gain and bias. :meth:`CompiledCPPN.evaluate` then runs one pass over the nodes,
each step a vectorised operation over all query points (no loop over points). Nodes that reach no
output are not evaluated.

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
    weights: np.ndarray  # float, aligned with ``sources``
    terms: tuple[tuple[int, float], ...]  # (source slot, weight) pairs, in predecessor-id order
    activation: int
    gain: float
    bias: float


@dataclass(frozen=True)
class CompiledCPPN:
    """A genome's network as arrays. Slots 0..4 hold the inputs; ``output_slots`` the 7 outputs in
    :data:`~asyncevo.body.genome.OUTPUT_NAMES` order."""

    n_slots: int
    steps: tuple[_Step, ...]
    output_slots: np.ndarray

    def evaluate(self, points: np.ndarray, sums: str = "ordered") -> np.ndarray:
        """Outputs (7, n) at ``points`` (n, 3): normalised coordinates x, y, z in [-1, 1]; ``sums`` one
        of :data:`SUM_RULES` (module docstring)."""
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
        term = np.empty(n)
        for step in self.steps:
            total = np.zeros(n)
            if sums == "blas":
                if step.sources.size:
                    total = step.weights @ values[step.sources]
            else:
                for source, weight in step.terms:
                    np.multiply(values[source], weight, out=term)
                    total += term
            values[step.slot] = apply_activation(step.activation, step.gain * total + step.bias)
        return values[self.output_slots]


def _evaluation_order(genome: Genome) -> list[int]:
    """Non-input nodes that feed an output, in topological order (ready nodes taken by smallest id)."""
    pred, succ = genome.pred, genome.succ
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


def compile_cppn(genome: Genome) -> CompiledCPPN:
    """Compile ``genome`` (a valid body CPPN, see :func:`~asyncevo.body.genome.validate_genome`)."""
    order = _evaluation_order(genome)
    slot = {n: n for n in INPUT_IDS}
    for n in order:
        slot[n] = len(slot)
    steps = []
    nodes, pred = genome.nodes, genome.pred
    for n in order:
        data = nodes[n]
        preds = sorted(pred[n])
        steps.append(
            _Step(
                slot=slot[n],
                sources=np.array([slot[p] for p in preds], dtype=np.intp),
                weights=np.array([pred[n][p]["weight"] for p in preds], dtype=np.float64),
                terms=tuple((slot[p], float(pred[n][p]["weight"])) for p in preds),
                activation=ACTIVATIONS.index(data["activation"]),
                gain=float(data["gain"]),
                bias=float(data["bias"]),
            )
        )
    return CompiledCPPN(
        n_slots=len(slot),
        steps=tuple(steps),
        output_slots=np.array([slot[o] for o in OUTPUT_IDS], dtype=np.intp),
    )
