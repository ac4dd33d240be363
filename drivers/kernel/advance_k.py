"""The actuators and ``advance``: commands now or through the latency queue, the truth one step on.

Why here: both engines hand the flight software's changed commands to the motors and advance the truth
with these (:class:`drivers.actuators.Actuators`, :meth:`drivers.simdrvr.SimDriver.advance`). The
latency queue is ``Q`` (:mod:`drivers.kernel.layout`): ``D[Q_LEN]`` rows in due order, ``Q[i, Q_DUE]``
the seconds until row i acts, then one column per command (nan: not in that row). What a caller must
handle returns ``WAKE`` before anything changes that it could not roll back: a command that is not
finite (Python raises), a full queue (Python makes room), a step out of (0, 3600] s, a re-plan that
needs the field's Python call. Times are s.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.kernel.glide_k import flight
from drivers.kernel.layout import (AIR_PUMP, BATT, COMMAND_LATENCY, FIN, GPS_MAX_DEPTH, GPS_ON, GPS_UP_S, OK,
                                   PITCH, PUMP, PUMP_POS, Q_AIR, Q_BATTPOS, Q_COLS, Q_DUE, Q_FIN, Q_GPS,
                                   Q_LEN, Q_OIL, T, WAKE, Z)
from drivers.kernel.motors_k import motor_command
from drivers.kernel.substeps_k import integrate
from drivers.protocol import C_BATTPOS, C_DE_OIL_VOL, C_FIN, C_GPS_ON, C_SIZE
from simstack.jit import njit

MAX_ADVANCE_S = 3600.0  #: s: the longest step


@njit
def command(D: np.ndarray, P: np.ndarray, k: int, v: float) -> None:
    """One command now: ``k`` its index in the commands ``C`` (drivers.protocol), ``v`` its finite value
    (rad, in, cc, 0/1): a motor's target, or a switch (the GPS off forgets its time up)."""
    if k == C_FIN:
        motor_command(D, P, FIN, v)
    elif k == C_BATTPOS:
        motor_command(D, P, BATT, v)
    elif k == C_DE_OIL_VOL:
        motor_command(D, P, PUMP, v)
    elif k == C_GPS_ON:
        on = v != 0.0
        if not on:
            D[GPS_UP_S] = 0.0
        D[GPS_ON] = 1.0 if on else 0.0
    else:
        D[AIR_PUMP] = 1.0 if v != 0.0 else 0.0


@njit
def _q_col(k: int) -> int:
    """The column of ``Q`` that holds command ``k`` of ``C``."""
    if k == C_FIN:
        return Q_FIN
    if k == C_BATTPOS:
        return Q_BATTPOS
    if k == C_DE_OIL_VOL:
        return Q_OIL
    if k == C_GPS_ON:
        return Q_GPS
    return Q_AIR


@njit
def apply_row(D: np.ndarray, P: np.ndarray, Q: np.ndarray, i: int) -> None:
    """Queue row ``i``'s commands (nan columns: not in it): motor targets and switches now.
    (One row's commands touch different motors and switches: the order of Python's dict does not
    matter.)"""
    for k in range(C_SIZE):
        v = Q[i, _q_col(k)]
        if v == v:
            command(D, P, k, v)


@njit
def send(D: np.ndarray, P: np.ndarray, Q: np.ndarray, C: np.ndarray, changed: np.ndarray) -> int:
    """The commands ``C[k]`` whose ``changed[k]``: applied now without a latency,
    else a queue row due in ``P[COMMAND_LATENCY]`` s. WAKE (nothing changed) for a command that is
    not finite (Python raises) or a full queue."""
    n = 0
    for k in range(C_SIZE):
        if changed[k]:
            if not math.isfinite(C[k]):
                return WAKE
            n += 1
    lat = P[COMMAND_LATENCY]
    if lat <= 0.0:
        for k in range(C_SIZE):
            if changed[k]:
                command(D, P, k, C[k])
        return OK
    if n == 0:
        return OK
    qn = int(D[Q_LEN])
    if qn >= Q.shape[0]:
        return WAKE
    for j in range(Q_COLS):
        Q[qn, j] = math.nan
    Q[qn, Q_DUE] = lat
    for k in range(C_SIZE):
        if changed[k]:
            Q[qn, _q_col(k)] = C[k]
    D[Q_LEN] = qn + 1
    return OK


@njit
def due_rows(D: np.ndarray, Q: np.ndarray, dt: float) -> int:
    """How many queue rows fall due within the next ``dt`` s (the first ones: the queue is in due order)."""
    qn = int(D[Q_LEN])
    n_due = 0
    while n_due < qn and Q[n_due, Q_DUE] <= dt:
        n_due += 1
    return n_due


@njit
def drop_due(D: np.ndarray, Q: np.ndarray, n_due: int, dt: float) -> None:
    """The first ``n_due`` rows off the queue, the rest ``dt`` s closer; the freed rows empty (nan)."""
    qn = int(D[Q_LEN])
    for i in range(n_due, qn):
        for j in range(Q_COLS):
            Q[i - n_due, j] = Q[i, j]
        Q[i - n_due, Q_DUE] -= dt
    for i in range(qn - n_due, qn):
        for j in range(Q_COLS):
            Q[i, j] = math.nan
    D[Q_LEN] = qn - n_due


@njit
def advance(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, PLAN: np.ndarray, Q: np.ndarray,
            dt: float) -> int:
    """The truth ``dt`` s on: the queued commands due within it act where they fall due (between runs of
    sub-steps), the rest move ``dt`` closer; then the end of the step. OK / WAKE (dt out of (0, 3600]
    s: Python raises; a re-plan that needs the field's Python call)."""
    if not (dt > 0.0 and dt <= MAX_ADVANCE_S):
        return WAKE
    n_due = due_rows(D, Q, dt)
    t_end = D[T] + dt
    if n_due > 0:
        done = 0.0
        for i in range(n_due):
            off = Q[i, Q_DUE]
            if off > done:
                if integrate(D, P, TA, TF, PLAN, off - done) != OK:
                    return WAKE
                done = off
            apply_row(D, P, Q, i)
        if dt > done:
            if integrate(D, P, TA, TF, PLAN, dt - done) != OK:
                return WAKE
    elif integrate(D, P, TA, TF, PLAN, dt) != OK:
        return WAKE
    drop_due(D, Q, n_due, dt)
    end_of_step(D, P, TA, TF, t_end, dt)
    return OK


@njit
def end_of_step(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, t_end: float, dt: float) -> None:
    """The end of a step (over the present water depth): the clock to ``t_end`` (s), the glide at
    the end pitch, the GPS's time up with the antenna out (s)."""
    D[T] = t_end
    flight(D, P, TA, TF, D[PITCH], D[Z], D[PUMP_POS])
    if D[GPS_ON] != 0.0 and D[Z] < P[GPS_MAX_DEPTH]:
        D[GPS_UP_S] += dt
    else:
        D[GPS_UP_S] = 0.0
