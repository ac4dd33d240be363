"""The flight software's numeric state: one flat float64 array ``F``, declared once as a table.

Why: numba compiles functions over arrays, not over :class:`FlightSoftware`. Each field is declared
once below (object, attribute, unit, meaning, kind); its index is a module-level int (numba folds
it). The dead reckoning, the heading autopilot and the pitch servo hold their state in ``F`` itself
(their attributes are views, :func:`simstack.control.kernel.state_table.bind`); the flight
software's own fields are copied in and out by :mod:`simstack.control.kernel.pack_fs`, generated
from the same table. Booleans are 0.0 / 1.0; ``nan`` stands for None where noted. Owners (of a
control, of the autopilot) are positions in ``fs.cycle_list``, :data:`NO_OWNER` for None,
:data:`HOLDER` for the flight software's own requests.
"""

from __future__ import annotations

from simstack.control.kernel.state_table import BOOL, INT, OTHER, OWNER, Table

NO_OWNER = -1.0  #: an owner field's value: no behaviour holds the control (Python's None)
HOLDER = -2.0  #: an owner field's value: the flight software's own requests (flight._Holder)

# the dead reckoning's states (x_dr_state, as on real gliders: simstack.control.dead_reckoning)
MISSION_START = 0
UNDERWATER = 1
AWAITING_FIX = 2
AWAITING_POSTFIX = 3
AWAITING_DIVE = 4

FS = Table()  #: the fields of F: (object "fs" / "dr" / "ap" / "servo", attribute, unit, meaning, kind)
# -- the settings (constants of the run, FlightSoftware._init_controllers)
U_CYCLE_TIME = FS.add("fs", "u_cycle_time", "s", "")
USE_CC = FS.add("fs", "use_cc", "", "0/1 u_use_current_correction", BOOL)
U_REQD_DEPTH_AT_SURFACE = FS.add("fs", "u_reqd_depth_at_surface", "m", "")
U_IRIDIUM_CALL_SECS = FS.add("fs", "u_iridium_call_secs", "s", "")
F_MAX_WORKING_DEPTH = FS.add("fs", "f_max_working_depth", "m", "")
U_DIVE_DEPTH = FS.add("fs", "u_dive_depth", "m", "u_dive_depth_underwater")
PUMP_MAX = FS.add("fs", "pump_max", "cc", "f_ballast_pumped_safety_max")
BATT_LO = FS.add("fs", "batt_lo", "in", "")
BATT_HI = FS.add("fs", "batt_hi", "in", "")
SURFACE_BATTPOS = FS.add("fs", "surface_battpos", "in", "")
HOLDOFF = FS.add("fs", "holdoff", "s", "u_hd_fin_ap_inflection_holdoff")
PITCH_STEADY = FS.add("fs", "pitch_steady", "rad", "u_pitch_ap_steady")

# -- the clock and the last readings
CYCLE_INDEX = FS.add("fs", "cycle_index", "cycles done", "", INT)
T0_ABS = FS.add("fs", "t0_abs", "s", "")
M_PRESENT_TIME = FS.add("fs", "m_present_time", "s", "")
T = FS.add("fs", "t", "s", "into the mission")
DT = FS.add("fs", "dt", "s", "")
M_DEPTH = FS.add("fs", "m_depth", "m", "")
M_PITCH = FS.add("fs", "m_pitch", "rad", "")
M_HEADING = FS.add("fs", "m_heading", "rad", "")
M_ROLL = FS.add("fs", "m_roll", "rad", "")
M_ALTITUDE = FS.add("fs", "m_altitude", "", "m (-1 none)")
M_BATTERY = FS.add("fs", "m_battery", "V", "")
M_CHARGE = FS.add("fs", "m_lithium_battery_relative_charge", "%", "m_lithium_battery_relative_charge")
M_BATTPOS = FS.add("fs", "m_battpos", "in", "")
M_OIL = FS.add("fs", "m_oil", "cc", "")
M_FIN = FS.add("fs", "m_fin", "rad", "")
M_HDG_RATE = FS.add("fs", "m_hdg_rate", "", "rad/s")
M_GPS_LAT = FS.add("fs", "m_gps_lat", "DDMM", "")
M_GPS_LON = FS.add("fs", "m_gps_lon", "DDMM", "")
GPS_FIX = FS.add("fs", "gps_fix", "", "", BOOL)
PITCH_PREV = FS.add("fs", "_pitch_prev", "rad", "the last cycle's m_pitch")
HAS_ORIGIN = FS.add("fs", "has_origin", "", "", BOOL)
LAT0 = FS.add("fs", "lat0", "deg", "")
LON0 = FS.add("fs", "lon0", "deg", "")
M_PER_LAT = FS.add("fs", "m_per_lat", "m/deg", "")
M_PER_LON = FS.add("fs", "m_per_lon", "m/deg", "")

# -- the behaviour interface: what behaviours request and read (owners: OWNER codes)
M_DIST_TO_WPT = FS.add("fs", "m_dist_to_wpt", "", "m (-1 none)")
X_HIT_A_WAYPOINT = FS.add("fs", "x_hit_a_waypoint", "", "", BOOL)
T_LAST_COMMS = FS.add("fs", "t_last_comms", "s", "")
HDG_OWNER = FS.add("fs", "hdg_owner", "", "who won the heading this cycle", OWNER)
PITCH_OWNER = FS.add("fs", "pitch_owner", "", "who won the pitch this cycle", OWNER)
BPUMP_OWNER = FS.add("fs", "bpump_owner", "", "who won the pump this cycle", OWNER)
PREV_HDG_OWNER = FS.add("fs", "prev_hdg_owner", "", "last cycle's heading owner", OWNER)
PREV_PITCH_OWNER = FS.add("fs", "prev_pitch_owner", "", "last cycle's pitch owner", OWNER)
PREV_BPUMP_OWNER = FS.add("fs", "prev_bpump_owner", "", "last cycle's pump owner", OWNER)
WANT_C_HEADING = FS.add("fs", "want_c_heading", "rad", "")
WANT_FIN_VALUE = FS.add("fs", "want_fin_value", "rad", "the fin a behaviour set (nan: None, the autopilot steers)",
                        OTHER)
PITCH_MODE = FS.add("fs", "pitch_mode", "", "1 battery position, 2/3 servo on a pitch")
PITCH_VALUE = FS.add("fs", "pitch_value", "", "")
BPUMP_VALUE = FS.add("fs", "bpump_value", "cc", "")
SURFACE_KIT = FS.add("fs", "surface_kit", "", "", BOOL)
SERVO_KEY_MODE = FS.add("", "_servo_key[0]", "", "the pitch mode the servo last settled for", OTHER)
SERVO_KEY_VALUE = FS.add("", "_servo_key[1]", "rad", "the pitch the servo last settled for", OTHER)

# -- outputs and mission status
C_HEADING = FS.add("fs", "c_heading", "rad", "")
C_FIN = FS.add("fs", "c_fin", "rad", "")
C_PITCH = FS.add("fs", "c_pitch", "rad", "")
C_BATTPOS = FS.add("fs", "c_battpos", "in", "")
C_DE_OIL_VOL = FS.add("fs", "c_de_oil_vol", "cc", "")
C_GPS_ON = FS.add("fs", "c_gps_on", "", "")
C_AIR_PUMP = FS.add("fs", "c_air_pump", "", "")
X_INFLECTING = FS.add("fs", "x_inflecting", "", "", BOOL)
T_INFLECTION = FS.add("fs", "t_inflection", "s", "")
X_WPT_INDEX = FS.add("fs", "x_wpt_index", "", "-1 none", INT)
C_WPT_X = FS.add("fs", "c_wpt_x", "m", "")
C_WPT_Y = FS.add("fs", "c_wpt_y", "m", "")
C_WPT_LAT = FS.add("fs", "c_wpt_lat", "DDMM", "")
C_WPT_LON = FS.add("fs", "c_wpt_lon", "DDMM", "")
M_TOT_NUM_INFLECTIONS = FS.add("fs", "m_tot_num_inflections", "", "", INT)
STATUS = FS.add("fs", "status", "", "0 running, 1 completed, 2 aborted", INT)
SURFACINGS = FS.add("fs", "surfacings", "", "", INT)
IDLE_CYCLES = FS.add("fs", "_idle_cycles", "", "_idle_cycles", INT)
ABORT_PHASE = FS.add("fs", "_abort_phase", "", "_abort_phase", INT)
ABORT_T_SURFACE = FS.add("fs", "_abort_t_surface", "s", "")

# -- dead reckoning (simstack.control.dead_reckoning.DeadReckoning, fs.dr: a view of these; LMC metres)
CORE_END = FS.next  #: the first index after the flight software's own fields
DR_X = FS.add("dr", "x", "m", "dr.x")
DR_Y = FS.add("dr", "y", "m", "dr.y")
DR_STATE = FS.add("dr", "state", "", "x_dr_state: MISSION_START, UNDERWATER, AWAITING_FIX, ...", INT)
DR_SPEED = FS.add("dr", "speed", "m/s", "dr.speed (m_speed)")
DR_AVG_SPEED = FS.add("dr", "avg_speed", "m/s", "dr.avg_speed (m_avg_speed)")
DR_WATER_VX = FS.add("dr", "water_vx", "m/s", "dr.water_vx (m_water_vx)")
DR_WATER_VY = FS.add("dr", "water_vy", "m/s", "dr.water_vy")
DR_T_LAST_FIX = FS.add("dr", "t_last_fix", "s", "")
DR_SURF_X = FS.add("dr", "surf_x", "m", "")
DR_SURF_Y = FS.add("dr", "surf_y", "m", "")
DR_T_SURF = FS.add("dr", "t_surf", "s", "")
DR_FIX_X = FS.add("dr", "fix_x", "m", "")
DR_FIX_Y = FS.add("dr", "fix_y", "m", "")
DR_MIN_PITCH = FS.add("dr", "min_pitch", "rad", "u_min_pitch_for_speed")
DR_MAX_SPEED = FS.add("dr", "max_speed", "m/s", "u_max_dr_speed")
DR_AVG_ALPHA = FS.add("dr", "avg_alpha", "", "u_avg_speed_alpha")
DR_FIXES = FS.add("dr", "fixes", "count", "", INT)
DR_WATER_ESTIMATES = FS.add("dr", "water_estimates", "count", "", INT)
DR_LAST_DR_TIME = FS.add("dr", "last_dr_time", "s", "")
DR_AOA = FS.add("dr", "aoa", "rad", "|u_angle_of_attack|")

# -- heading autopilot (simstack.control.autopilot.HeadingAutopilot, fs.ap: a view)
AP_KP = FS.add("ap", "kp", "rad/rad", "u_hd_fin_ap_gain")
AP_KI = FS.add("ap", "ki", "rad/(rad s)", "u_hd_fin_ap_igain")
AP_KD = FS.add("ap", "kd", "rad/(rad/s)", "u_hd_fin_ap_dgain")
AP_FIN_MAX = FS.add("ap", "fin_max", "rad", "f_fin_safety_max")
AP_DEADBAND = FS.add("ap", "deadband", "rad", "u_heading_deadband")
AP_INT_DIVE = FS.add("ap", "ints[0]", "rad s", "the dive integral of the heading error", OTHER)
AP_INT_CLIMB = FS.add("ap", "ints[1]", "rad s", "the climb integral of the heading error", OTHER)
AP_OWNER = FS.add("ap", "owner", "", "the heading owner the integrals belong to (cleared when it changes)", OWNER)

# -- pitch servo (simstack.control.autopilot.PitchServo, fs.servo: a view)
SV_GAIN = FS.add("servo", "gain", "in/rad", "u_pitch_ap_gain")
SV_DEADBAND = FS.add("servo", "deadband", "rad", "u_pitch_ap_deadband")
SV_MAX_STEP = FS.add("servo", "max_step", "in", "u_pitch_max_delta_battpos")
SV_LO = FS.add("servo", "lo", "in", "")
SV_HI = FS.add("servo", "hi", "in", "")
SV_SETTLED = FS.add("servo", "settled", "", "", BOOL)

FS_END = FS.next  #: the first index after the DR / AP / SV fields

# -- the event buffer: events the kernel flew itself (yo inflections), in ``EV`` (float64 [EV_CAP, EV_COLS],
#    FSArrays.EV), drained into fs.events by simstack.control.kernel.events_k.kernel_events
EV_LEN = FS.add("", "", "", "events held in EV (rows 0 .. EV_LEN-1); a cycle that would add one to a full EV: WAKE")
EV_END = FS.next  #: the first index after the event buffer's fields

EV_CAP = 256  #: rows of EV (nsb3: ~58 inflections in the loop's 4096-cycle chunk)
EV_T = 0  #: column: s into the mission (fs.t when the event was made)
EV_KIND = 1  #: column: the event's kind code (EV_INFLECTION)
EV_BEHAVIOR = 2  #: column: the behaviour's position in fs.cycle_list
EV_DEPTH = 3  #: column: m: depth_m (fs.m_depth)
EV_TO = 4  #: column: "to" code (EV_TO_DIVE / EV_TO_CLIMB / EV_TO_END)
EV_COLS = 5  #: columns of EV

EV_INFLECTION = 1  #: kind code: "inflection" (BehaviorInterface.inflection)
EV_TO_DIVE = 1  #: "to": "dive" (the yo's DIVING)
EV_TO_CLIMB = -1  #: "to": "climb" (the yo's CLIMBING)
EV_TO_END = 0  #: "to": "end" (dive_to / climb_to: the kernel wakes on those, it never writes this code)

F_SIZE = 160  #: length of F (room to grow)
