import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from asyncevo.control import ElmanBatch, ElmanShape, activation, n_params, unpack, unpack_batch


def test_activation_is_the_reference_sigmoid():
    x = np.linspace(-6, 6, 101)
    assert np.allclose(activation(x), 2.0 / (1.0 + np.exp(-x)) - 1.0)


@pytest.mark.parametrize("n_in,n_out,expected", [(0, 1, 6 + 36 + 6 + 1 + 18), (4, 4, 112), (2, 3, 18 + 36 + 18 + 3 + 18)])
def test_n_params_counts_every_connection(n_in, n_out, expected):
    assert n_params(n_in, n_out) == expected
    assert ElmanShape(n_in, n_out).n_params == expected


def test_unpack_layout_and_squashing():
    n_in, n_out = 3, 2
    params = np.arange(n_params(n_in, n_out), dtype=float) / 100.0
    w = unpack(params, n_in, n_out)
    assert w.w_in.shape == (6, 3) and w.w_context.shape == (6, 6) and w.w_out.shape == (2, 6)
    assert w.b_hidden.shape == w.w_copy.shape == w.w_self.shape == w.b_context.shape == (6,)
    assert w.w_in[0, 0] == pytest.approx(np.tanh(0.0)) and w.w_in[0, 1] == pytest.approx(np.tanh(0.01))
    assert w.b_context[-1] == pytest.approx(np.tanh(params[-1]))
    assert w.shape == ElmanShape(n_in, n_out)


def test_wrong_length_is_rejected_with_a_clear_message():
    with pytest.raises(ValueError, match="has 112 parameters"):
        unpack(np.zeros(10), 4, 4)


def test_step_matches_hand_computation():
    n_in, n_out = 2, 1
    rng = np.random.default_rng(0)
    params = rng.uniform(-1, 1, n_params(n_in, n_out))
    w = unpack(params, n_in, n_out)
    net = w.instance()
    x = np.array([0.3, -0.7])
    context = np.zeros(6)
    for _ in range(3):
        hidden = activation(w.w_in @ x + w.b_hidden + w.w_context @ context)
        expected = activation(w.w_out @ hidden + w.b_out)
        context = activation(w.w_copy * hidden + w.w_self * context + w.b_context)
        assert np.allclose(net.step(x), expected)
    assert np.allclose(net.context, context)
    net.reset()
    assert not net.context.any()


@settings(deadline=None, max_examples=25)
@given(st.integers(0, 8), st.integers(1, 12), st.integers(1, 16), st.integers(0, 2**32 - 1))
def test_batched_step_equals_single_steps(n_in, n_out, batch, seed):
    rng = np.random.default_rng(seed)
    params = rng.uniform(-1, 1, (batch, n_params(n_in, n_out)))
    nets = [unpack(p, n_in, n_out).instance() for p in params]
    many = ElmanBatch(unpack_batch(params, n_in, n_out))
    for _ in range(4):
        x = rng.uniform(0, 1.2, (batch, n_in))
        out = many.step(x)
        assert out.shape == (batch, n_out)
        assert np.all(np.abs(out) < 1.0)
        assert np.allclose(out, np.stack([n.step(xi) for n, xi in zip(nets, x)]))
