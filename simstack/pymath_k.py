"""Python's own float operations that numba would compute otherwise, compiled: ``x ** 2``, ``math.hypot``.

Why: the kernels (the driver's and the flight software's) must give the Python reference's floats
exactly. CPython computes ``x ** 2`` for a float as libm ``pow(x, 2.0)``, and glibc's pow is not
correctly rounded: it differs from ``x * x`` in the last bit for about 1 value in 1,000 (2e6 random
values, glibc 2.36); numba (LLVM) folds a constant exponent into ``x * x``. :func:`py_square` hands
pow an exponent LLVM cannot see is constant, and so gets libm's pow like CPython. ``math.hypot`` is not libm's
``hypot``: CPython (3.10, 3.11) computes it with ``vector_norm`` of Modules/mathmodule.c (power-of-two
scaling, Veltkamp-Dekker squares, compensated sums and a correction of the square root), and glibc's
``hypot`` -- what numba's ``math.hypot`` calls -- differs from it in the last bit for some inputs
(goto_wpt's distance to its waypoint, the runner's track lengths). :func:`py_hypot` is that
algorithm for two values, the operations in CPython's order (CPython 3.12 changed it: re-port then).
"""

from __future__ import annotations

import math

from simstack.jit import njit

__all__ = ["py_hypot", "py_square"]

_T27 = 134217729.0  # ldexp(1.0, 27) + 1.0: the Veltkamp split


@njit
def py_hypot(a: float, b: float) -> float:
    """``math.hypot(a, b)`` as CPython 3.11 computes it (math_hypot, then vector_norm with n = 2)."""
    x0 = abs(a)
    x1 = abs(b)
    mx = 0.0
    if x0 > mx:
        mx = x0
    if x1 > mx:
        mx = x1
    if math.isinf(mx):
        return mx
    if math.isnan(x0) or math.isnan(x1):
        return math.nan
    if mx == 0.0:
        return mx
    max_e = math.frexp(mx)[1]
    csum = 1.0
    frac1 = 0.0
    if max_e < -1023:  # ldexp(1.0, -max_e) would overflow: divide by the largest instead
        for x in (x0 / mx, x1 / mx):
            x = x * x
            oldcsum = csum
            csum += x
            frac1 += (oldcsum - csum) + x
        return mx * math.sqrt(csum - 1.0 + frac1)
    scale = math.ldexp(1.0, -max_e)
    frac2 = 0.0
    frac3 = 0.0
    for v in (x0, x1):
        x = v * scale
        t = x * _T27
        hi = t - (t - x)
        lo = x - hi
        x = hi * hi
        oldcsum = csum
        csum += x
        frac1 += (oldcsum - csum) + x
        x = 2.0 * hi * lo
        oldcsum = csum
        csum += x
        frac2 += (oldcsum - csum) + x
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    x = h
    t = x * _T27
    hi = t - (t - x)
    lo = x - hi
    x = -hi * hi
    oldcsum = csum
    csum += x
    frac1 += (oldcsum - csum) + x
    x = -2.0 * hi * lo
    oldcsum = csum
    csum += x
    frac2 += (oldcsum - csum) + x
    x = -lo * lo
    oldcsum = csum
    csum += x
    frac3 += (oldcsum - csum) + x
    x = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + x / (2.0 * h)) / scale


@njit
def py_square(x: float) -> float:
    """``x ** 2`` bit for bit as CPython computes it (libm pow(x, 2.0)), compiled or not.

    The exponent is ``2.0 + (x - x)``: exactly 2.0 for a finite ``x`` (x - x is +0.0), yet not a
    constant to the compiler. inf and nan (x - x is nan) square as x * x: inf and nan, as pow."""
    d = x - x
    if d == 0.0:
        return x ** (2.0 + d)
    return x * x
