"""Benchmarks behind ``asyncevo bench``.

Each benchmark is a function ``run(quick: bool) -> dict[str, float]`` in a module of this package;
``REGISTRY`` maps the benchmark's name to ``"module:function"`` and a one-line description. Figures are
measured, never asserted: compare ratios within one run, since these machines are shared and noisy.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

REGISTRY: dict[str, tuple[str, str]] = {
    "decode": ("asyncevo.benchmarks.decode:run", "milliseconds to decode a random CPPN genome"),
    "executor": ("asyncevo.benchmarks.executor:run", "speed-up of the process executor (2 workers) over inline on PyBullet"),
    "pybullet": ("asyncevo.benchmarks.pybullet:run", "real seconds per 60 s PyBullet evaluation of random viable robots; steps/s"),
    "cost": ("asyncevo.benchmarks.cost:run", "fit of the body cost model to PyBullet CPU time; R^2 and error on held-out bodies"),
    "kinematic": ("asyncevo.benchmarks.kinematic:run", "real seconds per 60 s kinematic evaluation, batched per body"),
    "fidelity": ("asyncevo.benchmarks.fidelity:run", "PyBullet vs kinematic on the same 200 pairs: Spearman of fitness, speed ratio"),
    "ray": ("asyncevo.benchmarks.ray:run", "evaluations/s of the Ray executor against process (kinematic, PyBullet); needs asyncevo[ray]"),
    "engine": ("asyncevo.benchmarks.engine:run", "microseconds of engine overhead per evaluation (M = 64, P = 25)"),
    "study": ("asyncevo.benchmarks.study:run", "all-in CPU microseconds per evaluation of a fixed AGW kinematic run, split into its parts"),
    "learner": ("asyncevo.benchmarks.learner:run", "microseconds of NIP-ES learner overhead per evaluation (ask + tell, 120 parameters)"),
}


def names() -> list[str]:
    return list(REGISTRY)


def get(name: str) -> Callable[[bool], dict[str, float]]:
    target, _ = REGISTRY[name]
    module, func = target.split(":")
    return getattr(importlib.import_module(module), func)
