"""The compiled motors, pitch oscillator, sub-step loop and advance against the Python driver, bit for bit.

Why these tests: the compiled cycle (issue 14) is only worth having if it flies exactly the Python
flight (the golden records, every result in the papers' tables). So every kernel function is held
to the Python method it mirrors with ``==`` (and the sign of zero), never a tolerance: the motors
and oscillator on many random values, the whole ``send`` / ``advance`` on nsb3 cycle by cycle (a
packed copy of the driver takes the commands the Python driver takes; after each cycle its arrays
equal a fresh pack of the Python driver, field for field). Run compiled here and uncompiled
(``SIMSTACK_NO_NUMBA=1``) in a subprocess: both are the reference's arithmetic.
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
from drivers.kernel import motors_k, pitch_k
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


def motor_arrays(motors: list[Motor]) -> tuple[np.ndarray, np.ndarray]:
    """D and P holding the three motors' state and configuration blocks (pump, battery, fin)."""
    D = np.zeros(L.D_SIZE)
    P = np.zeros(L.P_SIZE)
    for m, mo in enumerate(motors):
        d, c = L.PUMP_POS + 3 * m, L.PUMP_MIN + 8 * m
        D[d + L.M_POS], D[d + L.M_TARGET], D[d + L.M_MOVING] = mo.position, mo.target, float(mo.moving)
        cfg = mo.cfg
        P[c + L.C_MIN], P[c + L.C_MAX], P[c + L.C_DEADBAND] = cfg.minimum, cfg.maximum, cfg.deadband
        P[c + L.C_RATE_P], P[c + L.C_RATE_M] = mo._rp, mo._rm
        P[c + L.C_PH], P[c + L.C_STOP] = mo._ph, mo._stop
    return D, P


def motor_state_same(D: np.ndarray, m: int, mo: Motor) -> bool:
    d = L.PUMP_POS + 3 * m
    return (same(D[d + L.M_POS], mo.position) and same(D[d + L.M_TARGET], mo.target)
            and D[d + L.M_MOVING] == float(mo.moving))


def _random_configs(rng: random.Random) -> list[MotorConfig]:
    v = comet()
    out = [v.pump, v.battpos, v.fin]
    for k in range(30):
        lo = rng.uniform(-300.0, 0.0)
        hi = lo + rng.uniform(0.1, 600.0)
        db = rng.choice([0.0, rng.uniform(0.0, 5.0)])
        out.append(MotorConfig(f"m{k}", lo, hi, rng.uniform(0.01, 5.0), db,
                               rng.choice([None, rng.uniform(0.01, 5.0)]),
                               rng.choice([0.0, rng.uniform(1.0, 200.0)]),
                               rng.uniform(0.0, db) if db > 0 else rng.choice([0.0, rng.uniform(0.0, 3.0)])))
    return out


def test_motors_equal_the_python_motor_on_random_moves():
    """command / rate_at / time_to_target / step of comet's motors and 30 random ones, 200 moves each."""
    rng = random.Random(14)
    checked = 0
    for cfg in _random_configs(rng):
        span = cfg.maximum - cfg.minimum
        for _ in range(200):
            mo = Motor(cfg, rng.uniform(cfg.minimum, cfg.maximum))
            D, P = motor_arrays([mo, mo, mo])
            m = rng.randrange(3)
            value = rng.choice([rng.uniform(cfg.minimum - 0.2 * span, cfg.maximum + 0.2 * span), mo.position,
                                mo.position + rng.uniform(-cfg.deadband, cfg.deadband) * 1.01])
            mo.command(value)
            motors_k.motor_command(D, P, m, value)
            assert motor_state_same(D, m, mo)
            p_bar = rng.choice([0.0, rng.uniform(0.0, 100.0), -1.0])
            for direction in (1.0, -1.0, 0.0, -0.0, rng.uniform(-3, 3)):
                assert same(motors_k.motor_rate_at(P, m, direction, p_bar), mo.rate_at(direction, p_bar))
            assert same(motors_k.motor_time_to_target(D, P, m, p_bar), mo.time_to_target(p_bar))
            for _ in range(rng.randrange(1, 6)):
                dt = rng.choice([rng.uniform(0.0, 3.0), mo.time_to_target(p_bar), 0.5 * mo.time_to_target(p_bar)])
                assert same(motors_k.motor_step(D, P, m, dt, p_bar), mo.step(dt, p_bar))
                assert motor_state_same(D, m, mo)
                checked += 1
    assert checked > 10000


def test_static_pitch_in_equals_the_glide_models():
    """static_pitch_in with the pump and battery moving (comet's trim), against GlideModel._static_pitch_in."""
    drv = nsb3_driver()
    rng = random.Random(3)
    for _ in range(3000):
        for mo in (drv.pump, drv.batt):
            cfg = mo.cfg
            mo.position = rng.uniform(cfg.minimum, cfg.maximum)
            mo.moving = False
            mo.command(rng.uniform(cfg.minimum, cfg.maximum))
        D, P = motor_arrays([drv.pump, drv.batt, drv.fin])
        P[L.T1], P[L.T2], P[L.T3] = drv._t1, drv._t2, drv._t3
        tau, p_bar = rng.uniform(0.0, 2.0), rng.uniform(0.0, 5.0)
        assert same(motors_k.static_pitch_in(D, P, tau, p_bar), drv._static_pitch_in(tau, p_bar))


def osc_arrays(osc: PitchOscillator) -> np.ndarray:
    """P holding the oscillator's constants and snap tolerances."""
    P = np.zeros(L.P_SIZE)
    P[L.OSC_SIGMA], P[L.OSC_OMEGA_D], P[L.OSC_INV_OMEGA_D] = osc.sigma, osc.omega_d, osc.inv_omega_d
    P[L.OSC_WN2], P[L.OSC_RAMP_K] = osc.wn2, osc.ramp_k
    P[L.SNAP_PITCH], P[L.SNAP_RATE] = osc.snap_pitch_rad, osc.snap_rate_rad_s
    return P


def test_pitch_oscillator_equals_the_python_one_on_random_swings():
    """after_ramp, after_parabola, free_swing, parabola_nodes, snap_envelope, time_to_snap: comet's
    oscillator and 20 random ones, 500 random swings each (the values near the snap included)."""
    rng = random.Random(41)
    v = comet()
    oscs = [PitchOscillator(v.pitch_wn_rad_s, v.pitch_zeta)]
    oscs += [PitchOscillator(rng.uniform(0.05, 2.0), rng.uniform(0.05, 0.95)) for _ in range(20)]
    for osc in oscs:
        P = osc_arrays(osc)
        for _ in range(500):
            pitch, rate = rng.uniform(-0.6, 0.6), rng.uniform(-0.1, 0.1)
            t0, tm, t1 = (rng.uniform(-0.6, 0.6) for _ in range(3))
            h = rng.uniform(1e-4, 5.0)
            tau = rng.choice([rng.uniform(0.0, h), 0.5 * h, h])
            assert same(pitch_k.after_ramp(P, pitch, rate, t0, t1, h), osc.after_ramp(pitch, rate, t0, t1, h))
            assert same(pitch_k.after_parabola(P, pitch, rate, t0, tm, t1, h, tau),
                        osc.after_parabola(pitch, rate, t0, tm, t1, h, tau))
            assert same(pitch_k.free_swing(P, pitch, rate, t0, h), osc.free_swing(pitch, rate, t0, h))
            assert same(pitch_k.parabola_nodes(P, pitch, rate, t0, tm, t1, h),
                        osc.parabola_nodes(pitch, rate, t0, tm, t1, h))
            scale = rng.choice([1.0, 1e-3, 1e-4])
            e, q = (pitch - t0) * scale, rate * scale
            assert same(pitch_k.snap_envelope(P, e, q), osc.snap_envelope(e, q))
            assert same(pitch_k.time_to_snap(P, e, q), osc.time_to_snap(e, q))


def test_py_square_is_cpythons_power_not_a_product():
    """x ** 2 as CPython computes it (libm pow), which x * x is not for ~1e-3 of values."""
    from simstack.pymath_k import py_square

    rng = random.Random(5)
    xs = [rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-8.0, 3.0) for _ in range(100000)]
    assert all(same(py_square(x), x ** 2) for x in xs)
    assert sum(x * x != x ** 2 for x in xs) > 10  # the case the helper exists for is exercised
    assert py_square(math.inf) == math.inf and py_square(-math.inf) == math.inf
    assert math.isnan(py_square(math.nan))


#: the names of D's fields by index (the layout's names up to D_SIZE, in their order)
D_NAMES: dict[int, str] = {}
for _name, _val in vars(L).items():
    if _name == "D_SIZE":
        break
    if _name.isupper() and isinstance(_val, int):
        D_NAMES[_val] = _name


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
        self.arrays = None
        self.P0 = None  # the constants as first packed: the kernel only reads P (shared by every pack)
        self.cycles = self.matched = self.wakes = 0
        self.mismatches: list[str] = []
        self.seen = {"kink": 0, "due": 0, "surface": 0, "bottom": 0, "snap": 0, "pump": 0}
        cls = type(drv)
        drv.sense, drv.actuate, drv.advance = self.sense, self.actuate, self.advance
        kink = drv._first_kink_crossing

        def first_kink_crossing(h, *args):
            tk = kink(h, *args)
            self.seen["kink"] += 1e-6 < tk < h
            return tk
        drv._first_kink_crossing = first_kink_crossing
        self._sense, self._actuate, self._advance = (cls.sense.__get__(drv), cls.actuate.__get__(drv),
                                                     cls.advance.__get__(drv))

    def sense(self):
        s = self._sense()
        self.arrays = self.pack(self.drv)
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
                                  {"kink", "snap"}),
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
    a = pack(drv)
    a.P = a.P.copy()  # (pack shares P between packs of a driver: this test changes its latency)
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
    """A non-finite command, a full queue, a step outside (0, 3600] s, a dynamic glide, a re-plan in a
    field that is not uniform: WAKE, and the arrays as they were (the caller discards the cycle)."""
    from drivers.kernel.advance_k import advance, send
    from drivers.kernel.pack import pack

    drv = nsb3_driver()
    a = pack(drv)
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
    a.D[:], a.Q[:] = D0, Q0
    a.D[L.DYN_ACTIVE] = D0[L.DYN_ACTIVE] = 1.0
    assert advance(a.D, a.P, a.TA, a.TF, a.PLAN, a.Q, 4.0) == L.WAKE and unchanged()


@pytest.mark.skipif(UNCOMPILED, reason="this run is the uncompiled one")
def test_uncompiled_kernel_agrees():
    """The same tests with SIMSTACK_NO_NUMBA=1: the plain Python functions are the same arithmetic."""
    env = dict(os.environ, SIMSTACK_NO_NUMBA="1")
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", __file__],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
