"""A body's rest-pose facts for :func:`asyncevo.evaluators.kinematic_model.build_body`, compiled: its
organs as one array (:func:`organ_rows`), their frames (:func:`leg_axes`), the centre of mass
(:func:`centre_of_mass`) and the footprint rectangle (:func:`footprint_of`).

Each is the Python or numpy computation it replaces with the same float operations in the same order,
so the same bits (``robot_io.footprint``, ``Organ.axes``, the numpy centre of mass; ``tests/`` pins
them): a new body's model was ~50 small numpy calls and Python loops over organs (~0.2 ms), now a few
compiled calls. numpy's ``sum`` of a 1-D array is pairwise (blocks of 8, halves above 128 values);
:func:`_pairwise_sum` does the same additions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asyncevo.body.geometry import (
    HALF,
    HEAD_CENTRE,
    HEAD_MASS,
    HEAD_SIZE,
    ORGAN_SPECS,
    SKELETON_BASE_MASS,
    VOXEL_MASS,
    VOXEL_SIZE,
)
from asyncevo.body.plan import BodyPlan

R_POS, R_NRM, R_ROLL, R_MASS, R_REACH, R_HW, R_HH = 0, 3, 6, 7, 8, 9, 10  # columns of organ_rows
_SPEC = {k: (s.mass, s.reach, s.half_width, s.half_height) for k, s in ORGAN_SPECS.items()}
_HEAD_HX, _HEAD_HY = HEAD_SIZE[0] / 2, HEAD_SIZE[1] / 2
_HEAD_X, _HEAD_Y, _HEAD_Z = HEAD_CENTRE


def organ_rows(plan: BodyPlan) -> np.ndarray:
    """``(K, 11)`` float64, one row per organ: position (m), normal, roll (rad), then its kind's mass (kg),
    reach, half width and half height (m)."""
    return np.array([(*o.position, *o.normal, o.roll, *_SPEC[o.kind]) for o in plan.organs],
                    dtype=np.float64).reshape(-1, 11)


@njit(cache=True)
def leg_axes(rows, legs):
    """``(L, 3, 3)``: ``Organ.axes`` (normal, across, up) of the organs ``legs`` (indices into ``rows``)."""
    out = np.empty((legs.shape[0], 3, 3))
    for q in range(legs.shape[0]):
        k = legs[q]
        n0, n1, n2 = rows[k, R_NRM], rows[k, R_NRM + 1], rows[k, R_NRM + 2]
        a0, a1 = -n1, n0  # z x normal
        c, s = math.cos(rows[k, R_ROLL]), math.sin(rows[k, R_ROLL])
        out[q, 0, 0], out[q, 0, 1], out[q, 0, 2] = n0, n1, n2
        out[q, 1, 0], out[q, 1, 1], out[q, 1, 2] = c * a0, c * a1, s
        out[q, 2, 0], out[q, 2, 1], out[q, 2, 2] = -s * a0, -s * a1, c
    return out


@njit(cache=True)
def _block_sum(a, lo, n):
    """numpy's sum of ``a[lo:lo + n]`` for ``n <= 128``: one loop below 8 values, else 8 running sums."""
    if n < 8:
        res = -0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r = a[lo:lo + 8].copy()
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def _pairwise_sum(a):
    """numpy's ``a.sum()`` (float64, contiguous): above 128 values, the sum of its two halves (the first
    a multiple of 8 long), each summed so; the same additions in the same order (an explicit stack:
    numba's cache does not keep recursive functions)."""
    seg_lo, seg_n, stage, left = np.empty(64, np.int64), np.empty(64, np.int64), np.empty(64, np.int64), np.empty(64)
    top, val, have = 0, 0.0, False
    seg_lo[0], seg_n[0], stage[0] = 0, a.shape[0], 0
    while top >= 0:
        if have:  # a segment's sum is val: it was the left half (stage 1) or the right (stage 2) of top
            if stage[top] == 1:
                left[top], stage[top], have = val, 2, False
                n2 = seg_n[top] // 2
                n2 -= n2 % 8
                seg_lo[top + 1], seg_n[top + 1], stage[top + 1] = seg_lo[top] + n2, seg_n[top] - n2, 0
                top += 1
            else:
                val = left[top] + val
                top -= 1
            continue
        if seg_n[top] <= 128:
            val, have = _block_sum(a, seg_lo[top], seg_n[top]), True
            top -= 1
        else:
            n2 = seg_n[top] // 2
            n2 -= n2 % 8
            stage[top] = 1
            seg_lo[top + 1], seg_n[top + 1], stage[top + 1] = seg_lo[top], n2, 0
            top += 1
    return val


@njit(cache=True)
def centre_of_mass(vox, rows):
    """``(2,)`` xy centre of mass (m) of the voxels ``vox (V, 3)`` (array indices), the head and the
    organs (``rows``: their masses at half their reach out of their faces)."""
    n_v, n_o = vox.shape[0], rows.shape[0]
    m = np.empty(n_v + 1 + n_o)
    m[:n_v] = VOXEL_MASS + SKELETON_BASE_MASS / max(n_v, 1)
    m[n_v] = HEAD_MASS
    m[n_v + 1:] = rows[:, R_MASS]
    sx, sy = 0.0, 0.0
    for v in range(n_v):  # numpy's sum over axis 0: row after row
        px, py = (vox[v, 0] - float(HALF)) * VOXEL_SIZE, (vox[v, 1] - float(HALF)) * VOXEL_SIZE
        sx, sy = (m[v] * px, m[v] * py) if v == 0 else (sx + m[v] * px, sy + m[v] * py)
    hx, hy = m[n_v] * _HEAD_X, m[n_v] * _HEAD_Y
    sx, sy = (hx, hy) if n_v == 0 else (sx + hx, sy + hy)
    for k in range(n_o):
        half = rows[k, R_REACH] / 2
        px, py = rows[k, R_POS] + half * rows[k, R_NRM], rows[k, R_POS + 1] + half * rows[k, R_NRM + 1]
        sx, sy = sx + m[n_v + 1 + k] * px, sy + m[n_v + 1 + k] * py
    total = _pairwise_sum(m)
    out = np.empty(2)
    out[0], out[1] = sx / total, sy / total
    return out


@njit(cache=True)
def _low(cur, x):
    """Python's ``min(cur, x)`` (the first of equals)."""
    return x if x < cur else cur


@njit(cache=True)
def _high(cur, x):
    """Python's ``max(cur, x)``."""
    return x if x > cur else cur


@njit(cache=True)
def footprint_of(vox, rows):
    """``(4,)``: ``robot_io.footprint`` (xmin, xmax, ymin, ymax, metres) of the voxels ``vox`` and the
    organs ``rows``."""
    lo_x, lo_y, hi_x, hi_y = -_HEAD_HX, -_HEAD_HY, _HEAD_HX, _HEAD_HY
    if vox.shape[0]:
        mn_x, mn_y, mx_x, mx_y = vox[0, 0], vox[0, 1], vox[0, 0], vox[0, 1]
        for v in range(1, vox.shape[0]):
            mn_x, mn_y = min(mn_x, vox[v, 0]), min(mn_y, vox[v, 1])
            mx_x, mx_y = max(mx_x, vox[v, 0]), max(mx_y, vox[v, 1])
        lo_x = _low(lo_x, ((mn_x - HALF) - 0.5) * VOXEL_SIZE)
        lo_y = _low(lo_y, ((mn_y - HALF) - 0.5) * VOXEL_SIZE)
        hi_x = _high(hi_x, ((mx_x - HALF) + 0.5) * VOXEL_SIZE)
        hi_y = _high(hi_y, ((mx_y - HALF) + 0.5) * VOXEL_SIZE)
    for k in range(rows.shape[0]):  # the four corners of each envelope's rest outline
        roll = rows[k, R_ROLL]
        side = abs(rows[k, R_HW] * math.cos(roll)) + abs(rows[k, R_HH] * math.sin(roll))
        px, py, nx, ny, reach = rows[k, R_POS], rows[k, R_POS + 1], rows[k, R_NRM], rows[k, R_NRM + 1], rows[k, R_REACH]
        ax, ay = -ny, nx  # across
        fx, fy = px + reach * nx, py + reach * ny
        for x in (px - side * ax, px + side * ax, fx - side * ax, fx + side * ax):
            lo_x, hi_x = _low(lo_x, x), _high(hi_x, x)
        for y in (py - side * ay, py + side * ay, fy - side * ay, fy + side * ay):
            lo_y, hi_y = _low(lo_y, y), _high(hi_y, y)
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = lo_x, hi_x, lo_y, hi_y
    return out


@njit(cache=True)
def voxel_indices(voxels):
    """``np.argwhere(voxels)`` of a bool (X, Y, Z) grid: ``(V, 3)`` int64, in C order."""
    n = 0
    for i in range(voxels.shape[0]):
        for j in range(voxels.shape[1]):
            for k in range(voxels.shape[2]):
                n += voxels[i, j, k]
    out = np.empty((n, 3), dtype=np.int64)
    v = 0
    for i in range(voxels.shape[0]):
        for j in range(voxels.shape[1]):
            for k in range(voxels.shape[2]):
                if voxels[i, j, k]:
                    out[v, 0], out[v, 1], out[v, 2] = i, j, k
                    v += 1
    return out
