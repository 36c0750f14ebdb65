"""``learner`` benchmark: microseconds of NIP-ES learner overhead per evaluation (ask + tell only).

Learners of ``N_PARAMS`` parameters (the size of an Elman controller with a few sensors and
actuators) run their full default budget on synthetic results: a deterministic "walk" through the
8 x 8 tiles whose steps are read from the parameters (so descriptors, novelty, stagnation and restarts
behave as a function of the controller). Results are computed outside the timed region; only the
learner's construction and its ``ask()`` and ``tell()`` calls are timed, in process CPU time (wall
time on a shared machine counts the other processes' turns: 10-20x the CPU time at a load of 15).

The figure depends heavily on the BLAS thread setting: pycma's eigendecompositions and products go
through numpy's BLAS, whose default multi-threading makes them many times slower when the cores are
busy (as they are next to an executor's workers). Run with ``OPENBLAS_NUM_THREADS=1`` to measure (and
run) the learner as the engine should.
"""

from __future__ import annotations

import time

import numpy as np

from asyncevo.evaluators.protocol import N_TRAJECTORY_POINTS, EvalResult
from asyncevo.learning import NIPESConfig, NIPESLearner
from asyncevo.seeding import SeedTree

N_PARAMS = 120
TILE = 0.25
START = (0.6, -0.6)


def synthetic_result(params: np.ndarray, step: float = 0.3, still_below: float = 0.0) -> EvalResult:
    """A deterministic stand-in for an evaluation: the robot walks ``step * (p[2i], p[2i+1])`` per
    step from the task's start position (clipped to the 2 m arena); descriptor = tiles visited,
    fitness = tiles / 64. ``moved`` is False when every ``|p|`` is at most ``still_below``."""
    p = np.asarray(params, dtype=np.float64)
    n = min(p.size // 2, 45)
    steps = step * p[: 2 * n].reshape(n, 2)
    path = np.vstack([START, START + np.cumsum(steps, axis=0)])
    np.clip(path, -0.999, 0.999, out=path)
    tiles = np.clip(np.floor(path / TILE + 4).astype(np.int64), 0, 7)
    desc = np.zeros((8, 8), dtype=bool)
    desc[tiles[:, 0], tiles[:, 1]] = True
    idx = np.linspace(0, len(path) - 1, N_TRAJECTORY_POINTS).round().astype(np.int64)
    moved = bool(np.max(np.abs(p)) > still_below)
    return EvalResult(fitness=float(desc.sum()) / 64.0, descriptor=desc, trajectory=path[idx], moved=moved,
                      sim_time=60.0 if moved else 10.0, steps=600 if moved else 100)


def _one_learner(seed: int, config: NIPESConfig) -> tuple[float, float, int, int]:
    """Run one learner to completion: (seconds constructing it, seconds in ask + tell, evaluations,
    restarts). Restarts (a new pycma instance) happen inside ``tell`` and count as ask + tell."""
    tree = SeedTree(seed)
    order_rng = tree.rng("bench-order")
    t0 = time.process_time()
    learner = NIPESLearner(N_PARAMS, tree.child("learner"), config)
    construct = time.process_time() - t0
    spent = 0.0
    while True:
        t0 = time.process_time()
        batch = learner.ask()
        spent += time.process_time() - t0
        if not batch:
            break
        results = [(c.id, synthetic_result(c.params)) for c in batch]
        order = order_rng.permutation(len(results))  # results arrive in completion order, not id order
        t0 = time.process_time()
        for i in order:
            learner.tell(*results[i])
        spent += time.process_time() - t0
    return construct, spent, learner.n_evals, learner.restart


def run(quick: bool) -> dict[str, float]:
    """Figures (medians over repetitions of a batch of learners with the default config):
    ``overhead_us_per_eval`` ask + tell per evaluation; ``construction_us_per_eval`` building the
    learner (its first pycma instance), spread over its evaluations; ``total_us_per_eval`` both;
    ``evals_per_learner`` and ``restarts_per_learner`` (means)."""
    config = NIPESConfig()
    reps = 3 if quick else 7
    learners_per_rep = 4 if quick else 10
    ask_tell, construct, evals, restarts = [], [], [], []
    seed = 0
    for _ in range(reps):
        c_total, s_total, n_total = 0.0, 0.0, 0
        for _ in range(learners_per_rep):
            c, s, n, r = _one_learner(seed, config)
            seed += 1
            c_total += c
            s_total += s
            n_total += n
            evals.append(n)
            restarts.append(r)
        ask_tell.append(s_total / n_total * 1e6)
        construct.append(c_total / n_total * 1e6)
    return {
        "overhead_us_per_eval": float(np.median(ask_tell)),
        "construction_us_per_eval": float(np.median(construct)),
        "total_us_per_eval": float(np.median(np.add(ask_tell, construct))),
        "evals_per_learner": float(np.mean(evals)),
        "restarts_per_learner": float(np.mean(restarts)),
    }
