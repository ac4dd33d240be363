"""The motors and the pitch oscillator against closed forms; the compiled ``send`` / ``advance`` against the
Python driver's, bit for bit.

Why these tests: the motors and the oscillator are one definition each (:mod:`drivers.kernel`), checked
against what they solve (a motor's rate and stop, the oscillator's ODE integrated independently). The
latency queue is still Python's list in the Python engine and ``Q`` in the compiled one: the whole
``send`` / ``advance`` on nsb3 cycle by cycle (a copy of the driver's arrays takes the commands the
Python driver takes; after each cycle they equal the driver's own, field for field). Run compiled
here and uncompiled (``SIMSTACK_NO_NUMBA=1``) in a subprocess: both are the same arithmetic.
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


class KernelShadow:
    """Wraps a Python driver's sense / actuate / advance: at each cycle a pack of the driver (taken
    after its sense) takes the same commands through the kernel's ``send`` and ``advance``; after the
    Python advance the kernel's arrays are compared with a fresh pack of the Python driver."""

    def __init__(self, drv) -> None:
        from drivers.kernel.pack import pack
        from drivers.protocol import COMMANDS, C_SIZE

        self.drv, self.pack, self.commands, self.c_size = drv, pack, COMMANDS, C_SIZE
        self.copy = arrays_copy
        self.arrays = None
        self.P0 = None  # the constants as first packed: the kernel only reads P (shared by every pack)
        self.cycles = self.matched = self.wakes = 0
        self.mismatches: list[str] = []
        self.seen = {"due": 0, "surface": 0, "bottom": 0, "snap": 0, "pump": 0}
        cls = type(drv)
        drv.sense, drv.actuate, drv.advance = self.sense, self.actuate, self.advance
        self._sense, self._actuate, self._advance = (cls.sense.__get__(drv), cls.actuate.__get__(drv),
                                                     cls.advance.__get__(drv))

    def sense(self):
        s = self._sense()
        self.arrays = self.copy(self.drv)
        if self.P0 is None:
            self.P0 = self.arrays.P.copy()
        return s

    def actuate(self, commands) -> None:
        from drivers.kernel.advance_k import send

        a = self.arrays
        C = np.full(self.c_size, math.nan)
        changed = np.zeros(self.c_size, dtype=np.bool_)
        for k, v in commands.items():
            i = self.commands.index(k)
            C[i], changed[i] = v, True
        self.wakes += send(a.D, a.P, a.Q, C, changed) != L.OK
        self._actuate(commands)

    def advance(self, dt: float) -> None:
        from drivers.kernel.advance_k import advance

        drv, a = self.drv, self.arrays
        self.seen["due"] += sum(e[0] <= dt for e in drv.actuators.queue)
        settling = drv.pitch_settling
        pump_moving = drv.pump.moving
        wake = advance(a.D, a.P, a.TA, a.TF, a.PLAN, a.Q, dt) != L.OK
        self._advance(dt)
        self.seen["surface"] += drv.at_surface
        self.seen["bottom"] += drv.on_bottom
        self.seen["snap"] += settling and not drv.pitch_settling
        self.seen["pump"] += pump_moving and not drv.pump.moving
        self.cycles += 1
        fresh = self.pack(drv)
        bad = [f"D.{D_NAMES.get(i, i)}" for i in differing(a.D, fresh.D)]
        bad += ["PLAN"] * bool(differing(a.PLAN, fresh.PLAN)) + ["Q"] * bool(differing(a.Q, fresh.Q))
        bad += ["P"] * bool(differing(a.P, self.P0))
        if wake:
            self.wakes += 1
        elif not bad:
            self.matched += 1
        if bad and len(self.mismatches) < 5:
            self.mismatches.append(f"cycle {self.cycles} t={drv.t:.3f}: " + ", ".join(bad[:8]))


def fly_nsb3_shadowed(hours: float, current: tuple[float, float] = (0.0, 0.0),
                      command_latency_s: float | None = None, water_depth_m: float = 45.0,
                      vehicle=None) -> KernelShadow:
    """nsb3 (as benchmarks/glider_speed.py flies it, record off) for ``hours`` with a KernelShadow, in a
    uniform ``current`` (m/s east, north); ``command_latency_s`` None: comet's 7.5 s."""
    from simstack.control.mission_file import load_mission
    from simstack.glidersim.runner import fly

    drv = nsb3_driver(current, water_depth_m, vehicle)
    shadow = KernelShadow(drv)
    fly(load_mission(REPO / "missions/comet/missions/nsb3.mi"), driver=drv, max_mission_s=hours * 3600.0,
        record=False, command_latency_s=command_latency_s, engine="python")  # the Python driver is shadowed
    return shadow


#: (hours, current m/s, command latency s (None: comet's), water depth m, changes to comet, what is not
#: crossed): nsb3 as flown; in a current without latency; 20 m of water with a 1-m altimeter range
#: (the glider lands on the seafloor and rests); and without the pitch oscillator (w_n = 0)
SHADOW_FLIGHTS = {
    "still-12h": (12.0, (0.0, 0.0), None, 45.0, {}, {"bottom"}),
    "current-no-latency-3h": (3.0, (0.1, -0.05), 0.0, 45.0, {}, {"bottom", "due"}),
    "seafloor-3h": (3.0, (0.05, 0.1), None, 20.0, {"altimeter_range_m": 1.0}, set()),
    "no-oscillator-seafloor-3h": (3.0, (0.05, 0.1), None, 20.0, {"altimeter_range_m": 1.0, "pitch_wn_rad_s": 0.0},
                                  {"snap"}),
}


@pytest.mark.parametrize("case", list(SHADOW_FLIGHTS))
def test_send_and_advance_equal_the_python_driver_on_nsb3(case):
    """Every cycle of nsb3: the kernel's D, PLAN, Q after send / advance equal a fresh pack of the Python
    driver after its own, bit for bit (P never written); inflections, stall kinks, queued commands
    acting part-way (comet's 7.5 s latency) or at once (none), surfacings, the seafloor and pitch
    snaps all crossed; no WAKE in a uniform current."""
    hours, current, latency, depth, changes, not_crossed = SHADOW_FLIGHTS[case]
    if UNCOMPILED:
        hours = min(hours, 4.0)  # the plain Python kernel is the slow one: its 4 h cross every kind of event too
    sh = fly_nsb3_shadowed(hours, current, latency, depth, comet().with_(**changes))
    print(f"nsb3 {case}: {sh.matched}/{sh.cycles} cycles equal, {sh.wakes} wakes, crossed {sh.seen}")
    assert sh.cycles > 0.95 * hours * 3600.0 / 4.935
    assert not sh.mismatches, sh.mismatches
    assert sh.matched == sh.cycles and sh.wakes == 0
    assert all(n > 0 for k, n in sh.seen.items() if k not in not_crossed), sh.seen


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
    uniform: WAKE, and the arrays as they were (the caller discards the cycle)."""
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
