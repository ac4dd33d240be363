"""A :class:`drivers.simdrvr.SimDriver` into the flat arrays of :mod:`drivers.kernel.layout` and back.

Why: the compiled cycle flies arrays, the Python driver stays the source of truth between compiled
runs (records, observers and any cycle the kernel hands back read the objects). ``pack`` copies
every state field into ``D`` (and the plan, the latency queue), ``unpack`` copies them back;
a round trip is exact (floats are copied, never recomputed), so a driver unpacked from a pack flies
on in Python exactly as the original. The Python memo caches are exact shortcuts: ``unpack``
resets them to "nothing cached" and the Python driver recomputes what it needs.

``supported(drv)`` says why the kernel cannot fly a driver (None: it can).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np

from drivers.kernel import layout as L
from drivers.simdrvr import SimDriver
from simstack.ocean import UniformCurrent

__all__ = ["DriverArrays", "supported", "pack", "unpack"]

#: the latency queue's command columns and the names ``unpack`` gives them (ACTUATORS' order)
_Q_NAMES: tuple[tuple[int, str], ...] = ((L.Q_FIN, "c_fin"), (L.Q_BATTPOS, "c_battpos"), (L.Q_OIL, "c_de_oil_vol"),
                                         (L.Q_GPS, "c_gps_on"), (L.Q_AIR, "c_air_pump"))
_Q_COLUMN = {"c_fin": L.Q_FIN, "c_battpos": L.Q_BATTPOS, "c_de_oil_vol": L.Q_OIL, "c_ballast_pumped": L.Q_OIL,
             "c_gps_on": L.Q_GPS, "c_air_pump": L.Q_AIR}

#: (D index, SimDriver attribute) of the plain float truth (copied as they are)
_TRUTH_FLOATS: tuple[tuple[int, str], ...] = (
    (L.T, "t"), (L.T_START, "t_start"), (L.X, "x"), (L.Y, "y"), (L.Z, "z"), (L.PSI, "psi"), (L.UC, "uc"),
    (L.VC, "vc"), (L.WATER_DEPTH, "water_depth_m"), (L.U, "U"), (L.GAMMA, "gamma"), (L.ALPHA, "alpha"),
    (L.W, "w"), (L.UH, "uh"), (L.NET_B, "net_buoyancy_n"), (L.PITCH, "pitch"), (L.PITCH_END, "pitch_end"),
    (L.PITCH_RATE, "pitch_rate"), (L.PITCH_STATIC, "pitch_static"), (L.LAG_U, "_lag_u"), (L.LAG_W, "_lag_w"),
    (L.U_DYN, "u_dyn"), (L.W_UP, "w_up"), (L.PLAN_T0, "_plan_t0"), (L.PLAN_T1, "_plan_t1"),
    (L.GPS_LAT, "_gps_lat"), (L.GPS_LON, "_gps_lon"))
#: (D index, SimDriver attribute) of the booleans (0.0 / 1.0 in D)
_TRUTH_BOOLS: tuple[tuple[int, str], ...] = (
    (L.STALLED, "stalled"), (L.PITCH_SETTLING, "pitch_settling"), (L.AT_SURFACE, "at_surface"),
    (L.ON_BOTTOM, "on_bottom"), (L.DYN_ACTIVE, "dyn_active"))
#: (D index, EnergyIntegrator attribute) of the battery's floats (E_T0 / E_T_LAST: nan for None)
_BATTERY_FLOATS: tuple[tuple[int, str], ...] = (
    (L.E_AMPHR, "m_coulomb_amphr_total"), (L.E_CURRENT, "m_coulomb_current"), (L.E_I_AVG, "_i_avg"),
    (L.E_USED_J, "used_j"), (L.E_PREV_PUMPED, "_prev_pumped"), (L.E_PREV_BATTPOS, "_prev_battpos"),
    (L.E_PREV_FIN, "_prev_fin"))
#: the plan's rows and the lists CurrentSampling keeps them in
_PLAN_ROWS: tuple[tuple[int, str], ...] = (
    (L.PLAN_X, "_plan_x"), (L.PLAN_Y, "_plan_y"), (L.PLAN_Z, "_plan_z"), (L.PLAN_U, "_plan_u"),
    (L.PLAN_V, "_plan_v"), (L.PLAN_UZ, "_plan_uz"), (L.PLAN_VZ, "_plan_vz"))
assert [r for r, _ in _PLAN_ROWS] == list(range(L.PLAN_ROWS))  # pack fills PLAN's rows in this order at once


@dataclass
class DriverArrays:
    """The driver as arrays: state ``D``, constants ``P``, glide table columns ``TA`` (alpha) / ``TF``
    (factor), current plan ``PLAN`` (7 x points), latency queue ``Q`` (Q_CAP x 6)."""

    D: np.ndarray
    P: np.ndarray
    TA: np.ndarray
    TF: np.ndarray
    PLAN: np.ndarray
    Q: np.ndarray


def supported(drv: Any) -> str | None:
    """Why the kernel cannot fly ``drv`` (one line), or None when it can.

    The kernel flies a :class:`SimDriver` with the steady flight model, no sensor noise, a constant
    water depth and a latency queue of at most ``Q_CAP`` commands; any current field (a field other
    than a UniformCurrent has each re-plan made by Python: the kernel hands that cycle back)."""
    if type(drv) is not SimDriver:
        return f"not a drivers.simdrvr.SimDriver but a {type(drv).__name__} (its methods may differ)"
    if drv._dynamic or drv.dyn_active:
        return "the dynamic flight model (the kernel flies the steady glide only)"
    if drv._noisy:
        return "sensor noise (the kernel's sense() has none)"
    if drv._depth_varies:
        return "a seafloor that varies (a callable water depth: the kernel takes it constant)"
    if len(drv.actuators.queue) > L.Q_CAP:
        return f"{len(drv.actuators.queue)} commands in the latency queue (the kernel holds {L.Q_CAP})"
    return None


_TABLES: "weakref.WeakKeyDictionary[Any, tuple[np.ndarray, np.ndarray]]" = weakref.WeakKeyDictionary()


def _table_columns(table: Any) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, factor) of a glide table as arrays, made once per table (tables are shared, immutable)."""
    cols = _TABLES.get(table)
    if cols is None:
        cols = _TABLES[table] = (np.array(table.alpha, dtype=np.float64), np.array(table.factor, dtype=np.float64))
    return cols


def _motor_constants(P: np.ndarray, base: int, motor: Any) -> None:
    """A motor's configuration block (MIN, MAX, DEADBAND, RATE_P, RATE_M, PH, STOP) at ``base``."""
    cfg = motor.cfg
    P[base + L.C_MIN] = cfg.minimum
    P[base + L.C_MAX] = cfg.maximum
    P[base + L.C_DEADBAND] = cfg.deadband
    P[base + L.C_RATE_P] = motor._rp
    P[base + L.C_RATE_M] = motor._rm
    P[base + L.C_PH] = motor._ph
    P[base + L.C_STOP] = motor._stop


def _constants(drv: SimDriver) -> np.ndarray:
    """P: the run's constants, as the driver holds them (``SimDriver._init_constants``)."""
    P = np.zeros(L.P_SIZE)
    for i, name in ((L.RHO, "_rho"), (L.RHO_G, "_rho_g"), (L.VG_EFF, "_vg_eff"), (L.EPS, "_eps"), (L.FG, "_fg"),
                    (L.T1, "_t1"), (L.T2, "_t2"), (L.T3, "_t3"), (L.S, "_S"), (L.SV, "_Sv"),
                    (L.K_TURN, "_k_turn"), (L.K_ROLL, "_k_roll"), (L.ROLL0, "_roll0"), (L.ROLL_FIN, "_roll_fin"),
                    (L.INV_COS_G0, "_inv_cos_g0"), (L.DB_DZ, "_db_dz"), (L.MAX_SUBSTEP, "max_substep_s"),
                    (L.MAX_STEADY, "max_steady_step_s"), (L.MAX_DYNAMIC, "max_dynamic_step_s"),
                    (L.PLAN_POINTS, "current_plan_points"), (L.PLAN_DT, "_plan_dt"),
                    (L.PLAN_INV_DT, "_plan_inv_dt"), (L.TOL_Z, "current_tol_z_m"), (L.TOL_XY, "current_tol_xy_m"),
                    (L.FIELD_DT, "_field_dt"), (L.LAT0, "_lat0"), (L.LON0, "_lon0"), (L.M_LAT, "_m_lat"),
                    (L.M_LON, "_m_lon")):
        P[i] = getattr(drv, name)
    P[L.WN_POS] = 1.0 if drv._wn_pos else 0.0
    field = drv._field
    uniform = type(field) is UniformCurrent
    P[L.FIELD_KIND] = 0.0 if uniform else 1.0
    P[L.FIELD_U], P[L.FIELD_V] = (field.u, field.v) if uniform else (math.nan, math.nan)
    osc = drv.osc
    P[L.OSC_SIGMA], P[L.OSC_OMEGA_D], P[L.OSC_INV_OMEGA_D] = osc.sigma, osc.omega_d, osc.inv_omega_d
    P[L.OSC_WN2], P[L.OSC_RAMP_K] = osc.wn2, osc.ramp_k
    P[L.SNAP_PITCH], P[L.SNAP_RATE] = osc.snap_pitch_rad, osc.snap_rate_rad_s
    for base, motor in ((L.PUMP_MIN, drv.pump), (L.BATT_MIN, drv.batt), (L.FIN_MIN, drv.fin)):
        _motor_constants(P, base, motor)
    v = drv.vehicle
    P[L.COMMAND_LATENCY] = drv.actuators.command_latency_s
    P[L.GPS_MAX_DEPTH], P[L.GPS_ACQUIRE_S] = v.gps_max_depth_m, drv.env.gps_acquire_s
    P[L.ALT_MIN_DEPTH], P[L.ALT_RANGE], P[L.VACUUM] = v.altimeter_min_depth_m, v.altimeter_range_m, v.vacuum_inhg
    p = drv.battery.p
    for i, val in ((L.E_V_OPEN, p.v_open_v), (L.E_R_INT, p.r_internal_ohm), (L.E_CAPACITY, p.capacity_ah),
                   (L.E_HOTEL_W, p.hotel_w), (L.E_SURFACE_W, p.surface_w), (L.E_SURFACE_DEPTH, p.surface_depth_m),
                   (L.E_PUMP_OUT, p.pump_out_j_per_cc), (L.E_PUMP_IN, p.pump_in_j_per_cc),
                   (L.E_DENSITY, p.density_kg_m3), (L.E_PUMP_EFF, p.pump_efficiency),
                   (L.E_BATTPOS_J, p.battpos_j_per_in), (L.E_FIN_J, p.fin_j_per_rad), (L.E_TAU_V, p.tau_v_s)):
        P[i] = val
    tab = drv.table
    P[L.MIN_PITCH], P[L.TAB_PITCH0], P[L.TAB_INV_STEP] = tab.min_pitch_rad, tab.pitch[0], tab.inv_step
    P[L.TAB_N], P[L.TAB_GAMMA0] = tab.n, tab.gamma[0]
    return P


def _state(drv: SimDriver, D: np.ndarray | None = None) -> np.ndarray:
    """D (new, or ``D`` overwritten): the truth, the motors and switches, the battery (see the layout)."""
    if D is None:
        D = np.zeros(L.D_SIZE)
    else:
        D.fill(0.0)
    for i, name in _TRUTH_FLOATS:
        D[i] = getattr(drv, name)
    for i, name in _TRUTH_BOOLS:
        D[i] = 1.0 if getattr(drv, name) else 0.0
    D[L.SS0:L.SS5 + 1] = drv._ss
    D[L.CURRENT_CALLS], D[L.CURRENT_POINTS] = drv.current_calls, drv.current_points
    a = drv.actuators
    for base, m in ((L.PUMP_POS, a.pump), (L.BATT_POS, a.batt), (L.FIN_POS, a.fin)):
        D[base + L.M_POS], D[base + L.M_TARGET] = m.position, m.target
        D[base + L.M_MOVING] = 1.0 if m.moving else 0.0
    D[L.GPS_ON] = 1.0 if a.gps_on else 0.0
    D[L.AIR_PUMP] = 1.0 if a.air_pump else 0.0
    D[L.GPS_UP_S] = a.gps_up_s
    D[L.Q_LEN] = len(a.queue)
    bat = drv.battery
    for i, name in _BATTERY_FLOATS:
        D[i] = getattr(bat, name)
    D[L.E_T0] = math.nan if bat.t0 is None else bat.t0
    D[L.E_T_LAST] = math.nan if bat.t_last is None else bat.t_last
    return D


def _queue(drv: SimDriver, Q: np.ndarray | None = None) -> np.ndarray:
    """Q (new, or ``Q`` overwritten): the latency queue, one row per [due s, {command: value}] (nan: not
    in that entry)."""
    if Q is None:
        Q = np.full((L.Q_CAP, L.Q_COLS), math.nan)
    else:
        Q.fill(math.nan)
    for r, (due, cmds) in enumerate(drv.actuators.queue):
        Q[r, L.Q_DUE] = due
        for k, val in cmds.items():  # c_de_oil_vol and c_ballast_pumped: the later one acts, as in apply()
            Q[r, _Q_COLUMN[k]] = val
    return Q


_CONSTANTS: "weakref.WeakKeyDictionary[SimDriver, np.ndarray]" = weakref.WeakKeyDictionary()


def _constants_of(drv: SimDriver) -> np.ndarray:
    """P of ``drv``, built at its first pack and shared by the later ones (the kernel only reads P);
    the command latency, the one constant the driver's API changes (``set_command_latency``), re-read."""
    P = _CONSTANTS.get(drv)
    if P is None:
        P = _CONSTANTS[drv] = _constants(drv)
    P[L.COMMAND_LATENCY] = drv.actuators.command_latency_s
    return P


def pack(drv: SimDriver, into: DriverArrays | None = None) -> DriverArrays:
    """The driver as :class:`DriverArrays` (``supported(drv)`` must be None).

    ``into``: arrays of an earlier pack of this driver to overwrite (no new arrays: the compiled loop
    packs again after each cycle Python flies). P, TA, TF are made once per driver and shared:
    read them, never write them."""
    why = supported(drv)
    if why is not None:
        raise ValueError(f"drivers.kernel.pack: the kernel cannot fly this driver: {why}")
    P = _constants_of(drv)
    TA, TF = _table_columns(drv.table)
    if into is not None and into.PLAN.shape == (L.PLAN_ALL_ROWS, drv.current_plan_points):
        PLAN = into.PLAN
        D, Q = _state(drv, into.D), _queue(drv, into.Q)
        into.P, into.TA, into.TF = P, TA, TF
    else:
        PLAN = np.zeros((L.PLAN_ALL_ROWS, drv.current_plan_points))
        D, Q = _state(drv), _queue(drv)
        into = DriverArrays(D, P, TA, TF, PLAN, Q)
    PLAN[:L.PLAN_ROWS] = [getattr(drv, name) for _, name in _PLAN_ROWS]  # one conversion of the seven lists
    PLAN[L.PLAN_REQ, 0] = L.REQ_NONE  # no re-plan asked of Python (the request rows are the kernel's)
    return into


def _unpack_truth(d: list[float], drv: SimDriver) -> None:
    """The truth and the glide back into the driver (booleans as bool, counters as int)."""
    for i, name in _TRUTH_FLOATS:
        setattr(drv, name, d[i])
    for i, name in _TRUTH_BOOLS:
        setattr(drv, name, d[i] != 0.0)
    drv._ss = (d[L.SS0], d[L.SS1], d[L.SS2], d[L.SS3], d[L.SS4], d[L.SS5] != 0.0)
    points = int(d[L.CURRENT_POINTS])
    if drv.current_points != points and type(drv._field) is UniformCurrent:
        # the points of the plans the kernel made itself, as velocity() counts them (in any other field
        # the kernel's plans were answered by velocity() calls, which counted their own)
        drv._field.calls += points - drv.current_points
    drv.current_calls, drv.current_points = int(d[L.CURRENT_CALLS]), points


def _unpack_actuators(d: list[float], Q: np.ndarray, drv: SimDriver) -> None:
    """Motors, switches and the latency queue (as Python keeps it: [due s, {command: value}])."""
    a = drv.actuators
    for base, m in ((L.PUMP_POS, a.pump), (L.BATT_POS, a.batt), (L.FIN_POS, a.fin)):
        m.position, m.target, m.moving = d[base + L.M_POS], d[base + L.M_TARGET], d[base + L.M_MOVING] != 0.0
    a.gps_on, a.air_pump = d[L.GPS_ON] != 0.0, d[L.AIR_PUMP] != 0.0
    a.gps_up_s = d[L.GPS_UP_S]
    queue: list[list[Any]] = []
    for row in Q[:int(d[L.Q_LEN])].tolist():
        queue.append([row[L.Q_DUE], {name: row[c] for c, name in _Q_NAMES if row[c] == row[c]}])
    a.queue[:] = queue  # the same list object (the runner may hold it)


def _reset_memos(drv: SimDriver) -> None:
    """The memo caches to "nothing cached" (SimDriver._init_constants): Python recomputes them."""
    drv._psi_trig = (math.nan, 0.0, 0.0)
    drv._roll_turn = (math.nan, 0.0)
    drv._envelope_cache = (math.nan,) * 4
    drv._node_cache = None
    drv.table.last_node = (math.nan,) * 6


def unpack(arrays: DriverArrays, drv: SimDriver) -> None:
    """Every state field of ``arrays`` back into ``drv`` (the driver they were packed from, or a copy)."""
    d = arrays.D.tolist()
    _unpack_truth(d, drv)
    _unpack_actuators(d, arrays.Q, drv)
    bat = drv.battery
    for i, name in _BATTERY_FLOATS:
        setattr(bat, name, d[i])
    bat.t0 = None if math.isnan(d[L.E_T0]) else d[L.E_T0]
    bat.t_last = None if math.isnan(d[L.E_T_LAST]) else d[L.E_T_LAST]
    for row, name in _PLAN_ROWS:
        setattr(drv, name, arrays.PLAN[row].tolist())
    _reset_memos(drv)

