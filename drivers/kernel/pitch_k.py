"""The pitch as a damped oscillator about the trim pitch, solved exactly: pitch'' + 2 zeta wn pitch' +
wn^2 (pitch - T(t)) = 0 for a ramp or parabola T.

Why closed forms: the pitch is the one state of the driver with an exact solution (a linear
second-order system); the sub-steps take it at their middle and end and inside the stall-kink
search. Constants ``P[OSC_SIGMA]`` (1/s), ``P[OSC_OMEGA_D]`` (rad/s), ``P[OSC_INV_OMEGA_D]`` (s),
``P[OSC_WN2]`` (1/s^2), ``P[OSC_RAMP_K]`` (s) and the snap tolerances ``P[SNAP_PITCH]`` (rad),
``P[SNAP_RATE]`` (rad/s); :class:`drivers.pitch.PitchOscillator` is the view and holds the
derivations. Pitches are rad, rates rad/s, times s.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.kernel.layout import OSC_INV_OMEGA_D, OSC_OMEGA_D, OSC_RAMP_K, OSC_SIGMA, OSC_WN2, SNAP_PITCH, SNAP_RATE
from simstack.pymath_k import py_square
from simstack.jit import njit


@njit
def after_ramp(P: np.ndarray, pitch: float, rate: float, t0: float, t1: float, h: float) -> tuple[float, float]:
    """(pitch, rate) after ``h`` s, the static pitch ramping t0 -> t1."""
    c = (t1 - t0) / h
    off = P[OSC_RAMP_K] * c
    e0 = pitch - (t0 - off)
    q0 = rate - c
    sig, wd, iwd = P[OSC_SIGMA], P[OSC_OMEGA_D], P[OSC_INV_OMEGA_D]
    ex = math.exp(-sig * h)
    co = math.cos(wd * h)
    sn = math.sin(wd * h)
    e = ex * (e0 * co + (q0 + sig * e0) * iwd * sn)
    q = ex * (q0 * co - (P[OSC_WN2] * e0 + sig * q0) * iwd * sn)
    return t1 - off + e, c + q


@njit
def particular(P: np.ndarray, t0: float, tm: float, t1: float, h: float) -> tuple[float, float, float]:
    """(A, B, c2) of the parabola's particular solution A + B t + c2 t^2."""
    c2 = 2.0 * (t0 - 2.0 * tm + t1) / (h * h)
    c1 = (t1 - t0) / h - c2 * h
    sig, wn2 = P[OSC_SIGMA], P[OSC_WN2]
    B = c1 - 4.0 * sig * c2 / wn2
    return t0 - 2.0 * (c2 + sig * B) / wn2, B, c2


@njit
def after_parabola(P: np.ndarray, pitch: float, rate: float, t0: float, tm: float, t1: float, h: float,
                   tau: float) -> tuple[float, float]:
    """(pitch, rate) after ``tau`` s, the static pitch the parabola
    through t0, tm, t1 at 0, h/2, h."""
    A, B, c2 = particular(P, t0, tm, t1, h)
    sig, wn2 = P[OSC_SIGMA], P[OSC_WN2]
    e0 = pitch - A
    q0 = rate - B
    ex = math.exp(-sig * tau)
    wd, iwd = P[OSC_OMEGA_D], P[OSC_INV_OMEGA_D]
    co = math.cos(wd * tau)
    sn = math.sin(wd * tau)
    e = ex * (e0 * co + (q0 + sig * e0) * iwd * sn)
    q = ex * (q0 * co - (wn2 * e0 + sig * q0) * iwd * sn)
    return A + B * tau + c2 * tau * tau + e, B + 2.0 * c2 * tau + q


@njit
def free_swing(P: np.ndarray, pitch: float, rate: float, t: float, h: float) -> tuple[float, float, float, float]:
    """(pitch, rate) after ``h`` and ``2 h`` s about a constant static
    pitch ``t`` (after_ramp's arithmetic with c = off = 0.0, the subtractions of 0.0 kept: they keep
    the signs of zeros)."""
    c = off = 0.0
    sig, wd, iwd, wn2 = P[OSC_SIGMA], P[OSC_OMEGA_D], P[OSC_INV_OMEGA_D], P[OSC_WN2]
    ex = math.exp(-sig * h)
    co = math.cos(wd * h)
    sn = math.sin(wd * h)
    e0 = pitch - (t - off)
    q0 = rate - c
    e = ex * (e0 * co + (q0 + sig * e0) * iwd * sn)
    q = ex * (q0 * co - (wn2 * e0 + sig * q0) * iwd * sn)
    pm, qm = t - off + e, c + q
    e0 = pm - (t - off)
    q0 = qm - c
    e = ex * (e0 * co + (q0 + sig * e0) * iwd * sn)
    q = ex * (q0 * co - (wn2 * e0 + sig * q0) * iwd * sn)
    return pm, qm, t - off + e, c + q


@njit
def parabola_nodes(P: np.ndarray, pitch: float, rate: float, t0: float, tm: float, t1: float,
                   h: float) -> tuple[float, float, float, float]:
    """(pitch, rate) at ``h / 2`` and at ``h``, the coefficients once."""
    A, B, c2 = particular(P, t0, tm, t1, h)
    sig, wn2 = P[OSC_SIGMA], P[OSC_WN2]
    e0 = pitch - A
    q0 = rate - B
    wd, iwd = P[OSC_OMEGA_D], P[OSC_INV_OMEGA_D]
    ke, kq = (q0 + sig * e0) * iwd, (wn2 * e0 + sig * q0) * iwd
    tau = 0.5 * h
    ex = math.exp(-sig * tau)
    co = math.cos(wd * tau)
    sn = math.sin(wd * tau)
    pm = A + B * tau + c2 * tau * tau + ex * (e0 * co + ke * sn)
    qm = B + 2.0 * c2 * tau + ex * (q0 * co - kq * sn)
    ex = math.exp(-sig * h)
    co = math.cos(wd * h)
    sn = math.sin(wd * h)
    return (pm, qm, A + B * h + c2 * h * h + ex * (e0 * co + ke * sn),
            B + 2.0 * c2 * h + ex * (q0 * co - kq * sn))


@njit
def snap_envelope(P: np.ndarray, e: float, q: float) -> float:
    """the free swing's envelope over the snap tolerances (> 1: keep
    integrating) for the rest ``e`` (rad) from the static pitch and its rate ``q`` (rad/s)."""
    sig, iwd, sp, sq = P[OSC_SIGMA], P[OSC_INV_OMEGA_D], P[SNAP_PITCH], P[SNAP_RATE]
    a = (e * e + py_square((q + sig * e) * iwd)) / (sp * sp)  # ** 2 as CPython: libm pow
    b = (q * q + py_square((P[OSC_WN2] * e + sig * q) * iwd)) / (sq * sq)
    return math.sqrt(a if a > b else b)


@njit
def time_to_snap(P: np.ndarray, e: float, q: float) -> float:
    """seconds until the swing's envelope is within the snap
    tolerances (0: now). (Python may pass the envelope it cached; it is this one, recomputed.)"""
    env = snap_envelope(P, e, q)
    return math.log(env) / P[OSC_SIGMA] if env > 1.0 else 0.0
