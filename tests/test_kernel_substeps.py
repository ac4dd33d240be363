"""The motors and the pitch oscillator against closed forms; the compiled ``send`` / ``advance`` against the
kernel's own current plan, bit for bit.

Why these tests: the motors and the oscillator are one definition each (:mod:`drivers.kernel`), checked
against what they solve (a motor's rate and stop, the oscillator's ODE integrated independently). A
field other than a UniformCurrent is re-planned by its own Python call and the step flown sub-step by
sub-step in Python: nsb3 in a sum of two uniform fields flies exactly as in the one uniform field
(the kernel's own plans, whole steps). Run compiled here and uncompiled (``SIMSTACK_NO_NUMBA=1``) in a
subprocess: both are the same arithmetic.
"""

from __future__ import annotations

import math
import os
import random
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drivers.kernel import layout as L
from drivers.motors import Motor, MotorConfig
from drivers.pitch import PitchOscillator
from drivers.vehicle import comet

REPO = Path(__file__).resolve().parents[1]
UNCOMPILED = os.environ.get("SIMSTACK_NO_NUMBA", "") not in ("", "0")


def bits(v: float) -> int:
    """The float's bit pattern, every nan one pattern: equal bits are ``==`` with the sign of zero."""
    return -1 if v != v else struct.unpack("<q", struct.pack("<d", float(v)))[0]


def same(a, b) -> bool:
    """Two floats or tuples of floats equal bit for bit (nan == nan)."""
    if isinstance(a, tuple):
        return len(a) == len(b) and all(bits(x) == bits(y) for x, y in zip(a, b))
    return bits(a) == bits(b)


def nsb3_driver(current: tuple[float, float] = (0.0, 0.0), water_depth_m: float = 45.0, vehicle=None):
    """comet (or ``vehicle``) in 45 m of water off Helgoland at the surface, battery at 1.21 in (nsb3's
    start), in a uniform current (m/s east, north)."""
    from drivers.environment import Environment
    from drivers.simdrvr import SimDriver
    from drivers.state import StartState
    from simstack.geo import LocalFrame
    from simstack.ocean import UniformCurrent

    env = Environment(UniformCurrent(*current), LocalFrame(54.31612, 7.40984), water_depth_m=water_depth_m)
    return SimDriver(vehicle or comet(), env, StartState(battpos_in=1.21))


def arrays_copy(drv):
    """A copy of the driver's arrays (``pack`` hands over the driver's own: a shadow flies a copy)."""
    from drivers.kernel.pack import DriverArrays, pack

    a = pack(drv)
    return DriverArrays(a.D.copy(), a.P.copy(), a.TA, a.TF, a.PLAN.copy(), a.Q.copy())


@pytest.mark.parametrize("wn, zeta", [(0.217, 0.33), (1.3, 0.05), (0.05, 0.9)])
def test_pitch_oscillator_solves_its_equation(wn, zeta):
    """after_parabola against a fine RK4 integration of pitch'' + 2 zeta wn pitch' + wn^2 (pitch - T(t)) = 0
    with T the parabola through t0, tm, t1 at 0, h/2, h (an independent solution of the same ODE)."""
    osc = PitchOscillator(wn, zeta)
    rng = random.Random(41)
    for _ in range(20):
        pitch, rate = rng.uniform(-0.6, 0.6), rng.uniform(-0.1, 0.1)
        t0, tm, t1 = (rng.uniform(-0.6, 0.6) for _ in range(3))
        h = rng.uniform(0.5, 5.0)

        def T(t: float) -> float:  # the Lagrange parabola through the three nodes
            f = t / h
            return t0 * (2 * f - 1) * (f - 1) + tm * 4 * f * (1 - f) + t1 * f * (2 * f - 1)

        def acc(t: float, p: float, q: float) -> float:
            return -2.0 * zeta * wn * q - wn * wn * (p - T(t))
        p, q, n = pitch, rate, 2000
        dt = h / n
        for k in range(n):
            t = k * dt
            k1p, k1q = q, acc(t, p, q)
            k2p, k2q = q + 0.5 * dt * k1q, acc(t + 0.5 * dt, p + 0.5 * dt * k1p, q + 0.5 * dt * k1q)
            k3p, k3q = q + 0.5 * dt * k2q, acc(t + 0.5 * dt, p + 0.5 * dt * k2p, q + 0.5 * dt * k2q)
            k4p, k4q = q + dt * k3q, acc(t + dt, p + dt * k3p, q + dt * k3q)
            p += dt * (k1p + 2 * k2p + 2 * k3p + k4p) / 6.0
            q += dt * (k1q + 2 * k2q + 2 * k3q + k4q) / 6.0
        got = osc.after_parabola(pitch, rate, t0, tm, t1, h, h)
        assert abs(got[0] - p) < 1e-9 and abs(got[1] - q) < 1e-9
        ramp = osc.after_ramp(pitch, rate, t0, t1, h)
        lin = osc.after_parabola(pitch, rate, t0, 0.5 * (t0 + t1), t1, h, h)
        assert abs(ramp[0] - lin[0]) < 1e-12 and abs(ramp[1] - lin[1]) < 1e-12  # a ramp is a flat parabola


def test_motor_moves_at_its_rate_and_stops_short():
    """A motor moves at its rate (slower at depth for + moves, by 1 / (1 + p / p_half)), stops its
    stop distance short of the target, and takes |error| - stop over the rate to get there."""
    cfg = MotorConfig("pump", -233.0, 233.0, rate=35.0, deadband=5.0, rate_minus=44.0,
                      rate_halving_pressure_bar=20.0, stop_distance=2.5)
    m = Motor(cfg, -200.0)
    m.command(200.0)
    assert m.moving and m.time_to_target(20.0) == (400.0 - 2.5) / (35.0 / 2.0)
    assert m.step(1.0, 20.0) == 1.0 and m.position == -200.0 + 17.5
    assert m.step(100.0, 0.0) == (400.0 - 17.5 - 2.5) / 35.0 and not m.moving and m.position == 197.5
    m.command(199.0)  # inside the deadband: stays off
    assert not m.moving and m.target == 199.0
    m.command(-1000.0)  # clipped
    assert m.target == -233.0 and m.time_to_target(50.0) == (197.5 + 233.0 - 2.5) / 44.0


def test_py_square_is_cpythons_power_not_a_product():
    """x ** 2 as CPython computes it (libm pow), which x * x is not for ~1e-3 of values."""
    from simstack.pymath_k import py_square

    rng = random.Random(5)
    xs = [rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-8.0, 3.0) for _ in range(100000)]
    assert all(same(py_square(x), x ** 2) for x in xs)
    assert sum(x * x != x ** 2 for x in xs) > 10  # the case the helper exists for is exercised
    assert py_square(math.inf) == math.inf and py_square(-math.inf) == math.inf
    assert math.isnan(py_square(math.nan))


#: the names of D's fields by index
D_NAMES: dict[int, str] = {i: f.name for i, f in enumerate(L.D_TABLE)}


def differing(a: np.ndarray, b: np.ndarray) -> list[int]:
    """Flat indices where two arrays differ bit for bit (nan == nan)."""
    return [i for i, (x, y) in enumerate(zip(a.ravel().tolist(), b.ravel().tolist())) if bits(x) != bits(y)]


def fly_nsb3_truths(hours: float, field, command_latency_s: float | None, water_depth_m: float, vehicle):
    """The driver's state arrays after every cycle of nsb3 (record off) for ``hours`` in ``field``."""
    from drivers.environment import Environment
    from drivers.simdrvr import SimDriver
    from drivers.state import StartState
    from simstack.control.mission_file import load_mission
    from simstack.geo import LocalFrame
    from simstack.glidersim.runner import fly

    env = Environment(field, LocalFrame(54.31612, 7.40984), water_depth_m=water_depth_m)
    drv = SimDriver(vehicle, env, StartState(battpos_in=1.21))
    states = []
    adv = drv.advance

    def advance(dt):
        adv(dt)
        states.append(np.concatenate((drv.D, drv.Q.ravel())))
    drv.advance = advance
    fly(load_mission(REPO / "missions/comet/missions/nsb3.mi"), driver=drv, max_mission_s=hours * 3600.0,
        record=False, command_latency_s=command_latency_s, engine="python")
    return states, drv


#: (hours, current m/s, command latency s (None: comet's), water depth m, changes to comet): nsb3 as
#: flown; in a current without latency; 20 m of water with a 1-m altimeter range (the glider lands on
#: the seafloor and rests); without the pitch oscillator (w_n = 0); the dynamic flight model
SHADOW_FLIGHTS = {
    "still-6h": (6.0, (0.0, 0.0), None, 45.0, {}),
    "current-no-latency-3h": (3.0, (0.1, -0.05), 0.0, 45.0, {}),
    "seafloor-3h": (3.0, (0.05, 0.1), None, 20.0, {"altimeter_range_m": 1.0}),
    "no-oscillator-seafloor-3h": (3.0, (0.05, 0.1), None, 20.0, {"altimeter_range_m": 1.0, "pitch_wn_rad_s": 0.0}),
    "dynamic-3h": (3.0, (0.05, -0.1), None, 45.0, {"flight_model": "dynamic"}),
}


@pytest.mark.parametrize("case", list(SHADOW_FLIGHTS))
def test_python_replans_and_queue_equal_the_kernels_on_nsb3(case):
    """nsb3 in a UniformCurrent (the kernel plans the current itself and advances whole steps) and in the
    same current as a sum of two fields (each re-plan is the field's own Python call, answered and its
    sub-step flown again; the queue stepped by the Python loop): every cycle's state equal bit for bit,
    the queued commands acting part-way (comet's 7.5 s latency) or at once (none)."""
    from simstack.ocean import SumField, UniformCurrent

    hours, (u, v), latency, depth, changes = SHADOW_FLIGHTS[case]
    if UNCOMPILED:
        hours = min(hours, 2.0)
    vehicle = comet().with_(**changes)
    a, drv_a = fly_nsb3_truths(hours, UniformCurrent(u, v), latency, depth, vehicle)
    b, drv_b = fly_nsb3_truths(hours, SumField(UniformCurrent(u, 0.0), UniformCurrent(0.0, v)), latency, depth,
                               vehicle)
    assert drv_a.P[L.FIELD_KIND] == 0.0 and drv_b.P[L.FIELD_KIND] == 1.0
    assert len(a) == len(b) > 0.95 * hours * 3600.0 / 4.935
    bad = [k for k, (x, y) in enumerate(zip(a, b)) if differing(x, y)]
    assert not bad, (bad[:3], [D_NAMES.get(i, i) for i in differing(a[bad[0]], b[bad[0]])][:8])
    assert drv_a.current_calls == drv_b.current_calls > 0


def _commands(**values: float) -> tuple[np.ndarray, np.ndarray]:
    """C and changed (drivers.protocol) for the commands given by name."""
    from drivers.protocol import COMMANDS, C_SIZE

    C = np.full(C_SIZE, math.nan)
    changed = np.zeros(C_SIZE, dtype=np.bool_)
    for k, v in values.items():
        C[COMMANDS.index(k)], changed[COMMANDS.index(k)] = v, True
    return C, changed


def test_several_queued_commands_act_where_they_fall_due_within_one_step():
    """Three commands sent with latencies 2, 5 and 5 s act 2 and 5 s into one 20-s advance (the
    second run of sub-steps starts where the first command acted), as the Python driver has them."""
    from drivers.kernel.advance_k import advance, send
    from drivers.kernel.pack import pack

    drv = nsb3_driver()
    a = arrays_copy(drv)
    for lat, cmds in ((2.0, {"c_de_oil_vol": -200.0, "c_fin": 0.2}), (5.0, {"c_battpos": 0.5}),
                      (5.0, {"c_fin": -0.1, "c_gps_on": 0.0, "c_air_pump": 0.0})):
        drv.set_command_latency(lat)
        a.P[L.COMMAND_LATENCY] = lat
        assert send(a.D, a.P, a.Q, *_commands(**cmds)) == L.OK
        drv.actuate(cmds)
    assert a.D[L.Q_LEN] == 3 == len(drv.actuators.queue)
    assert advance(a.D, a.P, a.TA, a.TF, a.PLAN, a.Q, 20.0) == L.OK
    drv.advance(20.0)
    fresh = pack(drv)
    assert drv.pump.target == -200.0 and drv.fin.target == -0.1 and not drv.actuators.queue
    assert [D_NAMES[i] for i in differing(a.D, fresh.D)] == []
    assert differing(a.Q, fresh.Q) == [] and differing(a.PLAN, fresh.PLAN) == []


def test_what_the_kernel_does_not_fly_wakes_and_changes_nothing():
    """A non-finite command, a full queue, a step outside (0, 3600] s, a re-plan in a field that is not
    uniform: WAKE, and the arrays as they were (the caller discards the cycle, or makes room)."""
    from drivers.kernel.advance_k import advance, send
    from drivers.kernel.pack import pack

    drv = nsb3_driver()
    a = arrays_copy(drv)
    D0, Q0 = a.D.copy(), a.Q.copy()

    def unchanged() -> bool:
        return differing(a.D, D0) == [] and differing(a.Q, Q0) == []
    for bad in (math.nan, math.inf, -math.inf):
        assert send(a.D, a.P, a.Q, *_commands(c_fin=0.1, c_battpos=bad)) == L.WAKE and unchanged()
    a.D[L.Q_LEN] = D0[L.Q_LEN] = L.Q_CAP
    P = a.P.copy()
    P[L.COMMAND_LATENCY] = 7.5
    assert send(a.D, P, a.Q, *_commands(c_fin=0.1)) == L.WAKE and unchanged()
    a.D[L.Q_LEN] = D0[L.Q_LEN] = 0.0
    for dt in (0.0, -1.0, 3600.5, math.nan, math.inf):
        assert advance(a.D, a.P, a.TA, a.TF, a.PLAN, a.Q, dt) == L.WAKE and unchanged()
    P = a.P.copy()
    P[L.FIELD_KIND] = 1.0  # any field but a UniformCurrent: its re-plan (every 60 s) is Python's
    assert advance(a.D, P, a.TA, a.TF, a.PLAN, a.Q, 120.0) == L.WAKE


@pytest.mark.skipif(UNCOMPILED, reason="this run is the uncompiled one")
def test_uncompiled_kernel_agrees():
    """The same tests with SIMSTACK_NO_NUMBA=1: the plain Python functions are the same arithmetic."""
    env = dict(os.environ, SIMSTACK_NO_NUMBA="1")
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", __file__],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
