"""The reference's controller inputs (``learning.inputs = "reference"``) as dead search dimensions.

``M_NIPES::init_new_learner`` (experiments/mnipes_v2/M_NIPES.cpp@4ef0f145) gives the Elman network
``2 S + 1`` inputs for S sensors: the S time-of-flight readings, then one passive-IR reading per sensor
(``sim::readPassivIRSensors``: 1 only when the scene's ``IRBeacon_0`` is in unoccluded view), then one
camera input (``sim::readCamera``: 1 only when ArUco markers are in view). The paper's arena holds no
beacon and no marker, so those S + 1 inputs read 0 for the whole run: their input->hidden weights never
change an output, but they are dimensions of the learner's search (6 (S + 1) more parameters, which
changes CMA-ES's learning rates and what a step of sigma means).

:class:`DeadInputs` models exactly that: its learner searches ``n_params(2 S + 1, n_out)`` parameters;
every candidate handed out, and the best controller, carry only the ``n_params(S, n_out)`` live ones
(a network fed zeros on the dead inputs gives the same outputs as one without them), so evaluators,
records and the controller archive see the usual ToF-only controllers. A start point from the archive
gets zeros on the dead weights (the reference's archive keeps their values; they never act).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from asyncevo.control.elman import N_HIDDEN, n_params

INPUT_RULES = ("tof", "reference")


def reference_inputs(n_sensors: int) -> int:
    """Inputs of the reference's network for ``n_sensors`` sensors: ToF + passive IR per sensor + camera."""
    return 2 * n_sensors + 1


def live_params(params: np.ndarray, n_in: int, n_total: int, n_out: int) -> np.ndarray:
    """The ``n_params(n_in, n_out)`` parameters of a vector laid out for ``n_total`` inputs whose inputs
    ``n_in..n_total-1`` read 0: their input->hidden weights dropped (``control.elman.unpack``'s layout)."""
    p = np.asarray(params, dtype=np.float64)
    if p.shape != (n_params(n_total, n_out),):
        raise ValueError(f"expected {n_params(n_total, n_out)} parameters, got shape {p.shape}")
    block = N_HIDDEN * n_total
    w_in = p[:block].reshape(N_HIDDEN, n_total)[:, :n_in]
    return np.concatenate([w_in.ravel(), p[block:]])


def full_params(live: np.ndarray, n_in: int, n_total: int, n_out: int) -> np.ndarray:
    """The inverse of :func:`live_params` with zeros on the dead inputs' weights."""
    p = np.asarray(live, dtype=np.float64)
    if p.shape != (n_params(n_in, n_out),):
        raise ValueError(f"expected {n_params(n_in, n_out)} parameters, got shape {p.shape}")
    w_in = np.zeros((N_HIDDEN, n_total))
    w_in[:, :n_in] = p[: N_HIDDEN * n_in].reshape(N_HIDDEN, n_in)
    return np.concatenate([w_in.ravel(), p[N_HIDDEN * n_in :]])


class DeadInputs:
    """A learner over ``n_total`` inputs handing out controllers of the ``n_in`` live ones (module doc).
    Everything but ``ask`` and ``best_params`` is the inner learner's."""

    def __init__(self, inner: Any, n_in: int, n_total: int, n_out: int) -> None:
        self.inner, self.n_in, self.n_total, self.n_out = inner, n_in, n_total, n_out

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def _live(self, params: np.ndarray) -> np.ndarray:
        out = live_params(params, self.n_in, self.n_total, self.n_out)
        out.flags.writeable = False
        return out

    def ask(self) -> list[Any]:
        return [replace(c, params=self._live(c.params)) for c in self.inner.ask()]

    def tell(self, candidate_id: int, result: Any) -> Any:
        return self.inner.tell(candidate_id, result)

    @property
    def done(self) -> bool:
        return self.inner.done

    @property
    def best_params(self) -> np.ndarray | None:
        best = self.inner.best_params
        return None if best is None else self._live(best)
