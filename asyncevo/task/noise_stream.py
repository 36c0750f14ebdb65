"""Sensor-noise streams: where the N(0, ``SENSOR_NOISE_SD``) noise of a request's readings comes from.

``task.noise_stream`` names one (every evaluator draws the same noise for the same request):

- ``"counter"`` (the default): counter-based. The noise of sensor ``s`` at control step ``k`` is a
  pure function of ``(request seed, k, s)``: the splitmix64 generator's output number
  ``k * MAX_ORGANS + s + 1`` from the state ``mix64(seed + SALT)``, turned into a normal deviate by
  inverse-transform sampling (:data:`QUANTILES`). No generator object, no state: the compiled kernel
  draws it where a reading needs it (:mod:`asyncevo.evaluators.kinematic_jit`, bit for bit the
  values of :func:`counter_noise`), so it costs ~5 ns a reading instead of a ``SeedSequence`` and a
  ``Generator`` per request (~30 us).
- ``"seed_sequence"``: the stream before it, ``SeedTree(seed).rng("sensor_noise").normal(...)`` as an
  array ``(n_control_steps, n_sensors)``; kept so that runs made with it can be redone.

The deviate: the top ``QUANTILE_BITS`` bits of the 64-bit output pick an interval of the standard normal's
quantile function, tabulated at the probabilities ``(j + 1/2) / (2**QUANTILE_BITS + 1)``, and the next
39 bits place it linearly inside; the table is scaled so that the deviates' variance is exactly 1. The
distribution is the normal's to within that piecewise-linear quantile function, truncated at
``+-QUANTILES[-1]`` (3.99 standard deviations: a reading's noise stays within 2 cm).
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtri

from asyncevo.body.geometry import MAX_ORGANS
from asyncevo.protocols import SENSOR_NOISE_SD
from asyncevo.seeding import SeedTree

NOISE_STREAMS = ("counter", "seed_sequence")
QUANTILE_BITS = 14
SALT = 0x5E9503C0FFEE1234  # separates this stream from any other splitmix64 use of the same seed
GOLDEN = 0x9E3779B97F4A7C15  # splitmix64's increment
MIX1, MIX2 = 0xBF58476D1CE4E5B9, 0x94D049BB133111EB  # splitmix64's finaliser multipliers
FRACTION_BITS = 39
_MASK64 = (1 << 64) - 1


def _quantiles() -> np.ndarray:
    """The piecewise-linear quantile function's knots (``2**QUANTILE_BITS + 1``), scaled to variance 1."""
    n = 1 << QUANTILE_BITS
    z = ndtri((np.arange(n + 1) + 0.5) / (n + 1))
    z = (z - z[::-1]) / 2  # exactly antisymmetric: mean 0
    a, b = z[:-1], z[1:]
    var = float(np.mean((a * a + a * b + b * b) / 3))  # E[z^2] of a linear piece, averaged
    return z / np.sqrt(var)


QUANTILES = _quantiles()


def stream_state(seed: int) -> int:
    """The splitmix64 state (uint64 as a Python int) of a request's counter stream: ``mix64(seed + SALT)``
    (in Python integers, the same bits as :func:`_mix`; a few numpy calls would cost more)."""
    z = (int(seed) + SALT) & _MASK64
    z = ((z ^ (z >> 30)) * MIX1) & _MASK64
    z = ((z ^ (z >> 27)) * MIX2) & _MASK64
    return z ^ (z >> 31)


def _mix(z: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser on a uint64 array (wrapping arithmetic)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(MIX1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(MIX2)
    return z ^ (z >> np.uint64(31))


def counter_noise(seed: int, n_steps: int, n_sensors: int, sd: float = SENSOR_NOISE_SD) -> np.ndarray:
    """The ``"counter"`` stream's noise (metres) ``(n_steps, n_sensors)`` of standard deviation ``sd``
    (metres, the task's ``sensor_noise``) for one request."""
    if n_sensors > MAX_ORGANS:
        raise ValueError(f"at most {MAX_ORGANS} sensors, got {n_sensors}")
    counter = (np.arange(n_steps, dtype=np.uint64)[:, None] * np.uint64(MAX_ORGANS)
               + np.arange(n_sensors, dtype=np.uint64)[None, :] + np.uint64(1))
    with np.errstate(over="ignore"):
        h = _mix(np.uint64(stream_state(seed)) + counter * np.uint64(GOLDEN))
    j = (h >> np.uint64(64 - QUANTILE_BITS)).astype(np.int64)
    frac = ((h >> np.uint64(64 - QUANTILE_BITS - FRACTION_BITS)) & np.uint64((1 << FRACTION_BITS) - 1)).astype(np.float64)
    f = frac * (1.0 / (1 << FRACTION_BITS))
    lo = QUANTILES[j]
    return sd * (lo + f * (QUANTILES[j + 1] - lo))


def sensor_noise(seed: int, n_steps: int, n_sensors: int, stream: str, sd: float = SENSOR_NOISE_SD) -> np.ndarray:
    """Noise (metres) ``(n_steps, n_sensors)`` of standard deviation ``sd`` (metres) for one request
    from the named stream."""
    if stream == "counter":
        return counter_noise(seed, n_steps, n_sensors, sd)
    if stream == "seed_sequence":
        return SeedTree(seed).rng("sensor_noise").normal(0.0, sd, size=(n_steps, n_sensors))
    raise ValueError(f"unknown noise stream {stream!r}: known are {', '.join(NOISE_STREAMS)}")
