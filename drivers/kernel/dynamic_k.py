"""The dynamic glide: Merckelbach et al. (2019)'s accelerations with added mass, integrated with RK4.

Why: while motors move or the pitch swings, a vehicle with ``flight_model = "dynamic"`` flies the
velocity state (u, w_up) of the dynamic model instead of the steady glide; once the gap between them
settles it snaps back to the steady glide plus that lag (:func:`settle_dynamic_glide`).

RK4 over a sub-step whose inputs vary (motors move, the pitch swings): the stages take pitch and net
buoyancy interpolated (quadratically) through their start (p0, b0), midpoint (pm, bm) and end (p1,
b1) values, as gliderflight's integrator takes them at the step's ends and middle. The inner step
keeps lambda h <= ``INNER_LH`` for the fast (angle of attack) mode, lambda = rho S U (a_w + a_h) /
(2 m (1 + k2)) (RK4 is stable to 2.8). The mass matrix is taken at each inner step's middle pitch.
The same RK4 weights give the step's mean flow speed past the fin (the stall rule of the steady turn
rate at every stage) and that speed signed by climb / dive (for the heel's turn): the heading then
integrates the turn rate of the changing speed, not of the step's end speed.

State ``D[U_DYN]``, ``D[W_UP]`` (m/s, w + up), constants in ``P`` (:mod:`drivers.kernel.layout`).
"""

from __future__ import annotations

import math

import numpy as np

from drivers.kernel.layout import (A_LIFT, ALIN, ALPHA, AT_SURFACE, BATT_MOVING, CD0, CD1, CD_BS, DYN_ACTIVE,
                                   DYN_FIN_SPEED, DYN_FIN_SPEED_SIGNED, EPS, FIN_MOVING, GAMMA, GAP_U, GAP_W,
                                   INNER_LH, INV_COS_G0, K1, K2, K_ROLL, K_TURN, LAG_U, LAG_W, LAM_FAST, MG,
                                   NET_B, ON_BOTTOM, PITCH_SETTLING, PUMP_MOVING, PUMP_POS, RHO, RHO_G, S,
                                   SNAP_CALM, SNAP_GAP, SNAP_TOL, SS1, SS3, SS4, STALLED, U, U_DYN, UH, VG_EFF, W,
                                   W_UP)
from simstack.jit import njit
from simstack.pymath_k import py_square

#: sub-steps in a row with a settled gap before the dynamic glide snaps to the steady one
SNAP_CALM_STEPS = 3

MinV = tuple[float, float, float, float]


@njit
def inverse_mass_matrix(mg: float, k1: float, k2: float, pitch: float) -> MinV:
    """(M11, M12, M21, M22): the inverse of the glider's mass matrix with added mass (gliderflight).

    Added mass k1 m_g along the body axis and k2 m_g across it (Merckelbach et
    al. 2019: k1 = 0.2, k2 = 0.92), rotated into the horizontal/vertical frame
    by the pitch.
    """
    m11 = k1 * mg
    m22 = k2 * mg
    c2 = py_square(math.cos(pitch))
    cs = math.cos(pitch) * math.sin(pitch)
    den = mg * mg + (m22 + m11) * mg + m11 * m22
    a = ((m22 - m11) * c2 + m11 + mg) / den
    b = ((m22 - m11) * cs) / den
    d = (-(m22 - m11) * c2 + m22 + mg) / den
    return a, b, b, d


@njit
def lift_drag_coefficients(alpha: float, lift_slope: float, cd0: float, cd1: float, alpha_lin: float,
                           cd_broadside: float) -> tuple[float, float]:
    """(C_L, C_D) at angle of attack ``alpha`` (rad).

    |alpha| <= alpha_lin: the linear law C_L = (a_w + a_h) alpha, C_D = Cd0 +
    Cd1 alpha^2 (the steady model's). Beyond, the wing stalls: C_L falls
    linearly to 0 at 90 deg and C_D rises smoothly to the broadside value
    ``cd_broadside`` (= C_dv S_v / S) at 90 deg.
    """
    aa = -alpha if alpha < 0.0 else alpha
    if aa <= alpha_lin:
        return lift_slope * alpha, cd0 + cd1 * alpha * alpha
    x = (aa - alpha_lin) / (0.5 * math.pi - alpha_lin)
    if x > 1.0:
        x = 1.0
    cl = lift_slope * alpha_lin * (1.0 - x)
    cdl = cd0 + cd1 * alpha_lin * alpha_lin
    sx = math.sin(0.5 * math.pi * x)
    return (cl if alpha > 0.0 else -cl), cdl + (cd_broadside - cdl) * sx * sx


@njit
def dynamic_accel(u: float, w_up: float, pitch: float, net_buoyancy_n: float, rho: float, area_m2: float,
                  minv: MinV, lift_slope: float, cd0: float, cd1: float, alpha_lin: float,
                  cd_broadside: float) -> tuple[float, float]:
    """(du/dt, dw/dt) of the dynamic model (Merckelbach et al. 2019; gliderflight's DynamicGliderModel).

    u horizontal, w vertical (+ UP) velocity through water; gamma = atan2(w, u),
    alpha = gamma - pitch, q = rho S U^2 / 2, L = q C_L, D = q C_D;
    F_x = -cos(gamma) D + sin(gamma) L, F_z = -cos(gamma) L - sin(gamma) D + (F_B - F_g);
    (du, dw) = M^-1 (F_x, F_z).
    """
    U2 = u * u + w_up * w_up
    if U2 > 0.0:
        gam = math.atan2(w_up, u)
        alpha = gam - pitch
        if alpha > math.pi:
            alpha -= 2 * math.pi
        elif alpha < -math.pi:
            alpha += 2 * math.pi
        cl, cd = lift_drag_coefficients(alpha, lift_slope, cd0, cd1, alpha_lin, cd_broadside)
        q = 0.5 * rho * area_m2 * U2
        L = q * cl
        D = q * cd
        inv_u = 1.0 / math.sqrt(U2)
        cg = u * inv_u  # cos(gamma)
        sg = w_up * inv_u  # sin(gamma)
        fx = -cg * D + sg * L
        fz = -cg * L - sg * D + net_buoyancy_n
    else:
        fx = 0.0
        fz = net_buoyancy_n
    a, b, c, d = minv
    return a * fx + b * fz, c * fx + d * fz


@njit
def publish_dyn(D: np.ndarray, P: np.ndarray, pitch: float) -> None:
    """U, gamma, alpha, w, uh, stalled from the dynamic model's (u, w_up) at ``pitch`` (rad)."""
    u, wu = D[U_DYN], D[W_UP]
    speed = math.sqrt(u * u + wu * wu)
    D[U] = speed
    D[GAMMA] = math.atan2(wu, u) if speed > 0.0 else D[SS1]
    D[ALPHA] = D[GAMMA] - pitch if speed > 0.0 else 0.0
    D[W] = -wu
    D[UH] = u
    D[STALLED] = 1.0 if abs(D[ALPHA]) > P[ALIN] else 0.0


@njit
def _stage_fin_speed(s_in: float, g_in: float, uu: float, ww: float, pp: float, wt: float, al: float,
                     icg: float) -> tuple[float, float]:
    """An RK4 stage's flow speed past the fin (stalled: as the steady turn rate takes it), weighted
    ``wt``, added to ``s_in`` and, signed by climb / dive, to ``g_in``."""
    sp = math.sqrt(uu * uu + ww * ww)
    if sp > 0.0:
        g = math.atan2(ww, uu)
        if abs(g - pp) > al:  # stalled
            sh = uu * icg
            if sh < sp:
                sp = sh
        s_in += wt * sp
        g_in += wt * sp if g > 0.0 else -wt * sp
    return s_in, g_in


@njit
def dyn_step(D: np.ndarray, P: np.ndarray, h: float, p0: float, pm: float, p1: float, b0: float, bm: float,
             b1: float) -> tuple[float, float]:
    """Integrate the dynamic model over ``h`` s with RK4 (pitches rad, net buoyancies N at the start,
    middle and end); the step's mean (horizontal, vertical + down) velocity (RK4 weights), m/s."""
    if D[AT_SURFACE] != 0.0 or D[ON_BOTTOM] != 0.0:
        D[U_DYN] = 0.0
        D[W_UP] = 0.0
        D[DYN_FIN_SPEED] = 0.0
        D[DYN_FIN_SPEED_SIGNED] = 0.0
        publish_dyn(D, P, pm)
        return 0.0, 0.0
    mg, k1, k2 = P[MG], P[K1], P[K2]
    rho, area, a, cd0, cd1, al, cbs = P[RHO], P[S], P[A_LIFT], P[CD0], P[CD1], P[ALIN], P[CD_BS]
    lam = P[LAM_FAST] * (D[U] if D[U] > 0.05 else 0.05)
    n = int(lam * h / P[INNER_LH]) + 1
    hi = h / n
    hh = 0.5 * hi
    const = p0 == pm and pm == p1 and b0 == bm and bm == b1
    u, w = D[U_DYN], D[W_UP]
    sx = sz = ss_ = sg_ = 0.0
    turning = P[K_TURN] != 0.0 or P[K_ROLL] != 0.0
    icg = P[INV_COS_G0]
    mc = inverse_mass_matrix(mg, k1, k2, pm)
    for j in range(n):
        if const:
            pa = pb = pc = pm
            ba = bb = bc = bm
            ma = mc
        else:
            fa, fb, fc = j / n, (j + 0.5) / n, (j + 1.0) / n
            pa = p0 * (2 * fa - 1) * (fa - 1) + pm * 4 * fa * (1 - fa) + p1 * fa * (2 * fa - 1)
            pb = p0 * (2 * fb - 1) * (fb - 1) + pm * 4 * fb * (1 - fb) + p1 * fb * (2 * fb - 1)
            pc = p0 * (2 * fc - 1) * (fc - 1) + pm * 4 * fc * (1 - fc) + p1 * fc * (2 * fc - 1)
            ba = b0 * (2 * fa - 1) * (fa - 1) + bm * 4 * fa * (1 - fa) + b1 * fa * (2 * fa - 1)
            bb = b0 * (2 * fb - 1) * (fb - 1) + bm * 4 * fb * (1 - fb) + b1 * fb * (2 * fb - 1)
            bc = b0 * (2 * fc - 1) * (fc - 1) + bm * 4 * fc * (1 - fc) + b1 * fc * (2 * fc - 1)
            ma = inverse_mass_matrix(mg, k1, k2, pb)
        du1, dw1 = dynamic_accel(u, w, pa, ba, rho, area, ma, a, cd0, cd1, al, cbs)
        u1, w1 = u + hh * du1, w + hh * dw1
        du2, dw2 = dynamic_accel(u1, w1, pb, bb, rho, area, ma, a, cd0, cd1, al, cbs)
        u2, w2 = u + hh * du2, w + hh * dw2
        du3, dw3 = dynamic_accel(u2, w2, pb, bb, rho, area, ma, a, cd0, cd1, al, cbs)
        u3, w3 = u + hi * du3, w + hi * dw3
        du4, dw4 = dynamic_accel(u3, w3, pc, bc, rho, area, ma, a, cd0, cd1, al, cbs)
        sx += u + 2.0 * u1 + 2.0 * u2 + u3
        sz += w + 2.0 * w1 + 2.0 * w2 + w3
        w_start = w
        s_in = g_in = 0.0
        if turning:
            s_in, g_in = _stage_fin_speed(s_in, g_in, u, w, pa, 1.0, al, icg)
            s_in, g_in = _stage_fin_speed(s_in, g_in, u1, w1, pb, 2.0, al, icg)
            s_in, g_in = _stage_fin_speed(s_in, g_in, u2, w2, pb, 2.0, al, icg)
            s_in, g_in = _stage_fin_speed(s_in, g_in, u3, w3, pc, 1.0, al, icg)
        u += hi * (du1 + 2.0 * du2 + 2.0 * du3 + du4) / 6.0
        w += hi * (dw1 + 2.0 * dw2 + 2.0 * dw3 + dw4) / 6.0
        if turning:
            ss_ += s_in
            if (w_start > 0.0) != (w > 0.0) and w_start != w:
                # climb <-> dive within this inner step: the heel's turn reverses there (a jump that the
                # stages would smear by where they fall); split at the linear crossing
                f = w_start / (w_start - w)  # fraction of the inner step before the reversal
                sg_ += s_in * (2.0 * f - 1.0) if w_start > 0.0 else s_in * (1.0 - 2.0 * f)
            else:
                sg_ += g_in
    D[U_DYN] = u
    D[W_UP] = w
    D[DYN_FIN_SPEED] = ss_ / (6.0 * n)
    D[DYN_FIN_SPEED_SIGNED] = sg_ / (6.0 * n)
    publish_dyn(D, P, p1)
    return sx / (6.0 * n), -sz / (6.0 * n)


@njit
def dyn_substep(D: np.ndarray, P: np.ndarray, h: float, moving: bool, pump0: float, pump_mid: float, p0: float,
                pm: float, p1: float) -> tuple[float, float]:
    """:func:`dyn_step` over a sub-step of ``h`` s whose glide was just taken at its middle (pitch ``pm``,
    pump ``pump_mid`` cc); the buoyancy at its start and end from the pumped volume (``pump0`` cc at the
    start, the pump's position at the end) and the hull's compression."""
    rho_g = P[RHO_G]
    bm = D[NET_B]
    dbz = rho_g * P[VG_EFF] * P[EPS] * rho_g * (0.5 * h) * D[W]
    if moving:
        b0 = bm + rho_g * (pump0 - pump_mid) * 1e-6 + dbz
        b1 = bm + rho_g * (D[PUMP_POS] - pump_mid) * 1e-6 - dbz
    else:
        b0, b1 = bm + dbz, bm - dbz
    return dyn_step(D, P, h, p0, pm, p1, b0, bm, b1)


@njit
def settle_dynamic_glide(D: np.ndarray, P: np.ndarray, h: float) -> None:
    """After a dynamic sub-step of ``h`` s: once the transient has died out (the gap to the steady glide
    no longer changes, ``SNAP_CALM_STEPS`` sub-steps in a row: one calm sub-step may be the turning
    point of a swing) carry on with the steady glide plus that (lag) gap, in long steps again."""
    if not (D[PUMP_MOVING] != 0.0 or D[BATT_MOVING] != 0.0 or D[FIN_MOVING] != 0.0 or D[PITCH_SETTLING] != 0.0):
        gu = D[U_DYN] - D[SS4]
        gw = -D[W_UP] - D[SS3]
        if (abs(gu) + abs(gw) < P[SNAP_GAP] and P[SNAP_TOL] > 0.0
                and abs(gu - D[GAP_U]) + abs(gw - D[GAP_W]) < P[SNAP_TOL] * h):
            D[SNAP_CALM] += 1.0
            if D[SNAP_CALM] >= SNAP_CALM_STEPS:
                D[DYN_ACTIVE] = 0.0
                D[LAG_U] = gu
                D[LAG_W] = gw
                D[SNAP_CALM] = 0.0
        else:
            D[SNAP_CALM] = 0.0
        D[GAP_U] = gu
        D[GAP_W] = gw
    else:
        D[GAP_U] = math.inf
        D[GAP_W] = math.inf
        D[SNAP_CALM] = 0.0
