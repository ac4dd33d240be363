"""CPython's float arithmetic where numba would compute something else: ``x ** 2``.

Why: CPython computes ``x ** 2`` for a float as libm ``pow(x, 2.0)``, and glibc's pow is not
correctly rounded: it differs from ``x * x`` in the last bit for about 1 value in 1,000 (measured
on 2e6 random values, glibc 2.36). numba (LLVM) folds a constant exponent into ``x * x``, so a
kernel that wrote ``x ** 2`` would drift from the Python reference. :func:`py_square` hands pow an
exponent LLVM cannot see is constant, and so gets libm's pow like CPython.
"""

from __future__ import annotations

from simstack.jit import njit


@njit
def py_square(x: float) -> float:
    """``x ** 2`` bit for bit as CPython computes it (libm pow(x, 2.0)), compiled or not.

    The exponent is ``2.0 + (x - x)``: exactly 2.0 for a finite ``x`` (x - x is +0.0), yet not a
    constant to the compiler. inf and nan (x - x is nan) square as x * x: inf and nan, as pow."""
    d = x - x
    if d == 0.0:
        return x ** (2.0 + d)
    return x * x
