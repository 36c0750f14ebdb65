"""Generic k-nearest-neighbour novelty with an archive.

Novelty of a member of a population = mean distance to its ``k`` nearest neighbours among the
archive and the *other* members of the population (itself excluded; an identical other member counts
at distance 0). With fewer than ``k`` neighbours available the mean is over all of them; with none at
all the novelty is 0. ``include_self=True`` counts the member itself among its neighbours, at distance
0 (a rule of some implementations, which then also choose ``k`` from the population size: both are
explicit parameters here, so such a rule is a choice of arguments, not another function).

The whole population is scored at once: one distance matrix against population + archive, the
``k`` smallest of each row by ``np.partition``.

The distance is a parameter:

- default: Euclidean distance between rows of float arrays, vectorised (``(n, d)`` population,
  ``(m, d)`` archive);
- ``distance=f``: any pairwise function ``f(a, b) -> float`` of two items (e.g. the morphological
  distance between two body-plans); it need not be symmetric: ``f(member, other)`` is what counts;
- ``matrix=g``: a vectorised metric ``g(items_a, items_b) -> (len(a), len(b))`` array.

:class:`NoveltyArchive` also holds the add rule: after scoring a population, each member (in
population order) joins the archive if its novelty exceeds ``threshold``; otherwise it joins with
probability ``probability`` (one uniform draw from the caller's generator, drawn only when the
threshold test failed and ``probability > 0``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numba import njit
from scipy.spatial.distance import cdist

from asyncevo.learning.novelty_bits import binary_matrix, pack_counted, pack_rows, words_for

PairDistance = Callable[[Any, Any], float]
MatrixDistance = Callable[[Sequence[Any], Sequence[Any]], np.ndarray]


_EXACT_LIMIT = 2.0 ** 20  # integer values up to this size: every sum of squared differences is exact


def euclidean_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distances between the rows of ``a (n, d)`` and ``b (m, d)``: an ``(n, m)`` array.

    Direct differences (scipy's ``cdist``): exact 0 for identical rows, no BLAS threads. When every value
    is an integer of magnitude <= 2**20 (binary descriptors: visited tiles), the squared distances are
    integers computed exactly as ``|a|^2 + |b|^2 - 2 a.b`` in one matrix product, so their square roots
    equal ``cdist``'s bit for bit (tested) at a fraction of its cost."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise ValueError(f"euclidean_matrix needs (n, d) and (m, d) arrays, got {a.shape} and {b.shape}")
    if a.size and b.size and a.shape[1] <= 1024 and _small_integers(a) and _small_integers(b):
        sq = np.einsum("ij,ij->i", a, a)[:, None] + np.einsum("ij,ij->i", b, b)[None, :]
        sq -= 2.0 * (a @ b.T)
        return np.sqrt(sq)
    return cdist(a, b)


def _small_integers(x: np.ndarray) -> bool:
    """True if every value of ``x`` is an integer of magnitude <= 2**20 (no NaN, no inf)."""
    return bool(x.size == 0 or _all_small_integers(np.ascontiguousarray(x, dtype=np.float64).reshape(-1)))


@njit(cache=True, error_model="numpy")
def _all_small_integers(values: np.ndarray) -> bool:  # pragma: no cover - compiled
    """:func:`_small_integers` of a 1-D array, in one pass (stops at the first other value)."""
    for v in values:
        if not (abs(v) <= _EXACT_LIMIT and v == np.trunc(v)):  # NaN fails both tests
            return False
    return True


def knn_mean(distances: np.ndarray, k: int) -> np.ndarray:
    """Row-wise mean of the ``k`` smallest finite entries (``inf`` marks "not a neighbour"; 0 if none)."""
    if k < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim != 2:
        raise ValueError(f"knn_mean needs a 2-D distance matrix, got shape {d.shape}")
    n, m = d.shape
    out = np.zeros(n)
    if m == 0 or n == 0:
        return out
    finite = np.isfinite(d)
    counts = finite.sum(axis=1)
    if counts.min() == counts.max():  # the usual case: every row has the same number of neighbours
        kk = min(k, int(counts[0]))
        if kk == 0:
            return out
        nearest = np.partition(d, kk - 1, axis=1)[:, :kk] if kk < m else d
        return nearest.mean(axis=1)
    for i in range(n):
        row = np.sort(d[i][finite[i]])[:k]
        out[i] = row.mean() if row.size else 0.0
    return out


def _distance_block(pop: Sequence[Any] | np.ndarray, others: Sequence[Any] | np.ndarray,
                    distance: PairDistance | None, matrix: MatrixDistance | None) -> np.ndarray:
    if matrix is not None:
        block = np.asarray(matrix(pop, others), dtype=np.float64)
        if block.shape != (len(pop), len(others)):
            raise ValueError(f"matrix distance returned shape {block.shape}, expected {(len(pop), len(others))}")
        return block
    if distance is not None:
        return np.array([[float(distance(p, o)) for o in others] for p in pop], dtype=np.float64).reshape(
            len(pop), len(others))
    return euclidean_matrix(np.asarray(pop), np.asarray(others))


def novelty_scores(population: Sequence[Any] | np.ndarray, archive: Sequence[Any] | np.ndarray = (),
                   k: int = 15, *, include_self: bool = False, distance: PairDistance | None = None,
                   matrix: MatrixDistance | None = None) -> np.ndarray:
    """Novelty of every member of ``population`` against ``archive`` + the other members (see module doc);
    ``include_self``: the member itself is one of its neighbours, at distance 0 (the reference's
    ``Novelty::distances``), so k = 1 gives 0."""
    if distance is not None and matrix is not None:
        raise ValueError("give at most one of distance= and matrix=")
    if k < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    n = len(population)
    if n == 0:
        return np.zeros(0)
    if distance is None and matrix is None:  # fast path: one distance matrix against pop + archive
        pop = np.asarray(population, dtype=np.float64).reshape(n, -1)
        others = pop
        if len(archive):
            others = np.concatenate([pop, np.asarray(archive, dtype=np.float64).reshape(len(archive), -1)])
        d = euclidean_matrix(pop, others)
    else:
        d = _distance_block(population, population, distance, matrix)
        if len(archive):
            d = np.concatenate([d, _distance_block(population, archive, distance, matrix)], axis=1)
    return _knn_novelty(d, k, include_self)


def _self_distance(n_columns: int, k: int, include_self: bool) -> float:
    """What :func:`_knn_novelty` counts as a member's distance to itself: 0 (a neighbour at 0, or every
    neighbour summed) or inf (not a neighbour)."""
    available = n_columns if include_self else n_columns - 1
    return 0.0 if include_self or min(k, available) == available else math.inf


def _knn_novelty(d: np.ndarray, k: int, include_self: bool, self_set: bool = False) -> np.ndarray:
    """Novelty from ``d (n, n + m)``: distances to the population (first n columns) + the archive
    (changed in place: the diagonal, unless ``self_set``: it already holds :func:`_self_distance`)."""
    n = len(d)
    available = d.shape[1] if include_self else d.shape[1] - 1  # neighbours of every row
    kk = min(k, available)
    if kk == 0:
        return np.zeros(n)
    if not self_set:
        np.fill_diagonal(d[:, :n], _self_distance(d.shape[1], k, include_self))
    if kk == available:  # all of them: the row sum, its own distance counted as 0
        return d.sum(axis=1) / kk
    return np.partition(d, kk - 1, axis=1)[:, :kk].sum(axis=1) / kk


@njit(cache=True, error_model="numpy")
def _exact_matrix(sq_pop: np.ndarray, sq_arch: np.ndarray, gram_pop: np.ndarray, gram_arch: np.ndarray,
                  self_distance: float) -> np.ndarray:  # pragma: no cover - compiled
    """``sqrt(|a|^2 + |b|^2 - 2 a.b)`` for the population against itself then the archive, every term an
    exact integer (so any order gives the same bits), ``self_distance`` on the diagonal."""
    n, m = sq_pop.size, sq_arch.size
    out = np.empty((n, n + m))
    for i in range(n):
        for j in range(n):
            out[i, j] = self_distance if i == j else math.sqrt(sq_pop[j] + sq_pop[i] - 2.0 * gram_pop[i, j])
        for j in range(m):
            out[i, n + j] = math.sqrt(sq_arch[j] + sq_pop[i] - 2.0 * gram_arch[i, j])
    return out


class NoveltyArchive:
    """An archive of items (descriptors, body-plans...) scoring populations by k-NN novelty.

    ``threshold``: novelty above which a member always joins (``None``: never by threshold);
    ``probability``: chance that any other member joins; ``include_self``: see :func:`novelty_scores`. Euclidean items are kept in one growing
    float array (``items`` is a ``(m, d)`` view); other metrics keep a list of the items.
    """

    def __init__(self, k: int = 15, *, distance: PairDistance | None = None,
                 matrix: MatrixDistance | None = None, threshold: float | None = 0.9,
                 probability: float = 0.4, include_self: bool = False) -> None:
        if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or k < 1:
            raise ValueError(f"k must be an integer >= 1, got {k!r}")
        if distance is not None and matrix is not None:
            raise ValueError("give at most one of distance= and matrix=")
        if not 0.0 <= probability <= 1.0:
            raise ValueError(f"probability must be in [0, 1], got {probability}")
        self.k = int(k)
        self.distance = distance
        self.matrix = matrix
        self.threshold = threshold
        self.probability = float(probability)
        self.include_self = bool(include_self)
        self._euclid = distance is None and matrix is None
        self._buf: np.ndarray | None = None
        self._sq = np.zeros(0)  # Euclidean: squared norm of every archived row
        self._integral = True  # Euclidean: every archived value a small integer (exact distances)
        self._bits: np.ndarray | None = None  # Euclidean, every archived value 0 or 1: the rows as bits
        self._binary = True
        self._list: list[Any] = []
        self._size = 0

    def __len__(self) -> int:
        return self._size

    @property
    def items(self) -> np.ndarray | list[Any]:
        """The archived items, oldest first (Euclidean: a read-only ``(m, d)`` view)."""
        if self._euclid:
            if self._buf is None:
                return np.zeros((0, 0))
            view = self._buf[: self._size]
            view.flags.writeable = False
            return view
        return list(self._list)

    def add(self, item: Any) -> None:
        """Append one item unconditionally."""
        if not self._euclid:
            self._list.append(item)
            self._size += 1
            return
        row = np.asarray(item, dtype=np.float64).ravel()
        self.add_rows(row[None, :])

    def add_rows(self, rows: np.ndarray) -> None:
        """Append the rows of a ``(k, d)`` array, in order (Euclidean archives): ``add`` for each row."""
        rows = np.asarray(rows, dtype=np.float64)
        if len(rows) == 0:
            return
        rows = rows.reshape(len(rows), -1)
        if not self._euclid:
            for row in rows:
                self.add(row)
            return
        self._append(rows, np.einsum("ij,ij->i", rows, rows), _small_integers(rows))

    def _append(self, rows: np.ndarray, sq: np.ndarray, integral: bool, bits: np.ndarray | None = None) -> None:
        """Append float rows ``(k, d)`` (Euclidean) with their squared norms and whether all are small integers
        (``bits``: the rows already packed, every value 0 or 1)."""
        if self._buf is None:
            self._buf = np.empty((16, rows.shape[1]))
        elif rows.shape[1] != self._buf.shape[1]:
            raise ValueError(f"descriptor of size {rows.shape[1]} does not match the archive's {self._buf.shape[1]}")
        need = self._size + len(rows)
        if need > len(self._buf):
            grown = np.empty((max(2 * len(self._buf), need), rows.shape[1]))
            grown[: self._size] = self._buf[: self._size]
            self._buf = grown
        self._buf[self._size: need] = rows
        if len(self._sq) < len(self._buf):
            self._sq = np.concatenate([self._sq, np.empty(len(self._buf) - len(self._sq))])
        self._sq[self._size: need] = sq
        self._integral = self._integral and integral
        self._pack(rows, bits)
        self._size = need

    def _pack(self, rows: np.ndarray, bits: np.ndarray | None = None) -> None:
        """Keep the bits of ``rows`` (appended at ``self._size``; ``bits``: already packed) while every
        archived value is 0 or 1."""
        if not self._binary:
            return
        need = self._size + len(rows)
        if self._bits is None or len(self._bits) < need:
            grown = np.empty((len(self._buf), words_for(rows.shape[1])), dtype=np.uint64)
            if self._bits is not None:
                grown[: self._size] = self._bits[: self._size]
            self._bits = grown
        if bits is not None:
            self._bits[self._size: need] = bits
        elif not pack_rows(rows, self._bits[self._size: need]):
            self._binary, self._bits = False, None

    def _exact_distances(self, pop: np.ndarray, sq_pop: np.ndarray, self_distance: float) -> np.ndarray:
        """:func:`euclidean_matrix` of ``pop`` (squared norms ``sq_pop``) against ``pop`` + the archive, from
        the archive's cached squared norms (every value a small integer: exact, equal to ``cdist``), with
        ``self_distance`` on the diagonal (both binary: from their bits, :mod:`~asyncevo.learning.novelty_bits`)."""
        if self._binary and self._bits is not None:
            bits = np.empty((len(pop), self._bits.shape[1]), dtype=np.uint64)
            if pack_rows(pop, bits):
                return binary_matrix(bits, self._bits[: self._size], sq_pop, self._sq[: self._size], self_distance)
        return _exact_matrix(sq_pop, self._sq[: self._size], pop @ pop.T, pop @ self._buf[: self._size].T,
                             self_distance)

    def _exact_novelty(self, pop: np.ndarray, sq_pop: np.ndarray, k: int, include_self: bool) -> np.ndarray:
        """:func:`_knn_novelty` of the exact distance matrix (see :meth:`_exact_population`)."""
        self_distance = _self_distance(len(pop) + self._size, k, include_self)
        return _knn_novelty(self._exact_distances(pop, sq_pop, self_distance), k, include_self, self_set=True)

    def _exact_population(self, population: Sequence[Any] | np.ndarray, k: int) -> np.ndarray | None:
        """``population`` as a float ``(n, d)`` array when its distances to the archive are exact integers
        (a non-empty archive and a population of small integers), else None."""
        if not (self._euclid and self._size and len(population)):
            return None
        width = np.asarray(population[0]).size
        if width != self._buf.shape[1]:
            raise ValueError(f"descriptor of size {width} does not match the archive's {self._buf.shape[1]}")
        pop = np.asarray(population, dtype=np.float64).reshape(len(population), -1)
        return pop if self._integral and k >= 1 and _small_integers(pop) else None

    def scores(self, population: Sequence[Any] | np.ndarray, k: int | None = None,
               include_self: bool | None = None) -> np.ndarray:
        """Novelty of each member against the archive + the rest of ``population`` (archive unchanged);
        ``k`` and ``include_self`` (as in :func:`novelty_scores`) override the archive's own."""
        k = self.k if k is None else k
        include_self = self.include_self if include_self is None else include_self
        pop = self._exact_population(population, k)
        if pop is not None:
            return self._exact_novelty(pop, np.einsum("ij,ij->i", pop, pop), k, include_self)
        archive: Any = self._buf[: self._size] if self._euclid and self._buf is not None else (
            [] if self._euclid else self._list)
        return novelty_scores(population, archive, k, include_self=include_self, distance=self.distance,
                              matrix=self.matrix)

    def update(self, population: Sequence[Any] | np.ndarray, scores: np.ndarray,
               rng: np.random.Generator) -> list[int]:
        """Apply the add rule to each member in order; returns the indices that joined."""
        if len(scores) != len(population):
            raise ValueError(f"{len(scores)} scores for {len(population)} members")
        added = self._joining(scores, rng)
        if self._euclid and added and isinstance(population, np.ndarray):
            self.add_rows(population[added])
        else:
            for i in added:
                self.add(population[i])
        return added

    def _joining(self, scores: np.ndarray, rng: np.random.Generator) -> list[int]:
        """The add rule: indices of the members that join (draws from ``rng``, see the class doc)."""
        values = np.asarray(scores, dtype=np.float64).tolist()
        join = [v > self.threshold for v in values] if self.threshold is not None else [False] * len(values)
        if self.probability > 0.0:
            rest = [i for i, j in enumerate(join) if not j]  # one draw each, in member order
            for i, u in zip(rest, rng.random(len(rest)).tolist()):
                join[i] = u < self.probability
        return [i for i, j in enumerate(join) if j]

    def score_and_update(self, population: Sequence[Any] | np.ndarray, rng: np.random.Generator,
                         k: int | None = None, include_self: bool | None = None) -> np.ndarray:
        """:meth:`scores` then :meth:`update` (novelty is computed before any member joins); on the exact
        path, the population's conversion, integer check and squared norms serve both."""
        k = self.k if k is None else k
        include_self = self.include_self if include_self is None else include_self
        if self._binary and self._bits is not None:
            s = self._binary_score_and_update(population, rng, k, include_self)
            if s is not None:
                return s
        pop = self._exact_population(population, k)
        if pop is None:
            s = self.scores(population, k, include_self)
            self.update(population, s, rng)
            return s
        sq_pop = np.einsum("ij,ij->i", pop, pop)
        s = self._exact_novelty(pop, sq_pop, k, include_self)
        added = self._joining(s, rng)
        if added:
            self._append(pop[added], sq_pop[added], True)
        return s

    def _binary_score_and_update(self, population: Any, rng: np.random.Generator, k: int,
                                 include_self: bool) -> np.ndarray | None:
        """:meth:`score_and_update` of a float ``(n, d)`` population of 0/1 values against a non-empty
        archive of 0/1 rows, the population packed once (its bits and numbers of ones serve the distances
        and the archive): the exact path's numbers; None (nothing done) for any other population."""
        if not (isinstance(population, np.ndarray) and population.dtype == np.float64 and population.ndim == 2
                and len(population) and population.shape[1] == self._buf.shape[1] and self._size and k >= 1):
            return None
        bits = np.empty((len(population), self._bits.shape[1]), dtype=np.uint64)
        ones = np.empty(len(population))
        if not pack_counted(population, bits, ones):
            return None
        self_distance = _self_distance(len(population) + self._size, k, include_self)
        d = binary_matrix(bits, self._bits[: self._size], ones, self._sq[: self._size], self_distance)
        s = _knn_novelty(d, k, include_self, self_set=True)
        added = self._joining(s, rng)
        if added:
            self._append(population[added], ones[added], True, bits[added])
        return s
