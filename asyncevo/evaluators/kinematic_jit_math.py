"""numpy's float arithmetic, scalar and compiled (numba): the bits ``np.sin``/``np.cos`` (float32),
``np.tanh``, ``np.einsum``, ``np.clip``, ``np.mod``, ``np.fmin``/``np.fmax`` and ``np.interp`` give, for the kinematic
kernel (:mod:`asyncevo.evaluators.kinematic_jit`).

- ``fcos``/``fsin`` (and ``leg_target``): numpy's float32 sin/cos are its SIMD Cody-Waite + polynomial
  kernels, not libm's ``sinf``; :func:`sincos32` is that algorithm (with the fused multiply-adds it
  uses; the quadrant ``x * 2/pi`` rounding is fused too, as numpy's compiled code does it);
- ``np.tanh`` (the Elman activation) is numpy's SIMD tanh (from Intel SVML: a 16-interval table of
  degree-16 polynomials evaluated with fused multiply-adds), not libm's; :func:`tanh` is that algorithm;
- ``np.einsum`` (the network's and the twist's dot products) sums in the order of numpy's baseline
  (SSE, 2 lanes) ``sum_of_products_contig_contig_outstride0_two`` kernel: products added to two lane
  accumulators four at a time from the back (``dot6``, ``dot8``, ``dot16``), lanes added last, and
  over the same padded lengths (``MAX_ORGANS`` inputs, ``N_SLOTS`` right-hand sides);
- everything else is IEEE ``+ - * /`` in the numpy code's order, ``np.mod`` as numpy's ``npy_divmod``,
  ``fmin``/``fmax`` ignoring NaN; the kernel is compiled without fast-math (no reassociation, no
  contraction) and with numpy's error model (1/0 is inf, as in ``ray_distances``).

The float32 sin/cos and float64 tanh match numpy's exactly as numpy 2.x builds them for x86-64 with
AVX2/FMA3 or AVX512 (checked: every float32 with ``|x| < 16`` for sin/cos); on a machine where numpy
uses other kernels (no FMA: it falls back to libm), results can differ from ``kinematic.simulate`` in
the last bits -- still deterministic and batch-independent.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from asyncevo.control.elman import N_CONTEXT, N_HIDDEN
from asyncevo.task import noise_stream


def _fma_intrinsic(nb_type, ir_type):
    """A fused multiply-add (one rounding) in one float type, as a numba intrinsic (LLVM's ``fma``)."""

    def fma(typingctx, a, b, c):
        def codegen(context, builder, signature, args):
            return builder.call(builder.module.declare_intrinsic("llvm.fma", [ir_type], ir.FunctionType(ir_type, [ir_type] * 3)), args)

        return nb_type(nb_type, nb_type, nb_type), codegen

    return intrinsic(fma)


_fma32 = _fma_intrinsic(types.float32, ir.FloatType())
_fma64 = _fma_intrinsic(types.float64, ir.DoubleType())
fma64 = _fma64  # ``a * b + c`` rounded once (float64), for the "fast" arithmetic (kinematic_jit_fast)


@intrinsic
def _bits(typingctx, a):
    """The IEEE bits of a float64, as int64."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _from_bits(typingctx, a):
    """The float64 with these IEEE bits."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


from_bits = _from_bits  # for kinematic_jit_fast
bits = _bits  # for kinematic_jit_fast
_F = np.float32
_TWO_OVER_PI = _F(float.fromhex("0x1.45f306p-1"))
_PIO2_HI = _F(float.fromhex("-0x1.921fb0p+00"))
_PIO2_MED = _F(float.fromhex("-0x1.5110b4p-22"))
_PIO2_LO = _F(float.fromhex("-0x1.846988p-48"))
_RINT_MAGIC = _F(float.fromhex("0x1.800000p+23"))
_C8, _C6, _C4 = _F(float.fromhex("0x1.98e616p-16")), _F(float.fromhex("-0x1.6c06dcp-10")), _F(float.fromhex("0x1.55553cp-05"))
_C2, _C0 = _F(-0.5), _F(1.0)
_S9, _S7 = _F(float.fromhex("0x1.7d3bbcp-19")), _F(float.fromhex("-0x1.a06bbap-13"))
_S5, _S3 = _F(float.fromhex("0x1.11119ap-07")), _F(float.fromhex("-0x1.555556p-03"))
_ZERO32 = _F(0.0)


@njit(cache=True, inline="always")
def _sincos32_parts(x64):
    """:func:`sincos32`'s float32 sine and cosine polynomials of the reduced ``float32(x64)`` and its quadrant."""
    x = np.float32(x64)
    q = _fma32(x, _TWO_OVER_PI, _RINT_MAGIC) - _RINT_MAGIC  # round(x * 2/pi), ties to even
    r = _fma32(q, _PIO2_LO, _fma32(q, _PIO2_MED, _fma32(q, _PIO2_HI, x)))
    r2 = r * r
    c = _fma32(_fma32(_fma32(_fma32(_C8, r2, _C6), r2, _C4), r2, _C2), r2, _C0)
    s = _fma32(_fma32(_fma32(_fma32(_fma32(_S9, r2, _S7), r2, _S5), r2, _S3), r2, _ZERO32), r, r)
    return s, c, np.int32(q)


@njit(cache=True)
def sincos32(x64):
    """``(sin, cos)`` of ``float32(x64)`` as numpy's float32 SIMD kernel computes them (for
    ``|x| <= 71476``: Cody-Waite reduction by pi/2, then polynomials), returned as float64."""
    s, c, iq = _sincos32_parts(x64)
    sin_v = s if (iq & 1) == 0 else c
    if (iq & 2) == 2:
        sin_v = _ZERO32 - sin_v
    iq += 1
    cos_v = s if (iq & 1) == 0 else c
    if (iq & 2) == 2:
        cos_v = _ZERO32 - cos_v
    return np.float64(sin_v), np.float64(cos_v)


@njit(cache=True, inline="always")
def sincos32_sel(x64):
    """:func:`sincos32` (the same bits), its quadrant's choices as selects and inlined: the lane kernel's four pack."""
    s, c, iq = _sincos32_parts(x64)
    sin_v, cos_v = (s if (iq & 1) == 0 else c), (s if ((iq + 1) & 1) == 0 else c)
    return (np.float64(_ZERO32 - sin_v if (iq & 2) == 2 else sin_v),
            np.float64(_ZERO32 - cos_v if ((iq + 1) & 2) == 2 else cos_v))


def _tanh_table() -> np.ndarray:
    """numpy's tanh table (``loops_hyperbolic``, from SVML): row i = b, c0..c16 of interval i."""
    raw = """
    0 0 3ff0000000000000 bbf0b3ea3fdfaa19 bfd5555555555555 bce6863ee44ed636 3fc1111111112ab5 bda1ea19ddddb3b4
    bfaba1ba1990520b be351ca7f096011f 3f9664f94e6ac14e bea8c4c1fd7852fe bf822404577aa9dd befdd99a221ed573
    3f6e3be689423841 bf2a1306713a4f3a bf55d7e76dc56871 3f35e67ab76a26e7
    3fcc000000000000 3fcb8fd0416a7c92 3fee842ca3f08532 bfca48aaeb53bc21 bfd183afc292ba11 3fc04dcd0476c75e
    3fb5c19efdfc08ad bfb0b8df995ce4df bf96e37bba52f6fc 3f9eaaf3320c3851 bf94d3343bae39dd bfccce16b1046f13
    403d8b07f7a82aa3 4070593a3735bab4 c0d263511f5baac1 c1045e509116b066 41528c38809c90c7 41848ee0627d8206
    3fd4000000000000 3fd35f98a0ea650e 3fed11574af58f1b bfd19921f4329916 bfcc1a4b039c9bfa 3fc43d3449a80f08
    3fa74c98dc34fbac bfb2955cf41e8164 3ecff7df18455399 3f9cf823fe761fc1 bf7bc748e60df843 bf81a16f224bb7b6
    bf9f44ab92fbab0a bfccab654e44835e 40169f73b15ebe5c 4041fab9250984ce c076d57fb5190b02 c0a216d618b489ec
    3fdc000000000000 3fda5729ee488037 3fea945b9c24e4f9 bfd5e0f09bef8011 bfc16e1e6d8d0be6 3fc5c26f3699b7e7
    bf790d6a8eff0a77 bfaf9d05c309f7c6 3f97362834d33a4e 3f9022271754ff1f bf8c89372b43ba85 bf62cbf00406bc09
    3fb2eac604473d6a 3fd13ed80037dbac c025c1dd41cd6cb5 c0458d090ec3de95 4085f09f888f8ada 40a5b89107c8af4f
    3fe4000000000000 3fe1bf47eabb8f95 3fe6284c3374f815 bfd893b59c35c882 bf92426c751e48a2 3fc1a686f6ab2533
    bfac3c021789a786 bf987d27ccff4291 3f9e7f8380184b45 bf731fe77c9c60af bf8129a092de747a 3f75b29bb02cf69b
    3f45f87d903aaac8 bf6045b9076cc487 bf58fd89fe05e0d1 bf74949d60113d63 3fa246332a2fcba5 3fb69d8374520eda
    3fec000000000000 3fe686650b8c2015 3fe02500a09f8d6e bfd6ba7cb7576538 3fb4f152b2bad124 3faf203c316ce730
    bfae2196b7326859 3f8b2ca62572b098 3f869543e7c420d4 bf84a6046865ec7d 3f60c85b4d538746 3f607df0f9f90c17
    bf5e104671036300 3f2085ee7e8ac170 3f73f7af01d5af7a 3f7c9fd6200d0ade bfb29d851a896fcd bfbded519f981716
    3ff4000000000000 3feb2523bb6b2dee 3fd1f25131e3a8c0 bfce7291743d7555 3fbbba40cbef72be bf89c7a02788557c
    bf93a7a011ff8c2a 3f8f1cf6c7f5b00a bf7326bd4914222a bf4ca3f1f2b9192b 3f5be9392199ec18 bf4b852a6e0758d5
    3f19bc98ddf0f340 3f23524622610430 bf1e40bdead17e6b 3f02cd40e0ad0a9f 3ed9065ae369b212 bef02d288b5b3371
    3ffc000000000000 3fee1fbf97e33527 3fbd22ca1c24a139 bfbb6d85a01efb80 3fb01ba038be6a3d bf98157e26e0d541
    3f6e4709c7e8430e 3f60379811e43dd5 bf5fc15b0a9d98fa 3f4c77dee0afd227 bf2a0c68a4489f10 bf0078c63d1b8445
    3f0d4304bc9246e8 beff12a6626911b4 3ee224cd6c4513e5 be858ab8e019f311 beb8e1ba4c98a030 3eb290981209c1a6
    4004000000000000 3fef9258260a71c2 3f9b3afe1fba5c76 bf9addae58c7141a 3f916df44871efc8 bf807b55c1c7d278
    3f67682afa611151 bf4793826f78537e 3f14cffcfa69fbb6 3f04055bce68597a bf00462601dc2faa 3eec12eadd55be7a
    bed13c415f7b9d41 3eab9008bca408af be24b645e68eeaa3 be792fa6323b7cf8 3e6ffd0766ad4016 be567e924bf5ff6e
    400c000000000000 3feff112c63a9077 3f6dd37d19b22b21 bf6dc59376c7aa19 3f63c6869dfc8870 bf53a18d5843190f
    3f3ef2ee77717cbf bf2405695e36240f 3f057e48e5b79d10 bee2bf0cb4a71647 3eb7b6a219dea9f4 be6fa600f593181b
    be722b8d9720cdb0 3e634df71865f620 be4abfebfb72bc83 3e2df04d67876402 be0c63c29f505f5b 3de3f7f7de6b0eb6
    4014000000000000 3fefff419668df11 3f27ccec13a9ef96 bf27cc5e74677410 3f1fb9aef915d828 bf0fb6bbc89b1a5b
    3ef95a4482f180b7 bee0e08de39ce756 3ec33b66d7d77264 bea31eaafe73efd5 3e80cbcc8d4c5c8a be5a3c935dce3f7d
    3e322666d739bec0 be05bb1bcf83ca73 3dd51c38f8695ed3 bd95c72be95e4d2c bd7fab216b9e0e49 3d69ed18bae3ebbc
    401c000000000000 3feffffc832750f2 3ecbe6c3f33250ae becbe6c0e8b4cc87 3ec299d1e27c6e11 beb299c9c684a963
    3e9dc2c27da3b603 be83d709ba5f714e 3e66ac4e578b9b10 be46abb02c4368ed 3e2425bb231a5e29 be001c6d95e3ae96
    3dd76a553d7e7918 bdaf2ac143fb6762 3d8313ac38c6832b bd55a89c30203106 3d2826b62056aa27 bcf7534c4f3dfa71
    4024000000000000 3feffffffdc96f35 3e41b4865394f75f be41b486526b0565 3e379b5ddcca334c be279b5dd4fb3d01
    3e12e2afd9f7433e bdf92e3fc5ee63e0 3ddcc74b8d3d5c42 bdbcc749ca8079dd 3d9992a4beac8662 bd74755a00ea1fd3
    3d4de0fa59416a39 bd23eae52a3dbf57 3cf7787935626685 bccad6b3bb9eff65 3ca313e31762f523 bc730b73f1eaff20
    402c000000000000 3fefffffffffcf58 3d8853f01bda5f28 bd8853f01bef63a4 3d8037f57bc62c9a bd7037f57ae72aa6
    3d59f320348679ba bd414cc030f2110e 3d23c589137f92b4 bd03c5883836b9d2 3ce191ba5ed3fb67 bcbc1c6c063bb7ac
    3c948716cf3681b4 bc6b5e3e9ca0955e 3c401ffc49c6bc29 bc12705ccd3dd884 3bea37aa21895319 bbba2cff8135d462
    4034000000000000 3ff0000000000000 3c73953c0197ef58 bc73955be519be31 3c6a2d4b50a2cff7 bc5a2ca2bba78e86
    3c44b61d9bbcc940 bc2ba022e8d82a87 3c107f8e2c8707a1 bbf07a5416264aec 3bc892450bad44c4 bba3be9a4460fe00
    3b873f9f2d2fda99 bb5eca68e2c1ba2e babf0b21acfa52ab ba8e0a4c47ae75f5 3ae5c7f1fd871496 bab5a71b5f7d9035
    0 3ff0000000000000 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
    """
    vals = [int(t, 16) for t in raw.split()]
    assert len(vals) == 16 * 18
    return np.array(vals, dtype=np.uint64).view(np.float64).reshape(16, 18)


_TANH_LUT = _tanh_table()
TANH_TABLE = _TANH_LUT  # (16, 18): numpy's tanh table (read-only use)
_SIGN_BIT = np.int64(-0x8000000000000000)


@njit(cache=True)
def tanh_t(x, lut):
    """``np.tanh(x)`` (float64) as numpy's SIMD kernel computes it, with its table ``lut``
    (:data:`TANH_TABLE`, or a copy of it: a table in an array the caller holds is read with one
    instruction a coefficient, where the compiled-in constant takes two)."""
    bits = _bits(x)
    nd = bits & 0x7FF8000000000000
    hi = (nd >> 32) - 0x3FC00000
    hi = min(max(hi, 0), 0x780000)
    i = hi >> 19
    y = abs(x) - lut[i, 0]
    r = _fma64(lut[i, 17], y, lut[i, 16])
    for k in range(15, 0, -1):
        r = _fma64(r, y, lut[i, k])
    if nd > 0x7FE0000000000000:  # |x| huge, inf (nan stays nan through the polynomial)
        r = 1.0
    return _from_bits(_bits(r) | (bits & _SIGN_BIT))


@njit(cache=True)
def tanh(x):
    """``np.tanh(x)`` (float64) as numpy's SIMD kernel computes it."""
    return tanh_t(x, _TANH_LUT)


@njit(cache=True)
def act(x):
    """The Elman activation ``tanh(0.5 x)``."""
    return tanh(0.5 * x)


@njit(cache=True)
def act_t(x, lut):
    """:func:`act` with the table ``lut`` (see :func:`tanh_t`)."""
    return tanh_t(0.5 * x, lut)


# fmin/fmax ignoring NaN: b if a is NaN, else a if b is NaN, else the smaller (larger), b on a tie -- as
# selects, no branches, so the lane kernel's rays of four lanes go into vector instructions
@njit(cache=True, inline="always")
def fmin(a, b):
    r = a if a < b else b
    r = a if b != b else r
    return b if a != a else r


@njit(cache=True, inline="always")
def fmax(a, b):
    r = a if a > b else b
    r = a if b != b else r
    return b if a != a else r


@njit(cache=True)
def clip(x, lo, hi):
    """``np.clip`` of a float (numpy's ``_NPY_MIN(_NPY_MAX(x, lo), hi)``)."""
    v = x if (x != x or x > lo) else lo
    return v if (v != v or v < hi) else hi


@njit(cache=True)
def mod(a, b):
    """``np.mod(a, b)`` for floats (numpy's ``npy_divmod``), b > 0. ``fmod`` is exact, so where
    ``0 <= a < b`` it is ``a`` and where ``b <= a < 2 b`` it is ``a - b`` (exact there, by Sterbenz's
    lemma): the phases and headings of the kernel take these paths, not libm's slower ``fmod``."""
    if 0.0 <= a < b:
        m = a
    elif b <= a < 2.0 * b:
        m = a - b
    else:
        m = np.fmod(a, b)
    if m != 0.0:
        if (b < 0.0) != (m < 0.0):
            m += b
    else:
        m = math.copysign(0.0, b)
    return m


# np.einsum("bhi,bi->bh", ...) etc.: two lane accumulators, four products per lane per round, from the back.
@njit(cache=True)
def dot6(a, b):
    l0 = a[0] * b[0] + 0.0
    l1 = a[1] * b[1] + 0.0
    l0 = a[2] * b[2] + l0
    l1 = a[3] * b[3] + l1
    l0 = a[4] * b[4] + l0
    l1 = a[5] * b[5] + l1
    return 0.0 + (l0 + l1)


@njit(cache=True)
def dot8(a, b):
    l0 = a[0] * b[0] + (a[2] * b[2] + (a[4] * b[4] + (a[6] * b[6] + 0.0)))
    l1 = a[1] * b[1] + (a[3] * b[3] + (a[5] * b[5] + (a[7] * b[7] + 0.0)))
    return 0.0 + (l0 + l1)


@njit(cache=True)
def dot16(a, b):
    l0 = a[0] * b[0] + (a[2] * b[2] + (a[4] * b[4] + (a[6] * b[6] + 0.0)))
    l1 = a[1] * b[1] + (a[3] * b[3] + (a[5] * b[5] + (a[7] * b[7] + 0.0)))
    l0 = a[8] * b[8] + (a[10] * b[10] + (a[12] * b[12] + (a[14] * b[14] + l0)))
    l1 = a[9] * b[9] + (a[11] * b[11] + (a[13] * b[13] + (a[15] * b[15] + l1)))
    return 0.0 + (l0 + l1)


# the same sums over row ``i`` of a 2-D array ``a`` (``a[i]`` without making a view of it: a view in the
# control loop costs a reference count each time)
@njit(cache=True)
def dot6r(a, i, b):
    l0 = a[i, 0] * b[0] + 0.0
    l1 = a[i, 1] * b[1] + 0.0
    l0 = a[i, 2] * b[2] + l0
    l1 = a[i, 3] * b[3] + l1
    l0 = a[i, 4] * b[4] + l0
    l1 = a[i, 5] * b[5] + l1
    return 0.0 + (l0 + l1)


@njit(cache=True)
def dot8r(a, i, b):
    l0 = a[i, 0] * b[0] + (a[i, 2] * b[2] + (a[i, 4] * b[4] + (a[i, 6] * b[6] + 0.0)))
    l1 = a[i, 1] * b[1] + (a[i, 3] * b[3] + (a[i, 5] * b[5] + (a[i, 7] * b[7] + 0.0)))
    return 0.0 + (l0 + l1)


@njit(cache=True)
def dot16r(a, i, b):
    l0 = a[i, 0] * b[0] + (a[i, 2] * b[2] + (a[i, 4] * b[4] + (a[i, 6] * b[6] + 0.0)))
    l1 = a[i, 1] * b[1] + (a[i, 3] * b[3] + (a[i, 5] * b[5] + (a[i, 7] * b[7] + 0.0)))
    l0 = a[i, 8] * b[8] + (a[i, 10] * b[10] + (a[i, 12] * b[12] + (a[i, 14] * b[14] + l0)))
    l1 = a[i, 9] * b[9] + (a[i, 11] * b[11] + (a[i, 13] * b[13] + (a[i, 15] * b[15] + l1)))
    return 0.0 + (l0 + l1)


@njit(cache=True, error_model="numpy")
def resample(xy, m, period, query, out):
    """``resample_trajectory(arange(m) * period, xy[:m], ...)`` at the times ``query`` into ``out``
    (n, 2): numpy's ``interp`` (``arr_interp``: the interval by search, exact at a sample time, the last
    sample held after the end), column by column as ``resample_trajectory`` calls it."""
    last = (m - 1) * period
    for c in range(2):
        j = 0
        for i in range(query.shape[0]):
            x = query[i]
            if x >= last:
                out[i, c] = xy[m - 1, c]
                continue
            while (j + 1) * period <= x:
                j += 1
            xj, xj1 = j * period, (j + 1) * period
            if x == xj:
                out[i, c] = xy[j, c]
            else:
                slope = (xy[j + 1, c] - xy[j, c]) / (xj1 - xj)
                out[i, c] = slope * (x - xj) + xy[j, c]
    return out


_GOLDEN = np.uint64(noise_stream.GOLDEN)
_MIX1, _MIX2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_SH30, _SH27, _SH31 = np.uint64(30), np.uint64(27), np.uint64(31)
_SH_J = np.uint64(64 - noise_stream.QUANTILE_BITS)
_SH_F = np.uint64(64 - noise_stream.QUANTILE_BITS - noise_stream.FRACTION_BITS)
_F_MASK = np.uint64((1 << noise_stream.FRACTION_BITS) - 1)
_F_SCALE = 1.0 / (1 << noise_stream.FRACTION_BITS)


@njit(cache=True)
def counter_noise(state, counter, quantiles, sd):
    """``noise_stream.counter_noise``'s value number ``counter`` (``k * MAX_ORGANS + s``) of the stream
    with splitmix64 ``state`` (uint64): the same integer and float operations, one value."""
    z = state + (np.uint64(counter) + np.uint64(1)) * _GOLDEN
    z = (z ^ (z >> _SH30)) * _MIX1
    z = (z ^ (z >> _SH27)) * _MIX2
    z = z ^ (z >> _SH31)
    j = np.int64(z >> _SH_J)
    f = np.float64((z >> _SH_F) & _F_MASK) * _F_SCALE
    lo = quantiles[j]
    return sd * (lo + f * (quantiles[j + 1] - lo))


@njit(cache=True)
def unpack_controller(params, n_in, n_out, w_in, w_ctx, w_out, ctrl_v, b_out):
    """``elman.unpack`` into the kernel's arrays (``tanh`` of each parameter, numpy's bits): w_in padded
    to MAX_ORGANS inputs (6, 8), w_context (6, 6), w_out (n_out, 6), the vectors (b_hidden, w_copy,
    w_self, b_context) as (4, 6), b_out (n_out,) -- as ``kinematic_batch.padded_controllers``."""
    i = 0
    for h in range(N_HIDDEN):
        for j in range(n_in):
            w_in[h, j] = tanh(params[i])
            i += 1
    for h in range(N_HIDDEN):
        ctrl_v[0, h] = tanh(params[i + h])
    i += N_HIDDEN
    for h in range(N_HIDDEN):
        for c in range(N_CONTEXT):
            w_ctx[h, c] = tanh(params[i])
            i += 1
    for o in range(n_out):
        for h in range(N_HIDDEN):
            w_out[o, h] = tanh(params[i])
            i += 1
    for o in range(n_out):
        b_out[o] = tanh(params[i + o])
    i += n_out
    for row in range(1, 4):
        for c in range(N_CONTEXT):
            ctrl_v[row, c] = tanh(params[i])
            i += 1
