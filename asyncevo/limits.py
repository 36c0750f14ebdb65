"""Sizes that cannot fit in memory are refused before anything is created, with the limit computed
from what the run needs and what this machine has (not a fixed constant).

What a run holds at once (bytes, 8 per float):

- **learners**: the learning pool holds up to ``evolution.pool_size`` robots, each with an NIP-ES
  learner whose CMA-ES keeps its covariance, eigenvectors and inverse square root (3 n x n) and, for a
  generation of up to ``learning.pop_max`` candidates, the sampled, the scaled and the evaluated
  candidates (3 pop_max x n), with n the weights of the largest controller a body can have
  (:data:`MAX_WEIGHTS`: an Elman network with one input per organ and two outputs per organ, a leg's
  two joints);
- **workers** (``--workers`` with the process executor): each worker process is at least as large as
  this process is now (the same interpreter, numpy and asyncevo, plus its evaluator).

The memory available is the kernel's estimate (``MemAvailable`` in ``/proc/meminfo``).
"""

from __future__ import annotations

import os
import resource
import tracemalloc
from collections.abc import Callable
from typing import Any

from asyncevo.body.geometry import JOINTS_PER_LEG, MAX_ORGANS
from asyncevo.control.elman import n_params
from asyncevo.errors import UserError

MAX_WEIGHTS = n_params(MAX_ORGANS, MAX_ORGANS * JOINTS_PER_LEG)  # the largest controller a body can have


def max_search_weights(inputs: str = "tof") -> int:
    """The largest search dimension of a learner: :data:`MAX_WEIGHTS`, or with ``learning.inputs =
    "reference"`` the reference's 2 x sensors + 1 inputs (:mod:`asyncevo.learning.dead_inputs`)."""
    n_in = 2 * MAX_ORGANS + 1 if inputs == "reference" else MAX_ORGANS
    return n_params(n_in, MAX_ORGANS * JOINTS_PER_LEG)
GIB = 1024**3


def available_bytes() -> int:
    """Memory this machine can give a new run now (bytes)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def learner_bytes(pop_max: int, n: int = MAX_WEIGHTS) -> int:
    """Bytes one learner holds at most: 3 n x n matrices and 3 pop_max x n candidate arrays."""
    return 8 * (3 * n * n + 3 * pop_max * n)


def own_bytes() -> int:
    """This process's peak resident size (bytes): a lower bound of what a worker process needs."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def check_fits(config: Any, workers: int = 0, available: int | None = None, flag: str = "--workers") -> None:
    """A UserError naming the size that does not fit: the learners (``pool_size`` x ``pop_max``) or
    the worker processes. ``available``: bytes (default: what the machine has now)."""
    available = available_bytes() if available is None else available
    pool = int(config.evolution.pool_size)
    nipes = config.nipes()
    pop_max = int(nipes.pop_max)
    weights = max_search_weights(nipes.inputs)
    per_learner = learner_bytes(pop_max, weights)
    learners = pool * per_learner
    if learners > available:
        fits = available // per_learner
        raise UserError(
            f"evolution.pool_size = {pool} learners of up to learning.pop_max = {pop_max} candidates x {weights} weights "
            f"need {learners / GIB:.1f} GiB, {available / GIB:.1f} GiB is available: "
            + (f"at most pool_size = {fits} fits with this pop_max" if fits >= 1 else
               f"one learner alone needs {per_learner / GIB:.1f} GiB; lower learning.pop_size / pop_max"))
    if workers:
        per_worker = own_bytes()
        left = available - learners
        if workers * per_worker > left:
            raise UserError(f"{flag} {workers}: each worker process needs at least {per_worker / 2**20:.0f} MiB, "
                            f"{left / GIB:.1f} GiB is left after the learners: at most {flag} {max(left // per_worker, 0)} fits")


def check_point_count(count: int, make_one: Callable[[], Any], available: int | None = None) -> None:
    """A UserError when ``count`` sweep points, each as large as what ``make_one()`` allocates
    (measured with tracemalloc), cannot be held in memory at once."""
    available = available_bytes() if available is None else available
    tracing = tracemalloc.is_tracing()
    if not tracing:
        tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        kept = make_one()
        per_point = max(tracemalloc.get_traced_memory()[0] - before, 1)
    finally:
        if not tracing:
            tracemalloc.stop()
    del kept
    if count * per_point > available:
        raise UserError(f"sweep: {count} points of about {per_point / 1024:.0f} KiB each need {count * per_point / GIB:.1f} GiB, "
                        f"{available / GIB:.1f} GiB is available: at most {available // per_point} points fit; shrink the grid")
