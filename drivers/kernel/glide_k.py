"""The steady glide: net buoyancy, trim pitch, the glide from the pitch-indexed table, the turn rate.

Why here: the sub-step loop (:mod:`drivers.kernel.substeps_k`) takes the glide several times per
sub-step in either engine; over the flat arrays of :mod:`drivers.kernel.layout` numba compiles it.
The steady glide of Merckelbach et al. (2019) is sqrt|B| times a function of the pitch alone
(:func:`glide_tuple`); the heading rate is d psi / dt = U (K_fin fin + K_roll sin(roll) sign(gamma)).
While the dynamic glide flies (``D[DYN_ACTIVE]``) :func:`flight` sets only the steady tuple
(:mod:`drivers.kernel.dynamic_k` sets the glide). Units: N, m, s, rad, cc (the driver's).
"""

from __future__ import annotations

import math

import numpy as np

from drivers.kernel.layout import (ALPHA, AT_SURFACE, DYN_ACTIVE, EPS, FG, FIN_POS, GAMMA, INV_COS_G0, K_ROLL,
                                   K_TURN, LAG_U, LAG_W, MIN_PITCH, NET_B, ON_BOTTOM, PITCH, PSI, PUMP_POS,
                                   RHO, RHO_G, ROLL0, ROLL_FIN, S, SS0, SS1, SS2, SS3, SS4, SS5, STALLED, SV,
                                   T1, T2, T3, TAB_GAMMA0, TAB_INV_STEP, TAB_N, TAB_PITCH0, U, U_DYN, UH,
                                   VG_EFF, W, W_UP, WATER_DEPTH, Z, BATT_POS)
from drivers.kernel.dynamic_k import publish_dyn
from simstack.jit import njit

Glide = tuple[float, float, float, float, float, float]


@njit
def glide_tuple(P: np.ndarray, TA: np.ndarray, TF: np.ndarray, b: float, pitch: float) -> Glide:
    """(U, gamma, alpha, w, uh, stalled 0/1) at net buoyancy ``b`` (N, + up) and ``pitch`` (rad):
    from the pitch-indexed table (columns ``TA`` alpha, ``TF`` factor: U^2 = 2 |B| factor / (rho S));
    below the flattest steady glide's pitch the stall blends linearly to sinking broadside."""
    if b == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 1.0
    up = b > 0.0
    ps = pitch if up else -pitch  # > 0 when the nose points the way the buoyancy drives
    bb = b if up else -b
    pmin = P[MIN_PITCH]
    rho_s = P[RHO] * P[S]
    if ps >= pmin:
        ts = (ps - P[TAB_PITCH0]) * P[TAB_INV_STEP]
        n = int(P[TAB_N])
        if ts >= n - 1:
            alpha, factor = TA[n - 1], TF[n - 1]
        else:
            i = int(ts)
            f = ts - i
            a0 = TA[i]
            f0 = TF[i]
            alpha, factor = a0 + f * (TA[i + 1] - a0), f0 + f * (TF[i + 1] - f0)
        gamma = ps + alpha
        sin_g, cos_g = math.sin(gamma), math.cos(gamma)
        u = math.sqrt(2.0 * bb * factor / rho_s)
        if up:
            return u, gamma, alpha, -u * sin_g, u * cos_g, 0.0
        return u, -gamma, -alpha, u * sin_g, u * cos_g, 0.0
    # stalled: from the flattest steady glide (at pmin) to sinking or rising broadside
    u0 = math.sqrt(2.0 * bb * TF[0] / rho_s)
    g0 = P[TAB_GAMMA0]
    w_bs = math.sqrt(2.0 * bb / (P[RHO] * P[SV]))
    s = ps / pmin if ps > 0.0 else 0.0
    uh = s * u0 * math.cos(g0)
    wm = s * u0 * math.sin(g0) + (1.0 - s) * w_bs
    Us = math.sqrt(uh * uh + wm * wm)
    gam = math.atan2(wm, uh)
    if up:
        return Us, gam, gam - pitch, -wm, uh, 1.0
    return Us, -gam, -gam - pitch, wm, uh, 1.0


@njit
def static_pitch(D: np.ndarray, P: np.ndarray) -> float:
    """Trim pitch (rad) at the present motor positions: atan(T1 V_bp + T2 battpos + T3)."""
    return math.atan(P[T1] * D[PUMP_POS] + P[T2] * D[BATT_POS] + P[T3])


@njit
def buoyancy(P: np.ndarray, z: float, pumped_cc: float) -> float:
    """Net buoyancy F_B - F_g (N, + up) at depth ``z`` (m) with ``pumped_cc`` (cc) pumped."""
    return P[RHO_G] * (P[VG_EFF] * (1.0 - P[EPS] * P[RHO_G] * z) + pumped_cc * 1e-6) - P[FG]


@njit
def node_turn_rate(P: np.ndarray, U_: float, uh: float, gamma: float, stalled: float, fin: float) -> float:
    """Heading rate (rad/s, + clockwise) of the glide (U, uh, gamma, stalled 0/1) at ``fin`` (rad):
    U (K_fin fin + K_roll sin(roll) sign(gamma)); stalled, the flow past the fin is the horizontal speed
    over cos(gamma) of the flattest steady glide (the rate fades out continuously into the stall)."""
    if uh == 0.0:
        return 0.0
    if stalled != 0.0:
        sp = uh * P[INV_COS_G0]
        U_ = sp if sp < U_ else U_
    r = P[K_TURN] * fin
    if P[K_ROLL] != 0.0:
        c1 = P[K_ROLL] * math.sin(P[ROLL0] + P[ROLL_FIN] * fin)
        r += c1 if gamma > 0.0 else -c1
    return U_ * r


@njit
def flight(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, pitch: float, zb: float,
           vp: float) -> None:
    """The steady glide at ``pitch`` (rad), hull compressed at ``zb`` (m), ``vp`` cc pumped; sets the glide
    (plus the dynamic glide's lag kept after its snap), NET_B, AT_SURFACE (buoyant at the surface:
    floats) / ON_BOTTOM (heavy on the seafloor: rests) and SS0..SS5 (the steady tuple, zeroed resting)."""
    D[PITCH] = pitch
    z = D[Z]
    rg = P[RHO_G]
    fb = rg * (P[VG_EFF] * (1.0 - P[EPS] * rg * zb) + vp * 1e-6)
    b = fb - P[FG]
    D[NET_B] = b
    s0, s1, s2, s3, s4, s5 = glide_tuple(P, TA, TF, b, pitch)
    w = s3
    at_surface = w < 0.0 and z <= 0.0  # buoyant at the surface: floats
    on_bottom = w > 0.0 and z >= D[WATER_DEPTH]  # heavy on the seafloor: rests
    D[AT_SURFACE] = 1.0 if at_surface else 0.0
    D[ON_BOTTOM] = 1.0 if on_bottom else 0.0
    if at_surface or on_bottom:
        s0, s3, s4 = 0.0, 0.0, 0.0
    D[SS0], D[SS1], D[SS2], D[SS3], D[SS4], D[SS5] = s0, s1, s2, s3, s4, s5
    if D[DYN_ACTIVE] != 0.0:
        if at_surface or on_bottom:  # the dynamic glide stops where the glider floats or rests
            D[U_DYN] = 0.0
            D[W_UP] = 0.0
            publish_dyn(D, P, pitch)
        return
    lag_u, lag_w = D[LAG_U], D[LAG_W]
    if at_surface or on_bottom or (lag_u == 0.0 and lag_w == 0.0):
        D[U], D[GAMMA], D[ALPHA], D[W], D[UH], D[STALLED] = s0, s1, s2, s3, s4, s5
        D[LAG_U] = 0.0
        D[LAG_W] = 0.0
        D[U_DYN] = s4
        D[W_UP] = -s3
    else:
        # the steady glide plus the dynamic glide's lag behind it, as measured when it settled
        uh = s4 + lag_u
        w_down = s3 + lag_w
        D[UH] = uh
        D[W] = w_down
        D[U] = math.sqrt(uh * uh + w_down * w_down)
        gamma = math.atan2(-w_down, uh)
        D[GAMMA] = gamma
        D[ALPHA] = gamma - pitch
        D[STALLED] = s5
        D[U_DYN] = uh
        D[W_UP] = -w_down


@njit
def steady_transient(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, h: float, pump0: float,
                     p0: float, p1: float, fin0: float,
                     fin_mid: float) -> tuple[float, float, float, float, float]:
    """Mean (uh, w, uh sin psi, uh cos psi) over a sub-step of ``h`` s of the steady glide in a transient
    and the heading at its end: Simpson's rule on the glide at the start (pitch ``p0``, pump ``pump0``,
    fin ``fin0``), middle (:func:`flight`'s glide, fin ``fin_mid``) and end (``p1``, now). The steady
    glide is sqrt|B| times a function of the pitch alone: sqrt|B| of the linear buoyancy is integrated
    exactly against the parabola of that function (sqrt has no derivative where B crosses zero, where
    a sub-step ends); the heading integrates the nodes' turn rates. Fourth order where smooth."""
    z0, floor_m = D[Z], D[WATER_DEPTH]
    z1 = z0 + h * D[W]
    z1 = 0.0 if z1 < 0.0 else (floor_m if z1 > floor_m else z1)
    bm = D[NET_B]
    rg, vg, eps, fg = P[RHO_G], P[VG_EFF], P[EPS], P[FG]
    b0 = rg * (vg * (1.0 - eps * rg * z0) + pump0 * 1e-6) - fg
    b1 = rg * (vg * (1.0 - eps * rg * z1) + D[PUMP_POS] * 1e-6) - fg
    sg = 1.0 if bm > 0.0 else -1.0
    g00, g01, _g02, g03, g04, g05 = glide_tuple(P, TA, TF, sg, p0)
    g10, g11, _g12, g13, g14, g15 = glide_tuple(P, TA, TF, sg, p1)
    # a node just across a zero of B (the crossing's rounding) counts as 0
    a0 = b0 * sg if b0 * sg > 0.0 else 0.0
    a1 = b1 * sg if b1 * sg > 0.0 else 0.0
    am = bm * sg
    q0, qm, q1 = math.sqrt(a0), math.sqrt(am), math.sqrt(a1)
    qi = 1.0 / qm
    U_m, w_m, uh_m = D[SS0] * qi, D[SS3] * qi, D[SS4] * qi
    d = a1 - a0
    big = a1 if a1 > a0 else a0
    if d * d > 0.0025 * big * big:
        r0, r1 = q0, q1
        s3 = (a1 * r1 - a0 * r0) / 1.5
        s5 = (a1 * a1 * r1 - a0 * a0 * r0) / 2.5
        s7 = (a1 * a1 * a1 * r1 - a0 * a0 * a0 * r0) / 3.5
        m0 = s3 / d
        m1 = (s5 - a0 * s3) / (d * d)
        m2 = (s7 - 2.0 * a0 * s5 + a0 * a0 * s3) / (d * d * d)
        w0 = 2.0 * m2 - 3.0 * m1 + m0
        wm = 4.0 * (m1 - m2)
        w1 = 2.0 * m2 - m1
    else:
        w0 = q0 / 6.0
        wm = 4.0 * qm / 6.0
        w1 = q1 / 6.0
    r0 = node_turn_rate(P, q0 * g00, q0 * g04, g01, g05, fin0)
    rm = node_turn_rate(P, qm * U_m, qm * uh_m, D[SS1], D[SS5], fin_mid)
    r1 = node_turn_rate(P, q1 * g10, q1 * g14, g11, g15, D[FIN_POS])
    psi0 = D[PSI]
    psim = psi0 + h * (5.0 * r0 + 8.0 * rm - r1) / 24.0
    psi1 = psi0 + h * (r0 + 4.0 * rm + r1) / 6.0
    u0, um, u1 = w0 * g04, wm * uh_m, w1 * g14
    s0, c0 = math.sin(psi0), math.cos(psi0)
    s1, c1 = math.sin(psi1), math.cos(psi1)
    return (u0 + um + u1, w0 * g03 + wm * w_m + w1 * g13,
            u0 * s0 + um * math.sin(psim) + u1 * s1, u0 * c0 + um * math.cos(psim) + u1 * c1, psi1)
