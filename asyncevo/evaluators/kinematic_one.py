"""One kinematic request through the compiled kernel with as little Python around it as it can have
(:func:`evaluate_one`): what a learner asks for most (one body's members one at a time, ~200 times),
and what an executor hands the evaluator when a single request is ready.

The same kernel call as :func:`~asyncevo.evaluators.kinematic_jit.simulate_jit` makes for a group of
one, so the same result bit for bit (tests/test_evaluators_kinematic_one.py compares them), without
what a group needs: no grouping by body (the request's own vector is the controller matrix's row), the
noise stream's state mixed in Python integers (:func:`~asyncevo.task.noise_stream.stream_state`), the
empty noise table made once per input count. A one-step evaluation through ``KinematicEvaluator.evaluate``:
17.7 us all in, against 24.4 through ``simulate_jit`` before (timeit, best of 5; the kernel call itself ~7).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from asyncevo.evaluators.kinematic_inputs import controller_matrix
from asyncevo.evaluators.kinematic_jit import body_entry, member_result, run_scalar, task_arrays
from asyncevo.evaluators.kinematic_settings import ARITHMETICS
from asyncevo.evaluators.protocol import N_TRAJECTORY_POINTS, EvalResult, TaskSettings
from asyncevo.body.plan import BodyPlan
from asyncevo.task.noise_stream import QUANTILES, stream_state
from asyncevo.task.robot_io import sensor_noise

_NO_STATE = np.zeros(1, dtype=np.uint64)  # the state a kernel reads when the noise is a table (not the counter stream)


def evaluate_one(plan: BodyPlan, params: np.ndarray, seed: int, task: TaskSettings, models: dict,
                 arithmetic: str) -> EvalResult:
    """``simulate_jit([plan], [params], [seed], task, models=models, arithmetic=arithmetic)[0]``: one
    request's result (``models``: the caller's body-model cache, as ``simulate_jit`` keeps it)."""
    if arithmetic not in ARITHMETICS:
        raise ValueError(f"arithmetic must be one of {', '.join(ARITHMETICS)}, got {arithmetic!r}")
    arena, grid, consts, n_ctrl, n_still, query = task_arrays(task)
    body, start, (body_f, rays, below, legs, gains, n_w, n_l) = body_entry(models, plan, arena)
    n_in = body.layout.n_in
    row = controller_matrix([params], [0], n_in, body.layout.n_out)  # its own vector when numba takes it as it is
    if task.noise_stream == "counter":
        states, noises = np.array((stream_state(seed),), dtype=np.uint64), _no_noise(n_in)
    else:
        states = _NO_STATE
        noises = np.array(sensor_noise(seed, n_ctrl, n_in, task.noise_stream, task.sensor_noise), dtype=np.float64).reshape(1, n_ctrl, n_in)
    xy = np.empty((1, n_ctrl + 1, 2))
    visited = np.zeros((1, arena.tiles, arena.tiles), dtype=np.bool_)
    counts, dropped = np.empty((2, 1), dtype=np.int64), np.empty(1, dtype=np.bool_)  # recorded positions, tiles visited
    traj = np.empty((1, N_TRAJECTORY_POINTS, 2))
    obs, grid_start, grid_obs, use_grid = grid
    args = (consts, n_ctrl, n_still, task.still_rule()[1], arena.tiles, n_w, n_l, obs, grid_start, grid_obs, use_grid,
            below, body_f, rays, legs, gains, row, n_in, states, noises, QUANTILES, start, query,
            xy, visited, counts[0], dropped, counts[1], traj)
    run_scalar(args, arithmetic == "fast")
    return member_result(int(counts[1, 0]), visited[0], traj[0], bool(dropped[0]), int(counts[0, 0]), task, arena, n_l)


@lru_cache(maxsize=None)
def _no_noise(n_in: int) -> np.ndarray:
    """The empty noise table ``(1, 0, n_in)`` the kernel takes with the counter stream (never written)."""
    return np.empty((1, 0, n_in))
