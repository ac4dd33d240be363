"""Pack a :class:`~simstack.control.flight.FlightSoftware` into the compiled cycle's arrays, and back.

Why: the Python objects stay the source of truth between compiled runs. ``pack_fs`` copies the
flight software, its dead reckoning, heading autopilot and pitch servo into ``F``
(:mod:`simstack.control.kernel.fs_layout`) and its behaviours into ``BK`` / ``BS`` / ``BD``
(:mod:`simstack.control.kernel.pack_behaviors`); ``unpack_fs`` copies everything back, so the
Python flight software can fly the next cycle (an event) as if it had flown them all.
Owners (of a control, of the autopilot) are positions in ``fs.cycle_list``, -1 for None and -2
for the flight software's own holder; booleans are 0.0 / 1.0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from operator import attrgetter
from typing import Any

import numpy as np

from simstack.control import flight as _flight
from simstack.control.autopilot import HeadingAutopilot, PitchServo
from simstack.control.dead_reckoning import DeadReckoning
from simstack.control.kernel import fs_layout as L
from simstack.control.kernel.pack_behaviors import (owner_code, owner_from_code, pack_behaviors, supported_behaviors,
                                                    unpack_behaviors)

__all__ = ["FSArrays", "supported_fs", "pack_fs", "unpack_fs", "new_event_buffer"]

#: (F index, attribute of the FlightSoftware): plain numbers and booleans
FS_ATTRS: tuple[tuple[int, str], ...] = (
    (L.U_CYCLE_TIME, "u_cycle_time"), (L.USE_CC, "use_cc"), (L.U_REQD_DEPTH_AT_SURFACE, "u_reqd_depth_at_surface"),
    (L.U_IRIDIUM_CALL_SECS, "u_iridium_call_secs"), (L.F_MAX_WORKING_DEPTH, "f_max_working_depth"),
    (L.U_DIVE_DEPTH, "u_dive_depth"), (L.PUMP_MAX, "pump_max"), (L.BATT_LO, "batt_lo"), (L.BATT_HI, "batt_hi"),
    (L.SURFACE_BATTPOS, "surface_battpos"), (L.HOLDOFF, "holdoff"), (L.PITCH_STEADY, "pitch_steady"),
    (L.CYCLE_INDEX, "cycle_index"), (L.T0_ABS, "t0_abs"), (L.M_PRESENT_TIME, "m_present_time"), (L.T, "t"),
    (L.DT, "dt"), (L.M_DEPTH, "m_depth"), (L.M_PITCH, "m_pitch"), (L.M_HEADING, "m_heading"), (L.M_ROLL, "m_roll"),
    (L.M_ALTITUDE, "m_altitude"), (L.M_BATTERY, "m_battery"), (L.M_CHARGE, "m_lithium_battery_relative_charge"),
    (L.M_BATTPOS, "m_battpos"), (L.M_OIL, "m_oil"), (L.M_FIN, "m_fin"), (L.M_HDG_RATE, "m_hdg_rate"),
    (L.M_GPS_LAT, "m_gps_lat"), (L.M_GPS_LON, "m_gps_lon"), (L.GPS_FIX, "gps_fix"), (L.PITCH_PREV, "_pitch_prev"),
    (L.HAS_ORIGIN, "has_origin"), (L.LAT0, "lat0"), (L.LON0, "lon0"), (L.M_PER_LAT, "m_per_lat"),
    (L.M_PER_LON, "m_per_lon"), (L.M_DIST_TO_WPT, "m_dist_to_wpt"), (L.X_HIT_A_WAYPOINT, "x_hit_a_waypoint"),
    (L.T_LAST_COMMS, "t_last_comms"), (L.WANT_C_HEADING, "want_c_heading"), (L.PITCH_MODE, "pitch_mode"),
    (L.PITCH_VALUE, "pitch_value"), (L.BPUMP_VALUE, "bpump_value"), (L.SURFACE_KIT, "surface_kit"),
    (L.C_HEADING, "c_heading"), (L.C_FIN, "c_fin"), (L.C_PITCH, "c_pitch"), (L.C_BATTPOS, "c_battpos"),
    (L.C_DE_OIL_VOL, "c_de_oil_vol"), (L.C_GPS_ON, "c_gps_on"), (L.C_AIR_PUMP, "c_air_pump"),
    (L.X_INFLECTING, "x_inflecting"), (L.T_INFLECTION, "t_inflection"), (L.X_WPT_INDEX, "x_wpt_index"),
    (L.C_WPT_X, "c_wpt_x"), (L.C_WPT_Y, "c_wpt_y"), (L.C_WPT_LAT, "c_wpt_lat"), (L.C_WPT_LON, "c_wpt_lon"),
    (L.M_TOT_NUM_INFLECTIONS, "m_tot_num_inflections"), (L.STATUS, "status"), (L.SURFACINGS, "surfacings"),
    (L.IDLE_CYCLES, "_idle_cycles"), (L.ABORT_PHASE, "_abort_phase"), (L.ABORT_T_SURFACE, "_abort_t_surface"),
)
#: (F index, attribute of the FlightSoftware) holding a behaviour, the holder or None
OWNER_ATTRS: tuple[tuple[int, str], ...] = (
    (L.HDG_OWNER, "hdg_owner"), (L.PITCH_OWNER, "pitch_owner"), (L.BPUMP_OWNER, "bpump_owner"),
    (L.PREV_HDG_OWNER, "prev_hdg_owner"), (L.PREV_PITCH_OWNER, "prev_pitch_owner"),
    (L.PREV_BPUMP_OWNER, "prev_bpump_owner"),
)
#: (F index, attribute of fs.dr)
DR_ATTRS: tuple[tuple[int, str], ...] = (
    (L.DR_X, "x"), (L.DR_Y, "y"), (L.DR_STATE, "state"), (L.DR_SPEED, "speed"), (L.DR_AVG_SPEED, "avg_speed"),
    (L.DR_WATER_VX, "water_vx"), (L.DR_WATER_VY, "water_vy"), (L.DR_T_LAST_FIX, "t_last_fix"),
    (L.DR_SURF_X, "surf_x"), (L.DR_SURF_Y, "surf_y"), (L.DR_T_SURF, "t_surf"), (L.DR_FIX_X, "fix_x"),
    (L.DR_FIX_Y, "fix_y"), (L.DR_MIN_PITCH, "min_pitch"), (L.DR_MAX_SPEED, "max_speed"),
    (L.DR_AVG_ALPHA, "avg_alpha"), (L.DR_FIXES, "fixes"), (L.DR_WATER_ESTIMATES, "water_estimates"),
    (L.DR_LAST_DR_TIME, "last_dr_time"), (L.DR_AOA, "aoa"),
)
#: (F index, attribute of fs.ap) (its integrals and owner are handled apart)
AP_ATTRS: tuple[tuple[int, str], ...] = (
    (L.AP_KP, "kp"), (L.AP_KI, "ki"), (L.AP_KD, "kd"), (L.AP_FIN_MAX, "fin_max"), (L.AP_DEADBAND, "deadband"),
)
#: (F index, attribute of fs.servo)
SV_ATTRS: tuple[tuple[int, str], ...] = (
    (L.SV_GAIN, "gain"), (L.SV_DEADBAND, "deadband"), (L.SV_MAX_STEP, "max_step"), (L.SV_LO, "lo"),
    (L.SV_HI, "hi"), (L.SV_SETTLED, "settled"),
)
#: the attributes the Python code keeps as bool / int (all others are floats; pitch_mode keeps its own type:
#: behaviours pass an int or a float)
BOOLS = frozenset({"use_cc", "gps_fix", "has_origin", "x_hit_a_waypoint", "surface_kit", "x_inflecting", "settled"})
INTS = frozenset({"cycle_index", "x_wpt_index", "m_tot_num_inflections", "status", "surfacings", "_idle_cycles",
                  "_abort_phase", "state", "fixes", "water_estimates"})


class _Fields:
    """One object's fields in F, grouped so a pack is one attrgetter and one numpy assignment and an
    unpack one loop per type (a WAKE packs and unpacks: ~300 times in 24 h of nsb3)."""

    def __init__(self, attrs: tuple[tuple[int, str], ...]) -> None:
        self.index = np.array([i for i, _ in attrs], dtype=np.int64)
        self.get = attrgetter(*[a for _, a in attrs])
        self.groups = tuple((np.array([i for i, a in attrs if pick(a)], dtype=np.int64),
                             tuple(a for _, a in attrs if pick(a)), conv)
                            for pick, conv in ((lambda a: a in BOOLS, bool), (lambda a: a in INTS, int),
                                               (lambda a: a not in BOOLS and a not in INTS, None)))

    def pack(self, obj: Any, F: np.ndarray) -> None:
        F[self.index] = np.fromiter(self.get(obj), np.float64, len(self.index))

    def unpack(self, F: np.ndarray, obj: Any) -> None:
        for index, names, conv in self.groups:
            values = F[index].tolist()
            if conv is not None:
                values = map(conv, values)
            for a, v in zip(names, values):
                setattr(obj, a, v)


_FS = _Fields(tuple((i, a) for i, a in FS_ATTRS if a != "pitch_mode"))
_DR, _AP, _SV = _Fields(DR_ATTRS), _Fields(AP_ATTRS), _Fields(SV_ATTRS)


def new_event_buffer() -> np.ndarray:
    """An empty event buffer ``EV`` (float64 [EV_CAP, EV_COLS]; ``F[EV_LEN]`` counts its rows in use)."""
    return np.zeros((L.EV_CAP, L.EV_COLS))


@dataclass
class FSArrays:
    """The compiled cycle's flight-software arrays: ``F`` (float64 [F_SIZE]), the behaviours'
    ``BK`` (int64 kind per entry of ``fs.cycle_list``), ``BS`` (float64 state rows), ``BD`` (float64 data),
    and the event buffer ``EV`` (the events the kernel flew, ``F[EV_LEN]`` of them: drain them with
    :func:`simstack.control.kernel.events_k.kernel_events` before :func:`unpack_fs`)."""

    F: np.ndarray
    BK: np.ndarray
    BS: np.ndarray
    BD: np.ndarray
    EV: np.ndarray = field(default_factory=new_event_buffer)


def _owners(fs: Any) -> list[Any]:
    return [getattr(fs, a) for _, a in OWNER_ATTRS] + [fs.ap.owner]


def supported_fs(fs: Any) -> str | None:
    """None when the compiled cycle can fly ``fs``, else why not (one line).

    The kernel mirrors :class:`FlightSoftware` itself with its own dead reckoning, autopilot and
    servo; a subclass or replaced part may fly differently, so it is refused.
    """
    if type(fs) is not _flight.FlightSoftware:
        return f"the flight software is a {type(fs).__name__}, not a FlightSoftware"
    for part, cls in (("dr", DeadReckoning), ("ap", HeadingAutopilot), ("servo", PitchServo)):
        if type(getattr(fs, part)) is not cls:
            return f"fs.{part} is a {type(getattr(fs, part)).__name__}, not a {cls.__name__}"
    holder_or_listed = [_flight._Holder, None, *fs.cycle_list]
    for o in _owners(fs):
        if not any(o is c for c in holder_or_listed):
            return f"a control owner ({o!r}) is neither a behaviour of the cycle list nor the flight software"
    w = fs.want_fin_value
    if w is not None and w != w:
        return "want_fin_value is nan (the kernel's nan stands for None)"
    return supported_behaviors(fs)  # a behaviour class without a kernel kind is held: it wakes Python


def pack_fs(fs: Any) -> FSArrays:
    """``fs`` (a :class:`FlightSoftware` that :func:`supported_fs` accepts) as the kernel's arrays."""
    F = np.zeros(L.F_SIZE)
    _FS.pack(fs, F)
    F[L.PITCH_MODE] = fs.pitch_mode
    cl = fs.cycle_list
    for i, a in OWNER_ATTRS:
        F[i] = owner_code(cl, getattr(fs, a))
    F[L.WANT_FIN_VALUE] = math.nan if fs.want_fin_value is None else fs.want_fin_value
    F[L.SERVO_KEY_MODE], F[L.SERVO_KEY_VALUE] = fs._servo_key
    _DR.pack(fs.dr, F)
    ap = fs.ap
    _AP.pack(ap, F)
    _SV.pack(fs.servo, F)
    F[L.AP_INT_DIVE], F[L.AP_INT_CLIMB] = ap.ints
    F[L.AP_OWNER] = owner_code(cl, ap.owner)
    BK, BS, BD = pack_behaviors(fs)
    return FSArrays(F, BK, BS, BD, new_event_buffer())  # F[EV_LEN] = 0: the events so far are in fs.events


def unpack_fs(arrays: FSArrays, fs: Any) -> None:
    """Everything of ``arrays`` back into ``fs``, its parts and its behaviours (the inverse of pack_fs);
    every attribute keeps the type the Python code gives it. Events still in the buffer would be lost:
    refused (drain them first with :func:`simstack.control.kernel.events_k.kernel_events`)."""
    F = arrays.F
    if F[L.EV_LEN] != 0.0:
        raise RuntimeError(f"unpack_fs: {int(F[L.EV_LEN])} kernel events not drained into fs.events "
                           "(call simstack.control.kernel.events_k.kernel_events first)")
    _FS.unpack(F, fs)
    fs.pitch_mode = type(fs.pitch_mode)(F[L.PITCH_MODE].item())
    cl = fs.cycle_list
    for i, a in OWNER_ATTRS:
        setattr(fs, a, owner_from_code(cl, F[i]))
    w = F[L.WANT_FIN_VALUE].item()
    fs.want_fin_value = None if w != w else w
    fs._servo_key = (type(fs._servo_key[0])(F[L.SERVO_KEY_MODE].item()), F[L.SERVO_KEY_VALUE].item())
    _DR.unpack(F, fs.dr)
    ap = fs.ap
    _AP.unpack(F, ap)
    _SV.unpack(F, fs.servo)
    ap.ints[0], ap.ints[1] = F[L.AP_INT_DIVE].item(), F[L.AP_INT_CLIMB].item()
    ap.owner = owner_from_code(cl, F[L.AP_OWNER])
    unpack_behaviors(arrays.BK, arrays.BS, arrays.BD, fs)
