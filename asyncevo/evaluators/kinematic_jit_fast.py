"""The ``"fast"`` arithmetic of the kinematic kernel (``[task.kinematic] arithmetic = "fast"``): cheap,
accurate float64 approximations of the functions the model needs, in place of numpy's bits
(:mod:`asyncevo.evaluators.kinematic_jit_math`, the ``"numpy"`` arithmetic).

- :func:`tanh`: ``(1 - t) / (1 + t)`` with ``t = 2**(-2|x|/ln 2)`` from a degree-7 polynomial of the
  fraction and an exponent set by bits (numpy's replica: a 16-interval table of degree-16 polynomials);
- :func:`sincos_leg`: sin and cos of a joint angle (``|x| <= pi/2``; the commands are within
  ``LEG_MAX_ANGLE``) by two degree-11/10 polynomials, no range reduction, no float32 conversions;
- :func:`sincos`/:func:`sin`: any angle of a pose or an oscillator phase (``|x| <= 2**20``), reduced by
  the nearest multiple of pi (two-part pi, so the reduction is exact to ~1e-16 there), then the
  polynomials above.

Every function is IEEE ``+ - * /``, fused multiply-adds (one rounding each: LLVM's ``fma``, correctly
rounded on every machine) and bit operations: no libm, no lookup table, compiled without fast-math.
So the results are the same on every IEEE-754 machine and never depend on a batch. Each function's
largest error (absolute, over its whole input range) is in its docstring and checked by
tests/test_kinematic_jit_fast.py; the coefficients are weighted least-squares (near-minimax) fits with the constant term
held at 1, so ``tanh(0) = sin(0) = 0`` and ``cos(0) = 1`` exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asyncevo.evaluators.kinematic_jit_math import fma64 as _fma64
from asyncevo.evaluators.kinematic_jit_math import bits as _bits
from asyncevo.evaluators.kinematic_jit_math import from_bits as _from_bits

_H = float.fromhex
# sin(x) / x and cos(x) on |x| <= pi/2, in z = x * x (constant term first)
_S0, _S1, _S2 = 1.0, _H("-0x1.55555540a0d68p-3"), _H("0x1.11110af7cdd71p-7")
_S3, _S4, _S5 = _H("-0x1.a017810cf7590p-13"), _H("0x1.7166f37e00800p-19"), _H("-0x1.99add42b40000p-26")
_K0, _K1, _K2 = 1.0, _H("-0x1.ffffffb289d9fp-2"), _H("0x1.555547658cfdap-5")
_K3, _K4, _K5 = _H("-0x1.6c137f0d623e0p-10"), _H("0x1.9f6f6cb95ec00p-16"), _H("-0x1.17ff68af40000p-22")
# 2**f on |f| <= 1/2 (constant term first)
_E0, _E1, _E2 = 1.0, _H("0x1.62e42ff0e194cp-1"), _H("0x1.ebfbe07787c53p-3")
_E3, _E4, _E5 = _H("0x1.c6b08ac067a98p-5"), _H("0x1.3b29f39cc2e7cp-7"), _H("0x1.5d8a8601ea810p-10")
_E6, _E7 = _H("0x1.445c847034c60p-13"), _H("0x1.fde5fb78a5200p-17")
_RINT = 1.5 * 2.0 ** 52  # (y + _RINT) - _RINT rounds y to an integer (|y| < 2**51), ties to even
# ... and the bits of y + _RINT are _RINT's plus that integer: read it there, not by a float-to-int conversion
# (AVX2 has none for int64 lanes, so the conversion kept the lane kernel's tanh and sincos scalar)
_RINT_BITS = int(np.float64(_RINT).view(np.int64))
_ONE_BITS = int(np.float64(1.0).view(np.int64))  # 1.0's bits; with bit 63 set, -1.0's
_PI_HI = _H("0x1.921fb54400000p+1")  # pi's leading 33 bits: q * _PI_HI is exact for |q| < 2**20
_PI_LO = _H("0x1.0b4611a626331p-33")  # pi - _PI_HI
_INV_PI = 1.0 / np.pi
_M2_LOG2E = -2.0 / np.log(2.0)  # -2 log2(e)
TANH_SATURATES = 20.0  # |x| above which tanh(x) is +-1 in float64 (1 - tanh(20) < 2**-56)
TANH_MAX_ERROR = 5e-11  # the largest |tanh(x) - tanh_exact(x)| over every float64 x
SINCOS_LEG_MAX_ERROR = 3e-10  # the largest error of sincos_leg on |x| <= pi/2
SINCOS_MAX_ERROR = 3e-10  # the largest error of sincos / sin on |x| <= 2**20
SINCOS_MAX_ARG = 2.0 ** 20  # radians: sincos's range (q * _PI_HI exact)


@njit(cache=True, inline="always")
def _sin_poly(x, z):
    z2 = z * z  # Estrin's scheme: three short chains, not one of five (the latency is the kernel's cost)
    return x * _fma64(_fma64(_S5, z, _S4), z2 * z2, _fma64(_fma64(_S3, z, _S2), z2, _fma64(_S1, z, _S0)))


@njit(cache=True, inline="always")
def _cos_poly(z):
    z2 = z * z
    return _fma64(_fma64(_K5, z, _K4), z2 * z2, _fma64(_fma64(_K3, z, _K2), z2, _fma64(_K1, z, _K0)))


@njit(cache=True, inline="always")
def sincos_leg(x):
    """``(sin x, cos x)`` for a bounded angle, ``|x| <= pi/2`` (radians; a joint command is within
    ``LEG_MAX_ANGLE``): polynomials, no reduction. Largest error 3e-10 (``SINCOS_LEG_MAX_ERROR``)."""
    z = x * x
    return _sin_poly(x, z), _cos_poly(z)


@njit(cache=True, inline="always")
def _reduce(x):
    """``(r, sign)``: ``x = q pi + r``, ``|r| <= pi/2``, ``sign = (-1)**q``."""
    big = x * _INV_PI + _RINT
    q = big - _RINT
    r = _fma64(-q, _PI_LO, _fma64(-q, _PI_HI, x))
    sign = _from_bits(_ONE_BITS | (((_bits(big) - _RINT_BITS) & 1) << 63))  # (-1)**q from q's parity, by bits: an
    # int-to-float conversion (of the parity) has no AVX2 form for int64 lanes and kept the lane kernel's sines scalar
    return r, sign


@njit(cache=True, inline="always")
def sincos(x):
    """``(sin x, cos x)`` for ``|x| <= 2**20`` radians (a heading, a phase, a time times a frequency):
    reduced by the nearest multiple of pi, then :func:`sincos_leg`'s polynomials. Largest error 3e-10
    (``SINCOS_MAX_ERROR``; the reduction adds < 1e-15 there)."""
    r, sign = _reduce(x)
    z = r * r
    return sign * _sin_poly(r, z), sign * _cos_poly(z)


@njit(cache=True, inline="always")
def sin(x):
    """``sin x`` for ``|x| <= 2**20`` radians (:func:`sincos` without the cosine). Largest error 3e-10."""
    r, sign = _reduce(x)
    return sign * _sin_poly(r, r * r)


@njit(cache=True, inline="always")
def tanh(x):
    """``tanh x`` for every float64 (nan stays nan): ``(1 - t) / (1 + t)``, ``t = exp(-2|x|)`` computed
    as ``2**n * 2**f`` (``n`` the nearest integer, ``2**f`` a degree-7 polynomial by Estrin's scheme,
    ``2**n`` made from its bits), ``+-1`` beyond ``|x| = 20``. Largest absolute error 5e-11
    (``TANH_MAX_ERROR``), exactly odd."""
    a = abs(x)
    if a > TANH_SATURATES:
        a = TANH_SATURATES
    y = a * _M2_LOG2E  # in [-57.8, 0]
    big = y + _RINT
    n = big - _RINT
    f = y - n  # exact, |f| <= 1/2
    f2 = f * f  # Estrin's scheme (see _sin_poly)
    p = _fma64(_fma64(_fma64(_E7, f, _E6), f2, _fma64(_E5, f, _E4)), f2 * f2, _fma64(_fma64(_E3, f, _E2), f2, _fma64(_E1, f, _E0)))
    t = p * _from_bits((_bits(big) - (_RINT_BITS - 1023)) << 52)  # p * 2**n
    return math.copysign((1.0 - t) / (1.0 + t), x)


@njit(cache=True, inline="always")
def act(x):
    """The Elman activation ``tanh(0.5 x)`` (:func:`tanh`'s error)."""
    return tanh(0.5 * x)
