"""The sensors compiled: :meth:`drivers.sensing.Sensing.sense` (no noise) with the battery's step.

Why: the flight software reads the sensors every cycle; over the arrays of
:mod:`drivers.kernel.layout` the readings go into ``R`` (the order of
:mod:`drivers.protocol`, i.e. ``drivers.sensing.SENSED``) with the same
floating-point operations as the Python method: the altimeter, the GPS fix (DDMM.mmm as
:func:`simstack.geo.deg_to_ddmm_scalar` computes it) and
:meth:`drivers.energy.EnergyIntegrator.step_values` inlined over ``D[E_*]`` (``E_T_LAST`` nan: the
clock not started). ``pack`` refuses sensor noise, so there is none here.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.energy import G as ENERGY_G
from drivers.kernel.layout import (AIR_PUMP, ALT_MIN_DEPTH, ALT_RANGE, BATT_POS, E_AMPHR, E_BATTPOS_J, E_CAPACITY,
                                   E_CURRENT, E_DENSITY, E_FIN_J, E_HOTEL_W, E_I_AVG, E_PREV_BATTPOS, E_PREV_FIN,
                                   E_PREV_PUMPED, E_PUMP_EFF, E_PUMP_IN, E_PUMP_OUT, E_R_INT, E_SURFACE_DEPTH,
                                   E_SURFACE_W, E_T0, E_T_LAST, E_TAU_V, E_USED_J, E_V_OPEN, FIN_POS,
                                   GPS_ACQUIRE_S, GPS_LAT, GPS_LON, GPS_MAX_DEPTH, GPS_ON, GPS_UP_S, LAT0, LON0,
                                   M_LAT, M_LON, PITCH, PSI, PUMP_POS, RHO_G, ROLL0, ROLL_FIN, T, VACUUM,
                                   WATER_DEPTH, X, Y, Z)
from drivers import protocol as IO
from simstack.jit import njit

_G = ENERGY_G  #: m/s2: the battery model's gravity (a compile-time constant)


@njit
def ddmm(deg: float) -> float:
    """Decimal degrees -> signed DDMM.mmm: :func:`simstack.geo.deg_to_ddmm_scalar`'s arithmetic."""
    a = -deg if deg < 0 else deg
    w = math.floor(a)
    v = w * 100.0 + (a - w) * 60.0
    return -v if deg < 0 else v


@njit
def battery_step(D: np.ndarray, P: np.ndarray, t_s: float, pumped_cc: float, battpos_in: float, fin_rad: float,
                 depth_m: float) -> None:
    """EnergyIntegrator.step_values over D[E_*]: charge the interval since the last call (the first
    call only starts the clock); the readings are then :func:`battery_readings`."""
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
    i = e / ((P[E_V_OPEN] - P[E_R_INT] * D[E_I_AVG]) * dt)  # at the voltage before this interval's current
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


@njit
def sense(D: np.ndarray, P: np.ndarray, R: np.ndarray) -> None:
    """Sensing.sense without noise: the readings into ``R`` (drivers.protocol.READINGS order); a GPS fix (the GPS on,
    the antenna out for GPS_ACQUIRE_S) into D[GPS_LAT] / D[GPS_LON]; the battery charged."""
    z = D[Z]
    depth = z
    fin_pos = D[FIN_POS]
    roll = P[ROLL0] + P[ROLL_FIN] * fin_pos
    alt = D[WATER_DEPTH] - z
    if z < P[ALT_MIN_DEPTH] or alt > P[ALT_RANGE]:
        alt = -1.0
    gps_on = D[GPS_ON] != 0.0
    if gps_on and z < P[GPS_MAX_DEPTH] and D[GPS_UP_S] >= P[GPS_ACQUIRE_S]:
        D[GPS_LAT] = ddmm(P[LAT0] + D[Y] / P[M_LAT])
        D[GPS_LON] = ddmm(P[LON0] + D[X] / P[M_LON])
        status = 0.0  # GPS_STATUS_VALID
    else:
        status = 1.0  # GPS_STATUS_NO_FIX
    pumped = D[PUMP_POS]
    battpos = D[BATT_POS]
    t = D[T]
    battery_step(D, P, t, pumped, battpos, fin_pos, z)
    amphr = D[E_AMPHR]
    R[IO.R_PRESENT_TIME] = t
    R[IO.R_DEPTH] = depth
    R[IO.R_PRESSURE] = P[RHO_G] * depth * 1e-5
    R[IO.R_PITCH] = D[PITCH]
    R[IO.R_ROLL] = roll
    R[IO.R_HEADING] = D[PSI]
    R[IO.R_FIN] = fin_pos
    R[IO.R_BATTPOS] = battpos
    R[IO.R_DE_OIL_VOL] = pumped
    R[IO.R_BALLAST_PUMPED] = pumped
    R[IO.R_ALTITUDE] = alt
    R[IO.R_WATER_DEPTH] = depth + alt if alt >= 0 else -1.0
    R[IO.R_GPS_LAT] = D[GPS_LAT]
    R[IO.R_GPS_LON] = D[GPS_LON]
    R[IO.R_GPS_STATUS] = status
    R[IO.R_GPS_ON] = 1.0 if gps_on else 0.0
    R[IO.R_AIR_PUMP] = 1.0 if D[AIR_PUMP] != 0.0 else 0.0
    R[IO.R_VACUUM] = P[VACUUM]
    R[IO.R_BATTERY] = P[E_V_OPEN] - P[E_R_INT] * D[E_I_AVG]
    R[IO.R_COULOMB_AMPHR_TOTAL] = amphr
    R[IO.R_COULOMB_CURRENT] = D[E_CURRENT]
    R[IO.R_LITHIUM_BATTERY_RELATIVE_CHARGE] = 100.0 * (1.0 - amphr / P[E_CAPACITY])
