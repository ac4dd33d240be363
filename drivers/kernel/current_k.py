"""The true current along the track compiled: :class:`drivers.current_sampling.CurrentSampling`.

Why: the sub-step loop takes the current at every sub-step's midpoint from the plan
(``PLAN``, rows ``PLAN_X`` .. ``PLAN_VZ`` of :mod:`drivers.kernel.layout`); in steady flight the plan
is re-made once a minute. A :class:`simstack.ocean.UniformCurrent` (``P[FIELD_KIND] == 0``) is re-planned
here with the field's constant (u, v) and the arithmetic of ``_plan_current`` (the predicted track,
the depth gradient (u - u) / PLAN_DZ_M); any other field needs its Python ``velocity`` call, so a
re-plan hands the cycle back (``WAKE``) and the Python driver makes it. Units: m, s, m/s.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.current_sampling import PLAN_DZ_M
from drivers.kernel.glide_k import node_turn_rate
from drivers.kernel.layout import (CURRENT_CALLS, CURRENT_POINTS, FIELD_KIND, FIELD_U, FIELD_V, FIN_POS, GAMMA,
                                   OK, PLAN_DT, PLAN_INV_DT, PLAN_POINTS, PLAN_T0, PLAN_T1, PLAN_U, PLAN_UZ,
                                   PLAN_V, PLAN_VZ, PLAN_X, PLAN_Y, PLAN_Z, PSI, STALLED, T, TOL_XY, TOL_Z, U,
                                   UC, UH, VC, W, WAKE, WATER_DEPTH, X, Y, Z)
from simstack.jit import njit

_DZ = PLAN_DZ_M  #: m: the plan's depth offset for the gradient (a compile-time constant)


@njit
def plan_current(D: np.ndarray, P: np.ndarray, PLAN: np.ndarray) -> int:
    """CurrentSampling._plan_current for a UniformCurrent (``OK``); any other field: ``WAKE``.

    The predicted track (x, y, z clamped to the surface and seafloor) at the plan's points, the
    current there and ``PLAN_DZ_M`` deeper (the constant u, v: the gradient (u - u) / dz = 0),
    and the call counters, as Python's vectorised call would count them."""
    if P[FIELD_KIND] != 0.0:
        return WAKE
    n = int(P[PLAN_POINTS])
    dt = P[PLAN_DT]
    t0 = D[T]
    uh, w, psi = D[UH], D[W], D[PSI]
    r = node_turn_rate(P, D[U], uh, D[GAMMA], D[STALLED], D[FIN_POS])  # _turn_rate()
    uc, vc = D[UC], D[VC]
    x, y, z = D[X], D[Y], D[Z]
    floor_m = D[WATER_DEPTH]
    PLAN[PLAN_X, 0] = x
    PLAN[PLAN_Y, 0] = y
    PLAN[PLAN_Z, 0] = z
    rdt = r * dt
    wdt = w * dt
    for k in range(1, n):
        pm = psi + rdt * (k - 0.5)
        x += (uh * math.sin(pm) + uc) * dt
        y += (uh * math.cos(pm) + vc) * dt
        zk = z + wdt * k
        PLAN[PLAN_X, k] = x
        PLAN[PLAN_Y, k] = y
        PLAN[PLAN_Z, k] = 0.0 if zk < 0.0 else (floor_m if zk > floor_m else zk)
    fu, fv = P[FIELD_U], P[FIELD_V]
    for k in range(n):
        PLAN[PLAN_U, k] = fu
        PLAN[PLAN_V, k] = fv
        PLAN[PLAN_UZ, k] = (fu - fu) / _DZ
        PLAN[PLAN_VZ, k] = (fv - fv) / _DZ
    D[CURRENT_CALLS] += 1.0
    D[CURRENT_POINTS] += 2.0 * n
    D[PLAN_T0] = t0
    D[PLAN_T1] = t0 + dt * (n - 1)
    return OK


@njit
def current_at(D: np.ndarray, P: np.ndarray, PLAN: np.ndarray, t_mid: float, t_now: float, z_mid: float) -> int:
    """CurrentSampling._current_at: D[UC], D[VC] at ``t_mid`` (s) and true depth ``z_mid`` (m) from
    the plan, re-planned first if it ran out or the truth left it by more than the tolerances
    (``WAKE`` when that re-plan needs Python's field)."""
    n2 = int(P[PLAN_POINTS]) - 2
    inv_dt = P[PLAN_INV_DT]
    if t_mid > D[PLAN_T1]:
        if plan_current(D, P, PLAN) != OK:
            return WAKE
    else:
        s = (t_now - D[PLAN_T0]) * inv_dt
        i = int(s)
        if i > n2:
            i = n2
        f = s - i
        pzi = PLAN[PLAN_Z, i]
        ez, tol = D[Z] - (pzi + f * (PLAN[PLAN_Z, i + 1] - pzi)), P[TOL_Z]
        if ez > tol or ez < -tol:
            if plan_current(D, P, PLAN) != OK:
                return WAKE
        else:
            pxi, pyi = PLAN[PLAN_X, i], PLAN[PLAN_Y, i]
            ex = D[X] - (pxi + f * (PLAN[PLAN_X, i + 1] - pxi))
            ey = D[Y] - (pyi + f * (PLAN[PLAN_Y, i + 1] - pyi))
            if (ex if ex >= 0.0 else -ex) + (ey if ey >= 0.0 else -ey) > P[TOL_XY]:
                if plan_current(D, P, PLAN) != OK:
                    return WAKE
    s = (t_mid - D[PLAN_T0]) * inv_dt
    i = int(s)
    if i > n2:
        i = n2
    f = s - i
    pzi = PLAN[PLAN_Z, i]
    ez = z_mid - (pzi + f * (PLAN[PLAN_Z, i + 1] - pzi))  # true minus planned depth
    ui, vi, uzi, vzi = PLAN[PLAN_U, i], PLAN[PLAN_V, i], PLAN[PLAN_UZ, i], PLAN[PLAN_VZ, i]
    D[UC] = ui + f * (PLAN[PLAN_U, i + 1] - ui) + ez * (uzi + f * (PLAN[PLAN_UZ, i + 1] - uzi))
    D[VC] = vi + f * (PLAN[PLAN_V, i + 1] - vi) + ez * (vzi + f * (PLAN[PLAN_VZ, i + 1] - vzi))
    return OK
