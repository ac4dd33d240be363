"""The driver's state as flat float64 arrays: the compiled cycle's only view of the hardware.

Why flat arrays: numba compiles functions over arrays of numbers, not over :class:`SimDriver`'s
objects. ``pack`` (:mod:`drivers.kernel.pack`) copies a driver into these arrays; ``unpack`` copies
them back, so between compiled runs the driver object holds the truth as always and every Python
path (records, observers, a cycle the kernel hands back) sees the same state.

Arrays (all float64):

* ``D`` (``D_SIZE``): the mutable state, indexed by the names below (``D[Z]`` is the depth, m).
  Booleans are 0.0 / 1.0. A motor is a block of three (POS, TARGET, MOVING) at
  ``PUMP_POS + 3 * m`` (m = 0 pump, 1 battery, 2 fin).
* ``P`` (``P_SIZE``): the run's constants. A motor's configuration is a block of eight at
  ``PUMP_MIN + 8 * m`` (MIN, MAX, DEADBAND, RATE_P, RATE_M, PH, STOP, spare).
* ``TA``, ``TF``: the glide table's ``alpha`` and ``factor`` columns (``table.gamma[0]``,
  ``pitch[0]``, ``inv_step``, ``n``, ``min_pitch_rad`` are in ``P``).
* ``PLAN`` (``PLAN_ALL_ROWS`` x ``current_plan_points``): the current plan's rows ``PLAN_X`` ..
  ``PLAN_VZ``, then a re-plan's request to Python and its answer (``PLAN_RX`` .. ``PLAN_REQ``).
* ``Q`` (``Q_CAP`` x 6): the latency queue, ``D[Q_LEN]`` rows in due order, columns ``Q_DUE``
  (s until due) and the commands ``Q_FIN`` .. ``Q_AIR`` (nan: not in that command).

Units are the driver's (SI, cc, inches, rad); each name says what it holds.
"""

from __future__ import annotations

# -- D: the truth (glide_k, current_k, sense_k and substeps_k read and write these; advance_k too)
T = 0  #: s: driver clock (SimDriver.t)
T_START = 1  #: s: clock at the start
X = 2  #: m east, environment frame
Y = 3  #: m north
Z = 4  #: m, + down
PSI = 5  #: rad: true heading, [0, 2 pi)
UC = 6  #: m/s: true current east at the last sub-step
VC = 7  #: m/s: north
WATER_DEPTH = 8  #: m: seafloor depth under the glider
U = 9  #: m/s: speed through the water
GAMMA = 10  #: rad: glide angle, + climbing
ALPHA = 11  #: rad: angle of attack
W = 12  #: m/s: vertical speed, + down
UH = 13  #: m/s: horizontal speed through the water
STALLED = 14  #: 0/1
NET_B = 15  #: N: net buoyancy, + up
PITCH = 16  #: rad: the pitch the glide was last taken at
PITCH_END = 17  #: rad: pitch at the end of the last sub-step
PITCH_RATE = 18  #: rad/s
PITCH_STATIC = 19  #: rad: trim pitch
PITCH_SETTLING = 20  #: 0/1
AT_SURFACE = 21  #: 0/1
ON_BOTTOM = 22  #: 0/1
DYN_ACTIVE = 23  #: 0/1 (the kernel flies only 0)
LAG_U = 24  #: m/s: dynamic glide's lag kept after the snap
LAG_W = 25  #: m/s
U_DYN = 26  #: m/s
W_UP = 27  #: m/s
SS0 = 28  #: _ss[0]: steady glide tuple U
SS1 = 29  #: _ss[1] gamma
SS2 = 30  #: _ss[2] alpha
SS3 = 31  #: _ss[3] w
SS4 = 32  #: _ss[4] uh
SS5 = 33  #: _ss[5] stalled 0/1
PLAN_T0 = 34  #: s: current plan start
PLAN_T1 = 35  #: s: current plan end
CURRENT_CALLS = 36  #: vectorised field calls made
CURRENT_POINTS = 37  #: points evaluated in them
GPS_LAT = 38  #: DDMM.mmm of the last fix (69696969 none)
GPS_LON = 39  #: DDMM.mmm

# -- D: actuators and the latency queue (advance_k, motors_k)
PUMP_POS = 40  #: cc (motor block 0: POS, TARGET, MOVING)
PUMP_TARGET = 41  #: cc
PUMP_MOVING = 42  #: 0/1
BATT_POS = 43  #: in (motor block 1)
BATT_TARGET = 44  #: in
BATT_MOVING = 45  #: 0/1
FIN_POS = 46  #: rad (motor block 2)
FIN_TARGET = 47  #: rad
FIN_MOVING = 48  #: 0/1
GPS_ON = 49  #: 0/1
AIR_PUMP = 50  #: 0/1
GPS_UP_S = 51  #: s the GPS has been on with the antenna out
Q_LEN = 52  #: commands in the latency queue (rows of Q)

# -- D: the battery pack (sense_k)
E_AMPHR = 53  #: Ah: m_coulomb_amphr_total
E_CURRENT = 54  #: A: m_coulomb_current
E_I_AVG = 55  #: A: _i_avg
E_USED_J = 56  #: J
E_T0 = 57  #: s (nan: None)
E_T_LAST = 58  #: s (nan: None, not started)
E_PREV_PUMPED = 59  #: cc
E_PREV_BATTPOS = 60  #: in
E_PREV_FIN = 61  #: rad

D_SIZE = 70  #: length of D (8 spare slots)

# -- P: constants of the run (set once by pack)
RHO = 0  #: kg/m3
RHO_G = 1  #: rho g
VG_EFF = 2  #: m3: hull volume at the water temperature
EPS = 3  #: 1/Pa compressibility
FG = 4  #: N: weight
T1 = 5  #: trim T1 * 1e-6
T2 = 6  #: trim T2 * INCH_M
T3 = 7  #: trim T3
S = 8  #: m2 area
SV = 9  #: m2 broadside Cd area
K_TURN = 10  #: 1/m
K_ROLL = 11  #: 1/m
ROLL0 = 12  #: rad
ROLL_FIN = 13  #: roll per fin
WN_POS = 14  #: 0/1: pitch_wn > 0
INV_COS_G0 = 15  #: 1 / cos(table.gamma[0])
DB_DZ = 16  #: N/m hull compression
MIN_PITCH = 17  #: rad: table.min_pitch_rad (kinks -pm, 0, pm)
MAX_SUBSTEP = 18  #: s
MAX_STEADY = 19  #: s
MAX_DYNAMIC = 20  #: s
PLAN_POINTS = 21  #: current plan points n
PLAN_DT = 22  #: s
PLAN_INV_DT = 23  #: 1/s
TOL_Z = 24  #: m
TOL_XY = 25  #: m
FIELD_DT = 26  #: s: field time = t + FIELD_DT
FIELD_KIND = 27  #: 0: UniformCurrent (the kernel plans itself); 1: any other field (a re-plan wakes Python)
FIELD_U = 28  #: m/s: UniformCurrent u
FIELD_V = 29  #: m/s: UniformCurrent v
OSC_SIGMA = 30  #: 1/s
OSC_OMEGA_D = 31  #: rad/s
OSC_INV_OMEGA_D = 32  #: s
OSC_WN2 = 33  #: 1/s2
OSC_RAMP_K = 34  #: s
SNAP_PITCH = 35  #: rad
SNAP_RATE = 36  #: rad/s
PUMP_MIN = 37  #: cc (motor config block 0: MIN, MAX, DEADBAND, RATE_P, RATE_M, PH, STOP, spare)
PUMP_MAX = 38  #: cc
PUMP_DEADBAND = 39  #: cc
PUMP_RATE_P = 40  #: cc/s
PUMP_RATE_M = 41  #: cc/s
PUMP_PH = 42  #: bar
PUMP_STOP = 43  #: cc
PUMP_SPARE_ = 44  #: -
BATT_MIN = 45  #: in (block 1)
BATT_MAX = 46  #: in
BATT_DEADBAND = 47  #: in
BATT_RATE_P = 48  #: in/s
BATT_RATE_M = 49  #: in/s
BATT_PH = 50  #: bar
BATT_STOP = 51  #: in
BATT_SPARE_ = 52  #: -
FIN_MIN = 53  #: rad (block 2)
FIN_MAX = 54  #: rad
FIN_DEADBAND = 55  #: rad
FIN_RATE_P = 56  #: rad/s
FIN_RATE_M = 57  #: rad/s
FIN_PH = 58  #: bar
FIN_STOP = 59  #: rad
FIN_SPARE_ = 60  #: -
COMMAND_LATENCY = 61  #: s
GPS_MAX_DEPTH = 62  #: m
GPS_ACQUIRE_S = 63  #: s
LAT0 = 64  #: deg: environment frame origin
LON0 = 65  #: deg
M_LAT = 66  #: m per degree of latitude
M_LON = 67  #: m per degree of longitude
ALT_MIN_DEPTH = 68  #: m
ALT_RANGE = 69  #: m
VACUUM = 70  #: inHg
E_V_OPEN = 71  #: V
E_R_INT = 72  #: ohm
E_CAPACITY = 73  #: Ah
E_HOTEL_W = 74  #: W
E_SURFACE_W = 75  #: W
E_SURFACE_DEPTH = 76  #: m
E_PUMP_OUT = 77  #: J/cc
E_PUMP_IN = 78  #: J/cc
E_DENSITY = 79  #: kg/m3
E_PUMP_EFF = 80  #: -
E_BATTPOS_J = 81  #: J/in
E_FIN_J = 82  #: J/rad
E_TAU_V = 83  #: s
TAB_PITCH0 = 84  #: rad: table.pitch[0]
TAB_INV_STEP = 85  #: 1/rad
TAB_N = 86  #: table.n
TAB_GAMMA0 = 87  #: rad: table.gamma[0]

P_SIZE = 96  #: length of P (8 spare slots)

#: motor numbers (blocks in D and P)
PUMP, BATT, FIN = 0, 1, 2
#: offsets in a motor's D block / P block
M_POS, M_TARGET, M_MOVING = 0, 1, 2
C_MIN, C_MAX, C_DEADBAND, C_RATE_P, C_RATE_M, C_PH, C_STOP = 0, 1, 2, 3, 4, 5, 6

# -- PLAN rows
PLAN_X, PLAN_Y, PLAN_Z, PLAN_U, PLAN_V, PLAN_UZ, PLAN_VZ = 0, 1, 2, 3, 4, 5, 6
PLAN_ROWS = 7  #: the plan itself (the driver's _plan_* lists)
# -- PLAN rows of a re-plan in a field the kernel cannot evaluate (not a UniformCurrent): the kernel
#    asks (the predicted track at the plan's points), Python answers with the field's own vectorised
#    call on exactly those points, the kernel flies the cycle again and takes the answer
PLAN_RX, PLAN_RY, PLAN_RZ, PLAN_RT = 7, 8, 9, 10  #: the request: track x, y, z (m) and field time (s)
PLAN_AU0, PLAN_AU1, PLAN_AV0, PLAN_AV1 = 11, 12, 13, 14  #: the answer: u, v (m/s) at z and PLAN_DZ_M deeper
PLAN_REQ = 15  #: [PLAN_REQ, 0]: 0 none, 1 asked, 2 answered; [PLAN_REQ, 1]: the request's plan start t (s)
PLAN_ALL_ROWS = 16
REQ_NONE, REQ_ASKED, REQ_ANSWERED = 0.0, 1.0, 2.0

# -- Q: the latency queue
Q_CAP = 64  #: rows (a queue longer than this hands the cycle back to Python)
Q_DUE, Q_FIN, Q_BATTPOS, Q_OIL, Q_GPS, Q_AIR = 0, 1, 2, 3, 4, 5
Q_COLS = 6

# -- what a kernel function returns
OK = 0  #: flown
WAKE = 1  #: something the kernel does not fly happened: the caller discards the cycle, Python flies it
NEED_PLAN = 2  #: a re-plan needs the field's Python call: the caller answers it and flies the cycle again
