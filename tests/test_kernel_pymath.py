"""simstack.pymath_k.py_hypot against CPython's math.hypot, bit for bit.

Why: CPython's math.hypot is its own algorithm, not libm's hypot (which numba calls); a kernel that
measures a distance must give the interpreter's float to the last bit.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.pymath_k import py_hypot


def _same(a: float, b: float) -> bool:
    return (a != a and b != b) or np.float64(a).view(np.int64) == np.float64(b).view(np.int64)


def test_py_hypot_is_math_hypot_over_every_magnitude() -> None:
    rng = np.random.default_rng(3)
    cases = [(0.0, 0.0), (-0.0, 0.0), (3.0, 4.0), (math.inf, math.nan), (math.nan, 1.0), (-math.inf, 2.0),
             (5e-324, 5e-324), (1e-310, 3e-311), (1e308, 1e308), (1.0, 0.0)]
    for scale in (1e-320, 1e-300, 1e-8, 1.0, 1e3, 1e150, 1e300):
        cases += [(float(x), float(y)) for x, y in rng.normal(0.0, scale, (2000, 2))]
    cases += [(float(x), float(y)) for x, y in rng.uniform(-200.0, 200.0, (20000, 2))]
    bad = [(x, y) for x, y in cases if not _same(py_hypot(x, y), math.hypot(x, y))]
    assert not bad, f"{len(bad)} of {len(cases)} differ, e.g. {bad[:3]}"
