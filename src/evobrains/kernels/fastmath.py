"""Branch-free exp, log, sin/cos and atan2 for the compiled kernels and their references.

Why not ``math.exp``: pip's llvmlite has no vector math library, so a loop that calls libm
cannot be vectorised across agents (docs/performance.md). These functions use only
IEEE-exact operations (+, -, *, /, sqrt, floor, min/max, selects and bit casts), so a call
gives the same bits in a scalar call, in an LLVM-vectorised loop and in the pure-Python
reference, on any machine: numba emits no fused multiply-adds without ``fastmath``.

Accuracy (checked in tests against the math module): within a few ulp over the ranges the
kernels use. The kernels need determinism more than the last ulp.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

__all__ = ["exp", "log", "sincos", "sin", "cos", "atan2", "sigmoid", "f64_as_i64", "i64_as_f64"]


@intrinsic
def _f64_as_i64(typingctx, x):  # noqa: ANN001, ANN202 - numba intrinsic signature
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _i64_as_f64(typingctx, x):  # noqa: ANN001, ANN202
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


f64_as_i64, i64_as_f64 = _f64_as_i64, _i64_as_f64  # bit casts, for callers that order doubles

_LN2_HI = 6.93147180369123816490e-01  # fdlibm's split of ln 2: hi has trailing zero bits
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e00


@njit(cache=True, inline="always", error_model="numpy")
def exp(x: float) -> float:
    """e**x for x clamped to [-708, 708] (no overflow, no subnormals)."""
    x = min(max(x, -708.0), 708.0)
    k = np.floor(x * _INV_LN2 + 0.5)
    r = (x - k * _LN2_HI) - k * _LN2_LO  # |r| <= 0.347
    # Taylor series to r**13 (truncation < 2e-16 relative), Horner form
    p = 1.0 / 6227020800.0
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    p = p * r + 1.0
    scale = _i64_as_f64((np.int64(k) + np.int64(1023)) << np.int64(52))
    return p * scale


@njit(cache=True, inline="always", error_model="numpy")
def sigmoid(x: float) -> float:
    """1 / (1 + e**-x) (Capi & Doya eq. 1)."""
    return 1.0 / (1.0 + exp(-x))


_SQRT_HALF = 0.70710678118654752440


@njit(cache=True, inline="always", error_model="numpy")
def log(x: float) -> float:
    """Natural log for finite x > 0 (normal numbers)."""
    bits = _f64_as_i64(x)
    e = (bits >> np.int64(52)) - np.int64(1023)
    m = _i64_as_f64((bits & np.int64(0x000FFFFFFFFFFFFF)) | np.int64(0x3FF0000000000000))
    # m in [1, 2): fold to [sqrt(1/2), sqrt(2)) so that |s| <= 0.1716
    big = m > 1.4142135623730951
    m = m * 0.5 if big else m
    ef = np.float64(e) + (1.0 if big else 0.0)
    s = (m - 1.0) / (m + 1.0)
    z = s * s
    # 2 atanh(s) = 2 (s + s^3/3 + ...), to s^25 (truncation < 1e-19)
    p = 1.0 / 25.0
    p = p * z + 1.0 / 23.0
    p = p * z + 1.0 / 21.0
    p = p * z + 1.0 / 19.0
    p = p * z + 1.0 / 17.0
    p = p * z + 1.0 / 15.0
    p = p * z + 1.0 / 13.0
    p = p * z + 1.0 / 11.0
    p = p * z + 1.0 / 9.0
    p = p * z + 1.0 / 7.0
    p = p * z + 1.0 / 5.0
    p = p * z + 1.0 / 3.0
    lm = 2.0 * s + 2.0 * s * z * p
    return ef * _LN2_HI + (ef * _LN2_LO + lm)


_PIO2_1 = 1.57079632673412561417e00  # fdlibm: pi/2 in three parts
_PIO2_2 = 6.07710050650619224932e-11
_PIO2_3 = 2.02226624879595063154e-21
_TWO_OVER_PI = 6.36619772367581382433e-01


@njit(cache=True, inline="always", error_model="numpy")
def sincos(x: float) -> tuple[float, float]:
    """(sin x, cos x) for |x| up to about 1e6 (Cody-Waite reduction by pi/2)."""
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3  # |r| <= pi/4
    z = r * r
    # sin r = r - r^3/3! + ... to r^17; cos r = 1 - r^2/2! + ... to r^18
    ps = -1.0 / 355687428096000.0
    ps = ps * z + 1.0 / 1307674368000.0
    ps = ps * z - 1.0 / 6227020800.0
    ps = ps * z + 1.0 / 39916800.0
    ps = ps * z - 1.0 / 362880.0
    ps = ps * z + 1.0 / 5040.0
    ps = ps * z - 1.0 / 120.0
    ps = ps * z + 1.0 / 6.0
    sr = r - r * z * ps
    pc = 1.0 / 6402373705728000.0
    pc = pc * z - 1.0 / 20922789888000.0
    pc = pc * z + 1.0 / 87178291200.0
    pc = pc * z - 1.0 / 479001600.0
    pc = pc * z + 1.0 / 3628800.0
    pc = pc * z - 1.0 / 40320.0
    pc = pc * z + 1.0 / 720.0
    pc = pc * z - 1.0 / 24.0
    pc = pc * z + 0.5
    cr = 1.0 - z * pc
    q = np.int64(k) & np.int64(3)
    # quadrant q: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s); selects on floats so
    # that LLVM vectorises them
    odd = (q & np.int64(1)) == np.int64(1)
    s_sign = -1.0 if (q & np.int64(2)) != np.int64(0) else 1.0
    c_sign = -1.0 if ((q + np.int64(1)) & np.int64(2)) != np.int64(0) else 1.0
    s_out = s_sign * (cr if odd else sr)
    c_out = c_sign * (sr if odd else cr)
    return s_out, c_out


@njit(cache=True, inline="always", error_model="numpy")
def sin(x: float) -> float:
    return sincos(x)[0]


@njit(cache=True, inline="always", error_model="numpy")
def cos(x: float) -> float:
    return sincos(x)[1]


# Cephes atan: rational approximation on [0, 0.66], with tan(3pi/8) and 0.66 reductions
_P0 = -8.750608600031904122785e-01
_P1 = -1.615753718733365076637e01
_P2 = -7.500855792314704667340e01
_P3 = -1.228866684490136173410e02
_P4 = -6.485021904942025371773e01
_Q0 = 2.485846490142306297962e01
_Q1 = 1.650270098316988542046e02
_Q2 = 4.328810604912902668951e02
_Q3 = 4.853903996359136964868e02
_Q4 = 1.945506571482613964425e02
_PIO4 = 7.85398163397448309616e-01
_MOREBITS = 6.123233995736765886130e-17
_PI = 3.14159265358979323846


@njit(cache=True, inline="always", error_model="numpy")
def atan2(y: float, x: float) -> float:
    """atan2(y, x) in [-pi, pi]; atan2(0, 0) = 0."""
    ax = abs(x)
    ay = abs(y)
    hi = max(ax, ay)
    lo = min(ax, ay)
    t = lo / hi if hi > 0.0 else 0.0  # in [0, 1]
    mid = t > 0.66
    u = (t - 1.0) / (t + 1.0) if mid else t
    z = u * u
    num = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    den = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    a = u + u * z * num / den
    a = (_PIO4 + (a + 0.5 * _MOREBITS)) if mid else a  # atan t in [0, pi/4]
    a = (2.0 * _PIO4 - a) + _MOREBITS if ay > ax else a  # octant: atan(1/t) = pi/2 - atan t
    a = (_PI - a) + 2.0 * _MOREBITS if x < 0.0 else a
    return -a if y < 0.0 else a
