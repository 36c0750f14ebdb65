"""cma_covariance: pycma's covariance update with pycma's numbers."""

from __future__ import annotations

import copy

import numpy as np

from asyncevo.learning.cma_adapter import cma, pycma_instance
from asyncevo.learning.cma_covariance import _weighted_rows, covariance_step, covariance_update, decay_factor


def _run(es, iters: int) -> None:
    for _ in range(iters):
        x = es.fast_ask()
        es.fast_tell(x, [float(v) for v in np.argsort(np.argsort(np.sum((x - 0.3) ** 2, axis=1)))])


def test_covariance_update_equals_pycmas() -> None:
    rng = np.random.default_rng(0)
    es = pycma_instance(np.zeros(30), 1.0, 10, rng, 0.0)
    _run(es, 5)
    a, b = copy.deepcopy(es.sm), copy.deepcopy(es.sm)
    assert type(b) is cma.sampler.GaussFullSampler
    vectors = rng.standard_normal((11, 30))
    weights = [0.01, 0.3, 0.2, 0.1, 0.0, -0.05, -0.1, -0.2, -0.3, -0.4, -0.5]
    covariance_update(a, vectors.copy(), weights, [i for i, w in enumerate(weights) if w < 0])
    b.update(list(vectors.copy()), weights)
    assert np.array_equal(a.C, b.C) and a.count_tell == b.count_tell


def test_weighted_rows_are_numpys_weighted_transpose_in_values_and_layout() -> None:
    rng = np.random.default_rng(7)
    vectors, w = rng.standard_normal((11, 30)), rng.standard_normal(11)
    out = np.empty_like(vectors)
    _weighted_rows(w, vectors, out)
    expected = w * vectors.T
    assert out.T.tobytes(order="A") == expected.tobytes(order="A") and out.T.strides == expected.strides
    assert np.dot(out.T, vectors).tobytes() == np.dot(expected, vectors).tobytes()


def test_the_update_with_an_identity_b_equals_pycmas() -> None:
    es = pycma_instance(np.zeros(40), 1.0, 10, np.random.default_rng(1), 0.0)
    a, b = copy.deepcopy(es.sm), copy.deepcopy(es.sm)
    assert np.array_equal(a.B, np.eye(40))  # a fresh sampler, before any eigendecomposition
    vectors = np.random.default_rng(2).standard_normal((11, 40))
    vectors[3, :5] = -0.0
    weights = [0.01, 0.3, 0.2, 0.1, 0.0, -0.05, -0.1, -0.2, -0.3, -0.4, -0.5]
    negative = [i for i, w in enumerate(weights) if w < 0]
    covariance_step(a, vectors.copy(), np.array(weights), decay_factor(weights), negative, unit_b=True)
    b.update(list(vectors.copy()), weights)
    assert a.C.tobytes() == b.C.tobytes() and a.count_tell == b.count_tell
