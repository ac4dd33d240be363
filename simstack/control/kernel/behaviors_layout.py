"""The behaviours' state as flat arrays: kind ids ``BK``, per-behaviour state ``BS``, data ``BD``.

Why: numba compiles functions over arrays, not over :class:`simstack.control.behaviors.Behavior`
objects. One row of ``BS`` (float64 [n, NB]) per entry of ``fs.cycle_list`` holds what that behaviour
carries between cycles: the common columns of the base class first, then its own (the per-kind
columns share one region starting at :data:`K0`: each kind uses them its own way). ``BD`` (float64
[n, rows, cols]) holds the lists (goto_list's waypoints, heading_list's rows). ``BK`` (int64 [n]) is the
kind: one id per behaviour class, :data:`KIND_UNKNOWN` for a class the kernel does not fly (the
kernel then wakes the Python flight software whenever that behaviour is not done).
Booleans are 0.0 / 1.0; times in s into the mission, depths in m, angles in rad, pump in cc.
"""

from __future__ import annotations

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
STATE = 0  #: WAITING / ACTIVE / DONE
INDEX = 1  #: position in the mission (Behavior.index)
START_WHEN = 2  #: start_when code (goto_list's end_action 2 sets it to 0)
WHEN_SECS = 3  #: s
WHEN_WPT_DIST = 4  #: m
T_STARTED = 5  #: s (-inf before the first activation)
T_ENDED = 6  #: s
T_PRIOR_START = 7  #: s
ACTIVATIONS = 8
UTC_MATCHED = 9  #: 0/1: start_when 13's time matched in the last check (it fires on the first match)
N_ROWS = 10  #: rows of BD in use
UTC_MIN = 11  #: start_when 13: int(when_utc_min), -1 any
UTC_HOUR = 12  #: int(when_utc_hour), -1 any
UTC_DAY = 13  #: int(when_utc_day) (day of the month), -1 any
UTC_MONTH = 14  #: int(when_utc_month) (1-12), -1 any
K0 = 16  #: the first per-kind column

# -- abend
AB_OVERTIME = K0 + 0  #: s
AB_OVERDEPTH = K0 + 1  #: m
AB_OVERDEPTH_DT = K0 + 2  #: s
AB_SAMEDEPTH = K0 + 3  #: s
AB_SAMEDEPTH_DT = K0 + 4  #: s
AB_MAX_WPT = K0 + 5  #: m
AB_STALLED = K0 + 6  #: s
AB_STALLED_DT = K0 + 7  #: s
AB_T_NEXT_DEPTH = K0 + 8  #: s
AB_T_NEXT_SAME = K0 + 9  #: s
AB_Z_REF = K0 + 10  #: m
AB_T_REF = K0 + 11  #: s
AB_T_NEXT_STALL = K0 + 12  #: s
AB_T_MOVING = K0 + 13  #: s
AB_UNDERVOLTS = K0 + 14  #: V
AB_UNDERVOLTS_DT = K0 + 15  #: s
AB_CHARGE_MIN = K0 + 16  #: %
AB_CHARGE_DT = K0 + 17  #: s
AB_T_NEXT_VOLTS = K0 + 18  #: s
AB_T_NEXT_CHARGE = K0 + 19  #: s

# -- surface
SU_END_ACTION = K0 + 0
SU_GPS_WAIT = K0 + 1  #: s
SU_KEY_WAIT = K0 + 2  #: s
SU_USE_BPUMP = K0 + 3
SU_BPUMP = K0 + 4  #: cc
SU_USE_PITCH = K0 + 5
SU_PITCH = K0 + 6  #: in or rad (by c_use_pitch)
SU_END_WPT_DIST = K0 + 7  #: m
SU_PHASE = K0 + 8  #: 0 climb, 1 at the surface
SU_T_SURFACE = K0 + 9  #: s
SU_T_FIX = K0 + 10  #: s (-1 none yet)

# -- goto_list (BD rows: the waypoints; columns GL_COL_*)
GL_I = K0 + 0  #: the active waypoint (-1 none)
GL_LAST_ACHIEVED = K0 + 1
GL_LEGS = K0 + 2
GL_LEG_FROM_X = K0 + 3  #: m LMC
GL_LEG_FROM_Y = K0 + 4  #: m LMC
GL_PASSING = K0 + 5  #: 0/1
GL_RADIUS = K0 + 6  #: m
GL_NUM_LEGS = K0 + 7
GL_INITIAL = K0 + 8
GL_END_ACTION = K0 + 9
GL_N_XY = K0 + 10  #: len(xy): 0 until the first activation computes them
GL_COL_X = 0  #: m LMC
GL_COL_Y = 1  #: m LMC
GL_COL_LON = 2  #: DDMM.mmm
GL_COL_LAT = 3  #: DDMM.mmm

# -- yo, dive_to, climb_to (the current leg, the dive and climb legs: 7 columns each, LEG_*)
LG_HAS_LEG = K0 + 0  #: 0/1: a leg was started (its attributes exist)
LG_DIR = K0 + 1  #: 1 diving, -1 climbing
LG_T_LEG = K0 + 2  #: s
LG_Z_REF = K0 + 3  #: m
LG_T_REF = K0 + 4  #: s
LG_CUR = K0 + 5  #: the current leg (7 columns)
LG_DIVE = K0 + 12  #: the dive leg (7 columns)
LG_CLIMB = K0 + 19  #: the climb leg (7 columns)
LG_N_HALF = K0 + 26
LG_END_ACTION = K0 + 27
LG_START_DIVING = K0 + 28  #: 0/1
LG_HALF_DONE = K0 + 29
LG_HAS_DIR = K0 + 30  #: 0/1: the dir attribute exists (dive_to/climb_to: after a leg)
LEG_TARGET = 0  #: m
LEG_TARGET_ALT = 1  #: m
LEG_USE_BPUMP = 2
LEG_BPUMP = 3  #: cc
LEG_USE_PITCH = 4
LEG_PITCH = 5  #: in or rad
LEG_HOVER = 6  #: s (-1 off)
LEG_N = 7

# -- prepare_to_dive
PD_WAIT_TIME = K0 + 0  #: s

# -- goto_wpt
GW_UNITS = K0 + 0
GW_WX_ARG = K0 + 1
GW_WY_ARG = K0 + 2
GW_STOP_WHEN = K0 + 3
GW_RADIUS = K0 + 4  #: m
GW_END_ACTION = K0 + 5
GW_HAS_XY = K0 + 6  #: 0/1 (xy is None until the first activation)
GW_WX = K0 + 7  #: m LMC
GW_WY = K0 + 8  #: m LMC
GW_HAS_START = K0 + 9  #: 0/1
GW_START_X = K0 + 10  #: m LMC
GW_START_Y = K0 + 11  #: m LMC
GW_D0 = K0 + 12

# -- set_heading
SH_USE = K0 + 0  #: use_heading
SH_VALUE = K0 + 1  #: rad
SH_STOP_WHEN = K0 + 2
SH_END_ACTION = K0 + 3

# -- heading_list (BD rows: (t_s, heading_rad))
HL_TIME_BASE = K0 + 0
HL_END_SECS = K0 + 1  #: s
HL_K = K0 + 2  #: the row in force (-1 none yet)
HL_COL_T = 0  #: s
HL_COL_HEADING = 1  #: rad

# -- drift_at_depth
DD_TARGET = K0 + 0  #: m
DD_BAND = K0 + 1  #: m
DD_HOVER_FOR = K0 + 2  #: s
DD_END_ACTION = K0 + 3
DD_USE_PITCH = K0 + 4
DD_PITCH = K0 + 5  #: rad
DD_NEUTRAL = K0 + 6  #: cc
DD_Z_PREV = K0 + 7  #: m
DD_T_IN = K0 + 8  #: s (-1 not yet in the band)

# -- nop_cmds
NC_HEADING = K0 + 0  #: 0/1
NC_PITCH = K0 + 1  #: 0/1
NC_BPUMP = K0 + 2  #: 0/1
NC_SECS = K0 + 3  #: s (< 0 for ever)

NB = K0 + 32  #: columns of BS
BD_COLS = 4  #: columns of BD
