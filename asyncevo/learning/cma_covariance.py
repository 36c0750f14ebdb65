"""pycma's covariance matrix update (``GaussFullSampler.update``) with pycma's numbers, fewer numpy calls.

The steps of the rank-one + rank-mu update with negative weights, on pycma's sampler state, in pycma's
order: each negative vector rescaled by its Mahalanobis norm, ``w * vectors.T`` formed, one BLAS product,
``C * decay + update``; the elementwise steps as compiled loops with numpy's rounding (see
:mod:`asyncevo.learning.cma_fast`, which calls :func:`covariance_step` from its ``fast_tell``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from asyncevo.learning.identity_b import unit_rows


def covariance_update(sm: Any, vectors: np.ndarray, weights: list[float], negative: list[int]) -> bool:
    """``GaussFullSampler.update(vectors, weights)`` (no ``c1_times_delta_hsigma``), the same numbers;
    ``negative``: the indices of the negative weights (see :func:`covariance_step`). Returns True if a
    variance (diagonal entry) is negative."""
    return covariance_step(sm, np.ascontiguousarray(vectors), np.array(weights), decay_factor(weights), negative)


def decay_factor(weights: list[float]) -> float:
    """``1 + 0 - sum(weights)``, the factor of C in pycma's update: the weights summed left to right,
    uncompensated (the builtin sum of Python >= 3.12 compensates floats)."""
    total = 0
    for x in weights:
        total = total + x
    return 1 + 0 - total


def covariance_step(sm: Any, vectors: np.ndarray, w: np.ndarray, decay: float, negative: list[int],
                    unit_b: bool = False) -> bool:
    """:func:`covariance_update` of C-contiguous ``vectors`` with the weights as an array ``w`` (changed: the negative ones are
    rescaled) and C's ``decay`` factor. Each negative vector's Mahalanobis norm is one ``B.T @ v`` (as
    pycma's ``norm``) divided by ``D``, its squares summed left to right (what pycma's builtin ``sum``
    over a numpy vector does); ``w * vectors.T`` formed in one compiled pass with the layout numpy gives
    it (so the product is the same BLAS call); ``C * decay + update`` in one compiled pass (the norms do
    not read C); ``unit_b``: ``sm.B`` is exactly the identity. True if a variance (diagonal entry) is negative."""
    if not math.isfinite(vectors[0, 0]):
        raise AssertionError("non-finite update vector (pycma's assertion)")
    if negative:
        y = np.empty((len(negative), vectors.shape[1]))
        if not (unit_b and unit_rows(vectors, np.array(negative, dtype=np.int64), y)):  # B.T v is v + 0.0 for B = I, v finite
            b_t = sm.B.T
            for row, i in enumerate(negative):
                np.dot(b_t, vectors[i], out=y[row])
        n = vectors.shape[1]
        for i, squares in zip(negative, _scaled_square_sums(y, sm.D).tolist()):
            norm = squares**0.5  # on Python floats: libm's pow, as numpy's float64 power (not a square root)
            if not math.isfinite(norm):
                raise AssertionError("non-finite Mahalanobis norm (pycma's assertion)")
            w[i] *= n / (norm + 1e-9)**2
    sm.count_tell += 1
    weighted = np.empty_like(vectors)
    _weighted_rows(w, vectors, weighted)
    return _decay_add_matrix(sm.C, decay, np.matmul(weighted.T, vectors))  # np.dot zero-fills its output first


@njit(cache=True, error_model="numpy")
def _scaled_square_sums(y: np.ndarray, d: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Per row of ``y``: ``(y / d)**2`` summed left to right (``sum((y[r] / d)**2)``, the builtin sum)."""
    out = np.empty(y.shape[0])
    for r in range(y.shape[0]):
        total = 0.0
        for j in range(y.shape[1]):
            t = y[r, j] / d[j]
            total += t * t
        out[r] = total
    return out


@njit(cache=True, error_model="numpy")
def _weighted_rows(w: np.ndarray, vectors: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """``out[i] = w[i] * vectors[i]`` (rows): ``out.T`` is ``w * vectors.T``, values and memory layout."""
    for i in range(vectors.shape[0]):
        for j in range(vectors.shape[1]):
            out[i, j] = w[i] * vectors[i, j]


@njit(cache=True, error_model="numpy")
def _decay_add_matrix(c: np.ndarray, decay: float, update: np.ndarray) -> bool:  # pragma: no cover - compiled
    """``c *= decay; c += update`` in place; True if a diagonal entry of the result is negative."""
    negative = False
    for i in range(c.shape[0]):
        for j in range(c.shape[1]):
            c[i, j] = c[i, j] * decay + update[i, j]
        negative = negative or c[i, i] < 0
    return negative
