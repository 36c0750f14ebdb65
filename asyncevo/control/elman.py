"""The Elman network of the reference: 6 hidden, 6 context neurons, with bias.

Connections (all learned): input+bias -> hidden, hidden -> output, hidden -> context (1:1),
context self-loop (1:1), context -> hidden, bias -> context, bias -> output.
Activation: ``2 / (1 + exp(-x)) - 1`` (a sigmoid stretched to (-1, 1)).

A controller is described by a flat parameter vector (what NIP-ES learns, bounded in [-1, 1]); the
vector passes through ``tanh`` so that every weight and bias lies in (-1, 1). The layout of the vector
is fixed and documented in :func:`unpack`. ``ElmanWeights`` is the stateless description;
``ElmanState`` is one running instance (its context); ``ElmanBatch`` steps many controllers of the same
shape at once with array operations and no loop over controllers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_HIDDEN = 6
N_CONTEXT = 6  # one context neuron per hidden neuron (1:1 copy connections)


def activation(x: np.ndarray) -> np.ndarray:
    """``2 / (1 + e^-x) - 1``, the reference's activation, in (-1, 1); equal to ``tanh(x / 2)``."""
    return np.tanh(0.5 * np.asarray(x, dtype=np.float64))


@dataclass(frozen=True)
class ElmanShape:
    """The size of an Elman network: inputs (one per proximity sensor) and outputs (wheels, leg joints)."""

    n_in: int
    n_out: int

    def __post_init__(self) -> None:
        if self.n_in < 0 or self.n_out < 0:
            raise ValueError(f"an Elman network needs n_in, n_out >= 0, got {self.n_in}, {self.n_out}")

    @property
    def n_params(self) -> int:
        return n_params(self.n_in, self.n_out)


def n_params(n_in: int, n_out: int) -> int:
    """Number of learned parameters of an Elman network with ``n_in`` inputs and ``n_out`` outputs.

    ``(n_in + 1) * H`` input+bias->hidden, ``C * H`` context->hidden, ``H * n_out`` hidden->output,
    ``n_out`` bias->output, ``H`` hidden->context, ``C`` context self-loops, ``C`` bias->context.
    """
    if n_in < 0 or n_out < 0:
        raise ValueError(f"n_in and n_out must be >= 0, got {n_in}, {n_out}")
    h, c = N_HIDDEN, N_CONTEXT
    return (n_in + 1) * h + c * h + h * n_out + n_out + h + c + c


@dataclass(frozen=True)
class ElmanWeights:
    """Weights of one network (or of a batch: every array then has a leading batch axis).

    Shapes for one network: ``w_in (H, n_in)``, ``b_hidden (H,)``, ``w_context (H, C)``,
    ``w_out (n_out, H)``, ``b_out (n_out,)``, ``w_copy (C,)`` hidden->context, ``w_self (C,)``,
    ``b_context (C,)``.
    """

    w_in: np.ndarray
    b_hidden: np.ndarray
    w_context: np.ndarray
    w_out: np.ndarray
    b_out: np.ndarray
    w_copy: np.ndarray
    w_self: np.ndarray
    b_context: np.ndarray

    @property
    def shape(self) -> ElmanShape:
        return ElmanShape(self.w_in.shape[-1], self.w_out.shape[-2])

    def instance(self) -> "ElmanState":
        """A fresh running network (context all zero)."""
        return ElmanState(self)


def _split(params: np.ndarray, n_in: int, n_out: int) -> ElmanWeights:
    """Cut ``params[..., P]`` into the weight arrays (after tanh squashing)."""
    h, c = N_HIDDEN, N_CONTEXT
    expected = n_params(n_in, n_out)
    if params.shape[-1] != expected:
        raise ValueError(
            f"an Elman network with {n_in} inputs and {n_out} outputs has {expected} parameters, "
            f"got a vector of {params.shape[-1]}"
        )
    w = np.tanh(params.astype(np.float64, copy=False))
    lead = w.shape[:-1]
    parts, start = [], 0
    for size in (h * n_in, h, h * c, n_out * h, n_out, c, c, c):  # plain slices: np.split costs ~10 us
        parts.append(w[..., start : start + size])
        start += size
    return ElmanWeights(
        w_in=parts[0].reshape(*lead, h, n_in),
        b_hidden=parts[1],
        w_context=parts[2].reshape(*lead, h, c),
        w_out=parts[3].reshape(*lead, n_out, h),
        b_out=parts[4],
        w_copy=parts[5],
        w_self=parts[6],
        b_context=parts[7],
    )


def unpack(params: np.ndarray, n_in: int, n_out: int) -> ElmanWeights:
    """Weights of one network from its flat parameter vector (length :func:`n_params`).

    Layout, in order: input->hidden (row-major ``H x n_in``), bias->hidden ``H``, context->hidden
    (``H x C``), hidden->output (``n_out x H``), bias->output ``n_out``, hidden->context ``C``,
    context self-loop ``C``, bias->context ``C``. Every entry is ``tanh(param)``.
    """
    vec = np.asarray(params, dtype=np.float64)
    if vec.ndim != 1:
        raise ValueError(f"unpack() takes one parameter vector, got shape {vec.shape}")
    return _split(vec, n_in, n_out)


def unpack_batch(params: np.ndarray, n_in: int, n_out: int) -> ElmanWeights:
    """Weights of ``B`` networks from a ``(B, n_params)`` matrix (leading batch axis on every array)."""
    mat = np.asarray(params, dtype=np.float64)
    if mat.ndim != 2:
        raise ValueError(f"unpack_batch() takes a (B, n_params) matrix, got shape {mat.shape}")
    return _split(mat, n_in, n_out)


class ElmanState:
    """One running Elman network: holds its context vector and steps it."""

    def __init__(self, weights: ElmanWeights) -> None:
        if weights.w_in.ndim != 2:
            raise ValueError("ElmanState runs one network; use ElmanBatch for a batch")
        self.weights = weights
        self.context = np.zeros(N_CONTEXT)

    def reset(self) -> None:
        self.context = np.zeros(N_CONTEXT)

    def step(self, inputs: np.ndarray) -> np.ndarray:
        """Outputs in (-1, 1) for ``inputs`` (shape ``(n_in,)``, metres for proximity sensors)."""
        wt = self.weights
        x = np.asarray(inputs, dtype=np.float64)
        hidden = activation(wt.w_in @ x + wt.b_hidden + wt.w_context @ self.context)
        out = activation(wt.w_out @ hidden + wt.b_out)
        self.context = activation(wt.w_copy * hidden + wt.w_self * self.context + wt.b_context)
        return out


class ElmanBatch:
    """``B`` Elman networks of one shape stepped together (einsum over the batch, no Python loop)."""

    def __init__(self, weights: ElmanWeights) -> None:
        if weights.w_in.ndim != 3:
            raise ValueError("ElmanBatch needs batched weights (see unpack_batch)")
        self.weights = weights
        self.size = weights.w_in.shape[0]
        self.context = np.zeros((self.size, N_CONTEXT))

    @classmethod
    def from_params(cls, params: np.ndarray, n_in: int, n_out: int) -> "ElmanBatch":
        return cls(unpack_batch(params, n_in, n_out))

    def reset(self) -> None:
        self.context = np.zeros((self.size, N_CONTEXT))

    def step(self, inputs: np.ndarray) -> np.ndarray:
        """Outputs ``(B, n_out)`` for inputs ``(B, n_in)``."""
        wt = self.weights
        x = np.asarray(inputs, dtype=np.float64)
        pre = (
            np.einsum("bhi,bi->bh", wt.w_in, x)
            + wt.b_hidden
            + np.einsum("bhc,bc->bh", wt.w_context, self.context)
        )
        hidden = activation(pre)
        out = activation(np.einsum("boh,bh->bo", wt.w_out, hidden) + wt.b_out)
        self.context = activation(wt.w_copy * hidden + wt.w_self * self.context + wt.b_context)
        return out
