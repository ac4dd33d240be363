"""The flight software's cycle over ``F`` / ``R`` / ``C``: its steps, one definition for both engines.

Why: :meth:`simstack.control.flight.FlightSoftware.cycle` is these steps (:func:`read_sensors`,
:func:`gps_xy`, :func:`dives`, dead reckoning, the behaviours, :func:`control`) with the events
around them in Python; :func:`fs_cycle` is the same steps for a cycle in which Python reports no
event (or only the yo's inflections, which it writes into the event buffer ``EV``). On anything else
(the first cycle, a GPS fix that is an event, the dive, no origin yet, the abort sequence's
surfacing and end, a behaviour's WAKE, the mission's end) it returns ``WAKE`` and the caller, which
restores the arrays, lets the Python flight software fly that cycle.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.control.flight_api import RUNNING
from simstack.control.kernel import fs_layout as L
from drivers import protocol as IO
from simstack.control.kernel.autopilot_k import ap_fin, ap_reset, servo_battpos
from simstack.control.kernel.behavior_api_k import (hold_at_surface, reset_requests, want_bpump, want_fin,
                                                    want_pitch)
from simstack.control.kernel.behaviors_k import behaviors_step
from simstack.control.kernel.dr_k import dr_fix, dr_step
from simstack.control.kernel.fs_layout import AWAITING_FIX, MISSION_START, UNDERWATER
from simstack.ddmm_k import ddmm_to_deg_scalar
from simstack.jit import njit

__all__ = ["OK", "WAKE", "fs_cycle", "gps_xy", "gps_reports", "dives", "fs_gps", "read_sensors",
           "begin_cycle", "GPS_SEEN", "DIVING", "READS",
           "fs_readings", "abort_climb", "abort_wait", "abort_step", "control"]

OK = 0  #: the cycle was flown
WAKE = 1  #: the Python flight software must fly this cycle (the caller restores the arrays first)
GPS_INVALID = 69696969.0  #: DDMM: what the receiver reports without a fix (flight._GPS_INVALID)


@njit
def gps_xy(F: np.ndarray, glat: float, glon: float) -> tuple[float, float]:
    """The fix (DDMM) in LMC metres (east, north) from the origin."""
    lat_d, lon_d = ddmm_to_deg_scalar(glat), ddmm_to_deg_scalar(glon)
    return (lon_d - F[L.LON0]) * F[L.M_PER_LON], (lat_d - F[L.LAT0]) * F[L.M_PER_LAT]


@njit
def gps_reports(F: np.ndarray, R: np.ndarray) -> bool:
    """The receiver reports a fix and the GPS is on: the cycle looks at the fix."""
    return R[IO.R_GPS_STATUS] == 0.0 and F[L.C_GPS_ON] != 0.0


@njit
def dives(F: np.ndarray, depth: float) -> bool:
    """Below u_dive_depth_underwater (m) and not yet under water: the dive (an event). Normally after
    prepare_to_dive / a surface behaviour (awaiting_dive), but a mission without them, or a glider
    that sinks while waiting for a fix, is under water too."""
    return F[L.DR_STATE] != UNDERWATER and depth > F[L.U_DIVE_DEPTH]


@njit
def fs_gps(F: np.ndarray, R: np.ndarray) -> int:
    """FlightSoftware._gps for the fixes that are no event: at the surface after the first fix,
    :func:`dr_fix` puts the position on the fix. WAKE for the first fix after a dive or of the
    mission (events) and without an origin (it sets one)."""
    F[L.GPS_FIX] = 0.0
    glat, glon = R[IO.R_GPS_LAT], R[IO.R_GPS_LON]
    if glat == GPS_INVALID or glon == GPS_INVALID:
        return OK
    if F[L.HAS_ORIGIN] == 0.0:
        return WAKE
    x, y = gps_xy(F, glat, glon)
    st = F[L.DR_STATE]
    if st != UNDERWATER:
        if st == AWAITING_FIX or st == MISSION_START:
            return WAKE
        F[L.GPS_FIX] = 1.0
        F[L.M_GPS_LAT], F[L.M_GPS_LON] = glat, glon
        dr_fix(F, F[L.T], x, y, F[L.USE_CC] != 0.0)
    return OK


#: the readings (drivers.protocol R_* indices) the cycle reads; a driver need report no others
READS: tuple[int, ...] = (IO.R_PRESENT_TIME, IO.R_DEPTH, IO.R_PITCH, IO.R_ROLL, IO.R_HEADING, IO.R_FIN,
                          IO.R_BATTPOS, IO.R_DE_OIL_VOL, IO.R_ALTITUDE, IO.R_GPS_LAT, IO.R_GPS_LON, IO.R_GPS_STATUS,
                          IO.R_BATTERY, IO.R_LITHIUM_BATTERY_RELATIVE_CHARGE)


@njit
def read_sensors(F: np.ndarray, R: np.ndarray, first: bool) -> tuple[float, float, float]:
    """The clock and the readings ``R`` into ``F``, the heading rate (rad/s); returns the last cycle's
    depth (m), pitch and heading (rad) for the dead reckoning. On the first cycle the clock's zero
    is set, the last readings are this cycle's (no motion yet) and the commands start where the
    actuators are."""
    t_abs = R[IO.R_PRESENT_TIME]
    if first:
        F[L.T0_ABS] = t_abs
        dt = 0.0
    else:
        dt = t_abs - F[L.M_PRESENT_TIME]
    F[L.DT] = dt
    F[L.M_PRESENT_TIME] = t_abs
    F[L.T] = t_abs - F[L.T0_ABS]
    depth_prev, pitch_prev, hd_prev = F[L.M_DEPTH], F[L.M_PITCH], F[L.M_HEADING]
    depth = R[IO.R_DEPTH]
    pitch = R[IO.R_PITCH]
    hd = R[IO.R_HEADING]
    if first:
        depth_prev, pitch_prev, hd_prev = depth, pitch, hd
    F[L.M_DEPTH] = depth
    F[L.PITCH_PREV] = pitch_prev
    F[L.M_PITCH] = pitch
    F[L.M_HEADING] = hd
    F[L.M_ROLL] = R[IO.R_ROLL]
    F[L.M_ALTITUDE] = R[IO.R_ALTITUDE]
    F[L.M_BATTPOS] = R[IO.R_BATTPOS]
    F[L.M_OIL] = R[IO.R_DE_OIL_VOL]
    F[L.M_FIN] = R[IO.R_FIN]
    F[L.M_BATTERY] = R[IO.R_BATTERY]
    F[L.M_CHARGE] = R[IO.R_LITHIUM_BATTERY_RELATIVE_CHARGE]
    if dt > 0.0:
        d = hd - hd_prev
        if d > math.pi:
            d -= 2.0 * math.pi
        elif d < -math.pi:
            d += 2.0 * math.pi
        F[L.M_HDG_RATE] = d / dt
    if first:
        if F[L.C_BATTPOS] != F[L.C_BATTPOS]:
            F[L.C_BATTPOS] = F[L.M_BATTPOS]
        if F[L.C_DE_OIL_VOL] != F[L.C_DE_OIL_VOL]:
            F[L.C_DE_OIL_VOL] = F[L.M_OIL]
    return depth_prev, pitch_prev, hd_prev


GPS_SEEN = 1  #: begin_cycle's flag: the receiver reports a fix with the GPS on (FlightSoftware._gps looks at it)
DIVING = 2  #: begin_cycle's flag: the glider dives (an event)


@njit
def begin_cycle(F: np.ndarray, R: np.ndarray, first: bool) -> tuple[int, float, float, float]:
    """The cycle up to the behaviours: the readings (:func:`read_sensors`), then whether the GPS has a
    fix to look at (``GPS_SEEN``; else gps_fix is cleared) and whether the glider dives (``DIVING``:
    a fix never makes it under water, so this may be asked before the fix is taken). With neither flag
    the dead reckoning is flown too; with one, the caller takes the fix or makes the dive and then
    flies it (:func:`dr_step`, with the last cycle's depth, pitch and heading returned here)."""
    depth_prev, pitch_prev, hd_prev = read_sensors(F, R, first)
    flags = 0
    if gps_reports(F, R):
        flags |= GPS_SEEN
    else:
        F[L.GPS_FIX] = 0.0
    if dives(F, R[IO.R_DEPTH]):
        flags |= DIVING
    if flags == 0:
        dr_step(F, F[L.DT], depth_prev, R[IO.R_DEPTH], pitch_prev, R[IO.R_PITCH], hd_prev, R[IO.R_HEADING],
                F[L.USE_CC] != 0.0)
    return flags, depth_prev, pitch_prev, hd_prev


@njit
def fs_readings(F: np.ndarray, R: np.ndarray) -> int:
    """The first part of the cycle (:func:`begin_cycle`; a fix that is no event, :func:`fs_gps`). WAKE on
    the first cycle, the dive (an event) and where the behaviours step would not run the behaviours
    (no origin yet: the first-fix wait; a mission already over)."""
    if F[L.CYCLE_INDEX] == 0.0 or F[L.HAS_ORIGIN] == 0.0 or F[L.STATUS] != RUNNING:
        return WAKE
    if dives(F, R[IO.R_DEPTH]):
        return WAKE
    flags, depth_prev, pitch_prev, hd_prev = begin_cycle(F, R, False)
    if flags != 0:
        if fs_gps(F, R) == WAKE:
            return WAKE
        dr_step(F, F[L.DT], depth_prev, R[IO.R_DEPTH], pitch_prev, R[IO.R_PITCH], hd_prev, R[IO.R_HEADING],
                F[L.USE_CC] != 0.0)
    return OK


ABORT_PITCH = 0.4363  #: rad: the abort's climb, nose up on the servo


@njit
def abort_climb(F: np.ndarray) -> bool:
    """The abort sequence's climb (phase 1): full buoyancy, nose up on the servo, fin centred; False
    (nothing asked) once at the surface."""
    if F[L.M_DEPTH] <= F[L.U_REQD_DEPTH_AT_SURFACE]:
        return False
    want_bpump(F, L.HOLDER, F[L.PUMP_MAX])
    want_pitch(F, L.HOLDER, 3.0, ABORT_PITCH)
    want_fin(F, L.HOLDER, 0.0)
    return True


@njit
def abort_wait(F: np.ndarray) -> bool:
    """The abort sequence at the surface (phase 2): held there; True when it is over (a fix, or 300 s)."""
    hold_at_surface(F, L.HOLDER)
    return F[L.GPS_FIX] != 0.0 or F[L.T] - F[L.ABORT_T_SURFACE] >= 300.0


@njit
def abort_step(F: np.ndarray) -> int:
    """The behaviours step in the abort sequence while it reports nothing; WAKE where Python reports:
    reaching the surface, the end."""
    reset_requests(F)
    if F[L.ABORT_PHASE] == 1.0:
        return OK if abort_climb(F) else WAKE
    return WAKE if abort_wait(F) else OK


@njit
def _heading(F: np.ndarray, dt: float) -> None:
    """The heading: the fin a behaviour set (or 0 with no owner), else the autopilot's PID (integrals
    cleared when the owner changes; held at the surface, where the glider cannot turn without way on,
    and while inflecting)."""
    ho = F[L.HDG_OWNER]
    w = F[L.WANT_FIN_VALUE]
    if ho == L.NO_OWNER or w == w:
        F[L.C_FIN] = 0.0 if ho == L.NO_OWNER else w
        F[L.AP_OWNER] = L.NO_OWNER
        ap_reset(F)
    else:
        if F[L.AP_OWNER] != ho:
            F[L.AP_OWNER] = ho
            ap_reset(F)
        c_heading = F[L.WANT_C_HEADING]
        F[L.C_HEADING] = c_heading
        t = F[L.T]
        freeze = (F[L.X_INFLECTING] != 0.0 or t - F[L.T_INFLECTION] < F[L.HOLDOFF]
                  or F[L.M_DEPTH] <= F[L.U_REQD_DEPTH_AT_SURFACE])
        F[L.C_FIN] = ap_fin(F, c_heading, F[L.M_HEADING], F[L.M_HDG_RATE], dt, freeze, F[L.M_PITCH] > 0.0)


@njit
def _pitch(F: np.ndarray) -> None:
    """The pitch on the battery: the position itself (mode 1, clipped) or the servo (2 / 3),
    which is told it is unsettled whenever the (mode, value) asked for changes."""
    mode, val = F[L.PITCH_MODE], F[L.PITCH_VALUE]
    if mode == 1.0:
        b = val
        hi, lo = F[L.BATT_HI], F[L.BATT_LO]
        F[L.C_BATTPOS] = hi if b > hi else (lo if b < lo else b)
    else:
        if not (mode == F[L.SERVO_KEY_MODE] and val == F[L.SERVO_KEY_VALUE]):
            F[L.SERVO_KEY_MODE] = mode
            F[L.SERVO_KEY_VALUE] = val
            F[L.SV_SETTLED] = 0.0
        F[L.C_PITCH] = val
        c_battpos = F[L.C_BATTPOS]
        m_pitch = F[L.M_PITCH]
        idle = (abs(F[L.M_BATTPOS] - c_battpos) < 0.05 and abs(F[L.M_OIL] - F[L.C_DE_OIL_VOL]) < 15.0
                and abs(m_pitch - F[L.PITCH_PREV]) < F[L.PITCH_STEADY])
        F[L.C_BATTPOS] = servo_battpos(F, val, m_pitch, F[L.M_BATTPOS], c_battpos, idle, mode == 2.0)


@njit
def control(F: np.ndarray, C: np.ndarray, dt: float) -> None:
    """Dynamic control and the cycle closed: heading on the fin (the PID, or the fin a behaviour set),
    buoyancy on the pump, the end of an inflection (the pump arrived, 3 cycles passed), pitch on the
    battery, GPS and air pump at the surface; owners remembered, the cycle counted, the commands
    into ``C``."""
    _heading(F, dt)
    if F[L.BPUMP_OWNER] != L.NO_OWNER:
        v = F[L.BPUMP_VALUE]
        pm = F[L.PUMP_MAX]
        F[L.C_DE_OIL_VOL] = pm if v > pm else (-pm if v < -pm else v)
    if F[L.X_INFLECTING] != 0.0 and F[L.T] - F[L.T_INFLECTION] > 3.0 * F[L.U_CYCLE_TIME] \
            and abs(F[L.M_OIL] - F[L.C_DE_OIL_VOL]) < 15.0:
        F[L.X_INFLECTING] = 0.0
    if F[L.PITCH_OWNER] != L.NO_OWNER:
        _pitch(F)
    on = 1.0 if F[L.SURFACE_KIT] != 0.0 else 0.0
    F[L.C_GPS_ON] = on
    F[L.C_AIR_PUMP] = on
    F[L.PREV_HDG_OWNER] = F[L.HDG_OWNER]
    F[L.PREV_PITCH_OWNER] = F[L.PITCH_OWNER]
    F[L.PREV_BPUMP_OWNER] = F[L.BPUMP_OWNER]
    F[L.CYCLE_INDEX] += 1.0
    C[IO.C_FIN] = F[L.C_FIN]
    C[IO.C_BATTPOS] = F[L.C_BATTPOS]
    C[IO.C_DE_OIL_VOL] = F[L.C_DE_OIL_VOL]
    C[IO.C_GPS_ON] = on
    C[IO.C_AIR_PUMP] = on


@njit
def fs_cycle(F: np.ndarray, R: np.ndarray, C: np.ndarray, BK: np.ndarray, BS: np.ndarray, BD: np.ndarray,
             EV: np.ndarray) -> int:
    """FlightSoftware.cycle on the readings ``R`` for a cycle in which Python reports no event but the
    yo's inflections (rows appended to the event buffer ``EV``, ``F[EV_LEN]`` counts them): the
    readings and dead reckoning (:func:`fs_readings`), the behaviours (``behaviors_step``; in the abort
    sequence :func:`abort_step`), control and the commands into ``C`` (:func:`control`). OK, or WAKE:
    the caller restores ``F``, ``BS`` (they may be half written, and ``C``; rows of ``EV`` past the
    restored ``F[EV_LEN]`` are garbage) and lets Python fly the cycle."""
    if fs_readings(F, R) == WAKE:
        return WAKE
    if F[L.ABORT_PHASE] != 0.0:
        if abort_step(F) == WAKE:
            return WAKE
    elif behaviors_step(F, BK, BS, BD, EV) == WAKE:
        return WAKE
    control(F, C, F[L.DT])
    return OK if F[L.STATUS] == RUNNING else WAKE  # the mission's end: Python reports it
