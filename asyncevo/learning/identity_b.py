"""Products with an eigenvector matrix ``B`` that is exactly the identity, as BLAS computes them.

pycma's sampler starts with ``B = I`` and keeps it until its first eigendecomposition (12 of a 200-evaluation
learner's 20 generations at n = 120, population 10). A BLAS product ``B x`` (or ``B.T x``) of a finite
vector then sums ``1 * x_i`` and exact zeros into a zeroed output: ``x_i`` itself, a zero of either sign
ending as +0.0 -- the value of ``x + 0.0``. These compiled passes compute those values (one rounding per
operation, no fast-math, as numpy) and return False, leaving the product to BLAS, when a value is not
finite (BLAS's ``0 * inf`` products would spread NaN). Tested equal, bit for bit, to numpy's products.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def is_identity(b: np.ndarray) -> bool:  # pragma: no cover - compiled
    """True if the square matrix ``b`` is exactly the identity (ones on the diagonal, zeros -- of either
    sign -- elsewhere)."""
    for i in range(b.shape[0]):
        for j in range(b.shape[1]):
            if b[i, j] != (1.0 if i == j else 0.0):
                return False
    return True


@njit(cache=True, error_model="numpy")
def unit_sample(d: np.ndarray, z: np.ndarray, mean: np.ndarray, sigma: float, ary: np.ndarray,
                 pop: np.ndarray) -> bool:  # pragma: no cover - compiled
    """``ary = (d * z) + 0.0`` (what ``np.dot(B, (d * z).T).T`` is for B = I) and ``pop = mean + sigma * ary``
    (rows); False (outputs unspecified) if a ``d * z`` is not finite (BLAS would spread its NaN products)."""
    for r in range(z.shape[0]):
        for j in range(z.shape[1]):
            x = d[j] * z[r, j]
            if not math.isfinite(x):
                return False
            x = x + 0.0
            ary[r, j] = x
            pop[r, j] = mean[j] + sigma * x
    return True


@njit(cache=True, error_model="numpy")
def unit_whitened(x: np.ndarray, d: np.ndarray, factor: float, out: np.ndarray) -> bool:  # pragma: no cover
    """``out = (((x + 0.0) / d) + 0.0) * factor`` (``np.dot(B, np.dot(B.T, x) / d) * factor`` for B = I); False
    (``out`` unspecified) if an ``x`` or a quotient is not finite."""
    for i in range(x.size):
        t = (x[i] + 0.0) / d[i]
        if not (math.isfinite(x[i]) and math.isfinite(t)):
            return False
        out[i] = (t + 0.0) * factor
    return True


@njit(cache=True, error_model="numpy")
def unit_rows(vectors: np.ndarray, rows: np.ndarray, out: np.ndarray) -> bool:  # pragma: no cover - compiled
    """``out[r] = vectors[rows[r]] + 0.0`` (``B.T @ vectors[rows[r]]`` for B = I); False (``out`` unspecified)
    if a value is not finite."""
    for r in range(rows.size):
        for j in range(vectors.shape[1]):
            v = vectors[rows[r], j]
            if not math.isfinite(v):
                return False
            out[r, j] = v + 0.0
    return True
