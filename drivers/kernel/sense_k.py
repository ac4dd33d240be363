"""The sensors: what they read without noise, with the battery's step.

Why one function: the flight software reads the sensors every cycle, in either engine; over the
arrays of :mod:`drivers.kernel.layout` the readings go into ``R`` (the order of
:mod:`drivers.protocol`, i.e. ``drivers.sensing.SENSED``): the altimeter, the GPS fix (DDMM.mmm as
:func:`simstack.ddmm_k.deg_to_ddmm_scalar`) and the battery
(:func:`drivers.kernel.energy_k.battery_step`). Sensor noise is added by
:meth:`drivers.sensing.Sensing.sense` on top.
"""

from __future__ import annotations

import numpy as np

from drivers.kernel.energy_k import battery_step, battery_volts, relative_charge
from drivers.kernel.layout import (AIR_PUMP, ALT_MIN_DEPTH, ALT_RANGE, BATT_POS, E_AMPHR, E_CURRENT, FIN_POS,
                                   GPS_ACQUIRE_S, GPS_LAT, GPS_LON, GPS_MAX_DEPTH, GPS_ON, GPS_UP_S, LAT0, LON0,
                                   M_LAT, M_LON, PITCH, PSI, PUMP_POS, RHO_G, ROLL0, ROLL_FIN, T, VACUUM,
                                   WATER_DEPTH, X, Y, Z)
from drivers import protocol as IO
from simstack.ddmm_k import deg_to_ddmm_scalar
from simstack.jit import njit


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
        D[GPS_LAT] = deg_to_ddmm_scalar(P[LAT0] + D[Y] / P[M_LAT])
        D[GPS_LON] = deg_to_ddmm_scalar(P[LON0] + D[X] / P[M_LON])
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
    R[IO.R_BATTERY] = battery_volts(D, P)
    R[IO.R_COULOMB_AMPHR_TOTAL] = amphr
    R[IO.R_COULOMB_CURRENT] = D[E_CURRENT]
    R[IO.R_LITHIUM_BATTERY_RELATIVE_CHARGE] = relative_charge(D, P)
