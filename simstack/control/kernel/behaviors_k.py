"""The layered behaviours compiled: FlightSoftware._behaviors_step over the arrays F, BK, BS, BD.

Why: in a cycle where nothing is reported the behaviours only make requests (heading, fin, pitch,
pump, the surface kit) and move their own counters; that is all done here, by the very steps the
Python classes of :mod:`simstack.control.behaviors` call (:mod:`simstack.control.kernel.behavior_kinds_k`),
so the requests are equal by construction. The yo's inflections (~270 a day on nsb3) are flown here
too: their events become rows of the event buffer ``EV``
(:func:`simstack.control.kernel.events_k.kernel_events` hands them to Python). Wherever the Python
code would report anything else or change a behaviour's WAITING / ACTIVE / DONE state (an activation, a completion, an event, a waypoint set or
cleared, an abort, the mission's end) or meets a case the kernel does not fly (a behaviour class
without a kind), :func:`behaviors_step` returns ``WAKE`` at once and the caller rolls
the arrays back and lets the Python flight software fly the cycle. Owners are positions in
``fs.cycle_list`` (float): -1 none, -2 the flight software's own holder.
"""

from __future__ import annotations

import numpy as np

from simstack.control.flight_api import RUNNING
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel import fs_layout as FL
from simstack.control.kernel.behavior_api_k import count_idle, reset_requests
from simstack.control.kernel.behavior_kinds_k import (abend_step, drift_step, goto_list_step, goto_wpt_step,
                                                      heading_list_step, leg_once_step, nop_step,
                                                      prepare_step, set_heading_step, surface_step, yo_step)
from simstack.control.kernel.behavior_start_k import ready, stop_condition
from simstack.jit import njit

__all__ = ["OK", "WAKE", "behaviors_step", "ready", "stop_condition"]  # the last two re-exported

OK = 0
WAKE = 1


@njit
def behaviors_step(F: np.ndarray, BK: np.ndarray, BS: np.ndarray, BD: np.ndarray, EV: np.ndarray) -> int:
    """FlightSoftware._behaviors_step for a cycle in which nothing is reported but the yo's inflections
    (rows of the event buffer ``EV``, counted in ``F[EV_LEN]``): OK (F, BS, EV updated) or WAKE (the
    Python flight software must fly this cycle; F, BS and EV may be half written).

    The first-fix wait, the abort sequence, a mission without behaviours and a stopped mission wake
    at once: they are rare and the Python code reports on them.
    """
    n = BK.shape[0]
    if F[FL.HAS_ORIGIN] == 0.0 or F[FL.ABORT_PHASE] != 0.0 or n == 0 or F[FL.STATUS] != RUNNING:
        return WAKE
    reset_requests(F)
    for j in range(n):
        st = BS[j, B.STATE]
        if BK[j] == B.KIND_UNKNOWN and st != B.DONE:
            return WAKE  # its ready() / step() are Python's alone
        if st == B.WAITING:
            if ready(F, BS, n, j) != 0:
                return WAKE  # it activates: an event
        elif st == B.ACTIVE:
            # each kind's step called from here, not from a dispatch function: a compiled call that is
            # not inlined costs numba's reference counting on its arrays (0.375 -> 0.262 us a cycle)
            k = BK[j]
            if k == B.KIND_ABEND:
                r = abend_step(F, BS, j)
            elif k == B.KIND_SURFACE:
                r = surface_step(F, BS, j)
            elif k == B.KIND_GOTO_LIST:
                r = goto_list_step(F, BS, BD, j)
            elif k == B.KIND_YO:
                r = yo_step(F, BS, EV, j)
            elif k == B.KIND_PREPARE_TO_DIVE:
                r = prepare_step(F, BS, j)
            elif k == B.KIND_GOTO_WPT:
                r = goto_wpt_step(F, BS, j)
            elif k == B.KIND_SET_HEADING:
                r = set_heading_step(F, BS, n, j)
            elif k == B.KIND_HEADING_LIST:
                r = heading_list_step(F, BS, BD, j)
            elif k == B.KIND_DRIFT_AT_DEPTH:
                r = drift_step(F, BS, j)
            elif k == B.KIND_NOP_CMDS:
                r = nop_step(F, BS, j)
            else:  # dive_to, climb_to (the unknown kind woke above)
                r = leg_once_step(F, BS, j)
            if r != OK:
                return WAKE
    if count_idle(F):
        return WAKE  # the stack-idle mission end
    return OK
