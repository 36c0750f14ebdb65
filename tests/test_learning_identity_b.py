"""identity_b: products with an identity B are numpy's BLAS products, bit for bit."""

from __future__ import annotations

import numpy as np

from asyncevo.learning.identity_b import is_identity, unit_rows, unit_sample, unit_whitened


def test_products_with_an_identity_b_are_numpys_blas_products_bit_for_bit() -> None:
    rng = np.random.default_rng(11)
    for trial in range(60):
        n, lam = int(rng.integers(2, 130)), int(rng.integers(2, 45))
        b, d = np.eye(n), rng.uniform(0.2, 3.0, n)
        z = rng.standard_normal((lam, n))
        z[0, 0], z[1, 1] = -0.0, 0.0  # signed zeros: BLAS's sum makes them +0.0
        if trial % 4 == 0:
            z[1] = -0.0
        mean, sigma = rng.uniform(-1, 1, n), float(rng.uniform(0.1, 2.0))
        ary, pop = np.empty((n, lam)).T, np.empty((lam, n))
        assert unit_sample(d, z, mean, sigma, ary, pop)
        expected = np.dot(b, (d * z).T).T
        assert ary.tobytes(order="A") == expected.tobytes(order="A") and ary.strides == expected.strides
        assert pop.tobytes() == (mean + sigma * expected).tobytes()
        x, factor, out = z[1].copy(), float(rng.uniform(0.1, 5.0)), np.empty(n)
        assert unit_whitened(x, d, factor, out)
        w = np.dot(b, np.dot(b.T, x) / d)
        w *= factor
        assert out.tobytes() == w.tobytes()
        rows, y = np.array([1, 0, lam - 1], dtype=np.int64), np.empty((3, n))
        assert unit_rows(z, rows, y)
        assert y.tobytes() == np.array([np.dot(b.T, z[i]) for i in rows]).tobytes()


def test_identity_shortcuts_refuse_non_finite_values_and_non_identity_matrices() -> None:
    n = 5
    d, mean = np.ones(n), np.zeros(n)
    z = np.ones((3, n))
    z[2, 3] = np.inf
    assert not unit_sample(d, z, mean, 1.0, np.empty((n, 3)).T, np.empty((3, n)))
    assert not unit_sample(np.full(n, 1e300), np.full((3, n), 1e10), mean, 1.0, np.empty((n, 3)).T, np.empty((3, n)))
    assert not unit_whitened(np.array([1.0, np.nan, 0, 0, 0]), d, 1.0, np.empty(n))
    assert not unit_whitened(np.ones(n), np.full(n, 1e-320), 1.0, np.empty(n))  # an infinite quotient
    assert not unit_rows(z, np.array([2], dtype=np.int64), np.empty((1, n)))
    eye = np.eye(n)
    assert is_identity(eye) and is_identity(-0.0 * (1 - eye) + eye)
    for i, j, v in ((0, 1, 1e-300), (2, 2, np.nextafter(1.0, 2.0)), (4, 0, np.nan)):
        m = eye.copy()
        m[i, j] = v
        assert not is_identity(m)
