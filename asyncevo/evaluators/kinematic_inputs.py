"""The per-request inputs of a compiled kinematic kernel call (:mod:`kinematic_jit`), built for all
its members at once: the controllers' parameter matrix (:func:`controller_matrix`) and the counter
noise streams' states (:func:`stream_states`: :func:`asyncevo.task.noise_stream.stream_state` of each
seed in one compiled call, ~1 us for a batch where a Python call per seed costs ~0.8 us, the same bits).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from asyncevo.control.elman import n_params
from asyncevo.task.noise_stream import MIX1, MIX2, SALT, stream_state

_SALT, _MIX1, _MIX2 = np.uint64(SALT), np.uint64(MIX1), np.uint64(MIX2)
_S30, _S27, _S31 = np.uint64(30), np.uint64(27), np.uint64(31)
FEW_SEEDS = 2  # seeds mixed in Python: ~1.2 us for one where the compiled call costs ~5 (timeit, load ~3)


@njit(cache=True)
def _mix_states(seeds):
    """``noise_stream.stream_state`` of each seed (uint64, the seed modulo 2**64): splitmix64's
    finaliser of ``seed + SALT`` in wrapping uint64 arithmetic, the same bits."""
    out = np.empty_like(seeds)
    for i in range(seeds.shape[0]):
        z = seeds[i] + _SALT
        z = (z ^ (z >> _S30)) * _MIX1
        z = (z ^ (z >> _S27)) * _MIX2
        out[i] = z ^ (z >> _S31)
    return out


def stream_states(seeds: list) -> np.ndarray:
    """The counter streams' states (uint64 ``(n,)``) of the requests' seeds, in one compiled call (up to
    ``FEW_SEEDS`` seeds: ``stream_state`` of each, in Python integers, cheaper than a compiled call's ~5 us)."""
    if len(seeds) <= FEW_SEEDS:
        return np.array([stream_state(s) for s in seeds], dtype=np.uint64)
    ints = [int(s) for s in seeds]
    try:
        arr = np.array(ints, dtype=np.uint64)
    except OverflowError:  # a negative seed (or one past 2**64): modulo 2**64, as stream_state takes it
        arr = np.array([v & 0xFFFFFFFFFFFFFFFF for v in ints], dtype=np.uint64)
    return _mix_states(arr.reshape(-1))


def controller_matrix(params: list[np.ndarray], members: list[int], n_in: int, n_out: int) -> np.ndarray:
    """The parameter vectors ``params[i]`` of the ``members`` as one ``(n, n_params)`` float64 matrix;
    a vector of another shape is an error naming the network's size."""
    size = n_params(n_in, n_out)
    if len(members) == 1:  # one request: its own vector as a row, no copy, where numba takes it as it is
        v = np.asarray(params[members[0]], dtype=np.float64)
        if v.shape == (size,) and v.flags.c_contiguous and v.flags.behaved:
            return v.reshape(1, size)
    try:
        mat = np.array([params[i] for i in members], dtype=np.float64)
    except ValueError:  # vectors of different shapes
        mat = None
    if mat is None or mat.shape != (len(members), size):
        for i in members:
            v = np.asarray(params[i], dtype=np.float64)
            if v.shape != (size,):
                raise ValueError(f"an Elman network with {n_in} inputs and {n_out} outputs has {size} parameters, "
                                 f"got a vector of shape {v.shape}")
    return mat
