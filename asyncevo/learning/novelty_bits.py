"""Binary descriptors as bits: the exact Euclidean distances of 0/1 rows by counting common ones.

A row whose every value is 0 or 1 (visited tiles) is kept as bits, 64 values a word. For two such rows
``a.b`` is the number of ones they share (``popcount(a & b)``) and ``|a|^2`` the number of ones of each,
so the squared distance ``|a|^2 + |b|^2 - 2 a.b`` is the same exact integer as from a matrix product of
the float rows, and its square root has the same bits: what
:class:`~asyncevo.learning.novelty.NoveltyArchive`'s exact path computes, without the two small matrix
products (their BLAS calls cost more than the counting).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_M1 = np.uint64(0x5555555555555555)
_M2 = np.uint64(0x3333333333333333)
_M4 = np.uint64(0x0F0F0F0F0F0F0F0F)
_H01 = np.uint64(0x0101010101010101)


def words_for(width: int) -> int:
    """Words of 64 bits for rows of ``width`` values."""
    return (width + 63) // 64


@njit(cache=True, error_model="numpy")
def pack_rows(rows: np.ndarray, out: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Bits of the float ``(n, d)`` ``rows`` into ``out`` ``(n, words_for(d))`` (value 1 -> bit set); False
    (``out`` unspecified) as soon as a value is neither 0 nor 1."""
    for r in range(rows.shape[0]):
        for w in range(out.shape[1]):
            out[r, w] = 0
        for j in range(rows.shape[1]):
            v = rows[r, j]
            if v == 1.0:
                out[r, j >> 6] |= np.uint64(1) << np.uint64(j & 63)
            elif v != 0.0:  # NaN too
                return False
    return True


@njit(cache=True, inline="always")
def _popcount(x: np.uint64) -> np.uint64:  # pragma: no cover - compiled
    x = x - ((x >> np.uint64(1)) & _M1)
    x = (x & _M2) + ((x >> np.uint64(2)) & _M2)
    x = (x + (x >> np.uint64(4))) & _M4
    return (x * _H01) >> np.uint64(56)


@njit(cache=True, error_model="numpy")
def pack_counted(rows: np.ndarray, out: np.ndarray, ones: np.ndarray) -> bool:  # pragma: no cover - compiled
    """:func:`pack_rows`, and each row's number of ones into ``ones`` (as floats: ``|row|^2``, the exact
    ``einsum("ij,ij->i", rows, rows)`` of 0/1 rows); False (``out``, ``ones`` unspecified) as soon as a
    value is neither 0 nor 1."""
    if not pack_rows(rows, out):
        return False
    for r in range(out.shape[0]):
        count = np.uint64(0)
        for w in range(out.shape[1]):
            count += _popcount(out[r, w])
        ones[r] = float(count)
    return True


@njit(cache=True, error_model="numpy")
def binary_matrix(bits_pop: np.ndarray, bits_arch: np.ndarray, sq_pop: np.ndarray, sq_arch: np.ndarray,
                  self_distance: float) -> np.ndarray:  # pragma: no cover - compiled
    """``sqrt(|a|^2 + |b|^2 - 2 a.b)`` for the packed population against itself then the archive (squared
    norms ``sq_pop``, ``sq_arch``: their numbers of ones), ``self_distance`` on the diagonal: the exact
    matrix of the float rows, term for term."""
    n, m, words = sq_pop.size, sq_arch.size, bits_pop.shape[1]
    out = np.empty((n, n + m))
    for i in range(n):
        for j in range(n + m):
            if j == i:
                out[i, j] = self_distance
                continue
            common = np.uint64(0)
            if j < n:
                for w in range(words):
                    common += _popcount(bits_pop[i, w] & bits_pop[j, w])
                out[i, j] = math.sqrt(sq_pop[j] + sq_pop[i] - 2.0 * float(common))
            else:
                for w in range(words):
                    common += _popcount(bits_pop[i, w] & bits_arch[j - n, w])
                out[i, j] = math.sqrt(sq_arch[j - n] + sq_pop[i] - 2.0 * float(common))
    return out
