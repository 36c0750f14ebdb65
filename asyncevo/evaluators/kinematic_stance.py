"""A body's stance patterns (which of its legs stand), compiled parts of
:func:`asyncevo.evaluators.kinematic_model.build_body`: whether the centre of mass lies over each
pattern's support (:func:`supported`) and each pattern's least-squares system (:func:`stance_systems`).

The support of a pattern is the convex hull of the touching wheels' and casters' contact points and
the tips of the legs in stance; the centre of mass is over it when :func:`inside` says so (Qhull's hull,
a point within 1e-12 m of its boundary counts as inside). Qhull costs ~50 us a hull and a 4-legged body
has 16 patterns, so :func:`supported` first decides every pattern with a compiled hull (monotone chain)
and the centre's signed distance to its edges: farther than ``MARGIN`` inside or outside, Qhull's
answer is known (both hulls are the same polygon to within ~1e-16 m); only the patterns whose centre
lies within ``MARGIN`` of an edge (symmetric bodies, degenerate supports) are left to :func:`inside`.
So the answers are :func:`inside`'s, pattern for pattern.

:func:`level_rest` decides, without Qhull, the rests that are provably level (the support plane of
``build_body``).

:func:`stance_systems` adds up the constraints' normal equations with the same float operations, in the
same order, as numpy's ``outer`` products and sums did (elementwise arithmetic, no fused multiply-add:
the same bits).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.spatial import ConvexHull, QhullError

MARGIN = 1e-9  # metres: a centre this close to the compiled hull's boundary is left to Qhull
EPS = 1e-4  # regularisation of the least-squares twist
ELL = 0.1  # metres: length scale turning the yaw rate into a velocity in the least squares
W_ROLL, W_LAT, W_LEG, W_CHASSIS = 4.0, 1.0, 0.8, 0.5  # constraint weights (motor, friction coefficients)
LEVEL_BOUND = 1e-10  # metres: the least drop, at the centre of mass, of any tilted lower facet for the level shortcut


def inside(points: list[np.ndarray], q: np.ndarray) -> bool:
    """Whether ``q`` (2,) lies in the convex hull of ``points`` (False when they span no area)."""
    if len(points) < 3:
        return False
    try:
        hull = ConvexHull(np.array(points))
    except QhullError:  # collinear or coincident points: no support area
        return False
    return bool(np.all(hull.equations[:, :2] @ q + hull.equations[:, 2] <= 1e-12))


@njit(cache=True, inline="always")
def insert_sorted(pts, n, x, y):
    """Insert the point ``(x, y)`` into ``pts[:n]``, kept sorted by (x, y) (insertion sort; ``pts`` has room
    for ``n + 1`` rows)."""
    j = n
    while j > 0 and (pts[j - 1, 0] > x or (pts[j - 1, 0] == x and pts[j - 1, 1] > y)):
        pts[j, 0], pts[j, 1] = pts[j - 1, 0], pts[j - 1, 1]
        j -= 1
    pts[j, 0], pts[j, 1] = x, y


@njit(cache=True)
def _cross(o, a, b):
    """z of ``(a - o) x (b - o)`` for rows of (n, 2) arrays given as (x, y) pairs."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


@njit(cache=True)
def hull_margin(pts, n, cx, cy, hull):
    """The signed distance (metres, positive inside) from ``(cx, cy)`` to the boundary of the convex
    hull of ``pts[:n]`` (sorted by x, then y); NaN when the hull has no area."""
    h = 0
    for lower_upper in range(2):  # Andrew's monotone chain: lower hull left to right, upper right to left
        start = h
        for k in range(n):
            i = k if lower_upper == 0 else n - 1 - k
            while h >= start + 2 and _cross(hull[h - 2], hull[h - 1], pts[i]) <= 0.0:
                h -= 1
            hull[h, 0], hull[h, 1] = pts[i, 0], pts[i, 1]
            h += 1
        h -= 1  # the last point starts the other chain
    if h < 3:
        return math.nan
    margin = math.inf
    for e in range(h):
        ax, ay = hull[e, 0], hull[e, 1]
        ex, ey = hull[(e + 1) % h, 0] - ax, hull[(e + 1) % h, 1] - ay
        margin = min(margin, (ex * (cy - ay) - ey * (cx - ax)) / math.sqrt(ex * ex + ey * ey))
    return margin


@njit(cache=True)
def level_rest(points, cx, cy):
    """The floor's body-frame z when the body provably rests level on its lowest points, else NaN.

    Level: the centre ``(cx, cy)`` lies ``m`` metres inside the xy hull ``H`` of the points at the least
    z, ``z0``, and every other point is ``g`` metres higher or more. A tilted lower facet of the hull
    has a vertex ``g`` above ``z0`` at most ``D`` (the points' xy diameter) from ``H`` and lies at or
    below ``z0`` on ``H``, so at the centre its plane is ``m g / D`` or more below ``z0``; with that
    drop above ``LEVEL_BOUND`` (orders beyond Qhull's ~1e-16 m precision), the highest lower facet at the
    centre is Qhull's bottom facet: all its vertices at ``z0``, its normal exactly (0, 0, -1) and its
    plane ``z = z0`` exactly (``kinematic_model._support_plane`` takes the shortcut: the same values)."""
    n = points.shape[0]
    z0, gap = np.inf, np.inf
    for f in range(n):
        z0 = min(z0, points[f, 2])
    x_lo, x_hi, y_lo, y_hi = np.inf, -np.inf, np.inf, -np.inf
    pts = np.empty((n, 2))
    k = 0
    for f in range(n):
        x, y, z = points[f, 0], points[f, 1], points[f, 2]
        x_lo, x_hi, y_lo, y_hi = min(x_lo, x), max(x_hi, x), min(y_lo, y), max(y_hi, y)
        if z != z0:
            gap = min(gap, z - z0)
            continue
        insert_sorted(pts, k, x, y)
        k += 1
    if gap == np.inf:  # every point at z0: Qhull finds no volume, the rest is level at z0
        return z0
    if k < 3:
        return np.nan
    margin = hull_margin(pts, k, cx, cy, np.empty((2 * k + 2, 2)))
    diameter = math.sqrt((x_hi - x_lo) ** 2 + (y_hi - y_lo) ** 2)
    return z0 if margin * gap > LEVEL_BOUND * diameter else np.nan  # NaN margin (no area): not level


@njit(cache=True)
def _verdicts(static, tips, stance, cx, cy, out):
    """``out[p]``: 1 if the centre is clearly over pattern ``p``'s support, 0 if clearly not (or fewer
    than 3 points), -1 if within ``MARGIN`` of its boundary (or it has no area)."""
    n_s, n_l = static.shape[0], tips.shape[0]
    pts = np.empty((n_s + n_l, 2))
    hull = np.empty((2 * (n_s + n_l) + 2, 2))
    for p in range(stance.shape[0]):
        n = 0
        for r in range(n_s + n_l):
            if r >= n_s and not stance[p, r - n_s]:
                continue
            x, y = (static[r, 0], static[r, 1]) if r < n_s else (tips[r - n_s, 0], tips[r - n_s, 1])
            insert_sorted(pts, n, x, y)
            n += 1
        if n < 3:
            out[p] = 0
            continue
        m = hull_margin(pts, n, cx, cy, hull)
        out[p] = 1 if m > MARGIN else (0 if m < -MARGIN else -1)  # NaN: -1


def supported(static: np.ndarray, tips: np.ndarray, stance: np.ndarray, com: np.ndarray) -> np.ndarray:
    """Per stance pattern (rows of ``stance (P, L)``, bool), whether ``com (2,)`` lies in the convex hull
    of ``static (S, 2)`` and the stance rows of ``tips (L, 2)`` (metres): :func:`inside` of
    ``[*static, *tips[stance[p]]]``, its answer for every pattern."""
    static = np.ascontiguousarray(static, dtype=np.float64).reshape(-1, 2)
    tips = np.ascontiguousarray(tips, dtype=np.float64).reshape(-1, 2)
    stance = np.ascontiguousarray(stance, dtype=np.bool_)
    out = np.empty(stance.shape[0], dtype=np.int8)
    _verdicts(static, tips, stance, float(com[0]), float(com[1]), out)
    for p in np.flatnonzero(out < 0):
        out[p] = inside([*static, *tips[stance[p]]], com)
    return out == 1


@njit(cache=True)
def _row(px, py, dx, dy, out):
    """``out (3,)``: the row mapping the scaled twist (vx, vy, w * ELL) to the velocity of point
    ``(px, py)`` along ``(dx, dy)``."""
    out[0], out[1], out[2] = dx, dy, (px * dy - py * dx) / ELL


@njit(cache=True)
def _systems(wheel_c, wheel_n, contact, tips, drag, chassis_normal, a_mat, cols):
    """Fill ``a_mat (P, 3, 3)`` and ``cols (P, 3, W + 2L)`` (zeros on entry); see :func:`stance_systems`."""
    n_w, n_l = wheel_c.shape[0], tips.shape[0]
    base = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            base[i, j] = EPS * (1.0 if i == j else 0.0)
    roll, lat, rx, ry = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for k in range(n_w):
        if not contact[k]:
            continue
        cx, cy, nx, ny = wheel_c[k, 0], wheel_c[k, 1], wheel_n[k, 0], wheel_n[k, 1]
        _row(cx, cy, ny, -nx, roll)  # rolling direction n x z
        _row(cx, cy, nx, ny, lat)
        for i in range(3):
            for j in range(3):
                base[i, j] = base[i, j] + W_ROLL * (roll[i] * roll[j]) + W_LAT * (lat[i] * lat[j])
        for p in range(a_mat.shape[0]):
            for i in range(3):
                cols[p, i, k] = W_ROLL * roll[i]
    for p in range(a_mat.shape[0]):
        for i in range(3):
            for j in range(3):
                a_mat[p, i, j] = base[i, j]
        for j in range(n_l):
            if not (p >> j) & 1:
                continue
            _row(tips[j, 0], tips[j, 1], 1.0, 0.0, rx)
            _row(tips[j, 0], tips[j, 1], 0.0, 1.0, ry)
            for a in range(3):
                for b in range(3):
                    a_mat[p, a, b] += W_LEG * (rx[a] * rx[b] + ry[a] * ry[b])
                cols[p, a, n_w + 2 * j] = W_LEG * rx[a]
                cols[p, a, n_w + 2 * j + 1] = W_LEG * ry[a]
        if drag[p]:
            for a in range(3):
                for b in range(3):
                    a_mat[p, a, b] += chassis_normal[a, b]


def stance_systems(wheel_c: np.ndarray, wheel_n: np.ndarray, contact: np.ndarray, tips: np.ndarray,
                   drag: np.ndarray, chassis_normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The normal equations ``a_mat (P, 3, 3)`` and right-hand-side maps ``cols (P, 3, W + 2L)`` of the
    scaled twist for each stance pattern ``p`` (leg ``j`` stands when bit ``j`` of ``p`` is set): the
    regularisation, the touching (``contact``) wheels' rolling and side-slip rows (contact points
    ``wheel_c (W, 2)``, normals ``wheel_n (W, 2)``), the standing legs' rows (tips ``tips (L, 2)``) and,
    where ``drag[p]``, the chassis' ``chassis_normal (3, 3)``."""
    n_p, n_w, n_l = len(drag), len(wheel_c), len(tips)
    a_mat, cols = np.empty((n_p, 3, 3)), np.zeros((n_p, 3, n_w + 2 * n_l))
    _systems(np.ascontiguousarray(wheel_c, dtype=np.float64).reshape(-1, 2),
             np.ascontiguousarray(wheel_n, dtype=np.float64).reshape(-1, 2), np.asarray(contact, dtype=np.bool_),
             np.ascontiguousarray(tips, dtype=np.float64).reshape(-1, 2), np.asarray(drag, dtype=np.bool_),
             np.ascontiguousarray(chassis_normal, dtype=np.float64), a_mat, cols)
    return a_mat, cols
