"""The flight software's numeric state as one flat float64 array ``F`` (the compiled cycle's).

Why: numba compiles functions over arrays, not over :class:`FlightSoftware` and its behaviours.
``pack`` copies a flight software into ``F`` (and its behaviours into ``BK`` / ``BS`` / ``BD``,
:mod:`simstack.control.kernel.behaviors_k`); ``unpack`` copies back, so between compiled runs the
objects hold the state as always. Booleans are 0.0 / 1.0; ``nan`` stands for None where noted.
"""

from __future__ import annotations

# -- settings (constants of the run, from FlightSoftware._init_controllers)
U_CYCLE_TIME = 0  #: s
USE_CC = 1  #: 0/1 u_use_current_correction
U_REQD_DEPTH_AT_SURFACE = 2  #: m
U_IRIDIUM_CALL_SECS = 3  #: s
F_MAX_WORKING_DEPTH = 4  #: m
U_DIVE_DEPTH = 5  #: m: u_dive_depth_underwater
PUMP_MAX = 6  #: cc: f_ballast_pumped_safety_max
BATT_LO = 7  #: in
BATT_HI = 8  #: in
SURFACE_BATTPOS = 9  #: in
HOLDOFF = 10  #: s: u_hd_fin_ap_inflection_holdoff
PITCH_STEADY = 11  #: rad: u_pitch_ap_steady

# -- clock and the last readings
CYCLE_INDEX = 12  #: cycles done
T0_ABS = 13  #: s
M_PRESENT_TIME = 14  #: s
T = 15  #: s into the mission (fs.t)
DT = 16  #: s
M_DEPTH = 17  #: m
M_PITCH = 18  #: rad
M_HEADING = 19  #: rad
M_ROLL = 20  #: rad
M_ALTITUDE = 21  #: m (-1 none)
M_BATTERY = 22  #: V
M_CHARGE = 23  #: %: m_lithium_battery_relative_charge
M_BATTPOS = 24  #: in
M_OIL = 25  #: cc
M_FIN = 26  #: rad
M_HDG_RATE = 27  #: rad/s
M_GPS_LAT = 28  #: DDMM
M_GPS_LON = 29  #: DDMM
GPS_FIX = 30  #: 0/1
PITCH_PREV = 31  #: rad: _pitch_prev
HAS_ORIGIN = 32  #: 0/1
LAT0 = 33  #: deg
LON0 = 34  #: deg
M_PER_LAT = 35  #: m/deg
M_PER_LON = 36  #: m/deg

# -- the behaviour interface (what behaviours request and read; owners are positions in fs.cycle_list, -1 none, -2 the flight software's own holder)
NO_OWNER = -1.0  #: an owner field's value: no behaviour holds the control (Python's None)
HOLDER = -2.0  #: an owner field's value: the flight software's own requests (flight._Holder)
M_DIST_TO_WPT = 37  #: m (-1 none)
X_HIT_A_WAYPOINT = 38  #: 0/1
T_LAST_COMMS = 39  #: s
HDG_OWNER = 40  #: owner position
PITCH_OWNER = 41
BPUMP_OWNER = 42
PREV_HDG_OWNER = 43  #: last cycle's
PREV_PITCH_OWNER = 44
PREV_BPUMP_OWNER = 45
WANT_C_HEADING = 46  #: rad
WANT_FIN_VALUE = 47  #: rad (nan: None)
PITCH_MODE = 48  #: 1 battpos, 2/3 servo
PITCH_VALUE = 49
BPUMP_VALUE = 50  #: cc
SURFACE_KIT = 51  #: 0/1
SERVO_KEY_MODE = 52  #: _servo_key[0]
SERVO_KEY_VALUE = 53  #: _servo_key[1]

# -- outputs and mission status
C_HEADING = 54  #: rad
C_FIN = 55  #: rad
C_PITCH = 56  #: rad
C_BATTPOS = 57  #: in
C_DE_OIL_VOL = 58  #: cc
C_GPS_ON = 59  #: 0/1
C_AIR_PUMP = 60  #: 0/1
X_INFLECTING = 61  #: 0/1
T_INFLECTION = 62  #: s
X_WPT_INDEX = 63  #: -1 none
C_WPT_X = 64  #: m
C_WPT_Y = 65  #: m
C_WPT_LAT = 66  #: DDMM
C_WPT_LON = 67  #: DDMM
M_TOT_NUM_INFLECTIONS = 68
STATUS = 69  #: 0 running, 1 completed, 2 aborted
SURFACINGS = 70
IDLE_CYCLES = 71  #: _idle_cycles
ABORT_PHASE = 72  #: _abort_phase
ABORT_T_SURFACE = 73  #: s

# -- dead reckoning (DR_*), heading autopilot (AP_*), pitch servo (SV_*) follow CORE_END
CORE_END = 74  #: the first index after the fields above

# -- dead reckoning (fs.dr, simstack.control.dead_reckoning.DeadReckoning; LMC metres)
DR_X = 74  #: m: dr.x
DR_Y = 75  #: m: dr.y
DR_STATE = 76  #: x_dr_state (0 mission_start, 1 underwater, 2 awaiting_fix, 3 awaiting_postfix, 4 awaiting_dive)
DR_SPEED = 77  #: m/s: dr.speed (m_speed)
DR_AVG_SPEED = 78  #: m/s: dr.avg_speed (m_avg_speed)
DR_WATER_VX = 79  #: m/s: dr.water_vx (m_water_vx)
DR_WATER_VY = 80  #: m/s: dr.water_vy
DR_T_LAST_FIX = 81  #: s
DR_SURF_X = 82  #: m
DR_SURF_Y = 83  #: m
DR_T_SURF = 84  #: s
DR_FIX_X = 85  #: m
DR_FIX_Y = 86  #: m
DR_MIN_PITCH = 87  #: rad: u_min_pitch_for_speed
DR_MAX_SPEED = 88  #: m/s: u_max_dr_speed
DR_AVG_ALPHA = 89  #: u_avg_speed_alpha
DR_FIXES = 90  #: count
DR_WATER_ESTIMATES = 91  #: count
DR_LAST_DR_TIME = 92  #: s
DR_AOA = 93  #: rad: |u_angle_of_attack|

# -- heading autopilot (fs.ap, simstack.control.autopilot.HeadingAutopilot)
AP_KP = 94  #: rad/rad: u_hd_fin_ap_gain
AP_KI = 95  #: rad/(rad s): u_hd_fin_ap_igain
AP_KD = 96  #: rad/(rad/s): u_hd_fin_ap_dgain
AP_FIN_MAX = 97  #: rad: f_fin_safety_max
AP_DEADBAND = 98  #: rad: u_heading_deadband
AP_INT_DIVE = 99  #: rad s: ap.ints[0]
AP_INT_CLIMB = 100  #: rad s: ap.ints[1]
AP_OWNER = 101  #: owner position of ap.owner (-1 none, -2 the flight software's holder)

# -- pitch servo (fs.servo, simstack.control.autopilot.PitchServo)
SV_GAIN = 102  #: in/rad: u_pitch_ap_gain
SV_DEADBAND = 103  #: rad: u_pitch_ap_deadband
SV_MAX_STEP = 104  #: in: u_pitch_max_delta_battpos
SV_LO = 105  #: in
SV_HI = 106  #: in
SV_SETTLED = 107  #: 0/1

FS_END = 108  #: the first index after the DR / AP / SV fields

# -- the event buffer: events the kernel flew itself (yo inflections), in ``EV`` (float64 [EV_CAP, EV_COLS],
#    FSArrays.EV), drained into fs.events by simstack.control.kernel.events_k.kernel_events
EV_LEN = 108  #: events held in EV (rows 0 .. EV_LEN-1); a cycle that would add one to a full EV: WAKE
EV_END = 109  #: the first index after the event buffer's fields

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

F_SIZE = 160  #: length of F (room for the DR / AP / SV fields)
