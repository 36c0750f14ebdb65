"""Typed rows of the run store, built from the engine's objects."""

from __future__ import annotations

from itertools import repeat
from typing import Any

import numpy as np

from asyncevo.body.encoding import genome_to_json_any
from asyncevo.record.schema import pack_voxels


def evaluation_row(job: Any) -> tuple:
    """A row of the evaluations table, as a tuple in schema order (the hot path: one per evaluation).
    Its ``descriptor`` is the result's visited matrix itself: the store packs a segment's descriptors
    at once when it writes them (:func:`~asyncevo.record.schema.pack_descriptors`)."""
    result = job.result
    cand = job.candidate
    return (
        job.eval_id,
        job.robot_id,
        cand.id,
        cand.generation,
        cand.restart,
        job.core,
        job.t_ready,
        job.t_start,
        job.t_end,
        float(result.sim_time),
        int(result.steps),
        bool(result.moved),
        float(result.fitness),
        result.descriptor,
        job.seed,
    )


def robot_row(robot: Any) -> dict[str, Any]:
    plan = robot.plan
    width, depth, height = plan.extent()
    return {
        "robot_id": robot.robot_id,
        "parent_a": robot.parents[0],
        "parent_b": robot.parents[1],
        "born_at": float(robot.born_at),
        "born_update": robot.born_update,
        "learn_start": float(robot.learn_start),
        "learn_end": None if not robot.finished else float(robot.learn_end),
        "pool_index": robot.pool_index,
        "n_evals": robot.n_evals,
        "fitness": None if np.isnan(robot.fitness) else float(robot.fitness),
        "stop_reason": robot.stop_reason,
        "n_wheels": plan.n_wheels,
        "n_sensors": plan.n_sensors,
        "n_legs": plan.n_legs,
        "n_leg_joints": plan.n_leg_joints,
        "n_casters": plan.n_casters,
        "width": width,
        "depth": depth,
        "height": height,
        "n_voxels": plan.n_voxels,
        "mass": float(plan.mass),
        "voxels": pack_voxels(plan.voxels),
        "genome": genome_to_json_any(robot.genome),
        "best_params": None if robot.best_params is None else [float(v) for v in robot.best_params],
    }


def trajectory_rows(robot: Any) -> list[tuple]:
    """Rows of the trajectories table (schema order: robot_id, point, x, y; metres)."""
    traj = np.asarray(robot.best_trajectory, dtype=float).reshape(-1, 2)
    return list(zip(repeat(robot.robot_id), range(len(traj)), traj[:, 0].tolist(), traj[:, 1].tolist()))


def pool_rows(update: Any) -> list[tuple]:
    """Rows of the pool table (schema order: update, time, entered, robot_id, position)."""
    index, time, entered = update.index, float(update.time), update.entered
    return [(index, time, entered, rid, pos) for pos, rid in enumerate(update.members)]
