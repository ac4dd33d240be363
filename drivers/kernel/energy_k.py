"""The battery pack's step: the charge drawn over a cycle from the hotel load, the surface load and
the motors' moves (:class:`drivers.energy.EnergyIntegrator` is its view).

Why a compiled function: the driver charges the pack at every sensor reading, in either engine.
State in ``D[E_*]`` (``E_T_LAST`` nan: the clock not started), parameters in ``P[E_*]``
(:mod:`drivers.kernel.layout`). Units: s, cc, in, rad, m, J, A, Ah.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.flight import G
from drivers.kernel.layout import (E_AMPHR, E_BATTPOS_J, E_CAPACITY, E_CURRENT, E_DENSITY, E_FIN_J, E_HOTEL_W, E_I_AVG,
                                   E_PREV_BATTPOS, E_PREV_FIN, E_PREV_PUMPED, E_PUMP_EFF, E_PUMP_IN, E_PUMP_OUT,
                                   E_R_INT, E_SURFACE_DEPTH, E_SURFACE_W, E_T0, E_T_LAST, E_TAU_V, E_USED_J,
                                   E_V_OPEN)
from simstack.jit import njit

_G = G  #: m/s2 (a compile-time constant)


@njit
def battery_volts(D: np.ndarray, P: np.ndarray) -> float:
    """m_battery (V): the open-circuit voltage less the internal resistance times the smoothed current."""
    return P[E_V_OPEN] - P[E_R_INT] * D[E_I_AVG]


@njit
def relative_charge(D: np.ndarray, P: np.ndarray) -> float:
    """m_lithium_battery_relative_charge (%): 100 (1 - charge drawn / capacity)."""
    return 100.0 * (1.0 - D[E_AMPHR] / P[E_CAPACITY])


@njit
def battery_step(D: np.ndarray, P: np.ndarray, t_s: float, pumped_cc: float, battpos_in: float, fin_rad: float,
                 depth_m: float) -> None:
    """Charge the interval since the last call (the first call only starts the clock): the energy of
    the hotel load (plus the surface load above ``E_SURFACE_DEPTH``), the pump (out against the sea
    pressure, in through the valve), the battery and fin moves; the current at the voltage before
    it, smoothed over ``E_TAU_V``."""
    t_last = D[E_T_LAST]
    if math.isnan(t_last):
        D[E_T0] = t_s
        D[E_T_LAST] = t_s
        D[E_PREV_PUMPED], D[E_PREV_BATTPOS], D[E_PREV_FIN] = pumped_cc, battpos_in, fin_rad
        return
    dt = t_s - t_last
    if dt <= 0:
        return
    dv = pumped_cc - D[E_PREV_PUMPED]
    z = depth_m if depth_m > 0.0 else 0.0
    e = dt * (P[E_HOTEL_W] + (P[E_SURFACE_W] if z < P[E_SURFACE_DEPTH] else 0.0))
    if dv > 0:
        e += dv * (P[E_PUMP_OUT] + 1e-6 * P[E_DENSITY] * _G * z / P[E_PUMP_EFF])
    elif dv < 0:
        e += -dv * P[E_PUMP_IN]
    e += (abs(battpos_in - D[E_PREV_BATTPOS]) * P[E_BATTPOS_J]
          + abs(fin_rad - D[E_PREV_FIN]) * P[E_FIN_J])
    if not math.isfinite(e):  # a NaN sensor (not yet read): charge the hotel load only
        e = dt * P[E_HOTEL_W]
    i = e / (battery_volts(D, P) * dt)  # at the voltage before this interval's current
    D[E_CURRENT] = i
    i_avg = D[E_I_AVG]
    a = dt / P[E_TAU_V]
    if not a < 1.0:
        a = 1.0
    i_avg += a * (i - i_avg)
    D[E_I_AVG] = i_avg
    D[E_AMPHR] = D[E_AMPHR] + i * dt / 3600.0
    D[E_USED_J] += e
    D[E_T_LAST] = t_s
    D[E_PREV_PUMPED], D[E_PREV_BATTPOS], D[E_PREV_FIN] = pumped_cc, battpos_in, fin_rad
