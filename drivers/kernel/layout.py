"""The driver's state as flat float64 arrays, declared once: each block a table of (name, unit, meaning).

Why tables: the index constants (``D[Z]`` is the depth, m), the driver's attribute views
(``drv.z`` reads ``drv.D[Z]``) and the constants block ``P`` are all generated from the one row
that declares a field, so a new state field is one line here. The constants are module-level ints
(numba compiles them in as constants). :class:`drivers.simdrvr.SimDriver` holds its truth in these
arrays; the compiled cycle flies the very same arrays.

Arrays (all float64):

* ``D`` (``D_SIZE``): the mutable state (:data:`D_TABLE`). Booleans are 0.0 / 1.0. A motor is a
  block of three (POS, TARGET, MOVING) at ``PUMP_POS + 3 * m`` (m = 0 pump, 1 battery, 2 fin).
* ``P`` (``P_SIZE``): the run's constants (:data:`P_TABLE`). A motor's configuration is a block of
  eight at ``PUMP_MIN + 8 * m`` (MIN, MAX, DEADBAND, RATE_P, RATE_M, PH, STOP, spare).
* ``TA``, ``TF``: the glide table's ``alpha`` and ``factor`` columns (``table.gamma[0]``,
  ``pitch[0]``, ``inv_step``, ``n``, ``min_pitch_rad`` are in ``P``).
* ``PLAN`` (``PLAN_ALL_ROWS`` x ``current_plan_points``): the current plan's rows ``PLAN_X`` ..
  ``PLAN_VZ``, then a re-plan's request to Python and its answer (``PLAN_RX`` .. ``PLAN_REQ``).
* ``Q`` (``Q_CAP`` x 6): the latency queue, ``D[Q_LEN]`` rows in due order, columns ``Q_DUE``
  (s until due) and the commands ``Q_FIN`` .. ``Q_AIR`` (nan: not in that command).

Units are the driver's (SI, cc, inches, rad).
"""

from __future__ import annotations

from typing import Any, NamedTuple


class Field(NamedTuple):
    """One slot of a state block: its index constant, unit, meaning, the driver attribute that views it
    ("" none) and how the view reads it ("f" float, "b" bool 0/1, "i" int)."""

    name: str
    unit: str
    meaning: str
    attr: str = ""
    kind: str = "f"


#: D: the mutable state (the truth, the motors and switches, the battery)
D_TABLE: tuple[Field, ...] = (
    Field("T", "s", "driver clock", "t"),
    Field("T_START", "s", "clock at the start", "t_start"),
    Field("X", "m", "east, environment frame", "x"),
    Field("Y", "m", "north", "y"),
    Field("Z", "m", "depth, + down", "z"),
    Field("PSI", "rad", "true heading, [0, 2 pi)", "psi"),
    Field("UC", "m/s", "true current east at the last sub-step", "uc"),
    Field("VC", "m/s", "true current north", "vc"),
    Field("WATER_DEPTH", "m", "seafloor depth under the glider", "water_depth_m"),
    Field("U", "m/s", "speed through the water", "U"),
    Field("GAMMA", "rad", "glide angle, + climbing", "gamma"),
    Field("ALPHA", "rad", "angle of attack", "alpha"),
    Field("W", "m/s", "vertical speed, + down", "w"),
    Field("UH", "m/s", "horizontal speed through the water", "uh"),
    Field("STALLED", "0/1", "the glide is stalled", "stalled", "b"),
    Field("NET_B", "N", "net buoyancy, + up", "net_buoyancy_n"),
    Field("PITCH", "rad", "the pitch the glide was last taken at", "pitch"),
    Field("PITCH_END", "rad", "pitch at the end of the last sub-step", "pitch_end"),
    Field("PITCH_RATE", "rad/s", "pitch rate there", "pitch_rate"),
    Field("PITCH_STATIC", "rad", "trim pitch", "pitch_static"),
    Field("PITCH_SETTLING", "0/1", "the pitch still swings", "pitch_settling", "b"),
    Field("AT_SURFACE", "0/1", "floating at the surface", "at_surface", "b"),
    Field("ON_BOTTOM", "0/1", "resting on the seafloor", "on_bottom", "b"),
    Field("DYN_ACTIVE", "0/1", "the dynamic glide is flown (the kernel flies only 0)", "dyn_active", "b"),
    Field("LAG_U", "m/s", "dynamic glide's horizontal lag kept after the snap", "_lag_u"),
    Field("LAG_W", "m/s", "its vertical lag", "_lag_w"),
    Field("U_DYN", "m/s", "dynamic model's horizontal velocity", "u_dyn"),
    Field("W_UP", "m/s", "dynamic model's vertical velocity, + up", "w_up"),
    Field("SS0", "m/s", "steady glide U (zeroed when resting)"),
    Field("SS1", "rad", "steady glide gamma"),
    Field("SS2", "rad", "steady glide alpha"),
    Field("SS3", "m/s", "steady glide w"),
    Field("SS4", "m/s", "steady glide uh"),
    Field("SS5", "0/1", "steady glide stalled"),
    Field("PLAN_T0", "s", "current plan start", "_plan_t0"),
    Field("PLAN_T1", "s", "current plan end", "_plan_t1"),
    Field("CURRENT_CALLS", "-", "vectorised field calls made", "current_calls", "i"),
    Field("CURRENT_POINTS", "-", "points evaluated in them", "current_points", "i"),
    Field("GPS_LAT", "DDMM.mmm", "latitude of the last fix (69696969 none)", "_gps_lat"),
    Field("GPS_LON", "DDMM.mmm", "longitude of the last fix", "_gps_lon"),
    # actuators and the latency queue (motor blocks: POS, TARGET, MOVING)
    Field("PUMP_POS", "cc", "pump position (motor block 0)"),
    Field("PUMP_TARGET", "cc", "pump target"),
    Field("PUMP_MOVING", "0/1", "pump moving"),
    Field("BATT_POS", "in", "battery position (motor block 1)"),
    Field("BATT_TARGET", "in", "battery target"),
    Field("BATT_MOVING", "0/1", "battery moving"),
    Field("FIN_POS", "rad", "fin position (motor block 2)"),
    Field("FIN_TARGET", "rad", "fin target"),
    Field("FIN_MOVING", "0/1", "fin moving"),
    Field("GPS_ON", "0/1", "GPS switched on", "gps_on", "b"),
    Field("AIR_PUMP", "0/1", "air pump on", "air_pump", "b"),
    Field("GPS_UP_S", "s", "time the GPS has been on with the antenna out", "gps_up_s"),
    Field("Q_LEN", "-", "commands in the latency queue (rows of Q)"),
    # the battery pack (drivers.energy)
    Field("E_AMPHR", "Ah", "charge drawn", "m_coulomb_amphr_total"),
    Field("E_CURRENT", "A", "current of the last reading", "m_coulomb_current"),
    Field("E_I_AVG", "A", "smoothed current", "_i_avg"),
    Field("E_USED_J", "J", "energy drawn", "used_j"),
    Field("E_T0", "s", "first reading (nan: none)"),
    Field("E_T_LAST", "s", "last reading (nan: not started)"),
    Field("E_PREV_PUMPED", "cc", "pump at the last reading", "_prev_pumped"),
    Field("E_PREV_BATTPOS", "in", "battery at the last reading", "_prev_battpos"),
    Field("E_PREV_FIN", "rad", "fin at the last reading", "_prev_fin"),
    # the dynamic glide's snap to the steady one (drivers.kernel.dynamic_k)
    Field("GAP_U", "m/s", "dynamic minus steady horizontal speed at the last sub-step", "_gap_u"),
    Field("GAP_W", "m/s", "dynamic minus steady vertical speed there", "_gap_w"),
    Field("SNAP_CALM", "-", "sub-steps in a row with a settled gap", "_snap_calm", "i"),
    Field("DYN_FIN_SPEED", "m/s", "the dynamic sub-step's mean flow speed past the fin", "_dyn_fin_speed"),
    Field("DYN_FIN_SPEED_SIGNED", "m/s", "that speed signed by climb / dive (the heel's turn)",
          "_dyn_fin_speed_signed"),
)
D_SPARE = 8  #: spare slots at the end of D

_M = ("MIN", "MAX", "DEADBAND", "RATE_P", "RATE_M", "PH", "STOP", "SPARE_")
_M_MEANING = ("lower limit", "upper limit", "deadband", "speed, + moves", "speed, - moves",
              "rate-halving pressure (bar)", "stop distance short of the target", "-")


def _motor_config(motor: str, unit: str) -> tuple[Field, ...]:
    """A motor's configuration block of eight (the Motor's constants)."""
    units = (unit, unit, unit, f"{unit}/s", f"{unit}/s", "bar", unit, "-")
    return tuple(Field(f"{motor}_{n}", u, f"{motor.lower()} {m}") for n, u, m in zip(_M, units, _M_MEANING))


#: P: the run's constants (attr: the SimDriver attribute they are taken from once, at the start)
P_TABLE: tuple[Field, ...] = (
    Field("RHO", "kg/m3", "water density", "_rho"),
    Field("RHO_G", "N/m3", "rho g", "_rho_g"),
    Field("VG_EFF", "m3", "hull volume at the water temperature", "_vg_eff"),
    Field("EPS", "1/Pa", "hull compressibility", "_eps"),
    Field("FG", "N", "weight", "_fg"),
    Field("T1", "rad/cc", "trim T1 * 1e-6", "_t1"),
    Field("T2", "1/in", "trim T2 * INCH_M", "_t2"),
    Field("T3", "-", "trim T3", "_t3"),
    Field("S", "m2", "wing area", "_S"),
    Field("SV", "m2", "broadside Cd area", "_Sv"),
    Field("K_TURN", "1/m", "fin turn gain", "_k_turn"),
    Field("K_ROLL", "1/m", "heel turn gain", "_k_roll"),
    Field("ROLL0", "rad", "roll offset", "_roll0"),
    Field("ROLL_FIN", "-", "roll per fin angle", "_roll_fin"),
    Field("WN_POS", "0/1", "pitch_wn > 0 (0: the pitch jumps to the static pitch)", "_wn_pos", "b"),
    Field("INV_COS_G0", "-", "1 / cos(table.gamma[0])", "_inv_cos_g0"),
    Field("DB_DZ", "N/m", "hull compression", "_db_dz"),
    Field("MIN_PITCH", "rad", "table.min_pitch_rad (stall kinks -pm, 0, pm)"),
    Field("MAX_SUBSTEP", "s", "sub-step while motors move", "max_substep_s"),
    Field("MAX_STEADY", "s", "sub-step in steady flight", "max_steady_step_s"),
    Field("MAX_DYNAMIC", "s", "sub-step while the dynamic glide relaxes", "max_dynamic_step_s"),
    Field("PLAN_POINTS", "-", "current plan points n", "current_plan_points", "i"),
    Field("PLAN_DT", "s", "current plan's point spacing", "_plan_dt"),
    Field("PLAN_INV_DT", "1/s", "1 / PLAN_DT", "_plan_inv_dt"),
    Field("TOL_Z", "m", "re-plan depth tolerance", "current_tol_z_m"),
    Field("TOL_XY", "m", "re-plan horizontal tolerance", "current_tol_xy_m"),
    Field("FIELD_DT", "s", "field time = t + FIELD_DT", "_field_dt"),
    Field("FIELD_KIND", "-", "0: UniformCurrent (the kernel plans itself); 1: any other field (Python's call)"),
    Field("FIELD_U", "m/s", "UniformCurrent u"),
    Field("FIELD_V", "m/s", "UniformCurrent v"),
    Field("OSC_SIGMA", "1/s", "pitch oscillator decay rate"),
    Field("OSC_OMEGA_D", "rad/s", "damped frequency"),
    Field("OSC_INV_OMEGA_D", "s", "1 / omega_d"),
    Field("OSC_WN2", "1/s2", "wn^2"),
    Field("OSC_RAMP_K", "s", "a ramp's lag 2 zeta / wn"),
    Field("SNAP_PITCH", "rad", "pitch snap tolerance"),
    Field("SNAP_RATE", "rad/s", "pitch rate snap tolerance"),
    *_motor_config("PUMP", "cc"),
    *_motor_config("BATT", "in"),
    *_motor_config("FIN", "rad"),
    Field("COMMAND_LATENCY", "s", "command latency"),
    Field("GPS_MAX_DEPTH", "m", "deepest GPS antenna out"),
    Field("GPS_ACQUIRE_S", "s", "GPS time to a fix"),
    Field("LAT0", "deg", "environment frame origin latitude", "_lat0"),
    Field("LON0", "deg", "its longitude", "_lon0"),
    Field("M_LAT", "m/deg", "metres per degree of latitude", "_m_lat"),
    Field("M_LON", "m/deg", "metres per degree of longitude", "_m_lon"),
    Field("ALT_MIN_DEPTH", "m", "altimeter's shallowest depth"),
    Field("ALT_RANGE", "m", "altimeter range"),
    Field("VACUUM", "inHg", "vacuum reading"),
    Field("E_V_OPEN", "V", "battery open-circuit voltage"),
    Field("E_R_INT", "ohm", "internal resistance"),
    Field("E_CAPACITY", "Ah", "capacity"),
    Field("E_HOTEL_W", "W", "hotel load"),
    Field("E_SURFACE_W", "W", "extra load at the surface"),
    Field("E_SURFACE_DEPTH", "m", "depth counted as surface"),
    Field("E_PUMP_OUT", "J/cc", "pump energy out"),
    Field("E_PUMP_IN", "J/cc", "pump energy in"),
    Field("E_DENSITY", "kg/m3", "density of the pump's energy reference"),
    Field("E_PUMP_EFF", "-", "pump efficiency"),
    Field("E_BATTPOS_J", "J/in", "battery motor energy"),
    Field("E_FIN_J", "J/rad", "fin motor energy"),
    Field("E_TAU_V", "s", "smoothing time"),
    Field("TAB_PITCH0", "rad", "table.pitch[0]"),
    Field("TAB_INV_STEP", "1/rad", "table.inv_step"),
    Field("TAB_N", "-", "table.n"),
    Field("TAB_GAMMA0", "rad", "table.gamma[0]"),
    # the dynamic flight model (drivers.kernel.dynamic_k)
    Field("DYNAMIC", "0/1", "the vehicle flies the dynamic model", "_dynamic", "b"),
    Field("SNAP_TOL", "m/s2", "the dynamic glide snaps once its gap to the steady changes more slowly", "_snap_tol"),
    Field("SNAP_GAP", "m/s", "a larger gap is a transient, not a lag", "_snap_gap"),
    Field("INNER_LH", "-", "lambda h of RK4's inner steps", "_inner_lh"),
    Field("LAM_FAST", "1/m", "fast mode rate per m/s of speed", "_lam_fast"),
    Field("MG", "kg", "mass", "_mg"),
    Field("K1", "-", "added mass along the body", "_k1"),
    Field("K2", "-", "added mass across the body", "_k2"),
    Field("A_LIFT", "1/rad", "lift slope a_w + a_h", "_a_lift"),
    Field("CD0", "-", "drag coefficient", "_cd0"),
    Field("CD1", "1/rad2", "induced drag coefficient", "_cd1"),
    Field("ALIN", "rad", "stall angle of attack", "_alin"),
    Field("CD_BS", "-", "broadside drag over the wing area", "_cd_bs"),
)
P_SPARE = 8  #: spare slots at the end of P


def _declare(table: tuple[Field, ...]) -> dict[str, int]:
    """The index constant of each row (its position), checked unique."""
    out = {f.name: i for i, f in enumerate(table)}
    assert len(out) == len(table), "a state name declared twice"
    return out


D_INDEX = _declare(D_TABLE)
P_INDEX = _declare(P_TABLE)
globals().update(D_INDEX)
globals().update(P_INDEX)
D_SIZE = len(D_TABLE) + D_SPARE  #: length of D
P_SIZE = len(P_TABLE) + P_SPARE  #: length of P

#: motor numbers (blocks in D and P)
PUMP, BATT, FIN = 0, 1, 2
#: offsets in a motor's D block / P block
M_POS, M_TARGET, M_MOVING = 0, 1, 2
C_MIN, C_MAX, C_DEADBAND, C_RATE_P, C_RATE_M, C_PH, C_STOP = 0, 1, 2, 3, 4, 5, 6

# -- PLAN rows
PLAN_X, PLAN_Y, PLAN_Z, PLAN_U, PLAN_V, PLAN_UZ, PLAN_VZ = 0, 1, 2, 3, 4, 5, 6
PLAN_ROWS = 7  #: the plan itself
# -- PLAN rows of a re-plan by the field's own Python call: the predicted track at the plan's points
#    is asked, the field's vectorised call answers on exactly those points, the plan is taken from it
PLAN_RX, PLAN_RY, PLAN_RZ, PLAN_RT = 7, 8, 9, 10  #: the request: track x, y, z (m) and field time (s)
PLAN_AU0, PLAN_AU1, PLAN_AV0, PLAN_AV1 = 11, 12, 13, 14  #: the answer: u, v (m/s) at z and PLAN_DZ_M deeper
PLAN_REQ = 15  #: [PLAN_REQ, 0]: 0 none, 1 asked, 2 answered; [PLAN_REQ, 1]: the request's plan start t (s)
PLAN_ALL_ROWS = 16
REQ_NONE, REQ_ASKED, REQ_ANSWERED = 0.0, 1.0, 2.0
PLAN_DZ_M = 0.25  #: m: the plan's depth offset for the current's depth gradient

# -- Q: the latency queue
Q_CAP = 64  #: rows (a queue longer than this hands the cycle back to Python)
Q_DUE, Q_FIN, Q_BATTPOS, Q_OIL, Q_GPS, Q_AIR = 0, 1, 2, 3, 4, 5
Q_COLS = 6

# -- what a kernel function returns
OK = 0  #: flown
WAKE = 1  #: something the kernel does not fly happened: the caller discards the cycle, Python flies it
NEED_PLAN = 2  #: a re-plan needs the field's Python call: the caller answers it and flies the cycle again


def _view(array: str, i: int, kind: str, doc: str) -> property:
    """A property reading slot ``i`` of the owner's array ``array`` as a float / bool / int; setting writes it."""
    if kind == "b":
        def get(self: Any) -> bool:
            return getattr(self, array).item(i) != 0.0

        def put(self: Any, v: Any) -> None:
            getattr(self, array)[i] = 1.0 if v else 0.0
    elif kind == "i":
        def get(self: Any) -> int:  # type: ignore[misc]
            return int(getattr(self, array).item(i))

        def put(self: Any, v: Any) -> None:
            getattr(self, array)[i] = v
    else:
        def get(self: Any) -> float:  # type: ignore[misc]
            return getattr(self, array).item(i)

        def put(self: Any, v: Any) -> None:
            getattr(self, array)[i] = v
    return property(get, put, doc=doc)


def views(table: tuple[Field, ...], array: str, only: tuple[str, ...] = (), offset: int = 0) -> dict[str, property]:
    """The attribute views of ``table``'s rows that name one (``only``: of those names), over the owner's
    array attribute ``array`` starting at ``offset``: {attribute: property}, for a class body."""
    return {f.attr: _view(array, offset + i, f.kind, f"{f.unit}: {f.meaning}")
            for i, f in enumerate(table) if f.attr and (not only or f.attr in only)}
