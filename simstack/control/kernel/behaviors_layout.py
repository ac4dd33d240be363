"""The behaviours' state as flat arrays: kind ids ``BK``, per-behaviour state ``BS``, data ``BD``.

Why: numba compiles functions over arrays, not over :class:`simstack.control.behaviors.Behavior`
objects. One row of ``BS`` (float64 [n, NB]) per entry of ``fs.cycle_list`` holds what that behaviour
carries between cycles: the common columns of the base class first, then its own (the per-kind
columns share one region starting at :data:`K0`: each kind uses them its own way). ``BD`` (float64
[n, rows, cols]) holds the lists (goto_list's waypoints, heading_list's rows). ``BK`` (int64 [n]) is the
kind: one id per behaviour class, :data:`KIND_UNKNOWN` for a class the kernel does not fly (the
kernel then wakes the Python flight software whenever that behaviour is not done).
Booleans are 0.0 / 1.0; times in s into the mission, depths in m, angles in rad, pump in cc.

Each block of columns is declared once as a table (object, attribute, unit, meaning, kind:
:mod:`simstack.control.kernel.state_table`); the index constants follow from it, and so do the
behaviour classes' attribute views (``state_table.bind``: ``yo.half_done`` reads its row's
``LG_HALF_DONE``). A column of kind OTHER is the class's own property (a tuple, a list's length, a
has-been-set flag).
"""

from __future__ import annotations

from simstack.control.kernel.state_table import BOOL, INT, OTHER, Table


# -- kinds (BK): one per behaviour class
KIND_UNKNOWN = -1
KIND_ABEND = 0
KIND_SURFACE = 1
KIND_GOTO_LIST = 2
KIND_YO = 3
KIND_PREPARE_TO_DIVE = 4
KIND_GOTO_WPT = 5
KIND_SET_HEADING = 6
KIND_HEADING_LIST = 7
KIND_DRIFT_AT_DEPTH = 8
KIND_NOP_CMDS = 9
KIND_DIVE_TO = 10
KIND_CLIMB_TO = 11


# -- behaviour states (simstack.control.behaviors.base)
WAITING = 1
ACTIVE = 2
DONE = 3


# -- common columns (Behavior.__init__)
COMMON = Table()
STATE = COMMON.add("behavior", "state", "", "WAITING / ACTIVE / DONE", INT)
INDEX = COMMON.add("behavior", "index", "", "position in the mission (Behavior.index)", INT)
START_WHEN = COMMON.add("behavior", "start_when", "", "start_when code (goto_list's end_action 2 sets it to 0)", INT)
WHEN_SECS = COMMON.add("behavior", "when_secs", "s", "")
WHEN_WPT_DIST = COMMON.add("behavior", "when_wpt_dist", "m", "")
T_STARTED = COMMON.add("behavior", "t_started", "s", "(-inf before the first activation)")
T_ENDED = COMMON.add("behavior", "t_ended", "s", "")
T_PRIOR_START = COMMON.add("behavior", "t_prior_start", "s", "")
ACTIVATIONS = COMMON.add("behavior", "activations", "", "", INT)
UTC_MATCHED = COMMON.add("behavior", "_utc_matched", "", "start_when 13's time matched in the last check (it "
                         "fires on the first match)", BOOL)
N_ROWS = COMMON.add("behavior", "", "", "rows of BD in use", OTHER)
UTC_MIN = COMMON.add("behavior", "", "", "start_when 13: int(when_utc_min), -1 any", OTHER)
UTC_HOUR = COMMON.add("behavior", "", "", "int(when_utc_hour), -1 any", OTHER)
UTC_DAY = COMMON.add("behavior", "", "", "int(when_utc_day) (day of the month), -1 any", OTHER)
UTC_MONTH = COMMON.add("behavior", "", "", "int(when_utc_month) (1-12), -1 any", OTHER)
K0 = 16  #: the first per-kind column (each kind's table starts here)


# -- abend
AB_T = Table(K0)
AB_OVERTIME = AB_T.add("abend", "overtime", "s", "")
AB_OVERDEPTH = AB_T.add("abend", "overdepth", "m", "")
AB_OVERDEPTH_DT = AB_T.add("abend", "overdepth_dt", "s", "")
AB_SAMEDEPTH = AB_T.add("abend", "samedepth", "s", "")
AB_SAMEDEPTH_DT = AB_T.add("abend", "samedepth_dt", "s", "")
AB_MAX_WPT = AB_T.add("abend", "max_wpt", "m", "")
AB_STALLED = AB_T.add("abend", "stalled", "s", "")
AB_STALLED_DT = AB_T.add("abend", "stalled_dt", "s", "")
AB_T_NEXT_DEPTH = AB_T.add("abend", "t_next_depth", "s", "")
AB_T_NEXT_SAME = AB_T.add("abend", "t_next_same", "s", "")
AB_Z_REF = AB_T.add("abend", "z_ref", "m", "")
AB_T_REF = AB_T.add("abend", "t_ref", "s", "")
AB_T_NEXT_STALL = AB_T.add("abend", "t_next_stall", "s", "")
AB_T_MOVING = AB_T.add("abend", "t_moving", "s", "")
AB_UNDERVOLTS = AB_T.add("abend", "undervolts", "V", "")
AB_UNDERVOLTS_DT = AB_T.add("abend", "undervolts_dt", "s", "")
AB_CHARGE_MIN = AB_T.add("abend", "charge_min", "%", "")
AB_CHARGE_DT = AB_T.add("abend", "charge_dt", "s", "")
AB_T_NEXT_VOLTS = AB_T.add("abend", "t_next_volts", "s", "")
AB_T_NEXT_CHARGE = AB_T.add("abend", "t_next_charge", "s", "")


# -- surface
SU_T = Table(K0)
SU_END_ACTION = SU_T.add("surface", "end_action", "", "", INT)
SU_GPS_WAIT = SU_T.add("surface", "gps_wait", "s", "")
SU_KEY_WAIT = SU_T.add("surface", "key_wait", "s", "")
SU_USE_BPUMP = SU_T.add("surface", "use_bpump", "", "", INT)
SU_BPUMP = SU_T.add("surface", "bpump", "cc", "")
SU_USE_PITCH = SU_T.add("surface", "use_pitch", "", "", INT)
SU_PITCH = SU_T.add("surface", "pitch", "in or rad", "by c_use_pitch")
SU_END_WPT_DIST = SU_T.add("surface", "end_wpt_dist", "m", "")
SU_PHASE = SU_T.add("surface", "phase", "", "0 climb, 1 at the surface", INT)
SU_T_SURFACE = SU_T.add("surface", "t_surface", "s", "")
SU_T_FIX = SU_T.add("surface", "t_fix", "s", "(-1 none yet)")


# -- goto_list (BD rows: the waypoints; columns GL_COL_*)
GL_T = Table(K0)
GL_I = GL_T.add("goto_list", "i", "", "the active waypoint (-1 none)", INT)
GL_LAST_ACHIEVED = GL_T.add("goto_list", "last_achieved", "", "", INT)
GL_LEGS = GL_T.add("goto_list", "legs", "", "", INT)
GL_LEG_FROM_X = GL_T.add("goto_list", "", "m", "leg_from[0]: where the leg started, LMC east", OTHER)
GL_LEG_FROM_Y = GL_T.add("goto_list", "", "m", "leg_from[1]: LMC north", OTHER)
GL_PASSING = GL_T.add("goto_list", "passing", "", "", BOOL)
GL_RADIUS = GL_T.add("goto_list", "radius", "m", "")
GL_NUM_LEGS = GL_T.add("goto_list", "num_legs", "", "", INT)
GL_INITIAL = GL_T.add("goto_list", "initial", "", "", INT)
GL_END_ACTION = GL_T.add("goto_list", "end_action", "", "", INT)
GL_N_XY = GL_T.add("goto_list", "", "", "len(xy): 0 until the first activation computes them", OTHER)
GL_DIST_HIT = GL_T.add("goto_list", "dist_hit", "m", "the distance at which the last waypoint was reached")
GL_COL_X = 0  #: m LMC
GL_COL_Y = 1  #: m LMC
GL_COL_LON = 2  #: DDMM.mmm
GL_COL_LAT = 3  #: DDMM.mmm


# -- yo, dive_to, climb_to (the current leg, the dive and climb legs: 7 columns each, LEG_*)
LG_T = Table(K0)
LG_HAS_LEG = LG_T.add("legs", "", "", "a leg was started (set by the first start, kept)", OTHER)
LG_DIR = LG_T.add("legs", "dir", "", "1 diving, -1 climbing (0 before a dive_to/climb_to's first leg)", INT)
LG_T_LEG = LG_T.add("legs", "t_leg", "s", "the current leg started")
LG_Z_REF = LG_T.add("legs", "z_ref", "m", "the depth progress is timed from")
LG_T_REF = LG_T.add("legs", "t_ref", "s", "the last depth progress")
#: the current leg (LEG_N columns in LEG's order, from LG_CUR): the leg's arguments made current by _start_leg
LG_CUR = LG_T.add("legs", "target", "m", "target depth")
LG_T.add("legs", "target_alt", "m", "target altitude (> 0: on)")
LG_T.add("legs", "use_bpump", "", "", INT)
LG_T.add("legs", "bpump", "cc", "")
LG_T.add("legs", "use_pitch", "", "", INT)
LG_T.add("legs", "pitch", "in or rad", "by use_pitch")
LG_T.add("legs", "hover", "s", "the leg ends without depth progress for so long (-1 off)")
LG_DIVE = LG_T.add("legs", "", "", "the dive leg's arguments (LEG_*; Python's tuple dive)", OTHER, width=7)
LG_CLIMB = LG_T.add("legs", "", "", "the climb leg's arguments (LEG_*; Python's tuple climb)", OTHER, width=7)
LG_N_HALF = LG_T.add("yo", "n_half", "", "", INT)
LG_END_ACTION = LG_T.add("yo", "end_action", "", "", INT)
LG_START_DIVING = LG_T.add("yo", "start_diving", "", "", BOOL)
LG_HALF_DONE = LG_T.add("yo", "half_done", "", "", INT)
LEG = Table()  #: the columns of a leg (after LG_CUR, LG_DIVE, LG_CLIMB): _Legs._leg_args' tuple, in order
LEG_TARGET = LEG.add("leg", "target", "m", "target depth")
LEG_TARGET_ALT = LEG.add("leg", "target_alt", "m", "target altitude (> 0: on)")
LEG_USE_BPUMP = LEG.add("leg", "use_bpump", "", "", INT)
LEG_BPUMP = LEG.add("leg", "bpump", "cc", "")
LEG_USE_PITCH = LEG.add("leg", "use_pitch", "", "", INT)
LEG_PITCH = LEG.add("leg", "pitch", "in or rad", "by use_pitch")
LEG_HOVER = LEG.add("leg", "hover", "s", "the leg ends without depth progress for so long (-1 off)")
LEG_N = LEG.next
if [f.attr for f in LG_T.fields if LG_CUR <= f.index < LG_CUR + LEG_N] != [f.attr for f in LEG.fields]:
    raise ImportError("behaviors_layout: the current leg's columns are not LEG's")  # pragma: no cover


# -- prepare_to_dive
PD_T = Table(K0)
PD_WAIT_TIME = PD_T.add("prepare_to_dive", "wait_time", "s", "")


# -- goto_wpt
GW_T = Table(K0)
GW_UNITS = GW_T.add("goto_wpt", "units", "", "", INT)
GW_WX_ARG = GW_T.add("goto_wpt", "wx_arg", "", "")
GW_WY_ARG = GW_T.add("goto_wpt", "wy_arg", "", "")
GW_STOP_WHEN = GW_T.add("goto_wpt", "stop_when", "", "", INT)
GW_RADIUS = GW_T.add("goto_wpt", "radius", "m", "")
GW_END_ACTION = GW_T.add("goto_wpt", "end_action", "", "", INT)
GW_HAS_XY = GW_T.add("goto_wpt", "", "", "xy was set (it is None until the first activation)", OTHER)
GW_WX = GW_T.add("goto_wpt", "", "m", "xy[0]: the waypoint, LMC east", OTHER)
GW_WY = GW_T.add("goto_wpt", "", "m", "xy[1]: LMC north", OTHER)
GW_HAS_START = GW_T.add("goto_wpt", "", "", "start_xy was set (at the activation)", OTHER)
GW_START_X = GW_T.add("goto_wpt", "", "m", "start_xy[0]: where the leg started, LMC east", OTHER)
GW_START_Y = GW_T.add("goto_wpt", "", "m", "start_xy[1]: LMC north", OTHER)
GW_D0 = GW_T.add("goto_wpt", "d0", "", "")


# -- set_heading
SH_T = Table(K0)
SH_USE = SH_T.add("set_heading", "use", "", "use_heading", INT)
SH_VALUE = SH_T.add("set_heading", "value", "rad", "")
SH_STOP_WHEN = SH_T.add("set_heading", "stop_when", "", "", INT)
SH_END_ACTION = SH_T.add("set_heading", "end_action", "", "", INT)


# -- heading_list (BD rows: (t_s, heading_rad))
HL_T = Table(K0)
HL_TIME_BASE = HL_T.add("heading_list", "time_base", "", "", INT)
HL_END_SECS = HL_T.add("heading_list", "end_secs", "s", "")
HL_K = HL_T.add("heading_list", "k", "", "the row in force (-1 none yet)", INT)
HL_COL_T = 0  #: s
HL_COL_HEADING = 1  #: rad


# -- drift_at_depth
DD_T = Table(K0)
DD_TARGET = DD_T.add("drift_at_depth", "target", "m", "")
DD_BAND = DD_T.add("drift_at_depth", "band", "m", "")
DD_HOVER_FOR = DD_T.add("drift_at_depth", "hover_for", "s", "")
DD_END_ACTION = DD_T.add("drift_at_depth", "end_action", "", "", INT)
DD_USE_PITCH = DD_T.add("drift_at_depth", "use_pitch", "", "", INT)
DD_PITCH = DD_T.add("drift_at_depth", "pitch", "rad", "")
DD_NEUTRAL = DD_T.add("drift_at_depth", "neutral", "cc", "")
DD_Z_PREV = DD_T.add("drift_at_depth", "z_prev", "m", "")
DD_T_IN = DD_T.add("drift_at_depth", "t_in", "s", "(-1 not yet in the band)")


# -- nop_cmds
NC_T = Table(K0)
NC_HEADING = NC_T.add("nop_cmds", "heading", "", "", BOOL)
NC_PITCH = NC_T.add("nop_cmds", "pitch", "", "", BOOL)
NC_BPUMP = NC_T.add("nop_cmds", "bpump", "", "", BOOL)
NC_SECS = NC_T.add("nop_cmds", "secs", "s", "(< 0 for ever)")

NB = K0 + 32  #: columns of BS (room for the widest kind, the legs: 31)
BD_COLS = 4  #: columns of BD
#: each kind's table of columns (yo's also has the legs' own fields, obj "legs"; dive_to and climb_to only those)
KIND_TABLES: dict[int, Table] = {KIND_ABEND: AB_T, KIND_SURFACE: SU_T, KIND_GOTO_LIST: GL_T, KIND_YO: LG_T,
                                 KIND_PREPARE_TO_DIVE: PD_T, KIND_GOTO_WPT: GW_T, KIND_SET_HEADING: SH_T,
                                 KIND_HEADING_LIST: HL_T, KIND_DRIFT_AT_DEPTH: DD_T, KIND_NOP_CMDS: NC_T,
                                 KIND_DIVE_TO: LG_T, KIND_CLIMB_TO: LG_T}
if max(t.next for t in KIND_TABLES.values()) > NB or COMMON.next > K0:  # pragma: no cover - a layout edit
    raise ImportError("behaviors_layout: a kind's columns run past NB (or the common ones past K0)")
