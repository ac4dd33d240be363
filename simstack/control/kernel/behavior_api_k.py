"""The behaviour interface compiled: the want_* requests of BehaviorInterface over the array F.

Why a module of its own: every compiled behaviour (:mod:`simstack.control.kernel.behavior_kinds_k`)
makes its requests through these, as every Python behaviour calls
:class:`simstack.control.flight_api.BehaviorInterface`; the first request of a cycle wins the control.
``me`` is the behaviour's position in ``fs.cycle_list`` as a float (the owner code of
:mod:`simstack.control.kernel.fs_layout`); None is -1, ``want_fin_value`` None is nan. An event the
kernel makes itself (an inflection) is a row of the event buffer ``EV`` (``fs_layout.EV_*``), which
:func:`simstack.control.kernel.events_k.kernel_events` turns into the tuple Python appends to fs.events.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel import fs_layout as FL
from simstack.jit import njit
from simstack.pymath_k import py_hypot

__all__ = ["reset_requests", "set_waypoint", "want_heading", "want_fin", "want_pitch", "want_bpump", "hold_at_surface", "heading_to",
           "count_inflection", "count_idle", "inflection"]



@njit
def reset_requests(F: np.ndarray) -> None:
    """The start of FlightSoftware._behaviors_step: no control owned, no fin value, no surface kit, no
    waypoint hit -- before the behaviours (or the abort sequence) ask again this cycle."""
    F[FL.HDG_OWNER] = FL.NO_OWNER
    F[FL.PITCH_OWNER] = FL.NO_OWNER
    F[FL.BPUMP_OWNER] = FL.NO_OWNER
    F[FL.WANT_FIN_VALUE] = math.nan
    F[FL.SURFACE_KIT] = 0.0
    F[FL.X_HIT_A_WAYPOINT] = 0.0


@njit
def set_waypoint(F: np.ndarray, i: float, x: float, y: float, lat_ddmm: float, lon_ddmm: float) -> None:
    """BehaviorInterface.set_waypoint: waypoint ``i`` at (x, y) m LMC (lat, lon DDMM.mmm) is the active
    one; m_dist_to_wpt from the dead-reckoned position."""
    F[FL.X_WPT_INDEX] = i
    F[FL.C_WPT_X] = x
    F[FL.C_WPT_Y] = y
    F[FL.C_WPT_LAT] = lat_ddmm
    F[FL.C_WPT_LON] = lon_ddmm
    F[FL.M_DIST_TO_WPT] = py_hypot(x - F[FL.DR_X], y - F[FL.DR_Y])  # CPython's math.hypot, not libm's


@njit
def want_heading(F: np.ndarray, me: float, heading_rad: float) -> None:
    """BehaviorInterface.want_heading: steer to ``heading_rad`` (the heading autopilot on the fin)."""
    o = F[FL.HDG_OWNER]
    if o == FL.NO_OWNER or o == me:
        F[FL.HDG_OWNER] = me
        F[FL.WANT_C_HEADING] = heading_rad
        F[FL.WANT_FIN_VALUE] = math.nan


@njit
def want_fin(F: np.ndarray, me: float, fin_rad: float) -> None:
    """BehaviorInterface.want_fin: the fin at ``fin_rad`` (no autopilot)."""
    o = F[FL.HDG_OWNER]
    if o == FL.NO_OWNER or o == me:
        F[FL.HDG_OWNER] = me
        F[FL.WANT_FIN_VALUE] = fin_rad


@njit
def want_pitch(F: np.ndarray, me: float, mode: float, value: float) -> None:
    """BehaviorInterface.want_pitch: ``mode`` 1 battery position (in), 2/3 servo on a pitch (rad)."""
    o = F[FL.PITCH_OWNER]
    if o == FL.NO_OWNER or o == me:
        F[FL.PITCH_OWNER] = me
        F[FL.PITCH_MODE] = mode
        F[FL.PITCH_VALUE] = value


@njit
def want_bpump(F: np.ndarray, me: float, cc: float) -> None:
    """BehaviorInterface.want_bpump: the pump at ``cc``."""
    o = F[FL.BPUMP_OWNER]
    if o == FL.NO_OWNER or o == me:
        F[FL.BPUMP_OWNER] = me
        F[FL.BPUMP_VALUE] = cc


@njit
def hold_at_surface(F: np.ndarray, me: float) -> None:
    """BehaviorInterface.hold_at_surface: buoyant, battery forward, fin centred, GPS and air pump on."""
    want_bpump(F, me, F[FL.PUMP_MAX])
    want_pitch(F, me, 1.0, F[FL.SURFACE_BATTPOS])
    want_fin(F, me, 0.0)
    F[FL.SURFACE_KIT] = 1.0


@njit
def heading_to(F: np.ndarray, dx: float, dy: float, dist: float) -> float:
    """The heading (rad, atan2 range) toward a point ``dx`` east, ``dy`` north (m; ``dist`` its length).

    Straight at it; with current correction (u_use_current_correction) and a speed estimate, crabbed
    into the estimated current (the dead reckoning's water_vx, water_vy, avg_speed m/s) so that the
    track over ground points at it: the cross-track current is cancelled, v sin(beta) = -(current
    across); if the current across is stronger than v, head straight across (the paper's rule for a
    negative discriminant). goto_list and goto_wpt steer with it, in both engines."""
    if not (F[FL.USE_CC] != 0.0 and dist > 0.0):
        return math.atan2(dx, dy)
    v = F[FL.DR_AVG_SPEED]
    if v <= 0.0:
        return math.atan2(dx, dy)
    ex, ey = dx / dist, dy / dist
    nx, ny = ey, -ex  # e rotated 90 deg to the right (compass frame: x east, y north)
    w_across = F[FL.DR_WATER_VX] * nx + F[FL.DR_WATER_VY] * ny
    s = -w_across / v
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    c = math.sqrt(1.0 - s * s)
    hx = c * ex + s * nx
    hy = c * ey + s * ny
    return math.atan2(hx, hy)


@njit
def count_inflection(F: np.ndarray) -> None:
    """An inflection: counted, x_inflecting set (the autopilot's integral holds) from now."""
    F[FL.M_TOT_NUM_INFLECTIONS] += 1.0
    F[FL.X_INFLECTING] = 1.0
    F[FL.T_INFLECTION] = F[FL.T]


@njit
def count_idle(F: np.ndarray) -> bool:
    """No control was asked for this cycle: counted; True after 3 such cycles in a row (the stack is
    idle: the mission ends)."""
    if F[FL.HDG_OWNER] == FL.NO_OWNER and F[FL.PITCH_OWNER] == FL.NO_OWNER and F[FL.BPUMP_OWNER] == FL.NO_OWNER:
        F[FL.IDLE_CYCLES] += 1.0
        return F[FL.IDLE_CYCLES] >= 3.0
    F[FL.IDLE_CYCLES] = 0.0
    return False


@njit
def inflection(F: np.ndarray, EV: np.ndarray, me: float, depth: float, to: float) -> bool:
    """BehaviorInterface.inflection: the count, x_inflecting, t_inflection, and the "inflection" event
    (``to``: FL.EV_TO_* code) as a row of ``EV``. False (nothing written) when ``EV`` is full: the
    caller wakes Python, which reports it."""
    k = int(F[FL.EV_LEN])
    if k >= EV.shape[0]:
        return False
    count_inflection(F)
    t = F[FL.T]
    EV[k, FL.EV_T] = t
    EV[k, FL.EV_KIND] = FL.EV_INFLECTION
    EV[k, FL.EV_BEHAVIOR] = me
    EV[k, FL.EV_DEPTH] = depth
    EV[k, FL.EV_TO] = to
    F[FL.EV_LEN] = k + 1.0
    return True
