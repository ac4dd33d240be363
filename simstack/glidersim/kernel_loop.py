"""The compiled cycle loop: many glider cycles in one call, the runner's loop over flat arrays.

Why: a cycle of the Python runner costs ~50 us, almost all of it the interpreter's. This loop does
what :meth:`simstack.glidersim.runner._Flight.fly` does -- sense, the flight software's cycle, the
commands that changed to the actuators, ``advance`` one cycle, the distances sampled every
``TRUTH_EVERY`` cycles (every cycle when something records or watches, each cycle's record row
then written to a buffer the caller hands on) -- calling the compiled
driver (:mod:`drivers.kernel`) and flight software (:mod:`simstack.control.kernel`), which do the
Python code's floating-point operations bit for bit. It holds no state of its own: everything is in
the arrays the caller packed (:mod:`simstack.glidersim.compiled`).

A cycle that a kernel function cannot fly (``WAKE``: an event, a behaviour starting, a fix ...) is
undone -- every array is restored to the cycle's start -- and the loop returns; the Python runner
flies that cycle and calls the loop again. A cycle that re-plans the current in a field only Python
can evaluate (a gridded forecast, the jet) is undone the same way but returns ``NEED_PLAN`` with the
request in ``PLAN``'s request rows (kept): the caller answers it and calls the loop again, which
flies the cycle once more and takes the answer -- no Python cycle, no unpacking.

``RN`` (float64, the ``RN_*`` names below): the runner's own numbers -- the cycle count, the
distances flown, the last positions, the end time, the frames.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.kernel import layout as L
from drivers.kernel.advance_k import advance, send
from drivers.kernel.sense_k import sense
from simstack.control.kernel import fs_layout as FL
from simstack.control.kernel.cycle_k import fs_cycle
from simstack.ddmm_k import ddmm_to_deg_scalar, deg_to_ddmm_scalar
from drivers.protocol import C_SIZE, R_SIZE
from simstack.pymath_k import py_hypot  # CPython's math.hypot: numba's (libm's) differs in the last bit
from simstack.jit import njit

__all__ = ["fly_cycles", "RN_SIZE", "LIMIT", "WAKE", "END_TIME", "NEED_PLAN", "V_SIZE"]

# -- RN: the runner's numbers
RN_N = 0  #: cycles flown (the runner's n)
RN_STEP_S = 1  #: s: u_cycle_time + the computer's overrun
RN_T_MAX = 2  #: s: max_mission_s (inf: none)
RN_TRUTH_EVERY = 3  #: the truth is sampled every this many cycles
RN_DIST_TRUE = 4  #: m
RN_DIST_DR = 5  #: m
RN_HAVE_PREV_T = 6  #: 0/1: a true position has been sampled (the runner's prev_tx is not None)
RN_PREV_TX = 7  #: m, in the flight software's frame
RN_PREV_TY = 8
RN_PREV_DX = 9  #: m: the believed position at the last cycle
RN_PREV_DY = 10
RN_DR_ERR = 11  #: m
RN_SAME_FRAME = 12  #: 0/1: the driver's frame is the flight software's LMC frame
RN_FS_LAT0 = 13  #: deg: the flight software's origin
RN_FS_LON0 = 14
RN_FS_MLAT = 15  #: m per degree there
RN_FS_MLON = 16
RN_KERNEL_CYCLES = 17  #: cycles flown here (for the run's meta)
RN_FULL = 18  #: 0/1: something records or watches: every cycle is observed and its row written to ROWS
RN_ROWS = 19  #: rows written to ROWS in this call (the caller hands them on and sets it to 0)
RN_SIZE = 24

# -- the row's sources (RMAP[field] = (source, index)): the arrays a record field is read from
SRC_F = 0  #: the flight software's F (fs.* and dr.* sources, some run.* ones)
SRC_R = 1  #: the readings R (sensor.*)
SRC_D = 2  #: the driver's D (truth.* read as they are)
SRC_V = 3  #: the values computed for the row (V_* below)
# -- V: the values the row computes (as the runner's _observe and the driver's truth_row compute them)
V_T_S = 0  #: s: fs.t
V_M_LAT = 1  #: DDMM: the dead-reckoned position
V_M_LON = 2
V_CYCLE_TIME = 3  #: s: the cycle's length (u_cycle_time + overrun)
V_DR_ERR = 4  #: m
V_XS_LAT = 5  #: DDMM: the true position
V_XS_LON = 6
V_XS_X = 7  #: m: the true position in the flight software's frame
V_XS_Y = 8
V_SIZE = 9

# -- what fly_cycles returns
LIMIT = 0  #: n_max cycles flown
WAKE = 1  #: the next cycle is the Python runner's (nothing of it was kept)
END_TIME = 2  #: max_mission_s reached after the last cycle's reading (the runner's _ending)
NEED_PLAN = 3  #: the next cycle re-plans the current in a field only Python evaluates: answer, call again


@njit
def _sample_truth(D: np.ndarray, P: np.ndarray, F: np.ndarray, RN: np.ndarray) -> None:
    """The runner's ``_observe`` up to the row: the true distance, the DR distance, the DR error.

    The true position in the flight software's frame: the driver's x, y when the frames are the same,
    else through the DDMM lat / lon the truth row reports, as the runner converts it."""
    tx, ty = D[L.X], D[L.Y]
    if RN[RN_SAME_FRAME] == 0.0:
        lat = P[L.LAT0] + ty / P[L.M_LAT]
        lon = P[L.LON0] + tx / P[L.M_LON]
        tx = (ddmm_to_deg_scalar(deg_to_ddmm_scalar(lon)) - RN[RN_FS_LON0]) * RN[RN_FS_MLON]
        ty = (ddmm_to_deg_scalar(deg_to_ddmm_scalar(lat)) - RN[RN_FS_LAT0]) * RN[RN_FS_MLAT]
    if RN[RN_HAVE_PREV_T] != 0.0:
        RN[RN_DIST_TRUE] += py_hypot(tx - RN[RN_PREV_TX], ty - RN[RN_PREV_TY])
    RN[RN_PREV_TX] = tx
    RN[RN_PREV_TY] = ty
    RN[RN_HAVE_PREV_T] = 1.0
    dx, dy = F[FL.DR_X], F[FL.DR_Y]
    if F[FL.GPS_FIX] == 0.0:
        RN[RN_DIST_DR] += py_hypot(dx - RN[RN_PREV_DX], dy - RN[RN_PREV_DY])
    RN[RN_PREV_DX] = dx
    RN[RN_PREV_DY] = dy
    RN[RN_DR_ERR] = py_hypot(dx - tx, dy - ty)


@njit
def _behavior_code(F: np.ndarray, BIDX: np.ndarray) -> int:
    """FlightSoftware.x_behavior as a code: 2 + the position in cycle_list of the top of the last
    cycle's owners (the lowest mission index ``BIDX``; the first of equals), 1 "abort" in the abort
    phase, 0 none."""
    top = -1
    for k in (FL.PREV_HDG_OWNER, FL.PREV_PITCH_OWNER, FL.PREV_BPUMP_OWNER):
        o = int(F[k])
        if o >= 0 and (top < 0 or BIDX[o] < BIDX[top]):
            top = o
    if top >= 0:
        return top + 2
    return 1 if F[FL.ABORT_PHASE] != 0.0 else 0


@njit
def _write_row(D: np.ndarray, P: np.ndarray, R: np.ndarray, F: np.ndarray, RN: np.ndarray, V: np.ndarray,
               RMAP: np.ndarray, ROWS: np.ndarray, BEH: np.ndarray, BIDX: np.ndarray) -> None:
    """The cycle's record row (RowBuilder.row of the runner's _observe, after :func:`_sample_truth`)
    into ``ROWS[RN_ROWS]``, each field from ``RMAP``'s (source, index); its x_behavior code to ``BEH``."""
    V[V_T_S] = F[FL.T]
    V[V_M_LAT] = deg_to_ddmm_scalar(F[FL.LAT0] + F[FL.DR_Y] / F[FL.M_PER_LAT])
    V[V_M_LON] = deg_to_ddmm_scalar(F[FL.LON0] + F[FL.DR_X] / F[FL.M_PER_LON])
    V[V_CYCLE_TIME] = RN[RN_STEP_S]
    V[V_DR_ERR] = RN[RN_DR_ERR]
    V[V_XS_LAT] = deg_to_ddmm_scalar(P[L.LAT0] + D[L.Y] / P[L.M_LAT])
    V[V_XS_LON] = deg_to_ddmm_scalar(P[L.LON0] + D[L.X] / P[L.M_LON])
    V[V_XS_X] = RN[RN_PREV_TX]
    V[V_XS_Y] = RN[RN_PREV_TY]
    i = int(RN[RN_ROWS])
    for j in range(RMAP.shape[0]):
        src, k = RMAP[j, 0], RMAP[j, 1]
        if src == SRC_F:
            ROWS[i, j] = F[k]
        elif src == SRC_R:
            ROWS[i, j] = R[k]
        elif src == SRC_D:
            ROWS[i, j] = D[k]
        else:
            ROWS[i, j] = V[k]
    BEH[i] = _behavior_code(F, BIDX)
    RN[RN_ROWS] = i + 1


@njit
def fly_cycles(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, PLAN: np.ndarray, Q: np.ndarray,
               F: np.ndarray, BK: np.ndarray, BS: np.ndarray, BD: np.ndarray, EV: np.ndarray, RN: np.ndarray,
               SENT: np.ndarray, RMAP: np.ndarray, ROWS: np.ndarray, BEH: np.ndarray, BIDX: np.ndarray,
               n_max: int) -> int:
    """Fly up to ``n_max`` cycles; returns LIMIT, WAKE or END_TIME (see the module docstring).

    ``SENT`` (C_SIZE): the command values last sent to the driver (nan: never), as the runner's
    ``sent`` dict: only the commands that differ are sent (re-sending a target changes nothing).
    With ``RN[RN_FULL]`` (something records or watches; ``RN[RN_TRUTH_EVERY]`` is then 1, as the
    runner observes every cycle) each cycle's record row goes to ``ROWS`` (float64 [>= n_max, fields],
    the fields' sources in ``RMAP``, int64 [fields, 2]) and its x_behavior code to ``BEH`` (int64;
    ``BIDX``: the mission index of each behaviour of cycle_list), from ``RN[RN_ROWS]`` on; a cycle
    undone (WAKE) leaves no row. The caller hands the rows on after each call.
    ``EV``: the event buffer (``FSArrays.EV``): the events the kernel flies itself (the yo's
    inflections) are appended, ``F[EV_LEN]`` rows; a cycle that adds one is observed as the runner
    observes every cycle with events; the caller drains it after each call, before a Python cycle."""
    R = np.empty(R_SIZE)
    V = np.empty(V_SIZE)
    full = RN[RN_FULL] != 0.0
    C = np.empty(C_SIZE)
    changed = np.zeros(C_SIZE, dtype=np.bool_)
    D0, Q0, PLAN0, F0, BS0, RN0, SENT0 = D.copy(), Q.copy(), PLAN.copy(), F.copy(), BS.copy(), RN.copy(), SENT.copy()
    step_s, t_max, every = RN[RN_STEP_S], RN[RN_T_MAX], int(RN[RN_TRUTH_EVERY])
    for _ in range(n_max):
        D0[:] = D
        nq = int(D[L.Q_LEN])  # (rows past the queue's length are not state: nothing reads them)
        Q0[:nq] = Q[:nq]
        PLAN0[:L.PLAN_ROWS] = PLAN[:L.PLAN_ROWS]  # (the request rows are the caller's, never restored)
        F0[:] = F
        BS0[:] = BS
        RN0[:] = RN
        SENT0[:] = SENT
        sense(D, P, R)
        status = fs_cycle(F, R, C, BK, BS, BD, EV)
        ended = False
        if status == L.OK:
            n = int(RN[RN_N])
            t = F[FL.T]
            # (the runner observes every cycle with events: here the kernel's own, rows added to EV)
            if n % every == 0 or t >= t_max or F[FL.EV_LEN] != F0[FL.EV_LEN]:
                _sample_truth(D, P, F, RN)
                ended = t >= t_max
                if full:
                    _write_row(D, P, R, F, RN, V, RMAP, ROWS, BEH, BIDX)
            else:
                if F[FL.GPS_FIX] == 0.0:
                    RN[RN_DIST_DR] += py_hypot(F[FL.DR_X] - RN[RN_PREV_DX], F[FL.DR_Y] - RN[RN_PREV_DY])
                RN[RN_PREV_DX] = F[FL.DR_X]
                RN[RN_PREV_DY] = F[FL.DR_Y]
            RN[RN_N] = n + 1
            RN[RN_KERNEL_CYCLES] += 1.0
            if ended:
                return END_TIME
            any_changed = False
            for j in range(C_SIZE):
                c = C[j]
                ch = not (SENT[j] == c)
                changed[j] = ch
                if ch:
                    SENT[j] = c
                    any_changed = True
                    if not math.isfinite(c):
                        status = L.WAKE  # the Python driver refuses it, naming the command
            if status == L.OK and any_changed:
                status = send(D, P, Q, C, changed)
            if status == L.OK:
                status = advance(D, P, TA, TF, PLAN, Q, step_s)
        if status != L.OK:
            asked = PLAN[L.PLAN_REQ, 0] == L.REQ_ASKED
            D[:] = D0
            Q[:nq] = Q0[:nq]
            PLAN[:L.PLAN_ROWS] = PLAN0[:L.PLAN_ROWS]  # (the request rows stay: the caller answers them)
            F[:] = F0
            BS[:] = BS0
            RN[:] = RN0
            SENT[:] = SENT0
            return NEED_PLAN if asked else WAKE
    return LIMIT
