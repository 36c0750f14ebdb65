"""Many bodies in one numpy batch: every member padded to the same fixed shapes.

Each member of a batch has its own body model; arrays carry a leading member axis. Whatever enters a
sum (the controllers: ``MAX_ORGANS`` inputs, ``MAX_OUT`` outputs; the twist gains: ``N_SLOTS`` right-hand
sides) is padded to fixed maxima, so a member's arithmetic is the same in every batch -- a result
depends only on its request, batched or alone. Arrays used element-wise only (sensor rays, legs) are
padded to the batch's own maximum. Padded sensors read 0, padded outputs are 0 (zero weights), padded
wheels and legs have zero gain and never touch the ground.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from asyncevo.body.geometry import MAX_LEGS, MAX_ORGANS
from asyncevo.control.elman import N_CONTEXT, N_HIDDEN, ElmanBatch, ElmanWeights, unpack
from asyncevo.evaluators.kinematic_model import KinematicBody

MAX_OUT = MAX_ORGANS + MAX_LEGS  # wheels + 2 * legs <= 8 + 4 (at most 8 organs)
N_SLOTS = MAX_ORGANS + 2 * MAX_LEGS  # right-hand side slots: wheels, then (x, y) per leg
N_PATTERNS = 2 ** MAX_LEGS


@dataclass(frozen=True)
class Batch:
    """Per-member body arrays of a batch (metres; see :class:`KinematicBody` for their meaning)."""

    rect_centre: np.ndarray  # (B, 2)
    rect_half: np.ndarray  # (B, 2)
    radius: np.ndarray  # (B,)
    ray_origin: np.ndarray  # (B, S, 2)
    ray_dir: np.ndarray  # (B, S, 2)
    ray_valid: np.ndarray  # (B, S) bool
    ray_below: np.ndarray  # (O, B, S) bool
    leg_face: np.ndarray  # (B, L, 3)
    leg_n: np.ndarray
    leg_a: np.ndarray
    leg_u: np.ndarray
    leg_valid: np.ndarray  # (B, L) bool
    leg_ground: np.ndarray  # (B, L) floor height under each leg tip, body frame
    gains: np.ndarray  # (B, N_PATTERNS, 3, N_SLOTS)
    wheel_src: np.ndarray  # (B, MAX_ORGANS) controller output feeding each wheel slot (MAX_OUT: none)
    leg_src: np.ndarray  # (B, 2 * MAX_LEGS) output feeding each leg joint slot
    legged: np.ndarray  # (B,) bool

    @property
    def size(self) -> int:
        return self.radius.shape[0]

    def take(self, rows: np.ndarray) -> "Batch":
        """The batch of the members ``rows`` only."""
        fields = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out = {k: (v[:, rows] if k == "ray_below" else v[rows]) for k, v in fields.items()}
        return Batch(**out)


def _pad(rows: list[np.ndarray], shape: tuple[int, ...], fill: float = 0.0) -> np.ndarray:
    out = np.full((len(rows), *shape), fill, dtype=np.float64)
    for i, r in enumerate(rows):
        out[(i, *tuple(slice(0, n) for n in r.shape))] = r
    return out


def assemble(bodies: list[KinematicBody]) -> Batch:
    """The padded arrays for members with the given body models (one entry per member)."""
    n_obs = len(bodies[0].ray_below)
    gains = np.zeros((len(bodies), N_PATTERNS, 3, N_SLOTS))
    wheel_src = np.full((len(bodies), MAX_ORGANS), MAX_OUT, dtype=np.int64)
    leg_src = np.full((len(bodies), 2 * MAX_LEGS), MAX_OUT, dtype=np.int64)
    for b, body in enumerate(bodies):
        n_w, n_l = len(body.layout.wheels), body.n_legs
        gains[b, : 2 ** n_l, :, :n_w] = body.gains[:, :, :n_w]
        gains[b, : 2 ** n_l, :, MAX_ORGANS : MAX_ORGANS + 2 * n_l] = body.gains[:, :, n_w:]
        wheel_src[b, :n_w] = np.arange(n_w)
        leg_src[b, : 2 * n_l] = n_w + np.arange(2 * n_l)
    n_s = [b.ray_origin.shape[0] for b in bodies]
    n_l = [b.n_legs for b in bodies]
    s_max, l_max = max(max(n_s), 1), max(n_l)
    return Batch(
        rect_centre=np.array([b.rect_centre for b in bodies]),
        rect_half=np.array([b.rect_half for b in bodies]),
        radius=np.array([b.radius for b in bodies]),
        ray_origin=_pad([b.ray_origin for b in bodies], (s_max, 2)),
        ray_dir=_pad([b.ray_dir for b in bodies], (s_max, 2)),
        ray_valid=np.arange(s_max)[None] < np.array(n_s)[:, None],
        ray_below=np.array([[np.pad(b.ray_below[o], (0, s_max - len(b.ray_below[o]))) for b in bodies]
                            for o in range(n_obs)], dtype=bool).reshape(n_obs, len(bodies), s_max),
        leg_face=_pad([b.leg_face for b in bodies], (l_max, 3)),
        leg_n=_pad([b.leg_n for b in bodies], (l_max, 3)),
        leg_a=_pad([b.leg_a for b in bodies], (l_max, 3)),
        leg_u=_pad([b.leg_u for b in bodies], (l_max, 3)),
        leg_valid=np.arange(l_max)[None] < np.array(n_l)[:, None],
        leg_ground=_pad([b.leg_ground for b in bodies], (l_max,)),
        gains=gains,
        wheel_src=wheel_src,
        leg_src=leg_src[:, : 2 * l_max],
        legged=np.array(n_l) > 0,
    )


def take_controllers(net: ElmanBatch, rows: np.ndarray) -> ElmanBatch:
    """The networks (and their running context) of the members ``rows`` only."""
    w = net.weights
    sub = ElmanBatch(ElmanWeights(*(getattr(w, k)[rows] for k in w.__dataclass_fields__)))
    sub.context = net.context[rows]
    return sub


def padded_controllers(params: list[np.ndarray], bodies: list[KinematicBody]) -> ElmanBatch:
    """One :class:`ElmanBatch` of every member's network padded to ``MAX_ORGANS`` inputs and
    ``MAX_OUT`` outputs with zero weights (so padded outputs are exactly 0)."""
    ws = [unpack(p, b.layout.n_in, b.layout.n_out) for p, b in zip(params, bodies)]
    h, c = N_HIDDEN, N_CONTEXT
    return ElmanBatch(ElmanWeights(
        w_in=_pad([w.w_in for w in ws], (h, MAX_ORGANS)),
        b_hidden=np.array([w.b_hidden for w in ws]),
        w_context=np.array([w.w_context for w in ws]).reshape(-1, h, c),
        w_out=_pad([w.w_out for w in ws], (MAX_OUT, h)),
        b_out=_pad([w.b_out for w in ws], (MAX_OUT,)),
        w_copy=np.array([w.w_copy for w in ws]),
        w_self=np.array([w.w_self for w in ws]),
        b_context=np.array([w.b_context for w in ws]),
    ))
