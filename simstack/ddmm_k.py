"""The glider's signed DDMM.mmm (degrees times 100 plus decimal minutes) for one number, compiled.

Why here, alone: the driver's GPS (``drivers.kernel.sense_k``), the flight software's fix
(``simstack.control.kernel.cycle_k``), the compiled loop and their Python callers all need the
same per-cycle conversion, bit for bit; one ``njit`` definition in a layer both sides may import
is that. ``simstack.geo`` re-exports the names lazily, so importing geo does not load numba. The
array forms (``simstack.geo.deg_to_ddmm`` / ``ddmm_to_deg``) are for files and logs.
"""

from __future__ import annotations

import math

from simstack.jit import njit

__all__ = ["deg_to_ddmm_scalar", "ddmm_to_deg_scalar"]


@njit
def deg_to_ddmm_scalar(deg: float) -> float:
    """Decimal degrees -> signed DDMM.mmm (54.5 -> 5430.0; -7.25 -> -715.0)."""
    a = -deg if deg < 0 else deg
    w = math.floor(a)
    v = w * 100.0 + (a - w) * 60.0
    return -v if deg < 0 else v


@njit
def ddmm_to_deg_scalar(v: float) -> float:
    """Signed DDMM.mmm -> decimal degrees (-7012.3 -> -70.205); no check of the minutes (per cycle)."""
    a = -v if v < 0 else v
    d = math.floor(a / 100.0)
    deg = d + (a - 100.0 * d) / 60.0
    return -deg if v < 0 else deg
