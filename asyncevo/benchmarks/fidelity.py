"""Benchmark ``fidelity``: the same body+controller pairs scored by PyBullet and the kinematic model."""

from __future__ import annotations

import time

import numpy as np
from scipy.stats import spearmanr

from asyncevo.benchmarks._robots import random_bodies, random_controllers
from asyncevo.evaluators.kinematic import KinematicEvaluator
from asyncevo.evaluators.protocol import EvalRequest, TaskSettings
from asyncevo.evaluators.pybullet.evaluator import PyBulletEvaluator

PER_BODY = 10  # controllers per body: a NIP-ES initial population (the kinematic batch)


def pairs(n_bodies: int, stream: str = "fidelity", seed: int = 2024) -> list[EvalRequest]:
    """``n_bodies * PER_BODY`` requests: random viable bodies, random controllers, the default task."""
    out = []
    for i, plan in enumerate(random_bodies(n_bodies, stream, seed)):
        params = random_controllers(plan, PER_BODY, stream, i, seed)
        out += [EvalRequest(plan, params[j], seed=i * PER_BODY + j, task=TaskSettings()) for j in range(PER_BODY)]
    return out


def compare(requests: list[EvalRequest]) -> dict[str, float]:
    """Score ``requests`` with both evaluators (the kinematic one batched per body); the figures."""
    pb, kin = PyBulletEvaluator(), KinematicEvaluator()
    warm = random_bodies(1, "fidelity-warm-up")[0]  # load the compiled kernel before timing it (compile: `kinematic` bench)
    KinematicEvaluator().evaluate(EvalRequest(warm, random_controllers(warm, 1, "fidelity-warm-up", 0)[0], 0))
    t0 = time.perf_counter()
    fast = kin.evaluate_many(requests)
    t_kin = time.perf_counter() - t0
    t0 = time.perf_counter()
    real = [pb.evaluate(r) for r in requests]
    t_pb = time.perf_counter() - t0
    f_real = np.array([r.fitness for r in real])
    f_fast = np.array([r.fitness for r in fast])
    m_real = np.array([r.moved for r in real])
    m_fast = np.array([r.moved for r in fast])
    both = m_real & m_fast
    return {
        "spearman": float(spearmanr(f_real, f_fast)[0]),
        "spearman_both_moved": float(spearmanr(f_real[both], f_fast[both])[0]) if both.sum() > 2 else float("nan"),
        "speed_ratio": t_pb / t_kin,
        "pybullet_s_per_eval": t_pb / len(requests),
        "kinematic_s_per_eval": t_kin / len(requests),
        "moved_share_pybullet": float(m_real.mean()),
        "moved_share_kinematic": float(m_fast.mean()),
        "moved_agreement": float((m_real == m_fast).mean()),
        "mean_abs_fitness_diff": float(np.abs(f_real - f_fast).mean()),
        "mean_fitness_pybullet": float(f_real.mean()),
        "mean_fitness_kinematic": float(f_fast.mean()),
        "pairs": float(len(requests)),
    }


def run(quick: bool) -> dict[str, float]:
    """200 pairs (20 bodies x 10 controllers; 40 pairs when ``quick``), default task (not-moved stop on).

    Figures: ``spearman`` (rank correlation of fitness over all pairs), ``spearman_both_moved``,
    ``speed_ratio`` (PyBullet wall time / kinematic wall time for the same pairs, i.e. per evaluation),
    the moved shares of each evaluator and their agreement, mean fitnesses and mean |difference|.
    The kinematic model's constants were set on other pairs (the ``calibration`` seed stream), never these.
    """
    return compare(pairs(4 if quick else 20))
