"""The table of behaviours simstack knows, and each behaviour argument (b_arg).

A Slocum glider's ``masterdata`` declares every behaviour and every b_arg with
its unit and default; a mission file may only set what is declared there. This
module is simstack's equivalent: :data:`BEHAVIORS` maps a behaviour name (as in
``behavior: yo``) to its arguments, each an :class:`ArgSpec` (unit, default,
what it means). The mission parser rejects anything not in the table, with
file and line; the flight-software behaviours read their arguments by these
names, so a typo can never be skipped in silence.

The defaults follow Teledyne's masterdata as far as we know it; they matter
only when a mission leaves an argument out (well-written missions, comet's
included, set everything they depend on). ``heading_list`` is a simstack
extension -- it is *not* in Teledyne's firmware -- for the paper's timed heading
list (section II: "a list of times for heading changes").

Units are the masterdata spellings. Within a family the spellings are
interchangeable (``s`` / ``sec``; comet's own files use both); a unit from
another family (``overtime(m)``) is an error, because a value written in the
wrong unit would otherwise be silently misread.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

# ----------------------------------------------------------------------------
# Enumerations (beh_args.h on the glider)
# ----------------------------------------------------------------------------

#: ``start_when`` / ``stop_when`` / ``list_stop_when`` values (``BAW_*`` in
#: Teledyne's beh_args.h). For ``stop_when`` 0 means "when complete".
START_WHEN: Mapping[int, str] = MappingProxyType({
    0: "BAW_IMMEDIATELY: at once (for stop_when: BAW_COMPLETE, when the behaviour is done)",
    1: "BAW_STK_IDLE: when the stack is idle (no behaviour commands anything)",
    2: "BAW_PITCH_IDLE: when nothing commands pitch",
    3: "BAW_HEADING_IDLE: when nothing commands heading (e.g. goto_list finished)",
    4: "BAW_UPDWN_IDLE: when nothing commands the buoyancy pump / thruster (vertical motion)",
    5: "BAW_NEVER: never",
    6: "BAW_WHEN_SECS: when_secs after the behaviour last ended (from prior END if cycling)",
    7: "BAW_WHEN_WPT_DIST: when m_dist_to_wpt < when_wpt_dist (list_when_wpt_dist for goto_list)",
    8: "BAW_WHEN_HIT_WAYPOINT: when x_hit_a_waypoint is set by the waypoint behaviour",
    9: "BAW_EVERY_SECS: every when_secs, counted from the prior START if cycling",
    10: "BAW_EVERY_SECS_UPDWN_IDLE: every when_secs from prior START, and vertical motion idle",
    11: "BAW_SCI_SURFACE: when the science computer asks to surface (sci_wants_surface != 0)",
    12: "BAW_NOCOMM_SECS: when there have been no comms for when_secs",
    13: "BAW_WHEN_UTC_TIME: at a UTC time (when_utc_min/hour/day/month, -1 = any)",
    14: "BAW_HOVER_ACTIVE: while hovering",
    15: "external control (MIT-LL backseat driver); simstack has no backseat: never",
    16: "BAW_NUM_INFLECTIONS: after a number of inflections",
})

#: ``end_action`` of surface (and the meanings yo / goto_list share: 0, 2).
END_ACTION: Mapping[int, str] = MappingProxyType({
    0: "quit the mission",
    1: "wait for ^C, then quit or resume (resume if keystroke_wait_time passes)",
    2: "resume the mission",
    3: "drift until end_wpt_dist",
    4: "wait for ^C once",
    5: "wait for ^C, quit on timeout",
})

#: ``state_to_sample`` of sample: a bit field.
STATE_TO_SAMPLE_BITS: Mapping[int, str] = MappingProxyType({
    1: "diving", 2: "hovering", 4: "climbing", 8: "on_surface",
})

#: ``c_use_pitch`` / ``d_use_pitch`` / ``use_pitch``.
USE_PITCH: Mapping[int, str] = MappingProxyType({
    1: "battery position, value in inches (in), > 0 nose down",
    2: "pitch set once from the battery-position curve, value in rad",
    3: "servo on pitch, value in rad (< 0 dive, > 0 climb)",
})

#: ``c_use_bpump`` / ``d_use_bpump`` / ``use_bpump``.
USE_BPUMP: Mapping[int, str] = MappingProxyType({
    0: "leave the pump alone",
    1: "relative (flown as 2, absolute)",
    2: "absolute, value in cc (clipped to the pump's legal range), > 0 goes up",
    3: "thruster-assisted (seen in public files; flown as 2, simstack's gliders have no thruster)",
})

#: ``time_base`` of heading_list (simstack extension).
TIME_BASE: Mapping[int, str] = MappingProxyType({
    0: "t_s counts seconds since mission start (m_present_secs_into_mission)",
    1: "t_s counts seconds since the behaviour became active",
})

# ----------------------------------------------------------------------------
# Units
# ----------------------------------------------------------------------------

#: Spellings that mean the same unit. Anything not listed is its own family.
UNIT_FAMILIES: tuple[frozenset[str], ...] = (
    frozenset({"s", "sec", "secs", "seconds"}),
    frozenset({"m", "meters", "metres"}),
    frozenset({"nodim", "enum", "bool", "int"}),     # plain numbers
    frozenset({"deg", "degrees"}),
    frozenset({"min", "mins"}),
    frozenset({"hour", "hours", "hr"}),
    frozenset({"m/s"}),
    frozenset({"rad"}),
    frozenset({"%"}),
    frozenset({"cc"}),
    frozenset({"in", "inches"}),
    frozenset({"msec", "ms"}),
    frozenset({"degc", "celsius", "c"}),
    frozenset({"inhg"}),
    frozenset({"volts", "v"}),
    frozenset({"bytes", "byte"}),
    frozenset({"day", "days"}),
    frozenset({"month", "months"}),
    frozenset({"year", "years"}),
)

#: ``X``: "unit depends on another argument" (e.g. c_pitch_value is in or rad
#: depending on c_use_pitch). Accepts X or one of the units it may stand for.
X_UNITS = frozenset({"x", "rad", "in", "cc", "nodim"})


def unit_family(unit: str) -> frozenset[str]:
    """The set of spellings equivalent to ``unit`` (lower case)."""
    u = unit.lower()
    if u == "x":
        return X_UNITS
    for fam in UNIT_FAMILIES:
        if u in fam:
            return fam
    return frozenset({u})


def units_compatible(given: str, schema: str) -> bool:
    """True if a value written as ``(given)`` may stand for one in ``schema`` units.

    ``schema`` may list alternatives seen on different gliders (``timestamp|sec``).
    """
    g = given.lower()
    if g == "x":  # "depends on another setting": stands for any of the units X may stand for
        return any(u.lower() in X_UNITS or unit_family(u) & X_UNITS for u in schema.split("|") if u)
    return any(g in unit_family(u) for u in schema.split("|") if u)


# ----------------------------------------------------------------------------
# Schema
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class ArgSpec:
    """One b_arg: its masterdata unit, default value, meaning, and allowed values.

    ``choices`` (if set) lists the legal values (enums, bools); ``integer``
    demands a whole number; ``minimum`` a lower bound. The parser enforces them.
    """

    unit: str
    default: float
    doc: str
    choices: frozenset[int] | None = None
    integer: bool = False
    minimum: float | None = None


_BOOL = frozenset({0, 1})
_START = frozenset(START_WHEN)
_END = frozenset(END_ACTION)
_PITCH = frozenset(USE_PITCH)
_BPUMP = frozenset(USE_BPUMP)


def _a(unit: str, default: float, doc: str, **kw) -> ArgSpec:
    return ArgSpec(unit, float(default), doc, **kw)


def _enum(default: int, doc: str, choices: frozenset[int] | None = None, **kw) -> ArgSpec:
    return ArgSpec("enum", float(default), doc, choices=choices, integer=True, **kw)


def _bool(default: int, doc: str) -> ArgSpec:
    return ArgSpec("bool", float(default), doc, choices=_BOOL, integer=True)


ARGS_FROM_FILE = _enum(
    -1,
    "-1: no file; N >= 0: load b_args (and blocks) from mafiles/<first 6 letters "
    "of the behaviour><N, 2 digits>.ma; the .ma values win over the .mi's",
    minimum=-1,
)


def _when(start_default: int = 0) -> dict[str, ArgSpec]:
    """start_when plus the arguments its conditions read."""
    return {
        "start_when": _enum(start_default, "when to start; see START_WHEN", _START),
        "when_secs": _a("sec", 180, "seconds for start_when 6, 9, 10, 12"),
        "when_wpt_dist": _a("m", 10, "distance to the waypoint for start_when 7"),
    }


def _updown(prefix: str, depth: float, bpump: float, pitch: float) -> dict[str, ArgSpec]:
    """The arguments of one dive_to / climb_to leg (``d_`` / ``c_`` in yo, none in dive_to)."""
    p = prefix
    return {
        f"{p}target_depth": _a("m", depth, "depth (m, positive down) at which this leg ends"),
        f"{p}target_altitude": _a("m", -1, "altitude above the seafloor at which the leg ends; <= 0 disables"),
        f"{p}use_bpump": _enum(2, "buoyancy pump mode; see USE_BPUMP", _BPUMP),
        f"{p}bpump_value": _a("X", bpump, "pump setting (cc for use_bpump 2; clipped to the legal range)"),
        f"{p}use_pitch": _enum(1, "pitch control mode; see USE_PITCH", _PITCH),
        f"{p}pitch_value": _a("X", pitch, "pitch setting (in for use_pitch 1, rad for 2 and 3)"),
        f"{p}stop_when_hover_for": _a("sec", 180, "end the leg when depth has not changed for this long; < 0 disables"),
        f"{p}stop_when_stalled_for": _a("sec", 240, "end the leg when not moving for this long; < 0 disables"),
        f"{p}use_thruster": _enum(0, "thruster mode (0 off)"),
        f"{p}thruster_value": _a("X", 0, "thruster setting"),
        f"{p}speed_min": _a("m/s", -100, "minimum speed before the leg is called stalled (-100 disables)"),
        f"{p}speed_max": _a("m/s", 100, "maximum speed (100 disables)"),
    }


_ABEND = {
    "overdepth": _a("m", -1, "abort if m_depth exceeds this; < 0 disables (MS_ABORT_OVERDEPTH)"),
    "overdepth_sample_time": _a("s", 10, "how often to check overdepth"),
    "overtime": _a("s", -1, "abort if the mission lasts longer; < 0 disables (MS_ABORT_OVERTIME)"),
    "samedepth_for": _a("s", -1, "abort if the depth stays the same this long; < 0 disables"),
    "samedepth_for_sample_time": _a("s", 30, "how often to check samedepth_for"),
    "stalled_for": _a("sec", -1, "abort if stalled this long; < 0 disables"),
    "stalled_for_sample_time": _a("sec", 150, "how often to check stalled_for"),
    "no_cop_tickle_for": _a("sec", -1, "abort if the watchdog is not tickled for this long; < 0 disables"),
    "no_cop_tickle_percent": _a("%", -1, "abort at this fraction of the watchdog time; < 0 disables"),
    "max_wpt_distance": _a("m", -1, "abort if the waypoint is farther than this (MS_ABORT_WPT_TOOFAR); < 0 disables"),
    "remaining_charge_min": _a("%", 10, "abort below this battery charge"),
    "chk_sensor_reasonableness": _bool(1, "abort if a sensor reads out of range"),
    "reqd_spare_heap": _a("bytes", 50000, "abort below this much free memory"),
    "leakdetect_sample_time": _a("sec", -1, "how often to check the leak detectors; < 0 disables"),
    "vacuum_min": _a("inHg", 4, "abort below this internal vacuum"),
    "vacuum_max": _a("inHg", 12, "abort above this internal vacuum"),
    "vacuum_sample_time": _a("sec", -1, "how often to check the vacuum; < 0 disables"),
    "battery_min": _a("volts", 10, "abort below this battery voltage"),
    "battery_sample_time": _a("sec", -1, "how often to check the battery; < 0 disables"),
}

_SURFACE = {
    **_when(0),
    "when_utc_min": _a("min", -1, "minute for start_when 13; -1 any"),
    "when_utc_hour": _a("hour", -1, "hour for start_when 13; -1 any"),
    "when_utc_day": _a("day", -1, "day of month for start_when 13; -1 any"),
    "when_utc_month": _a("month", -1, "month for start_when 13; -1 any"),
    "when_utc_on_surface": _bool(0, "start_when 13: be at the surface by that time"),
    "end_action": _enum(1, "what to do at the surface; see END_ACTION", _END),
    "end_wpt_dist": _a("m", 0, "end_action 3: drift until this far from the waypoint"),
    "report_all": _bool(0, "report all sensors once at the surface (else just GPS)"),
    "gps_wait_time": _a("s", 120, "how long to wait for a GPS fix at the surface"),
    "gps_postfix_wait_time": _a("sec", 60, "how long to wait after the first fix before Iridium"),
    "keystroke_wait_time": _a("sec", 300, "how long to wait for ^C (end_action 1, 4, 5)"),
    "printout_cycle_time": _a("sec", 60, "how often to print the surface dialog"),
    "strobe_on": _bool(0, "switch the strobe light on at the surface"),
    "force_iridium_use": _enum(0, "0 let the glider choose, 1 force Iridium, 2 force Freewave"),
    "c_use_bpump": _enum(2, "pump mode for the climb to the surface; see USE_BPUMP", _BPUMP),
    "c_bpump_value": _a("X", 1000, "pump setting for the climb (cc)"),
    "c_use_pitch": _enum(1, "pitch mode for the climb; see USE_PITCH", _PITCH),
    "c_pitch_value": _a("X", 0.4538, "pitch setting for the climb (rad for mode 3: 26 deg)"),
    "c_stop_when_air_pump": _bool(1, "end the climb once the air bladder is inflated"),
    "c_use_thruster": _enum(0, "thruster mode for the climb (0 off)"),
    "c_thruster_value": _a("X", 0, "thruster setting for the climb"),
}

_GOTO_LIST = {
    "start_when": _enum(0, "when to start; see START_WHEN", _START),
    "num_waypoints": _a("nodim", 0, "number of waypoints in the <start:waypoints> block; must match it",
                        integer=True, minimum=0),
    "num_legs_to_run": _a("nodim", -1, "-1 loop forever, -2 traverse the list once, N > 0 this many legs",
                          integer=True, minimum=-2),
    "initial_wpt": _enum(-2, "first waypoint: 0..N-1, -1 the one after the last achieved, -2 closest",
                         minimum=-2),
    "list_stop_when": _enum(7, "when a waypoint counts as reached: 7 within list_when_wpt_dist; 8, 12, 15: "
                               "within it or past the waypoint along the leg (simstack's reading)", _START),
    "list_when_wpt_dist": _a("m", 10, "radius around a waypoint that counts as reached (m)", minimum=0),
    "end_action": _enum(0, "when the list is done: 0 quit (behaviour ends), 2 resume", frozenset({0, 2})),
}

_YO = {
    **_when(2),
    "start_diving": _bool(1, "1 start with a dive, 0 with a climb"),
    "num_half_cycles_to_do": _a("nodim", -1, "dives + climbs to do; < 0 never finishes", integer=True),
    **_updown("d_", 10, -1000, -0.4538),
    **_updown("c_", 10, 1000, 0.4538),
    "end_action": _enum(0, "when the half cycles are done: 0 quit, 2 resume", frozenset({0, 2})),
}

_DIVE_TO = {**_when(0), **_updown("", 10, -1000, -0.4538)}
_CLIMB_TO = {**_when(0), **_updown("", 3, 1000, 0.4538)}

_PREPARE_TO_DIVE = {
    **_when(0),
    "wait_time": _a("s", 720, "how long to wait for a GPS fix before diving"),
    "max_thermal_charge_time": _a("s", 1200, "thermal gliders only: longest charge at the surface"),
}

_SENSORS_IN = {
    "c_att_time": _a("sec", 0, "attitude sensor sampling: < 0 off, 0 as fast as possible, > 0 every N s"),
    "c_pressure_time": _a("sec", 0, "depth sensor sampling: < 0 off, 0 fastest, > 0 every N s"),
    "c_alt_time": _a("sec", 0, "altimeter sampling: < 0 off, 0 fastest, > 0 every N s"),
    "u_battery_time": _a("sec", 0, "battery voltage sampling: < 0 off, 0 fastest, > 0 every N s"),
    "u_vacuum_time": _a("sec", 0, "internal vacuum sampling: < 0 off, 0 fastest, > 0 every N s"),
    "c_profile_on": _a("sec", 0, "science CTD profile sampling: < 0 off, 0 fastest, > 0 every N s"),
    "c_gps_on": _bool(0, "GPS under water: 1 on, 0 off"),
    "u_leakdetect_time": _a("sec", 0, "leak detector sampling: < 0 off, 0 fastest, > 0 every N s"),
}

_SAMPLE = {
    "sensor_type": _enum(0, "which science sensor: 0 all (c_science_all_on), 1 CTD profile, "
                            "19 FLNTU, 39 logger, 43 DVL, ...", minimum=0),
    "state_to_sample": _enum(1, "bit field: 1 diving, 2 hovering, 4 climbing, 8 on surface (0 none)",
                             frozenset(range(16))),
    "sample_time_after_state_change": _a("s", 15, "delay after a state change before sampling"),
    "intersample_time": _a("s", 0, "< 0 off, 0 as fast as possible, > 0 seconds between samples"),
    "nth_yo_to_sample": _a("nodim", 1, "after the first yo sample every nth; < 0 skips the first", integer=True),
    "intersample_depth": _a("m", -1, "> 0 sample every this many metres (overrides intersample_time)"),
    "min_depth": _a("m", -5, "sample only deeper than this"),
    "max_depth": _a("m", 2000, "sample only shallower than this"),
}

_SET_HEADING = {
    **_when(0),
    "stop_when": _enum(5, "when to stop; see START_WHEN (0 = complete, 5 = never)", _START),
    "use_heading": _enum(1, "1 C_HEADING (heading_value in rad, true, autopilot), 2 C_ROLL (rad), "
                            "3 C_BATTROLL (rad), 4 C_FIN (rad, > 0 turns to starboard), as the masterdata "
                            "numbers them; 2 and 3 are flown as the fin angle (no roll battery modelled)",
                         frozenset({1, 2, 3, 4})),
    "heading_value": _a("X", 0.0, "heading in rad, 0 = north, clockwise (use_heading 1)"),
}

_HEADING_LIST = {
    "start_when": _enum(0, "when to start; see START_WHEN", _START),
    "time_base": _enum(0, "what the block's t_s counts from; see TIME_BASE", frozenset(TIME_BASE)),
    "num_headings": _a("nodim", 0, "number of rows in the <start:headings> block; must match it",
                       integer=True, minimum=0),
    "end_secs": _a("s", -1, "time (same base as t_s) at which the last heading ends and the "
                            "behaviour completes (heading idle); < 0 holds the last heading forever"),
}

_NOP_CMDS = {
    **_when(0),
    "nop_heading": _bool(1, "hold the heading control (no fin motion) so lower behaviours cannot steer"),
    "nop_pitch": _bool(1, "hold the pitch control"),
    "nop_bpump": _bool(1, "hold the buoyancy pump"),
    "nop_threng": _bool(1, "hold the thermal engine / thruster"),
    "nop_air_pump": _bool(1, "hold the air pump"),
    "secs_to_run": _a("s", -1, "how long to hold the controls; < 0 forever"),
}

_GOTO_WPT = {
    **_when(0),
    "stop_when": _enum(7, "when the waypoint counts as reached; see START_WHEN (7: within when_wpt_dist)", _START),
    "wpt_units": _enum(0, "0 LMC metres, 1 UTM (flown as LMC), 2 lat/lon DDMM.mmm", frozenset({0, 1, 2})),
    "wpt_x": _a("X", 0, "waypoint x (m east of the LMC origin) or longitude DDMM.mmm (wpt_units 2)"),
    "wpt_y": _a("X", 0, "waypoint y (m north) or latitude DDMM.mmm (wpt_units 2)"),
    "end_action": _enum(2, "when reached: 0 quit (heading idle), 2 resume (wait again)", frozenset({0, 2})),
}

_DRIFT_AT_DEPTH = {
    **_when(2),
    "target_depth": _a("m", 10, "depth to hold (m)"),
    "target_deadband": _a("m", 5, "+- band around target_depth within which the pump rests (m)"),
    "target_altitude": _a("m", -1, "hold this height above the seafloor instead, if > 0 and the altimeter is valid"),
    "stop_when_hover_for": _a("sec", 600, "done after holding the depth this long; < 0 never"),
    "bpump_delta_value": _a("cc", 10, "pump step per correction (cc)"),
    "bpump_deadz_width": _a("cc", 30, "pump changes smaller than this are not made (cc)"),
    "bpump_delay": _a("s", 90, "seconds between pump corrections (the glider settles in between)"),
    "end_action": _enum(0, "when done: 0 quit, 2 resume (wait again)", frozenset({0, 2})),
}

_PINGER_ON = {**_when(0)}
_COMPASS_CAL = {**_when(0), "num_samples": _a("nodim", 300, "compass samples to take (accepted; no motion modelled)")}
_OOB_ABORT = {**_when(0)}

#: behaviour name -> {b_arg name -> ArgSpec}. Every behaviour also takes
#: ``args_from_file``. Order of insertion is the documentation order.
BEHAVIORS: Mapping[str, Mapping[str, ArgSpec]] = MappingProxyType({
    name: MappingProxyType({"args_from_file": ARGS_FROM_FILE, **args})
    for name, args in {
        "abend": _ABEND,
        "surface": _SURFACE,
        "goto_list": _GOTO_LIST,
        "yo": _YO,
        "dive_to": _DIVE_TO,
        "climb_to": _CLIMB_TO,
        "prepare_to_dive": _PREPARE_TO_DIVE,
        "sensors_in": _SENSORS_IN,
        "sample": _SAMPLE,
        "set_heading": _SET_HEADING,
        "heading_list": _HEADING_LIST,
        "nop_cmds": _NOP_CMDS,
        "goto_wpt": _GOTO_WPT,
        "drift_at_depth": _DRIFT_AT_DEPTH,
        "pinger_on": _PINGER_ON,
        "compass_cal": _COMPASS_CAL,
        "oob_abort": _OOB_ABORT,
    }.items()
})


@dataclass(frozen=True)
class BlockSpec:
    """A ``<start:NAME>`` ... ``<end:NAME>`` block of number rows in a .ma file."""

    columns: tuple[str, ...]
    doc: str
    count_arg: str  # the b_arg that must equal the number of rows


#: behaviour name -> {block name -> BlockSpec}: which data blocks a .ma may hold.
BLOCKS: Mapping[str, Mapping[str, BlockSpec]] = MappingProxyType({
    "goto_list": MappingProxyType({
        "waypoints": BlockSpec(
            ("lon_ddmm", "lat_ddmm"),
            "one waypoint a row: longitude then latitude, signed DDMM.mmm (degrees*100 + minutes)",
            "num_waypoints",
        ),
    }),
    "heading_list": MappingProxyType({
        "headings": BlockSpec(
            ("t_s", "heading_deg"),
            "one heading change a row: time t_s (s, see time_base, strictly increasing) and "
            "compass heading (deg, 0 = north, clockwise, [0, 360))",
            "num_headings",
        ),
    }),
})

#: Behaviours that are simstack's own, not Teledyne's.
SIMSTACK_EXTENSIONS = frozenset({"heading_list"})


def ma_file_name(behavior: str, n: int) -> str:
    """The .ma file ``args_from_file n`` names: first 6 letters + 2 digits (DOS 8.3)."""
    if not 0 <= n <= 99:
        raise ValueError(f"args_from_file must be 0..99 (8.3 file names), got {n}")
    return f"{behavior[:6].lower()}{n:02d}.ma"
