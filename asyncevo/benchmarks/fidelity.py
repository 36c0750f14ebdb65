"""Benchmark ``fidelity``: the same body+controller pairs scored by PyBullet and the kinematic model."""

from __future__ import annotations

import time

import numpy as np
from scipy.stats import spearmanr

from asyncevo.benchmarks._robots import random_bodies, random_controllers
from asyncevo.evaluators.kinematic import KinematicEvaluator
from asyncevo.evaluators.kinematic_settings import ARITHMETICS, KinematicSettings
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
    """Score ``requests`` with PyBullet and the kinematic model, in its default arithmetic and in the
    other one (batched per body); the figures (see :func:`run`)."""
    pb = PyBulletEvaluator()
    default = KinematicSettings().arithmetic
    kin = {a: KinematicEvaluator(KinematicSettings(arithmetic=a)) for a in ARITHMETICS}
    # load the compiled kernels before timing them (compiling: the `kinematic` bench): a body's batch of
    # PER_BODY, as timed, so the lane kernel (kinematic_jit_lanes) is loaded too, not only the scalar one
    warm = random_bodies(1, "fidelity-warm-up")[0]
    warm_batch = [EvalRequest(warm, p, j) for j, p in enumerate(random_controllers(warm, PER_BODY, "fidelity-warm-up", 0))]
    for a in ARITHMETICS:  # other evaluators: the timed ones build their bodies' models, as a fresh one does
        KinematicEvaluator(KinematicSettings(arithmetic=a)).evaluate_many(warm_batch)
    fast, t_kin = {}, {}
    for a, ev in kin.items():
        t0 = time.perf_counter()
        fast[a] = ev.evaluate_many(requests)
        t_kin[a] = time.perf_counter() - t0
    t0 = time.perf_counter()
    real = [pb.evaluate(r) for r in requests]
    t_pb = time.perf_counter() - t0
    f_real = np.array([r.fitness for r in real])
    m_real = np.array([r.moved for r in real])
    out = _versus(f_real, m_real, fast[default], "")
    out.update(speed_ratio=t_pb / t_kin[default], pybullet_s_per_eval=t_pb / len(requests),
               kinematic_s_per_eval=t_kin[default] / len(requests), moved_share_pybullet=float(m_real.mean()),
               mean_fitness_pybullet=float(f_real.mean()), pairs=float(len(requests)))
    for a in ARITHMETICS:
        out.update(_versus(f_real, m_real, fast[a], f"_{a}"))
        out[f"kinematic_s_per_eval_{a}"] = t_kin[a] / len(requests)
    out.update(arithmetics_agree(fast["fast"], fast["numpy"]))
    return out


def _versus(f_real: np.ndarray, m_real: np.ndarray, results: list, suffix: str) -> dict[str, float]:
    """The kinematic ``results``' agreement with PyBullet's fitnesses and moved flags, keys ending in ``suffix``."""
    f_fast = np.array([r.fitness for r in results])
    m_fast = np.array([r.moved for r in results])
    both = m_real & m_fast
    return {
        f"spearman{suffix}": float(spearmanr(f_real, f_fast)[0]),
        f"spearman_both_moved{suffix}": float(spearmanr(f_real[both], f_fast[both])[0]) if both.sum() > 2 else float("nan"),
        f"moved_share_kinematic{suffix}": float(m_fast.mean()),
        f"moved_agreement{suffix}": float((m_real == m_fast).mean()),
        f"mean_abs_fitness_diff{suffix}": float(np.abs(f_real - f_fast).mean()),
        f"mean_fitness_kinematic{suffix}": float(f_fast.mean()),
    }


def arithmetics_agree(fast: list, numpy: list) -> dict[str, float]:
    """How far the ``"fast"`` arithmetic's results are from the ``"numpy"`` one's on the same requests:
    ``arithmetic_fitness_equal`` (share of equal fitnesses), ``arithmetic_mean_abs_fitness_diff``,
    ``arithmetic_max_abs_fitness_diff``, ``arithmetic_descriptor_agreement`` (mean share of tiles marked
    alike), ``arithmetic_moved_agreement``, ``arithmetic_spearman`` (rank correlation of fitness)."""
    f_a, f_b = np.array([r.fitness for r in fast]), np.array([r.fitness for r in numpy])
    diff = np.abs(f_a - f_b)
    tiles = np.array([(a.descriptor == b.descriptor).mean() for a, b in zip(fast, numpy)])
    return {
        "arithmetic_fitness_equal": float((diff == 0).mean()),
        "arithmetic_mean_abs_fitness_diff": float(diff.mean()),
        "arithmetic_max_abs_fitness_diff": float(diff.max()),
        "arithmetic_descriptor_agreement": float(tiles.mean()),
        "arithmetic_moved_agreement": float(np.mean([a.moved == b.moved for a, b in zip(fast, numpy)])),
        "arithmetic_spearman": float(spearmanr(f_a, f_b)[0]),
    }


def run(quick: bool) -> dict[str, float]:
    """200 pairs (20 bodies x 10 controllers; 40 pairs when ``quick``), default task (not-moved stop on).

    Figures: ``spearman`` (rank correlation of fitness over all pairs), ``spearman_both_moved``,
    ``speed_ratio`` (PyBullet wall time / kinematic wall time for the same pairs, i.e. per evaluation),
    the moved shares of each evaluator and their agreement, mean fitnesses and mean |difference| -- for
    the kinematic model's default arithmetic (``[task.kinematic]``), and the same figures for each
    arithmetic with its name appended (``spearman_numpy``, ``spearman_fast``, ...,
    ``kinematic_s_per_eval_fast``); ``arithmetic_*``: the fast arithmetic against the numpy one on these
    pairs (:func:`arithmetics_agree`).
    The kinematic model's constants were set on other pairs (the ``calibration`` seed stream), never these.
    """
    return compare(pairs(4 if quick else 20))
