"""Rate-limited motors with deadbands (pump, battery, fin) over a motor's blocks of ``D`` and ``P``.

A Slocum motor does not jump to its command: the controller switches it on only when the error
|command - position| exceeds the deadband, then drives it at its finite speed until it is its stop
distance short of the command; the deep pump is slower pumping out against the sea pressure, as
rate / (1 + p / p_half). Motor ``m`` (0 pump, 1 battery, 2 fin) keeps its position, target and
moving flag (0.0 / 1.0) at ``D[PUMP_POS + 3 m + M_*]`` and its configuration at ``P[PUMP_MIN + 8 m +
C_*]`` (MIN, MAX, DEADBAND, RATE_P, RATE_M, PH, STOP); :class:`drivers.motors.Motor` is the view.
Units are the motor's own (cc, in, rad; per s; bar).
"""

from __future__ import annotations

import math

import numpy as np

from drivers.kernel.layout import (BATT, C_DEADBAND, C_MAX, C_MIN, C_PH, C_RATE_M, C_RATE_P, C_STOP, M_MOVING,
                                   M_POS, M_TARGET, PUMP, PUMP_MIN, PUMP_POS, T1, T2, T3)
from simstack.jit import njit


@njit
def motor_command(D: np.ndarray, P: np.ndarray, m: int, value: float) -> None:
    """the target ``value`` clipped to the limits; start moving outside the deadband.

    (A NaN command is the caller's to refuse: the actuators check commands before they get here.)"""
    d = PUMP_POS + 3 * m
    c = PUMP_MIN + 8 * m
    v = value
    lo, hi = P[c + C_MIN], P[c + C_MAX]
    v = lo if lo > v else v
    v = hi if hi < v else v
    D[d + M_TARGET] = v
    if abs(v - D[d + M_POS]) > P[c + C_DEADBAND]:
        D[d + M_MOVING] = 1.0


@njit
def motor_rate_at(P: np.ndarray, m: int, direction: float, p_bar: float) -> float:
    """speed (units/s) for a move in ``direction`` (sign) at ``p_bar`` (bar)."""
    c = PUMP_MIN + 8 * m
    if direction > 0.0:
        r = P[c + C_RATE_P]
        ph = P[c + C_PH]
        if ph > 0.0 and p_bar > 0.0:
            r = r / (1.0 + p_bar / ph)
        return r
    return P[c + C_RATE_M]


@njit
def motor_time_to_target(D: np.ndarray, P: np.ndarray, m: int, p_bar: float) -> float:
    """seconds until the motor stops (0 if it is not moving)."""
    d = PUMP_POS + 3 * m
    if D[d + M_MOVING] == 0.0:
        return 0.0
    err = D[d + M_TARGET] - D[d + M_POS]
    dd = abs(err) - P[PUMP_MIN + 8 * m + C_STOP]
    return (0.0 if 0.0 > dd else dd) / motor_rate_at(P, m, err, p_bar)


@njit
def motor_step(D: np.ndarray, P: np.ndarray, m: int, dt: float, p_bar: float) -> float:
    """move for ``dt`` s at ``p_bar`` (bar); return the time (s) spent moving."""
    d = PUMP_POS + 3 * m
    if D[d + M_MOVING] == 0.0:
        return 0.0
    err = D[d + M_TARGET] - D[d + M_POS]
    r = motor_rate_at(P, m, err, p_bar)
    move = r * dt
    dist = abs(err) - P[PUMP_MIN + 8 * m + C_STOP]
    if move >= dist:
        if dist > 0.0:
            D[d + M_POS] += dist if err > 0.0 else -dist
        D[d + M_MOVING] = 0.0
        return (dist if dist > 0.0 else 0.0) / r
    D[d + M_POS] += move if err > 0.0 else -move
    return dt


@njit
def static_pitch_in(D: np.ndarray, P: np.ndarray, tau: float, p_bar: float) -> float:
    """The trim pitch (rad) ``tau`` s ahead with the pump and battery
    moving on at their speeds at ``p_bar`` (bar), stopping where Motor.step would."""
    v0 = v1 = 0.0
    for m in (PUMP, BATT):
        d = PUMP_POS + 3 * m
        pos = D[d + M_POS]
        if D[d + M_MOVING] != 0.0:
            err = D[d + M_TARGET] - pos
            r = motor_rate_at(P, m, err, p_bar) * tau
            dist = abs(err) - P[PUMP_MIN + 8 * m + C_STOP]
            if r > dist:
                r = dist if dist > 0.0 else 0.0
            pos = pos + r if err > 0.0 else pos - r
        if m == PUMP:
            v0 = pos
        else:
            v1 = pos
    return math.atan(P[T1] * v0 + P[T2] * v1 + P[T3])
