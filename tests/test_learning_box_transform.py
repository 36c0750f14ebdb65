"""The box transform: pycma's LinQuad transform, bit for bit, compiled."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from asyncevo.learning import BoxTransform

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import cma


@settings(deadline=None, max_examples=60)
@given(x=arrays(np.float64, st.integers(1, 30), elements=st.floats(-50, 50, allow_nan=False)),
       bounds=st.sampled_from([(-1.0, 1.0), (-3.0, 2.0), (0.0, 0.5), (-20.0, 30.0)]))
def test_box_transform_equals_pycma_linquad_transform(x, bounds) -> None:
    ours = BoxTransform(*bounds)
    theirs = cma.transformations.BoxConstraintsLinQuadTransformation([list(bounds)])
    y = ours(x)
    np.testing.assert_array_equal(y, np.asarray(theirs(x.copy()), dtype=np.float64))
    assert np.all((y >= bounds[0]) & (y <= bounds[1]))
    np.testing.assert_allclose(ours(ours.inverse(y)), y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours.inverse(y), np.asarray(theirs.inverse(list(y))), rtol=0, atol=1e-12)


def test_box_transform_is_identity_inside_and_validates() -> None:
    t = BoxTransform(-1.0, 1.0)
    inner = np.linspace(-0.95, 0.95, 41)
    np.testing.assert_array_equal(t(inner), inner)
    np.testing.assert_array_equal(t.inverse(inner), inner)
    assert t(np.array([1.05]))[0] == 1.0 and t(np.array([-1.05]))[0] == -1.0
    with pytest.raises(ValueError):
        t.inverse(np.array([1.01]))
    with pytest.raises(ValueError):
        BoxTransform(1.0, 1.0)



@pytest.mark.parametrize("bounds", [(-1.0, 1.0), (-3.0, 2.0), (0.0, 0.5), (-20.0, 30.0), (-1e-3, 2e-3), (5.0, 7.0)])
def test_box_transform_equals_pycma_on_many_values_near_and_far(bounds) -> None:
    ours = BoxTransform(*bounds)
    theirs = cma.transformations.BoxConstraintsLinQuadTransformation([list(bounds)])
    rng = np.random.default_rng(7)
    width = bounds[1] - bounds[0]
    # the kinks (margins, mirror points, period ends) and their neighbouring floats
    kinks = np.array([bounds[0], bounds[1], bounds[0] + ours.al, bounds[1] - ours.au, bounds[0] - ours.al,
                      bounds[1] + ours.au, bounds[0] - 2 * ours.al - width / 2, bounds[1] + 2 * ours.au + width / 2])
    x = np.concatenate([rng.normal(bounds[0], 2 * width, 4000), rng.normal(0.0, 1e6, 1000),
                        rng.uniform(-1e3, 1e3, 1000) * width, kinks, np.nextafter(kinks, -np.inf),
                        np.nextafter(kinks, np.inf)])
    np.testing.assert_array_equal(ours(x), np.asarray(theirs(x.copy()), dtype=np.float64))
    grid = x[:600].reshape(20, 30)  # any shape, a new array, the input untouched
    before = grid.copy()
    out = ours(grid)
    assert out.shape == grid.shape and out is not grid and np.array_equal(grid, before)
    np.testing.assert_array_equal(out.ravel(), ours(grid.ravel()))
    np.testing.assert_array_equal(ours(np.asfortranarray(grid)), out)
