"""Each behaviour's per-cycle step, written once, over its row ``BS[j]`` of the behaviour state (and ``BD[j]``).

Why: the Python behaviours of :mod:`simstack.control.behaviors` call these for their ``step`` (their
numbers are views of the same row) and do only the event part in Python; the compiled loop
(:mod:`simstack.control.kernel.behaviors_k`) calls them for every active behaviour. Each returns OK (0)
or a code (non-zero) that says what the Python step must report or do: an event (but the yo's
inflection, a row of the event buffer ``EV``), a completion, a waypoint cleared or set, an abort or
the mission's end. The compiled loop hands any non-zero back (WAKE): it discards the cycle and the
Python flight software flies it, calling the same step. ``j`` is the behaviour's position in
``fs.cycle_list``, its owner code ``float(j)``.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel import fs_layout as FL
from simstack.control.kernel.behavior_api_k import (heading_to, hold_at_surface, inflection, set_waypoint,
                                                    want_bpump, want_fin, want_heading, want_pitch)
from simstack.control.kernel.behavior_start_k import stop_condition
from simstack.pymath_k import py_hypot
from simstack.jit import njit

__all__ = ["abend_step", "surface_step", "goto_list_step", "yo_step", "prepare_step", "goto_wpt_step",
           "set_heading_step", "heading_list_step", "drift_step", "nop_step", "leg_once_step", "start_leg"]

_OK = 0
END = 1  #: the behaviour completes (its end_action decides how); bit 0 of the flag codes
EVENT = 2  #: heading_list's new row, drift_at_depth's arrival, goto_list's waypoint: an event to report (bit 1)
#: abend's failed check (the abort's reason), by code
AB_OVERTIME, AB_OVERDEPTH, AB_WPT_TOOFAR, AB_SAMEDEPTH, AB_STALLED, AB_UNDERVOLTS, AB_CHARGE_MIN = range(1, 8)
SU_RESUME = 1  #: surface: resume (surface_done, back to waiting)
SU_QUIT = 2  #: surface: end the mission (end_action 0 or 5)
SU_SURFACED = 4  #: surface: the surface reached this cycle (surface_reached)
SU_NO_FIX = 8  #: surface: gave up waiting for a fix
YO_EV_FULL = 2  #: yo: the event buffer is full (the caller's EV: only the compiled loop's can fill)
_TWO_PI = 2.0 * math.pi
_UNDERWATER = 1.0  # DeadReckoning UNDERWATER
_DIVING = 1.0
_CLIMBING = -1.0
_PROGRESS_M = 0.5  # yo: depth progress that counts as "not hovering"
_KP = 40.0  # drift_at_depth gains (cc per m, cc per m/s, cc per m s)
_KD = 1500.0
_KI = 0.2


@njit
def _next_sample(t: float, dt: float) -> float:
    """``t + max(dt, 0.0)`` as Python's max picks (the first argument unless 0.0 is greater)."""
    return t + (0.0 if 0.0 > dt else dt)


@njit
def abend_step(F: np.ndarray, BS: np.ndarray, j: int) -> int:
    """Abend.step: the sampling clocks move; the first check that fails: its code (AB_*: the abort)."""
    t = F[FL.T]
    if BS[j, B.AB_OVERTIME] > 0.0 and t > BS[j, B.AB_OVERTIME]:
        return AB_OVERTIME
    if BS[j, B.AB_OVERDEPTH] > 0.0 and t >= BS[j, B.AB_T_NEXT_DEPTH]:
        BS[j, B.AB_T_NEXT_DEPTH] = t + BS[j, B.AB_OVERDEPTH_DT]
        if F[FL.M_DEPTH] > BS[j, B.AB_OVERDEPTH]:
            return AB_OVERDEPTH
    if BS[j, B.AB_MAX_WPT] > 0.0 and F[FL.M_DIST_TO_WPT] > BS[j, B.AB_MAX_WPT]:
        return AB_WPT_TOOFAR
    under = F[FL.DR_STATE] == _UNDERWATER
    if BS[j, B.AB_SAMEDEPTH] > 0.0 and t >= BS[j, B.AB_T_NEXT_SAME]:
        BS[j, B.AB_T_NEXT_SAME] = t + BS[j, B.AB_SAMEDEPTH_DT]
        z = F[FL.M_DEPTH]
        if not under or abs(z - BS[j, B.AB_Z_REF]) > 0.5:
            BS[j, B.AB_Z_REF] = z
            BS[j, B.AB_T_REF] = t
        elif t - BS[j, B.AB_T_REF] >= BS[j, B.AB_SAMEDEPTH]:
            return AB_SAMEDEPTH
    if BS[j, B.AB_STALLED] > 0.0 and t >= BS[j, B.AB_T_NEXT_STALL]:
        BS[j, B.AB_T_NEXT_STALL] = t + BS[j, B.AB_STALLED_DT]
        if not under or F[FL.DR_SPEED] >= 0.05:
            BS[j, B.AB_T_MOVING] = t
        elif t - BS[j, B.AB_T_MOVING] >= BS[j, B.AB_STALLED]:
            return AB_STALLED
    if BS[j, B.AB_UNDERVOLTS] > 0.0 and t >= BS[j, B.AB_T_NEXT_VOLTS]:
        BS[j, B.AB_T_NEXT_VOLTS] = _next_sample(t, BS[j, B.AB_UNDERVOLTS_DT])
        if F[FL.M_BATTERY] < BS[j, B.AB_UNDERVOLTS]:
            return AB_UNDERVOLTS
    if BS[j, B.AB_CHARGE_MIN] > 0.0 and t >= BS[j, B.AB_T_NEXT_CHARGE]:
        BS[j, B.AB_T_NEXT_CHARGE] = _next_sample(t, BS[j, B.AB_CHARGE_DT])
        if F[FL.M_CHARGE] < BS[j, B.AB_CHARGE_MIN]:
            return AB_CHARGE_MIN
    return _OK


@njit
def surface_step(F: np.ndarray, BS: np.ndarray, j: int) -> int:
    """Surface.step: the climb's requests, the hold at the surface and its timers; flags SU_* of what
    happened (the surface reached, no fix, resume or quit)."""
    me = float(j)
    t = F[FL.T]
    r = _OK
    if BS[j, B.SU_PHASE] == 0.0:
        if F[FL.M_DEPTH] > F[FL.U_REQD_DEPTH_AT_SURFACE]:
            if BS[j, B.SU_USE_BPUMP] != 0.0:  # 1, 3 flown as 2 (absolute cc); a thruster is not modelled
                want_bpump(F, me, BS[j, B.SU_BPUMP])
            want_pitch(F, me, BS[j, B.SU_USE_PITCH], BS[j, B.SU_PITCH])
            return _OK
        BS[j, B.SU_PHASE] = 1.0
        BS[j, B.SU_T_SURFACE] = t
        r = SU_SURFACED
    hold_at_surface(F, me)
    if BS[j, B.SU_T_FIX] < 0.0:
        if F[FL.GPS_FIX] != 0.0:
            BS[j, B.SU_T_FIX] = t
        elif t - BS[j, B.SU_T_SURFACE] < BS[j, B.SU_GPS_WAIT]:
            return r
        else:
            BS[j, B.SU_T_FIX] = t  # gave up waiting: carry on without a fix
            r |= SU_NO_FIX
    ea = BS[j, B.SU_END_ACTION]
    waited = t - BS[j, B.SU_T_FIX] - F[FL.U_IRIDIUM_CALL_SECS]  # the Iridium session comes first
    if waited < 0.0:
        return r
    if ea == 0.0:
        return r | SU_QUIT
    if ea == 2.0:
        return r | SU_RESUME
    if ea == 1.0 or ea == 4.0:
        return r | SU_RESUME if waited >= BS[j, B.SU_KEY_WAIT] else r
    if ea == 5.0:
        return r | SU_QUIT if waited >= BS[j, B.SU_KEY_WAIT] else r
    if ea == 3.0:
        d = F[FL.M_DIST_TO_WPT]
        if 0.0 <= d < BS[j, B.SU_END_WPT_DIST] or d < 0.0:
            return r | SU_RESUME
    return r


@njit
def _wpt_dist(F: np.ndarray, BD: np.ndarray, j: int, i: int) -> tuple[float, float, float]:
    """(dx, dy, dist) m from the dead-reckoned position to goto_list ``j``'s waypoint ``i``."""
    dx = BD[j, i, B.GL_COL_X] - F[FL.DR_X]
    dy = BD[j, i, B.GL_COL_Y] - F[FL.DR_Y]
    return dx, dy, math.sqrt(dx * dx + dy * dy)


@njit
def goto_list_step(F: np.ndarray, BS: np.ndarray, BD: np.ndarray, j: int) -> int:
    """GotoList.step: the distance to the active waypoint and the heading to it. A waypoint reached
    (x_hit_a_waypoint set; last_achieved, dist_hit): EVENT, the next one announced and steered to, or
    END: the list is done (nothing steered)."""
    i = int(BS[j, B.GL_I])
    dx, dy, dist = _wpt_dist(F, BD, j, i)
    F[FL.M_DIST_TO_WPT] = dist
    wx = BD[j, i, B.GL_COL_X]
    wy = BD[j, i, B.GL_COL_Y]
    r = _OK
    if dist < BS[j, B.GL_RADIUS] or (BS[j, B.GL_PASSING] != 0.0 and  # or past the line across the leg
                                     (wx - BS[j, B.GL_LEG_FROM_X]) * dx + (wy - BS[j, B.GL_LEG_FROM_Y]) * dy < 0.0):
        F[FL.X_HIT_A_WAYPOINT] = 1.0
        BS[j, B.GL_DIST_HIT] = dist
        BS[j, B.GL_LAST_ACHIEVED] = i
        BS[j, B.GL_LEGS] += 1.0
        n = int(BS[j, B.N_ROWS])
        nl = BS[j, B.GL_NUM_LEGS]
        if (nl > 0.0 and BS[j, B.GL_LEGS] >= nl) or (nl == -2.0 and i == n - 1):
            return END
        i = (i + 1) % n
        BS[j, B.GL_I] = i
        BS[j, B.GL_LEG_FROM_X] = F[FL.DR_X]  # the announcement: the leg starts here
        BS[j, B.GL_LEG_FROM_Y] = F[FL.DR_Y]
        set_waypoint(F, float(i), BD[j, i, B.GL_COL_X], BD[j, i, B.GL_COL_Y], BD[j, i, B.GL_COL_LAT],
                     BD[j, i, B.GL_COL_LON])
        dx, dy, dist = _wpt_dist(F, BD, j, i)
        r = EVENT
    hd = heading_to(F, dx, dy, dist)
    if hd < 0.0:
        hd += _TWO_PI
    want_heading(F, float(j), hd)
    return r


@njit
def start_leg(F: np.ndarray, BS: np.ndarray, j: int, direction: float) -> None:
    """_Legs._start_leg: the leg's arguments become the current ones; depth progress timed from now."""
    BS[j, B.LG_DIR] = direction
    BS[j, B.LG_HAS_LEG] = 1.0
    BS[j, B.LG_T_LEG] = F[FL.T]
    BS[j, B.LG_Z_REF] = F[FL.M_DEPTH]
    BS[j, B.LG_T_REF] = F[FL.T]
    src = B.LG_DIVE if direction == _DIVING else B.LG_CLIMB
    for k in range(B.LEG_N):
        BS[j, B.LG_CUR + k] = BS[j, src + k]


@njit
def _leg_step(F: np.ndarray, BS: np.ndarray, j: int) -> bool:
    """_Legs._leg_step: the leg's requests; True when the leg's end is reached this cycle."""
    me = float(j)
    c = B.LG_CUR
    if BS[j, c + B.LEG_USE_BPUMP] != 0.0:
        want_bpump(F, me, BS[j, c + B.LEG_BPUMP])
    want_pitch(F, me, BS[j, c + B.LEG_USE_PITCH], BS[j, c + B.LEG_PITCH])
    z = F[FL.M_DEPTH]
    t = F[FL.T]
    if BS[j, B.LG_DIR] == _DIVING:
        if z >= BS[j, c + B.LEG_TARGET]:
            return True
        alt = F[FL.M_ALTITUDE]
        ta = BS[j, c + B.LEG_TARGET_ALT]
        if ta > 0.0 and 0.0 <= alt <= ta:
            return True
        if z - BS[j, B.LG_Z_REF] >= _PROGRESS_M:
            BS[j, B.LG_Z_REF] = z
            BS[j, B.LG_T_REF] = t
    else:
        if z <= BS[j, c + B.LEG_TARGET]:
            return True
        if BS[j, B.LG_Z_REF] - z >= _PROGRESS_M:
            BS[j, B.LG_Z_REF] = z
            BS[j, B.LG_T_REF] = t
    hover = BS[j, c + B.LEG_HOVER]
    if hover > 0.0 and t - BS[j, B.LG_T_REF] >= hover:
        return True
    return False


@njit
def yo_step(F: np.ndarray, BS: np.ndarray, EV: np.ndarray, j: int) -> int:
    """Yo.step: the leg's requests and hover timing, and the inflection to the next leg (its event a
    row of ``EV``); END: the yo completes, YO_EV_FULL: ``EV`` is full.

    A leg that ends while another behaviour held the pump is neither counted nor reported: the
    next leg starts in this cycle without an event, as in Python.
    """
    owned = F[FL.PREV_BPUMP_OWNER] == float(j) or F[FL.CYCLE_INDEX] == 0.0
    if not owned:
        BS[j, B.LG_Z_REF] = F[FL.M_DEPTH]
        BS[j, B.LG_T_REF] = F[FL.T]
    if _leg_step(F, BS, j):
        new = _CLIMBING if BS[j, B.LG_DIR] == _DIVING else _DIVING
        if owned:
            BS[j, B.LG_HALF_DONE] += 1.0
            # "to": "climb" / "dive" -- FL.EV_TO_CLIMB / EV_TO_DIVE are the directions' own codes
            if not inflection(F, EV, float(j), F[FL.M_DEPTH], new):
                return YO_EV_FULL  # the compiled loop's buffer is full: Python reports this one
        n_half = BS[j, B.LG_N_HALF]
        if 0.0 < n_half <= BS[j, B.LG_HALF_DONE]:
            if BS[j, B.LG_END_ACTION] == 2.0:
                BS[j, B.LG_HALF_DONE] = 0.0
            else:
                return END  # complete
        start_leg(F, BS, j, new)
        _leg_step(F, BS, j)
    return _OK


@njit
def leg_once_step(F: np.ndarray, BS: np.ndarray, j: int) -> int:
    """DiveTo.step / ClimbTo.step: the leg's requests; END: its end (an inflection, complete)."""
    return END if _leg_step(F, BS, j) else _OK


@njit
def prepare_step(F: np.ndarray, BS: np.ndarray, j: int) -> int:
    """PrepareToDive.step: hold at the surface; END: the fix or the wait's end completes it."""
    hold_at_surface(F, float(j))
    if F[FL.GPS_FIX] != 0.0 or F[FL.T] - BS[j, B.T_STARTED] >= BS[j, B.PD_WAIT_TIME]:
        return END
    return _OK


@njit
def goto_wpt_step(F: np.ndarray, BS: np.ndarray, j: int) -> int:
    """GotoWpt.step: the distance and heading to the waypoint; END: reached or passed (x_hit_a_waypoint set)."""
    wx = BS[j, B.GW_WX]
    wy = BS[j, B.GW_WY]
    dx = wx - F[FL.DR_X]
    dy = wy - F[FL.DR_Y]
    dist = py_hypot(dx, dy)  # CPython's math.hypot, not libm's
    F[FL.M_DIST_TO_WPT] = dist
    sw = BS[j, B.GW_STOP_WHEN]
    passed = False
    if sw == 8.0 or sw == 12.0 or sw == 15.0:
        lx = wx - BS[j, B.GW_START_X]
        ly = wy - BS[j, B.GW_START_Y]
        passed = lx * dx + ly * dy < 0.0
    if (sw == 7.0 or sw == 8.0 or sw == 12.0 or sw == 15.0) and (dist < BS[j, B.GW_RADIUS] or passed):
        F[FL.X_HIT_A_WAYPOINT] = 1.0
        return END
    hd = heading_to(F, dx, dy, dist)
    want_heading(F, float(j), hd % _TWO_PI)
    return _OK


@njit
def set_heading_step(F: np.ndarray, BS: np.ndarray, n: int, j: int) -> int:
    """SetHeading.step: END: its stop condition met (it completes), else the heading or the fin."""
    if stop_condition(F, BS, n, j, int(BS[j, B.SH_STOP_WHEN])):
        return END
    if BS[j, B.SH_USE] == 1.0:
        want_heading(F, float(j), BS[j, B.SH_VALUE])
    else:  # 4 C_FIN (rad); 2 C_ROLL and 3 C_BATTROLL (rad) flown as the fin that would roll it that far
        want_fin(F, float(j), BS[j, B.SH_VALUE])
    return _OK


@njit
def heading_list_step(F: np.ndarray, BS: np.ndarray, BD: np.ndarray, j: int) -> int:
    """HeadingList.step: the heading of the row in force; END: the end; EVENT: a new row (its event).
    Before the first row's time the first heading is held: an active list never leaves heading idle."""
    tb = F[FL.T] if BS[j, B.HL_TIME_BASE] == 0.0 else F[FL.T] - BS[j, B.T_STARTED]
    end = BS[j, B.HL_END_SECS]
    if 0.0 <= end <= tb:
        return END
    k = int(BS[j, B.HL_K])
    n = int(BS[j, B.N_ROWS])
    while k + 1 < n and BD[j, k + 1, B.HL_COL_T] <= tb:
        k += 1
    r = _OK
    if k != int(BS[j, B.HL_K]):
        BS[j, B.HL_K] = k
        r = EVENT
    want_heading(F, float(j), BD[j, k if k >= 0 else 0, B.HL_COL_HEADING])
    return r


@njit
def drift_step(F: np.ndarray, BS: np.ndarray, j: int) -> int:
    """DriftAtDepth.step: the pump PID on the depth (the neutral volume learnt in the band); EVENT: the
    band reached (its event), END: the hover's end (it completes)."""
    z = F[FL.M_DEPTH]
    dt = F[FL.DT]
    w = (z - BS[j, B.DD_Z_PREV]) / dt if dt > 0.0 else 0.0
    BS[j, B.DD_Z_PREV] = z
    err = z - BS[j, B.DD_TARGET]
    r = _OK
    if abs(err) <= BS[j, B.DD_BAND]:
        if BS[j, B.DD_T_IN] < 0.0:
            BS[j, B.DD_T_IN] = F[FL.T]
            r = EVENT
        BS[j, B.DD_NEUTRAL] += _KI * err * dt
        if 0.0 <= BS[j, B.DD_HOVER_FOR] <= F[FL.T] - BS[j, B.DD_T_IN]:
            return r | END
    me = float(j)
    want_bpump(F, me, BS[j, B.DD_NEUTRAL] + _KP * err + _KD * w)
    up = BS[j, B.DD_USE_PITCH]
    want_pitch(F, me, up if (up == 1.0 or up == 2.0 or up == 3.0) else 3.0, BS[j, B.DD_PITCH])
    want_fin(F, me, 0.0)
    return r


@njit
def nop_step(F: np.ndarray, BS: np.ndarray, j: int) -> int:
    """NopCmds.step: hold the controls at their commands in force; END: its time is up (it completes)."""
    secs = BS[j, B.NC_SECS]
    if 0.0 <= secs <= F[FL.T] - BS[j, B.T_STARTED]:
        return END
    me = float(j)
    if BS[j, B.NC_HEADING] != 0.0:
        want_fin(F, me, 0.0)
    if BS[j, B.NC_PITCH] != 0.0:
        want_pitch(F, me, 1.0, F[FL.C_BATTPOS])
    if BS[j, B.NC_BPUMP] != 0.0:
        want_bpump(F, me, F[FL.C_DE_OIL_VOL])
    return _OK
