"""Column schemas of the run directory's parquet tables (the contract every tool reads)."""

from __future__ import annotations

import numpy as np
import polars as pl

EVALUATIONS = {
    "eval_id": pl.Int64, "robot_id": pl.Int64, "candidate": pl.Int64, "generation": pl.Int64,
    "restart": pl.Int64, "core": pl.Int64, "t_ready": pl.Float64, "t_start": pl.Float64,
    "t_end": pl.Float64, "sim_time": pl.Float64, "steps": pl.Int64, "moved": pl.Boolean,
    "fitness": pl.Float64, "descriptor": pl.UInt64, "seed": pl.Int64,
}
SCORES = {"eval_id": pl.Int64, "novelty": pl.Float64, "objective": pl.Float64}
ROBOTS = {
    "robot_id": pl.Int64, "parent_a": pl.Int64, "parent_b": pl.Int64, "born_at": pl.Float64, "born_update": pl.Int64,
    "learn_start": pl.Float64, "learn_end": pl.Float64, "pool_index": pl.Int64, "n_evals": pl.Int64,
    "fitness": pl.Float64, "stop_reason": pl.String, "n_wheels": pl.Int64, "n_sensors": pl.Int64,
    "n_legs": pl.Int64, "n_leg_joints": pl.Int64, "n_casters": pl.Int64, "width": pl.Int64,
    "depth": pl.Int64, "height": pl.Int64, "n_voxels": pl.Int64, "mass": pl.Float64,
    "voxels": pl.Binary, "genome": pl.String, "best_params": pl.List(pl.Float64),
}
REMOVALS = {"robot_id": pl.Int64, "removed_at": pl.Float64}
POOL = {"update": pl.Int64, "time": pl.Float64, "entered": pl.Int64, "robot_id": pl.Int64, "position": pl.Int64}
TRAJECTORIES = {"robot_id": pl.Int64, "point": pl.Int64, "x": pl.Float64, "y": pl.Float64}

TABLES: dict[str, dict[str, pl.DataType]] = {
    "evaluations": EVALUATIONS,
    "unfinished": EVALUATIONS,
    "scores": SCORES,
    "robots": ROBOTS,
    "removals": REMOVALS,
    "pool": POOL,
    "trajectories": TRAJECTORIES,
}
# The consolidated tables a finished run directory holds (``<name>.parquet``): evaluations carry their
# learner's scores, robots their removal time.
CONSOLIDATED: dict[str, dict[str, pl.DataType]] = {
    "evaluations": {**EVALUATIONS, **{k: v for k, v in SCORES.items() if k != "eval_id"}},
    "robots": {**ROBOTS, **{k: v for k, v in REMOVALS.items() if k != "robot_id"}},
    "pool": POOL,
    "trajectories": TRAJECTORIES,
    "unfinished": EVALUATIONS,
}
SORT_KEYS = {
    "evaluations": ["eval_id"],
    "unfinished": ["eval_id"],
    "scores": ["eval_id"],
    "robots": ["robot_id"],
    "removals": ["robot_id"],
    "pool": ["update", "position"],
    "trajectories": ["robot_id", "point"],
}

_BIT_WEIGHTS = (np.uint64(1) << np.arange(64, dtype=np.uint64)).astype(np.uint64)


def pack_descriptor(descriptor: np.ndarray) -> int:
    """8x8 visited matrix -> 64-bit integer (bit ``8 * ix + iy``)."""
    bits = np.asarray(descriptor, dtype=bool).reshape(64)
    return int.from_bytes(np.packbits(bits, bitorder="little").tobytes(), "little")


def pack_descriptors(values: list) -> "np.ndarray | list":
    """A descriptor column: each value a packed 64-bit integer or an 8x8 visited matrix -> the packed
    integers, as :func:`pack_descriptor` gives them (matrices packed in one call: a uint64 array when
    every value is one; a list when some are integers already)."""
    if not values:
        return []
    kinds = set(map(type, values))
    if kinds == {np.ndarray}:  # the engine's rows: every value a matrix
        raw = b"".join(map(np.ndarray.tobytes, values))
        if len(raw) == 64 * len(values):  # one byte per cell (bool): the matrices' cells, in order
            bits = (np.frombuffer(raw, dtype=np.uint8) != 0).reshape(len(values), 64)
        else:
            bits = np.asarray(values, dtype=bool).reshape(len(values), 64)
        return np.packbits(bits, axis=1, bitorder="little").view("<u8").reshape(-1)
    matrices = [i for i, v in enumerate(values) if not isinstance(v, (int, np.integer))]
    if not matrices:
        return values
    bits = np.asarray([values[i] for i in matrices], dtype=bool).reshape(len(matrices), 64)
    packed = np.packbits(bits, axis=1, bitorder="little").view("<u8").reshape(-1)
    out = list(values)
    for i, value in zip(matrices, packed.tolist()):
        out[i] = value
    return out


def unpack_descriptor(value: int) -> np.ndarray:
    """64-bit integer -> 8x8 bool matrix (inverse of :func:`pack_descriptor`)."""
    bits = (np.uint64(value) & _BIT_WEIGHTS) != 0
    return bits.reshape(8, 8)


def pack_voxels(voxels: np.ndarray) -> bytes:
    return np.packbits(np.asarray(voxels, dtype=bool).reshape(-1)).tobytes()


def unpack_voxels(blob: bytes) -> np.ndarray:
    return np.unpackbits(np.frombuffer(blob, dtype=np.uint8))[: 11**3].astype(bool).reshape(11, 11, 11)
