"""The true current along the track: the plan, the re-plan decision, the current from the plan.

Why a plan: a field call costs tens of µs, as much as a vectorised call on 16 points; so the driver
predicts its own track ``current_plan_s`` ahead (present glide, heading and turn rate, depth clamped
to the surface and seafloor), takes the current there and ``PLAN_DZ_M`` deeper in one call (the depth
gradient), and interpolates at each sub-step's midpoint (``PLAN``, rows ``PLAN_X`` .. ``PLAN_VZ`` of
:mod:`drivers.kernel.layout`); the plan is redone when it runs out or the truth leaves it by more
than the tolerances. A :class:`simstack.ocean.UniformCurrent` (``P[FIELD_KIND] == 0``) is planned
here with its constant (u, v). Any other field needs its own Python ``velocity`` call (numpy's exp /
tanh differ from libm's in the last bit): the re-plan writes the predicted track into PLAN's
request rows and returns ``NEED_PLAN``; the caller answers with the field's call on exactly those
points (:func:`drivers.current_sampling.answer_plan`) and flies the sub-step (or the cycle) again,
which then takes the answer. Units: m, s, m/s.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.kernel.layout import PLAN_DZ_M
from drivers.kernel.glide_k import node_turn_rate
from drivers.kernel.layout import (CURRENT_CALLS, CURRENT_POINTS, FIELD_DT, FIELD_KIND, FIELD_U, FIELD_V, FIN_POS,
                                   GAMMA, NEED_PLAN, OK, PLAN_AU0, PLAN_AU1, PLAN_AV0, PLAN_AV1, PLAN_DT,
                                   PLAN_INV_DT, PLAN_POINTS, PLAN_REQ, PLAN_RT, PLAN_RX, PLAN_RY, PLAN_RZ, PLAN_T0,
                                   PLAN_T1, PLAN_U, PLAN_UZ, PLAN_V, PLAN_VZ, PLAN_X, PLAN_Y, PLAN_Z, PSI,
                                   REQ_ANSWERED, REQ_ASKED, REQ_NONE, STALLED, T, TOL_XY, TOL_Z, U, UC, UH, VC, W,
                                   WAKE, WATER_DEPTH, X, Y, Z)
from simstack.jit import njit

_DZ = PLAN_DZ_M  #: m: the plan's depth offset for the gradient (a compile-time constant)


@njit
def _track(D: np.ndarray, P: np.ndarray, PLAN: np.ndarray, rx: int, ry: int, rz: int) -> None:
    """The predicted track into PLAN's rows ``rx``, ``ry``, ``rz``: x, y, z (m, z
    clamped to the surface and seafloor) at the plan's points, with the present glide and turn."""
    n = int(P[PLAN_POINTS])
    dt = P[PLAN_DT]
    uh, w, psi = D[UH], D[W], D[PSI]
    r = node_turn_rate(P, D[U], uh, D[GAMMA], D[STALLED], D[FIN_POS])  # _turn_rate()
    uc, vc = D[UC], D[VC]
    x, y, z = D[X], D[Y], D[Z]
    floor_m = D[WATER_DEPTH]
    PLAN[rx, 0] = x
    PLAN[ry, 0] = y
    PLAN[rz, 0] = z
    rdt = r * dt
    wdt = w * dt
    for k in range(1, n):
        pm = psi + rdt * (k - 0.5)
        x += (uh * math.sin(pm) + uc) * dt
        y += (uh * math.cos(pm) + vc) * dt
        zk = z + wdt * k
        PLAN[rx, k] = x
        PLAN[ry, k] = y
        PLAN[rz, k] = 0.0 if zk < 0.0 else (floor_m if zk > floor_m else zk)


@njit
def _planned(D: np.ndarray, P: np.ndarray, t0: float) -> None:
    """The counters and the plan's time span, after a plan is taken."""
    n = int(P[PLAN_POINTS])
    D[CURRENT_CALLS] += 1.0
    D[CURRENT_POINTS] += 2.0 * n
    D[PLAN_T0] = t0
    D[PLAN_T1] = t0 + P[PLAN_DT] * (n - 1)


@njit
def plan_current(D: np.ndarray, P: np.ndarray, PLAN: np.ndarray) -> int:
    """``OK``, or ``NEED_PLAN`` (the request written, see the module).

    A UniformCurrent: the current at every point is the constant u, v (the gradient (u - u) / dz = 0).
    Any other field: the answer Python gave for exactly this track, if it has; else the request."""
    n = int(P[PLAN_POINTS])
    t0 = D[T]
    if P[FIELD_KIND] == 0.0:
        _track(D, P, PLAN, PLAN_X, PLAN_Y, PLAN_Z)
        fu, fv = P[FIELD_U], P[FIELD_V]
        for k in range(n):
            PLAN[PLAN_U, k] = fu
            PLAN[PLAN_V, k] = fv
            PLAN[PLAN_UZ, k] = (fu - fu) / _DZ
            PLAN[PLAN_VZ, k] = (fv - fv) / _DZ
        _planned(D, P, t0)
        return OK
    _track(D, P, PLAN, PLAN_X, PLAN_Y, PLAN_Z)  # (a NEED_PLAN cycle is undone: the old plan comes back)
    answered = PLAN[PLAN_REQ, 0] == REQ_ANSWERED and PLAN[PLAN_REQ, 1] == t0
    ft = t0 + P[FIELD_DT]
    dt = P[PLAN_DT]
    for k in range(n):
        if answered and not (PLAN[PLAN_RT, k] == ft + dt * k and PLAN[PLAN_RX, k] == PLAN[PLAN_X, k]
                             and PLAN[PLAN_RY, k] == PLAN[PLAN_Y, k] and PLAN[PLAN_RZ, k] == PLAN[PLAN_Z, k]):
            answered = False
    if not answered:
        for k in range(n):
            PLAN[PLAN_RX, k] = PLAN[PLAN_X, k]
            PLAN[PLAN_RY, k] = PLAN[PLAN_Y, k]
            PLAN[PLAN_RZ, k] = PLAN[PLAN_Z, k]
            PLAN[PLAN_RT, k] = ft + dt * k
        PLAN[PLAN_REQ, 0] = REQ_ASKED
        PLAN[PLAN_REQ, 1] = t0
        return NEED_PLAN
    for k in range(n):  # the answer, as _plan_current takes its field call's u, v
        PLAN[PLAN_U, k] = PLAN[PLAN_AU0, k]
        PLAN[PLAN_V, k] = PLAN[PLAN_AV0, k]
        PLAN[PLAN_UZ, k] = (PLAN[PLAN_AU1, k] - PLAN[PLAN_AU0, k]) / _DZ
        PLAN[PLAN_VZ, k] = (PLAN[PLAN_AV1, k] - PLAN[PLAN_AV0, k]) / _DZ
    PLAN[PLAN_REQ, 0] = REQ_NONE
    _planned(D, P, t0)
    return OK


@njit
def plan_index(D: np.ndarray, P: np.ndarray, t: float) -> tuple[int, float]:
    """The plan's interval ``i`` at time ``t`` (s) and the fraction ``f`` into it (the last interval
    beyond the plan's end): where needs_plan and interpolate read the plan."""
    n2 = int(P[PLAN_POINTS]) - 2
    s = (t - D[PLAN_T0]) * P[PLAN_INV_DT]
    i = int(s)
    if i > n2:
        i = n2
    return i, s - i


@njit
def needs_plan(D: np.ndarray, P: np.ndarray, PLAN: np.ndarray, t_mid: float, t_now: float) -> bool:
    """The plan ran out before ``t_mid`` (s) or the truth at ``t_now`` left it by more than the tolerances."""
    if t_mid > D[PLAN_T1]:
        return True
    i, f = plan_index(D, P, t_now)
    pzi = PLAN[PLAN_Z, i]
    ez, tol = D[Z] - (pzi + f * (PLAN[PLAN_Z, i + 1] - pzi)), P[TOL_Z]
    if ez > tol or ez < -tol:
        return True
    pxi, pyi = PLAN[PLAN_X, i], PLAN[PLAN_Y, i]
    ex = D[X] - (pxi + f * (PLAN[PLAN_X, i + 1] - pxi))
    ey = D[Y] - (pyi + f * (PLAN[PLAN_Y, i + 1] - pyi))
    return (ex if ex >= 0.0 else -ex) + (ey if ey >= 0.0 else -ey) > P[TOL_XY]


@njit
def interpolate(D: np.ndarray, P: np.ndarray, PLAN: np.ndarray, t_mid: float, z_mid: float) -> None:
    """D[UC], D[VC] at ``t_mid`` (s) and true depth ``z_mid`` (m) from the plan: linear along it, plus the
    depth gradient times the true minus the planned depth."""
    i, f = plan_index(D, P, t_mid)
    pzi = PLAN[PLAN_Z, i]
    ez = z_mid - (pzi + f * (PLAN[PLAN_Z, i + 1] - pzi))  # true minus planned depth
    ui, vi, uzi, vzi = PLAN[PLAN_U, i], PLAN[PLAN_V, i], PLAN[PLAN_UZ, i], PLAN[PLAN_VZ, i]
    D[UC] = ui + f * (PLAN[PLAN_U, i + 1] - ui) + ez * (uzi + f * (PLAN[PLAN_UZ, i + 1] - uzi))
    D[VC] = vi + f * (PLAN[PLAN_V, i + 1] - vi) + ez * (vzi + f * (PLAN[PLAN_VZ, i + 1] - vzi))


@njit
def current_at(D: np.ndarray, P: np.ndarray, PLAN: np.ndarray, t_mid: float, t_now: float, z_mid: float) -> int:
    """D[UC], D[VC] at ``t_mid`` (s) and true depth ``z_mid`` (m) from the plan, re-planned first if it ran
    out or the truth left it by more than the tolerances (``WAKE`` when that re-plan needs Python's field)."""
    if needs_plan(D, P, PLAN, t_mid, t_now) and plan_current(D, P, PLAN) != OK:
        return WAKE
    interpolate(D, P, PLAN, t_mid, z_mid)
    return OK
