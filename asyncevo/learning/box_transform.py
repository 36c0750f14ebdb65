"""The box transform from an unbounded CMA-ES genotype onto ``[lower, upper]`` (pycma's LinQuad transform).

The same piecewise linear/quadratic periodic map as pycma's ``BoxConstraintsLinQuadTransformation`` (and
libcmaes' ``pwqBoundStrategy`` used by the reference framework), one compiled pass over the values
(numba, no fast-math: no reassociation, no contraction), each value taken through pycma's steps with
pycma's IEEE operations in pycma's order, so every phenotype has pycma's bits (tested equal).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def _box_in_place(y: np.ndarray, lb: float, ub: float, al: float, au: float, far_low: float,
                  far_high: float, period: float) -> None:  # pragma: no cover - compiled
    """Map every value of the 1-D array ``y`` in place (see :class:`BoxTransform`): the values outside
    ``[far_low, far_high]`` into one period first, then every value through the mirror and margin steps,
    each computed and selected by its condition (a branch-free loop the compiler vectorises)."""
    for i in range(y.size):
        v = y[i]
        if v < far_low or v > far_high:  # by Python's (and numpy's) floor division
            y[i] = v - period * ((v - far_low) // period)
    for i in range(y.size):
        v = y[i]
        w = v - 2 * (v - ub - au)  # mirrored at the upper and lower ends of the period
        v = w if v > ub + au else v
        w = v + 2 * (lb - al - v)
        v = w if v < lb - al else v
        d = v - (lb - al)  # the quadratic margins; the identity between them
        w = lb + d * d / 4 / al
        v = w if v < lb + al else v
        d = v - (ub + au)
        w = ub - d * d / 4 / au
        y[i] = w if v > ub - au else v


class BoxTransform:
    """Bijective-on-a-band, periodic, C^1 map from R onto ``[lower, upper]`` (pycma's LinQuad transform).

    Identity on ``[lower + a, upper - a]``, quadratic in margins of width ``a = max(1, |bound|) / 20``
    (capped at half the range) next to each bound, mirrored and periodic outside.
    """

    def __init__(self, lower: float, upper: float) -> None:
        if not (math.isfinite(lower) and math.isfinite(upper) and lower < upper):
            raise ValueError(f"BoxTransform needs finite lower < upper, got {lower}, {upper}")
        self.lower = float(lower)
        self.upper = float(upper)
        half = (self.upper - self.lower) / 2
        self.al = min(half, max(1.0, abs(self.lower)) / 20)
        self.au = min(half, max(1.0, abs(self.upper)) / 20)
        self._period = 2 * (self.upper - self.lower + self.al + self.au)
        self._far_low = self.lower - 2 * self.al - (self.upper - self.lower) / 2.0  # also the period's start
        self._far_high = self.upper + 2 * self.au + (self.upper - self.lower) / 2.0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Phenotype (in bounds) of genotype array ``x`` (any shape); a new array."""
        y = np.array(x, dtype=np.float64, copy=True, order="C")
        _box_in_place(y.reshape(-1), self.lower, self.upper, self.al, self.au, self._far_low, self._far_high,
                      self._period)
        return y

    def inverse(self, y: np.ndarray) -> np.ndarray:
        """The genotype in ``[lower - al, upper + au]`` mapping to phenotype ``y`` (must be in bounds)."""
        lb, ub, al, au = self.lower, self.upper, self.al, self.au
        y = np.asarray(y, dtype=np.float64)
        if not np.all((y >= lb) & (y <= ub)):
            raise ValueError(f"BoxTransform.inverse needs values in [{lb}, {ub}]")
        x = y.copy()
        low = y < lb + al
        x[low] = (lb - al) + 2 * np.sqrt(al * (y[low] - lb))
        high = y >= ub - au
        x[high] = (ub + au) - 2 * np.sqrt(au * (ub - y[high]))
        return x
