"""Bracketing methods for a 1-D minimum on an interval (paper section V.C, Table X).

All three take an objective ``f``, an interval ``[a, b]`` and an absolute
tolerance ``xtol`` and return a ``BracketResult`` whose ``x`` is guaranteed
(for a unimodal ``f`` on ``[a, b]``) to lie within ``xtol`` of the minimiser --
the same guarantee for every method, so their call counts compare fairly
(the paper: "tolerance parameters were defined so that the methods delivered
similar results"). ``nfev`` counts calls of ``f`` through a wrapper, whatever
the method does internally.

* ``golden_section``: Kiefer's golden-section search, written here.
  ``scipy.optimize.minimize_scalar(method='golden')`` does not fit: given a
  2-point bracket it first runs ``scipy.optimize.bracket``, a downhill walk
  that leaves the interval and spends extra calls, it needs an interior point
  lower than both ends for a 3-point bracket, and its ``xtol`` is relative to
  ``|x|`` (headings near 0 rad would never converge in absolute terms).
* ``fibonacci``: Kiefer's Fibonacci search, written here: the number of
  evaluations ``n`` is fixed up front as the smallest with ``F_n >= (b-a)/xtol``.
* ``brent``: Brent's method on an interval, i.e.
  ``scipy.optimize.minimize_scalar(method='bounded')`` (``fminbound``: golden
  sections plus parabolic interpolation). Its convergence test guarantees
  ``|x - x*| <= 2 xatol / 3 + 2 sqrt(eps_mach) |x|``, so it is called with
  ``xatol = 1.5 xtol``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from simstack.guidance.common import GuidanceError

#: 1 / golden ratio.
INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0

METHODS = ("golden", "fibonacci", "brent")


@dataclass
class BracketResult:
    """Minimum found on an interval, scipy.optimize style.

    ``x`` the minimiser, ``fun`` f(x), ``nfev`` objective calls,
    ``interval`` the final bracket (a, b), ``method`` the name.
    """

    x: float
    fun: float
    nfev: int
    nit: int
    interval: tuple[float, float]
    method: str
    success: bool = True
    message: str = "ok"


class _Counted:
    """Counts calls and rejects a NaN objective value with a clear error."""

    def __init__(self, f: Callable[[float], float]) -> None:
        self.f = f
        self.nfev = 0

    def __call__(self, x: float) -> float:
        self.nfev += 1
        y = float(self.f(float(x)))
        if math.isnan(y):
            raise GuidanceError(f"objective returned NaN at x = {x}")
        return y


def _check(a: float, b: float, xtol: float) -> tuple[float, float, float]:
    a, b, xtol = float(a), float(b), float(xtol)
    if not (math.isfinite(a) and math.isfinite(b)):
        raise GuidanceError(f"bracketing interval must be finite, got [{a}, {b}]")
    if a > b:
        raise GuidanceError(f"bracketing interval is reversed: [{a}, {b}]")
    if not (math.isfinite(xtol) and xtol > 0):
        raise GuidanceError(f"bracketing tolerance must be positive, got {xtol}")
    return a, b, xtol


def _within_tol(a: float, b: float, xtol: float) -> bool:
    """The midpoint is already within xtol of every point (rounding of a +- xtol allowed)."""
    return b - a <= 2.0 * xtol * (1.0 + 1e-9)


def _degenerate(fc: _Counted, a: float, b: float, method: str) -> BracketResult:
    x = 0.5 * (a + b)
    return BracketResult(x, fc(x), fc.nfev, 0, (a, b), method, True, "interval within tolerance")


def golden_section(f: Callable[[float], float], a: float, b: float, xtol: float) -> BracketResult:
    """Golden-section search on ``[a, b]`` to ``|x - x*| <= xtol``.

    Stops when the best interior point is within ``xtol`` of both ends of the bracket.
    """
    a, b, xtol = _check(a, b, xtol)
    fc = _Counted(f)
    if _within_tol(a, b, xtol):
        return _degenerate(fc, a, b, "golden")
    x1 = b - INV_PHI * (b - a)
    x2 = a + INV_PHI * (b - a)
    f1, f2 = fc(x1), fc(x2)
    nit = 0
    while True:
        xb, fb = (x1, f1) if f1 < f2 else (x2, f2)
        if max(xb - a, b - xb) <= xtol:
            break
        nit += 1
        if f1 < f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - INV_PHI * (b - a)
            f1 = fc(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + INV_PHI * (b - a)
            f2 = fc(x2)
    # shrink the reported bracket to the one that holds the minimiser
    lo, hi = (a, x2) if f1 < f2 else (x1, b)
    return BracketResult(xb, fb, fc.nfev, nit, (lo, hi), "golden")


def fibonacci(f: Callable[[float], float], a: float, b: float, xtol: float) -> BracketResult:
    """Fibonacci search on ``[a, b]`` to ``|x - x*| <= xtol``.

    With F_0 = F_1 = 1, n - 1 evaluations reduce the interval to 2 (b - a) / F_n
    with the best point in its middle; n is the smallest with F_n >= (b - a) / xtol.
    """
    a, b, xtol = _check(a, b, xtol)
    fc = _Counted(f)
    L0 = b - a
    if _within_tol(a, b, xtol):
        return _degenerate(fc, a, b, "fibonacci")
    F = [1, 1]
    while F[-1] < L0 / xtol:
        F.append(F[-1] + F[-2])
    n = len(F) - 1
    if n < 3:  # F_2 = 2 >= L0 / xtol: one evaluation in the middle is enough
        return _degenerate(fc, a, b, "fibonacci")
    x1 = a + F[n - 2] / F[n] * L0
    x2 = a + F[n - 1] / F[n] * L0
    f1, f2 = fc(x1), fc(x2)
    nit = 0
    for k in range(n, 3, -1):
        # bracket [a, b] has length L0 F_k / F_n; go to stage k - 1
        nit += 1
        if f1 < f2:
            b, x2, f2 = x2, x1, f1
            x1 = a + F[k - 3] / F[k - 1] * (b - a)
            f1 = fc(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + F[k - 2] / F[k - 1] * (b - a)
            f2 = fc(x2)
    # stage 3: [a, b] = L0 F_3 / F_n with points at 1/3 and 2/3; one last comparison
    if f1 < f2:
        b, xb, fb = x2, x1, f1
    else:
        a, xb, fb = x1, x2, f2
    return BracketResult(xb, fb, fc.nfev, nit, (a, b), "fibonacci")


def brent(f: Callable[[float], float], a: float, b: float, xtol: float, maxiter: int = 500) -> BracketResult:
    """Brent's method on ``[a, b]`` (scipy's ``minimize_scalar(method='bounded')``) to ``|x - x*| <= xtol``."""
    a, b, xtol = _check(a, b, xtol)
    fc = _Counted(f)
    if _within_tol(a, b, xtol):
        return _degenerate(fc, a, b, "brent")
    from scipy.optimize import minimize_scalar  # here, not at import: 0.3-0.5 s CPU every command would pay

    r = minimize_scalar(fc, bounds=(a, b), method="bounded", options=dict(xatol=1.5 * xtol, maxiter=maxiter))
    return BracketResult(float(r.x), float(r.fun), fc.nfev, int(r.nit), (a, b), "brent",
                         bool(r.success), str(r.message))


def minimize_on_interval(method: str, f: Callable[[float], float], a: float, b: float, xtol: float) -> BracketResult:
    """Dispatch by name: 'golden', 'fibonacci' or 'brent'."""
    m = method.lower()
    if m == "golden":
        return golden_section(f, a, b, xtol)
    if m == "fibonacci":
        return fibonacci(f, a, b, xtol)
    if m == "brent":
        return brent(f, a, b, xtol)
    raise GuidanceError(f"unknown bracketing method {method!r}; choose one of {', '.join(METHODS)}")
