"""A body CPPN compiled to numpy arrays and evaluated over many query points at once.

:func:`compile_cppn` sorts the nodes that feed an output topologically (ties broken by node id) and
stores, for every such node, the slots of its predecessors (sorted by id), the weights of those edges,
its activation code, gain and bias. :meth:`CompiledCPPN.evaluate` then runs one pass over the nodes,
each step a vectorised operation over all query points (no loop over points). Nodes that reach no
output are not evaluated.

Activations (every one maps onto [-1, 1], so the decoder's thresholds at 0 suit all of them):
``sine`` sin(a); ``sigmoid`` 2/(1+e^-a)-1; ``gaussian`` 2 e^(-a^2) - 1; ``linear`` a clamped to [-1, 1];
where ``a = gain * (sum of weighted inputs) + bias``.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from asyncevo.body.genome import ACTIVATIONS, INPUT_IDS, OUTPUT_IDS, Genome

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

    def evaluate(self, points: np.ndarray) -> np.ndarray:
        """Outputs (7, n) at ``points`` (n, 3): normalised coordinates x, y, z in [-1, 1]."""
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3), got {points.shape}")
        values = np.zeros((self.n_slots, points.shape[0]))
        values[0:3] = points.T
        values[3] = np.sqrt(np.einsum("ij,ij->i", points, points))
        values[4] = 1.0
        for step in self.steps:
            if step.sources.size:
                total = step.weights @ values[step.sources]
            else:
                total = np.zeros(points.shape[0])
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
