"""The sub-steps of one ``advance``: each ends at the next kink, so the truth converges with the sub-step.

Each sub-step: motors to the midpoint and the end (:mod:`drivers.kernel.motors_k`), pitch there (the
exact oscillator, :mod:`drivers.kernel.pitch_k`), the glide at the midpoint
(:mod:`drivers.kernel.glide_k`); in steady flight heading and position with the midpoint velocity
(the chord of a steady turn exact: sinc(r h / 2)); in the steady glide's transients Simpson's rule on
the start, middle and end (``glide_k.steady_transient``); with the dynamic model RK4
(:mod:`drivers.kernel.dynamic_k`). Sub-steps end at the surface or the seafloor, where a motor stops,
where B crosses zero, where the pitch crosses a stall kink (regula falsi on the exact pitch) and
where the pitch swing may be snapped. Position dx/dt = U cos(gamma) sin(psi) + u_c, dy/dt = U
cos(gamma) cos(psi) + v_c, dz/dt = w; at the surface (z = 0, rising) the glider floats and drifts,
on the seafloor (sinking) it rests, without drift.

A function that returns an int returns ``OK`` or ``WAKE``: ``WAKE`` comes up from ``current_at`` (a
re-plan that needs the field's Python call) and the caller flies the sub-step again once it is
answered (the Python driver) or discards the cycle (the compiled loop).
Times are s, depths m (+ down), pitches rad, pressures bar.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.kernel.current_k import current_at
from drivers.kernel.dynamic_k import dyn_substep, settle_dynamic_glide
from drivers.kernel.glide_k import buoyancy, flight, node_turn_rate, static_pitch, steady_transient
from drivers.kernel.layout import (DYN_FIN_SPEED, DYN_FIN_SPEED_SIGNED, DYNAMIC, K_ROLL, K_TURN, ROLL0, ROLL_FIN)
from drivers.kernel.layout import (AT_SURFACE, BATT, BATT_MOVING, DB_DZ, DYN_ACTIVE, FIN, FIN_MOVING, FIN_POS,
                                   GAMMA, LAG_U, LAG_W, MAX_DYNAMIC, MAX_STEADY, MAX_SUBSTEP, MIN_PITCH, NET_B,
                                   OK, ON_BOTTOM, PITCH, PITCH_END, PITCH_RATE, PITCH_SETTLING, PITCH_STATIC, PSI,
                                   PUMP, PUMP_MOVING, PUMP_POS, PUMP_TARGET, RHO_G, STALLED, T, U, UC, UH, VC, W,
                                   WAKE, WATER_DEPTH, WN_POS, X, Y, Z)
from drivers.kernel.motors_k import motor_rate_at, motor_step, motor_time_to_target, static_pitch_in
from drivers.kernel.pitch_k import after_parabola, after_ramp, free_swing, parabola_nodes, snap_envelope, time_to_snap
from simstack.pymath_k import py_square
from simstack.jit import njit

TWO_PI = 2.0 * math.pi


@njit
def integrate(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, PLAN: np.ndarray,
              h_total: float) -> int:
    """Sub-steps over ``h_total`` s (the current from the plan at each one's midpoint); ``OK``, or
    ``WAKE`` from the current (a re-plan by the field's Python call) or a dynamic glide."""
    rem = h_total
    while rem > 1e-9:
        h = substep(D, P, TA, TF, PLAN, rem)
        if h < 0.0:
            return WAKE
        rem -= h
    D[PITCH] = D[PITCH_END]
    return OK


@njit
def substep(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, PLAN: np.ndarray, rem: float) -> float:
    """One sub-step of at most ``rem`` s, ending at the next kink; its length (s), or -1.0 (WAKE: a
    re-plan needs the field's Python call)."""
    moving = D[PUMP_MOVING] != 0.0 or D[BATT_MOVING] != 0.0 or D[FIN_MOVING] != 0.0
    settling = D[PITCH_SETTLING] != 0.0
    if not (moving or settling or D[DYN_ACTIVE] != 0.0):
        # steady flight, the usual sub-step: no motor, pitch swing or dynamic glide to end at
        max_steady = P[MAX_STEADY]
        h, st = _steady_substep(D, P, TA, TF, PLAN, rem if rem < max_steady else max_steady)
        return h if st == OK else -1.0
    # the glide itself changes only while the pump or battery move or the pitch swings (a fin-only
    # move turns the glider but leaves the glide constant)
    transient = D[PUMP_MOVING] != 0.0 or D[BATT_MOVING] != 0.0 or settling
    if (moving or settling) and P[DYNAMIC] != 0.0 and D[DYN_ACTIVE] == 0.0:
        D[DYN_ACTIVE] = 1.0  # from the steady glide: (u_dyn, w_up) hold it
    dyn = D[DYN_ACTIVE] != 0.0
    if moving:
        hmax = P[MAX_SUBSTEP]
    elif settling:
        # only the pitch swings: exact oscillator, and Simpson's rule for the steady glide (fourth
        # order) affords the longer step; the dynamic glide follows the swing
        hmax = P[MAX_SUBSTEP] if dyn else P[MAX_DYNAMIC]
    elif dyn:
        hmax = P[MAX_DYNAMIC]  # only the glide's velocity still relaxes
    else:
        hmax = P[MAX_STEADY]
    h, p_bar, has_nodes, pm, qm, p1, q1 = _substep_length(D, P, rem if rem < hmax else hmax, moving, transient,
                                                           dyn)
    st = _substep(D, P, TA, TF, PLAN, h, p_bar, has_nodes, pm, qm, p1, q1, moving, transient, dyn)
    if st != OK:
        return -1.0
    if dyn:
        settle_dynamic_glide(D, P, h)
    return h


@njit
def _substep_length(D: np.ndarray, P: np.ndarray, h: float, moving: bool, transient: bool,
                    dyn: bool) -> tuple[float, float, bool, float, float, float, float]:
    """(the sub-step s ending at the next event, the pump's pressure
    bar at its middle, whether the stall-kink search left the pitch nodes, those nodes: pitch and
    rate at the middle and end)."""
    rho_g = P[RHO_G]
    wn_pos = P[WN_POS] != 0.0
    h = _until_surface_or_floor(D, h)
    p_bar = 0.0
    if moving:
        h = _motor_event(D, P, h, dyn)
    if D[PITCH_SETTLING] != 0.0 and wn_pos and not (D[PUMP_MOVING] != 0.0 or D[BATT_MOVING] != 0.0):
        # the swing's snap instant (Python may reuse the envelope _settle_pitch cached: the same value)
        pe, qe, ps = D[PITCH_END], D[PITCH_RATE], D[PITCH_STATIC]
        ts = time_to_snap(P, pe - ps, qe)
        if ts <= 1e-9:
            D[PITCH_END], D[PITCH_RATE] = ps, 0.0
            D[PITCH_SETTLING] = 0.0
        elif ts < h:
            h = ts
    if moving:
        zp = D[Z] + 0.5 * h * D[W]
        p_bar = rho_g * (zp if zp > 0.0 else 0.0) * 1e-5
    has_nodes = False
    pm = qm = p1 = q1 = 0.0
    if transient and not dyn and wn_pos:
        tk, pm, qm, p1, q1 = _time_to_stall_kink(D, P, h, p_bar if moving else 0.0)
        has_nodes = True
        if 1e-6 < tk < h:
            h = tk
            has_nodes = False  # computed for the longer sub-step
            if moving:
                zp = D[Z] + 0.5 * h * D[W]
                p_bar = rho_g * (zp if zp > 0.0 else 0.0) * 1e-5
    return h, p_bar, has_nodes, pm, qm, p1, q1


@njit
def _until_surface_or_floor(D: np.ndarray, h: float) -> float:
    """``h`` (s) shortened to where the glider reaches the
    surface or the seafloor at its present vertical speed (not below 1 ms)."""
    w0, z = D[W], D[Z]
    if w0 < 0.0 and z > 0.0:
        th = z / -w0
        if 1e-3 < th < h:
            h = th
    elif w0 > 0.0 and z < D[WATER_DEPTH]:
        th = (D[WATER_DEPTH] - z) / w0
        if 1e-3 < th < h:
            h = th
    return h


@njit
def _steady_substep(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, PLAN: np.ndarray,
                    h: float) -> tuple[float, int]:
    """one sub-step of steady flight of at most ``h`` s; (its
    length s, OK / WAKE)."""
    h = _until_surface_or_floor(D, h)
    hh = 0.5 * h
    floor_m = D[WATER_DEPTH]
    z_mid = D[Z] + hh * D[W]
    if z_mid < 0.0:
        z_mid = 0.0
    elif z_mid > floor_m:
        z_mid = floor_m
    ps = D[PITCH_STATIC]
    flight(D, P, TA, TF, ps, z_mid, D[PUMP_POS])
    st = _move(D, P, PLAN, h, D[FIN_POS], False, 0.0, 0.0, 0.0, D[UH], D[W], False)
    D[PITCH_END], D[PITCH_RATE] = ps, 0.0
    return h, st


@njit
def _motor_event(D: np.ndarray, P: np.ndarray, h: float, dyn: bool) -> float:
    """``h`` (s) shortened to where a moving motor
    stops or the net buoyancy crosses zero."""
    rho_g = P[RHO_G]
    zp = D[Z] + 0.5 * h * D[W]
    p_bar = rho_g * (zp if zp > 0.0 else 0.0) * 1e-5
    for m in (PUMP, BATT, FIN):
        if D[PUMP_MOVING + 3 * m] != 0.0:
            ts = motor_time_to_target(D, P, m, p_bar)
            if 1e-6 < ts < h:
                h = ts
    if D[PUMP_MOVING] != 0.0 and not dyn:
        # ... and where the net buoyancy crosses zero: the glide goes as sqrt|B| (not smooth there)
        b_now = buoyancy(P, D[Z], D[PUMP_POS])
        err = D[PUMP_TARGET] - D[PUMP_POS]
        bdot = (rho_g * 1e-6 * (motor_rate_at(P, PUMP, err, p_bar) if err > 0.0
                                else -motor_rate_at(P, PUMP, err, p_bar))
                - P[DB_DZ] * D[W])
        if b_now * bdot < 0.0:
            tb = -b_now / bdot
            if 1e-6 < tb < h:
                h = tb
    return h


@njit
def _time_to_stall_kink(D: np.ndarray, P: np.ndarray, h: float,
                        p_bar: float) -> tuple[float, float, float, float, float]:
    """(seconds <= h until the pitch first crosses 0 or
    +-min_pitch_rad, h if it does not; pitch and rate at h/2 and h)."""
    p0, q0, T0 = D[PITCH_END], D[PITCH_RATE], D[PITCH_STATIC]
    hh = 0.5 * h
    ramp = D[PUMP_MOVING] != 0.0 or D[BATT_MOVING] != 0.0
    Tm = T1 = 0.0
    if ramp:
        Tm = static_pitch_in(D, P, hh, p_bar)
        T1 = static_pitch_in(D, P, h, p_bar)
        pm, qm, p1, q1 = parabola_nodes(P, p0, q0, T0, Tm, T1, h)
    else:
        pm, qm, p1, q1 = free_swing(P, p0, q0, T0, hh)
    lo_p = p0 if p0 < pm else pm
    lo_p = lo_p if lo_p < p1 else p1
    hi_p = p0 if p0 > pm else pm
    hi_p = hi_p if hi_p > p1 else p1
    reach = P[MIN_PITCH]
    if not (lo_p < reach and hi_p > -reach):
        return h, pm, qm, p1, q1
    tk = _first_kink_crossing(P, h, p0, q0, T0, ramp, Tm, T1, pm, p1, lo_p, hi_p)
    return tk, pm, qm, p1, q1


@njit
def _kink_pitch(P: np.ndarray, p0: float, q0: float, T0: float, ramp: bool, Tm: float, T1: float, h: float,
                tau: float) -> float:
    """The pitch (rad) ``tau`` s into the sub-step: _first_kink_crossing's closure ``pitch(tau)``."""
    if ramp:
        return after_parabola(P, p0, q0, T0, Tm, T1, h, tau)[0]
    return after_ramp(P, p0, q0, T0, T0, tau)[0]


@njit
def _first_kink_crossing(P: np.ndarray, h: float, p0: float, q0: float, T0: float, ramp: bool, Tm: float,
                         T1: float, pm: float, p1: float, lo_p: float, hi_p: float) -> float:
    """seconds (<= h) until the pitch first crosses a stall
    kink within [lo_p, hi_p] (rad): regula falsi (Illinois) in the half sub-step bracketing it. The
    static pitch is ``T0`` constant, or (``ramp``) the parabola through T0, ``Tm``, ``T1``."""
    hh = 0.5 * h
    pk = P[MIN_PITCH]
    best = h
    for k in (-pk, 0.0, pk):
        if not lo_p < k < hi_p:
            continue
        for half in range(2):
            if half == 0:
                ta, fa, tb, fb = 0.0, p0 - k, hh, pm - k
            else:
                ta, fa, tb, fb = hh, pm - k, h, p1 - k
            if fa * fb < 0.0 and ta < best:
                side = 0
                tc = 0.0
                for _ in range(40):
                    tc = (ta * fb - tb * fa) / (fb - fa)
                    fc = _kink_pitch(P, p0, q0, T0, ramp, Tm, T1, h, tc) - k
                    if fc == 0.0 or tb - ta < 1e-9:
                        break
                    if fc * fa < 0.0:
                        tb, fb = tc, fc
                        if side == -1:
                            fa *= 0.5
                        side = -1
                    else:
                        ta, fa = tc, fc
                        if side == 1:
                            fb *= 0.5
                        side = 1
                    if abs(fc) < 1e-13:
                        break
                best = tc if tc < best else best
                break
    return best


@njit
def _step_motors(D: np.ndarray, P: np.ndarray, hh: float, p_bar: float, ramp: bool,
                 t_start: float) -> tuple[float, float, float, float]:
    """_substep's motors: the moving ones over two halves of ``hh`` s at ``p_bar`` (bar); (pump cc and
    fin rad at the middle, static pitch rad at the middle and end; the end one also to D)."""
    pump_on, batt_on, fin_on = D[PUMP_MOVING] != 0.0, D[BATT_MOVING] != 0.0, D[FIN_MOVING] != 0.0
    if pump_on:
        motor_step(D, P, PUMP, hh, p_bar)
    if batt_on:
        motor_step(D, P, BATT, hh, p_bar)
    if fin_on:
        motor_step(D, P, FIN, hh, p_bar)
    pump_mid = D[PUMP_POS]
    fin_mid = D[FIN_POS]
    t_mid = static_pitch(D, P) if ramp else t_start
    if pump_on:
        motor_step(D, P, PUMP, hh, p_bar)
    if batt_on:
        motor_step(D, P, BATT, hh, p_bar)
    if fin_on:
        motor_step(D, P, FIN, hh, p_bar)
    t_end = static_pitch(D, P) if ramp else t_start
    D[PITCH_STATIC] = t_end
    return pump_mid, fin_mid, t_mid, t_end


@njit
def _substep(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, PLAN: np.ndarray, h: float,
             p_bar: float, has_nodes: bool, n_pm: float, n_qm: float, n_p1: float, n_q1: float, moving: bool,
             transient: bool, dyn: bool) -> int:
    """one sub-step of ``h`` s: motors, pitch, the glide
    at the midpoint, then heading and position. ``has_nodes``: the kink search's pitch and rate at
    the middle and end of this very sub-step (``n_*``). OK / WAKE."""
    hh = 0.5 * h
    pump0 = D[PUMP_POS]
    fin0 = D[FIN_POS]
    t_start = D[PITCH_STATIC]
    ramp = D[PUMP_MOVING] != 0.0 or D[BATT_MOVING] != 0.0
    settle = moving or D[PITCH_SETTLING] != 0.0 or has_nodes
    if moving:
        pump_mid, fin_mid, t_mid, t_end = _step_motors(D, P, hh, p_bar, ramp, t_start)
    else:
        pump_mid = pump0
        fin_mid = D[FIN_POS]
        t_mid = t_end = t_start
    floor_m = D[WATER_DEPTH]
    z_mid = D[Z] + hh * D[W]
    if z_mid < 0.0:
        z_mid = 0.0
    elif z_mid > floor_m:
        z_mid = floor_m
    if has_nodes:
        p_start = D[PITCH_END]
        p_mid, p_end, q_end = n_pm, n_p1, n_q1
    elif P[WN_POS] != 0.0 and (D[PITCH_SETTLING] != 0.0 or moving):
        p_start = D[PITCH_END]
        if not (ramp or D[PITCH_SETTLING] != 0.0) and p_start == t_end and D[PITCH_RATE] == 0.0:
            # only the fin moves and the pitch rests on its constant static pitch: it stays there
            p_mid = p_end = t_end + 0.0
            q_end = 0.0
            settle = False
        elif moving:
            p_mid, _qm, p_end, q_end = parabola_nodes(P, p_start, D[PITCH_RATE], t_start, t_mid, t_end, h)
        else:
            p_mid, _qm, p_end, q_end = free_swing(P, p_start, D[PITCH_RATE], t_start, hh)
    else:
        p_start = p_mid = p_end = t_end
        q_end = 0.0
    flight(D, P, TA, TF, p_mid, z_mid, pump_mid)
    uh_step, w_step = D[UH], D[W]
    has_tr = False
    tr_sx = tr_cy = tr_psi = 0.0
    if dyn:
        uh_step, w_step = dyn_substep(D, P, h, moving, pump0, pump_mid, p_start, p_mid, p_end)
    elif (transient and not (D[AT_SURFACE] != 0.0 or D[ON_BOTTOM] != 0.0) and D[NET_B] != 0.0
            and D[LAG_U] == 0.0 and D[LAG_W] == 0.0):
        uh_step, w_step, tr_sx, tr_cy, tr_psi = steady_transient(D, P, TA, TF, h, pump0, p_start, p_end, fin0,
                                                                 fin_mid)
        has_tr = True
    if settle:
        p_end, q_end = _settle_pitch(D, P, p_end, q_end)
    else:
        p_end, q_end = D[PITCH_STATIC], 0.0
    st = _move(D, P, PLAN, h, fin_mid, has_tr, tr_sx, tr_cy, tr_psi, uh_step, w_step, dyn)
    D[PITCH_END], D[PITCH_RATE] = p_end, q_end
    return st


@njit
def _settle_pitch(D: np.ndarray, P: np.ndarray, p_end: float, q_end: float) -> tuple[float, float]:
    """(pitch rad, rate rad/s) at the sub-step's end, snapped to the
    static pitch once the swing is below the snap tolerances; sets D[PITCH_SETTLING]."""
    if P[WN_POS] != 0.0:
        ps_ = D[PITCH_STATIC]
        if D[PUMP_MOVING] != 0.0 or D[BATT_MOVING] != 0.0:
            settling = True
        elif p_end == ps_ and q_end == 0.0:
            settling = False
        else:
            settling = snap_envelope(P, p_end - ps_, q_end) > 1.0 + 1e-9
        if not settling:
            p_end, q_end = D[PITCH_STATIC], 0.0
        D[PITCH_SETTLING] = 1.0 if settling else 0.0
    else:
        p_end, q_end = D[PITCH_STATIC], 0.0
    return p_end, q_end


@njit
def _move(D: np.ndarray, P: np.ndarray, PLAN: np.ndarray, h: float, fin_mid: float, has_tr: bool, tr_sx: float,
          tr_cy: float, tr_psi: float, uh_step: float, w_step: float, dyn: bool) -> int:
    """heading, position and time over the sub-step from the
    glide's mean velocity (``uh_step`` m/s horizontal, ``w_step`` m/s + down; ``has_tr``: the
    transient's Simpson sums ``tr_sx``, ``tr_cy`` m/s and end heading ``tr_psi`` rad) plus the
    current at the midpoint; stopped at the surface, resting on the seafloor. OK / WAKE."""
    hh = 0.5 * h
    floor_m = D[WATER_DEPTH]
    z, t = D[Z], D[T]
    zm = z + hh * w_step
    if current_at(D, P, PLAN, t + hh, t, 0.0 if zm < 0.0 else (floor_m if zm > floor_m else zm)) != OK:
        return WAKE
    if not has_tr:
        if dyn:  # the turn of the dynamic sub-step's mean flow speed past the fin
            r = P[K_TURN] * fin_mid * D[DYN_FIN_SPEED]
            if P[K_ROLL] != 0.0:
                r += P[K_ROLL] * math.sin(P[ROLL0] + P[ROLL_FIN] * fin_mid) * D[DYN_FIN_SPEED_SIGNED]
        else:
            r = node_turn_rate(P, D[U], D[UH], D[GAMMA], D[STALLED], fin_mid)
        psi = D[PSI]
        rh = r * hh
        psi_mid = psi + rh
        D[PSI] = (psi + r * h) % TWO_PI
        a2 = py_square(rh)
        uc_ = uh_step * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0)) if a2 < 1e-2 else uh_step * math.sin(rh) / rh
        sx, cy = uc_ * math.sin(psi_mid), uc_ * math.cos(psi_mid)
    else:
        sx, cy = tr_sx, tr_cy
        D[PSI] = tr_psi % TWO_PI
    w = w_step
    z_new = z + w * h
    if 0.0 <= z_new <= floor_m and D[ON_BOTTOM] == 0.0:
        D[Z] = z_new
        D[X] += (sx + D[UC]) * h
        D[Y] += (cy + D[VC]) * h
        D[T] = t + h
        return OK
    frac = 1.0
    drift = 0.0 if D[ON_BOTTOM] != 0.0 else 1.0
    if z_new < 0.0:
        frac = z / (-w * h) if w < 0.0 else 0.0
        z_new = 0.0
    elif z_new > floor_m:
        frac = (floor_m - z) / (w * h) if w > 0.0 else 0.0
        drift = frac
        z_new = floor_m
    D[Z] = z_new
    D[X] += (sx * frac + D[UC] * drift) * h
    D[Y] += (cy * frac + D[VC] * drift) * h
    D[T] = t + h
    return OK
