"""The heading autopilot and the pitch servo over ``F``: one definition for both engines.

Why: the fin PID and the battery servo run every cycle; :mod:`simstack.control.autopilot`'s classes
are views of the ``AP_*`` / ``SV_*`` fields of :mod:`simstack.control.kernel.fs_layout` and call
these, and so does the compiled cycle.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.control.kernel.fs_layout import (AP_DEADBAND, AP_FIN_MAX, AP_INT_CLIMB, AP_INT_DIVE, AP_KD, AP_KI,
                                               AP_KP, SV_DEADBAND, SV_GAIN, SV_HI, SV_LO, SV_MAX_STEP, SV_SETTLED)
from simstack.jit import njit

__all__ = ["wrap_pi", "ap_reset", "ap_fin", "servo_battpos"]

TWO_PI = 2.0 * math.pi


@njit
def wrap_pi(a: float) -> float:
    """An angle difference (rad) wrapped into (-pi, pi]. ``np.fmod`` because numba has no
    ``math.fmod``; fmod is exact, so any correct implementation gives the same float."""
    a = np.fmod(a, TWO_PI)
    if a > math.pi:
        a -= TWO_PI
    elif a <= -math.pi:
        a += TWO_PI
    return a


@njit
def ap_reset(F: np.ndarray) -> None:
    """Both integrals (dive, climb) cleared (a new heading owner)."""
    F[AP_INT_DIVE] = 0.0
    F[AP_INT_CLIMB] = 0.0


@njit
def ap_fin(F: np.ndarray, c_heading: float, m_heading: float, hdg_rate: float, dt: float, freeze: bool,
           climbing: bool) -> float:
    """The fin command (rad): c_fin = Kp e + Ki int(e) dt - Kd r from the heading error e (rad),
    the heading rate r (rad/s) and the dive or climb integral (rad s), clipped to +-fin_max; the
    integral holds while ``freeze`` (inflection holdoff, the surface) or the fin is saturated."""
    e = c_heading - m_heading
    if e > math.pi or e <= -math.pi:
        e = wrap_pi(e)
    db = F[AP_DEADBAND]
    if -db < e < db:
        e = 0.0
    k = AP_INT_CLIMB if climbing else AP_INT_DIVE
    u = F[AP_KP] * e + F[AP_KI] * F[k] - F[AP_KD] * hdg_rate
    fm = F[AP_FIN_MAX]
    if u > fm:
        u = fm
    elif u < -fm:
        u = -fm
    elif not freeze and dt > 0.0:
        F[k] += e * dt
    return float(u)  # (uncompiled: a Python float, not numpy's)


@njit
def servo_battpos(F: np.ndarray, c_pitch: float, m_pitch: float, m_battpos: float, c_battpos: float,
                  motors_idle: bool, once: bool) -> float:
    """The new c_battpos (in) for the commanded pitch (rad); moves only when the motors rest and
    the error is outside the deadband; ``once`` (use_pitch 2) holds after settling."""
    if once and F[SV_SETTLED] != 0.0:
        return c_battpos
    e = c_pitch - m_pitch
    db = F[SV_DEADBAND]
    if -db < e < db:
        F[SV_SETTLED] = 1.0
        return c_battpos
    if not motors_idle:
        return c_battpos
    step = F[SV_GAIN] * e
    ms = F[SV_MAX_STEP]
    if step > ms:
        step = ms
    elif step < -ms:
        step = -ms
    b = m_battpos + step
    if b > F[SV_HI]:
        b = F[SV_HI]
    elif b < F[SV_LO]:
        b = F[SV_LO]
    return float(b)
