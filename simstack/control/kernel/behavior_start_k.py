"""When a behaviour starts and stops, written once: Behavior.ready and stop_condition over F and BS.

Why a module of its own: the loop (:mod:`simstack.control.kernel.behaviors_k`) and
:meth:`simstack.control.behaviors.Behavior.ready` ask ``ready`` of every waiting behaviour, and
set_heading and :meth:`~simstack.control.behaviors.Behavior.stop_condition` ask ``stop_condition``;
both need the layering rules (``idle``, ``lower_starts_on``, ``starting_on_idle``), written here once. Owners are positions in ``fs.cycle_list`` (float), -1 none.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel import fs_layout as FL
from simstack.jit import njit

__all__ = ["ready", "stop_condition", "utc_fields"]



@njit
def _idle(owner: float, me: float) -> bool:
    """The control had no owner, or ``me`` held it (its own requests do not make it busy)."""
    return owner == FL.NO_OWNER or owner == me


@njit
def _prev_owner(F: np.ndarray, code: int) -> float:
    """The previous cycle's owner of the control start_when ``code`` waits for: 2 pitch, 3 heading,
    anything else bpump (the order of Behavior.ready's if / elif / else)."""
    if code == 2:
        return F[FL.PREV_PITCH_OWNER]
    if code == 3:
        return F[FL.PREV_HDG_OWNER]
    return F[FL.PREV_BPUMP_OWNER]


@njit
def _lower_starts_on(F: np.ndarray, BS: np.ndarray, n: int, me: int, code: int) -> bool:
    """A behaviour below ``me``, waiting on the same idle control, starts now (cycle_index > 0 known):
    the glider evaluates its stack from the bottom up, so of the behaviours waiting for the same idle
    control the lowest starts and takes it (a chain of start_when 3 set_headings flies a box).

    Each such behaviour's ready() is "idle and none below it starts": of those
    whose control was idle, the lowest one always starts, so "one starts" is exactly "one was idle"
    -- the same truth value without the recursion (ready() has no side effects for codes 1-4).
    """
    me_index = BS[me, B.INDEX]
    prev = _prev_owner(F, code)
    for j in range(n):
        if BS[j, B.INDEX] > me_index and BS[j, B.STATE] == B.WAITING and BS[j, B.START_WHEN] == code \
                and _idle(prev, float(j)):
            return True
    return False


@njit
def _starting_on_idle(F: np.ndarray, BS: np.ndarray, n: int, me: int) -> bool:
    """Another waiting behaviour with start_when 2-4 starts this cycle (cycle_index > 0 known).

    Why: "stack idle" (start_when 1) means no behaviour is active. When prepare_to_dive ends, the yo
    waiting for the pump to go idle starts in the same cycle; a stack-idle surfacing must not take
    that cycle for an idle stack (it would end missions at their first dive)."""
    for j in range(n):
        if j == me or BS[j, B.STATE] != B.WAITING:
            continue
        c = int(BS[j, B.START_WHEN])
        if 2 <= c <= 4 and _idle(_prev_owner(F, c), float(j)) and not _lower_starts_on(F, BS, n, j, c):
            return True
    return False


@njit
def utc_fields(t_abs: float) -> tuple[int, int, int, int]:
    """(tm_min, tm_hour, tm_mday, tm_mon) of time.gmtime(t_abs): ``t_abs`` s since 1970 floored to
    whole seconds, as CPython does; the date by the proleptic Gregorian calendar (days -> civil)."""
    secs = int(math.floor(t_abs))
    days = secs // 86400
    rem = secs - days * 86400
    z = days + 719468
    era = z // 146097
    doe = z - era * 146097
    yoe = (doe - doe // 1460 + doe // 36524 - doe // 146096) // 365
    doy = doe - (365 * yoe + yoe // 4 - yoe // 100)
    mp = (5 * doy + 2) // 153
    mday = doy - (153 * mp + 2) // 5 + 1
    mon = mp + 3 if mp < 10 else mp - 9
    return (rem % 3600) // 60, rem // 3600, mday, mon


@njit
def _utc_ready(F: np.ndarray, BS: np.ndarray, j: int) -> int:
    """Behavior._utc_ready (start_when 13): 1 on the first check at which every given field of the UTC
    time matches. Its side effect (the match remembered) is BS's UTC_MATCHED, as in Python."""
    mi, hr, md, mo = utc_fields(F[FL.M_PRESENT_TIME])
    ok = True
    for col, val in ((B.UTC_MIN, mi), (B.UTC_HOUR, hr), (B.UTC_DAY, md), (B.UTC_MONTH, mo)):
        want = BS[j, col]
        if want >= 0.0 and want != val:
            ok = False
            break
    fire = ok and BS[j, B.UTC_MATCHED] == 0.0
    BS[j, B.UTC_MATCHED] = 1.0 if ok else 0.0
    return 1 if fire else 0


@njit
def ready(F: np.ndarray, BS: np.ndarray, n: int, j: int) -> int:
    """Behavior.ready of behaviour ``j``: 1 its start condition is met, 0 not. Start_when 13 updates
    the behaviour's UTC match (as Python's does; ready is asked once a cycle of a waiting behaviour)."""
    c = int(BS[j, B.START_WHEN])
    if c == 0:
        return 1
    t = F[FL.T]
    if c == 12:
        return 1 if t - F[FL.T_LAST_COMMS] >= BS[j, B.WHEN_SECS] else 0
    if c == 9:
        return 1 if t - BS[j, B.T_PRIOR_START] >= BS[j, B.WHEN_SECS] else 0
    me = float(j)
    if c <= 4:
        if F[FL.CYCLE_INDEX] == 0.0:
            return 0
        if c == 1:
            ok = _idle(F[FL.PREV_HDG_OWNER], me) and _idle(F[FL.PREV_PITCH_OWNER], me) \
                and _idle(F[FL.PREV_BPUMP_OWNER], me) and not _starting_on_idle(F, BS, n, j)
            return 1 if ok else 0
        ok = _idle(_prev_owner(F, c), me) and not _lower_starts_on(F, BS, n, j, c)
        return 1 if ok else 0
    if c == 6:
        return 1 if t - BS[j, B.T_ENDED] >= BS[j, B.WHEN_SECS] else 0
    if c == 7:
        d = F[FL.M_DIST_TO_WPT]
        return 1 if 0.0 <= d < BS[j, B.WHEN_WPT_DIST] else 0
    if c == 8:
        return 1 if F[FL.X_HIT_A_WAYPOINT] != 0.0 else 0
    if c == 10:
        ok = t - BS[j, B.T_PRIOR_START] >= BS[j, B.WHEN_SECS] and F[FL.CYCLE_INDEX] > 0.0 \
            and _idle(F[FL.PREV_BPUMP_OWNER], me)
        return 1 if ok else 0
    if c == 13:
        return _utc_ready(F, BS, j)
    return 0


@njit
def stop_condition(F: np.ndarray, BS: np.ndarray, n: int, j: int, code: int) -> bool:
    """Behavior.stop_condition of behaviour ``j`` for the stop_when ``code`` (timed from its activation)."""
    t = F[FL.T]
    if code == 6 or code == 9:
        return t - BS[j, B.T_STARTED] >= BS[j, B.WHEN_SECS]
    if code == 7:
        d = F[FL.M_DIST_TO_WPT]
        return 0.0 <= d < BS[j, B.WHEN_WPT_DIST]
    if code == 8:
        return F[FL.X_HIT_A_WAYPOINT] != 0.0
    if 1 <= code <= 4:
        if code == int(BS[j, B.START_WHEN]):
            return ready(F, BS, n, j) == 1
        if F[FL.CYCLE_INDEX] == 0.0:  # base._idle
            return False
        me = float(j)
        if code == 1:
            return _idle(F[FL.PREV_HDG_OWNER], me) and _idle(F[FL.PREV_PITCH_OWNER], me) \
                and _idle(F[FL.PREV_BPUMP_OWNER], me)
        return _idle(_prev_owner(F, code), me)
    if code == 12:
        return t - F[FL.T_LAST_COMMS] >= BS[j, B.WHEN_SECS]
    return False
