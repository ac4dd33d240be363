"""The driver's functions against what they solve, and the arrays that hold its state.

Why: the glide, the sensors, the current plan are one definition each (:mod:`drivers.kernel`), used
by both engines; they are checked here against independent statements of the physics (the steady
glide's force balance, simstack.geo's DDMM, the sensors' ranges, a uniform current's plan). The
driver's state is its arrays: a copy of a driver given another's arrays flies on exactly as that
one (nothing of the state lives elsewhere). Run compiled here and, in a subprocess, with
``SIMSTACK_NO_NUMBA=1`` (the very same functions uncompiled).
"""

from __future__ import annotations

import copy
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.kernel import layout as L
from drivers.kernel.current_k import current_at, plan_current
from drivers.kernel.glide_k import flight, glide_tuple, node_turn_rate, steady_transient
from drivers.kernel.pack import DriverArrays, pack, supported, unpack
from drivers.kernel.sense_k import sense
from drivers.kernel.substeps_k import substep
from drivers.sensing import GPS_STATUS_NO_FIX, GPS_STATUS_VALID, SensorNoise
from drivers.simdrvr import SimDriver
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.jit import numba_enabled
from simstack.glidersim.runner import _latency_and_overrun, _start_flight_software
from simstack.ocean import SumField, UniformCurrent

ROOT = Path(__file__).resolve().parents[1]
NSB3 = ROOT / "missions" / "comet" / "missions" / "nsb3.mi"


def _env(field: Any = None) -> Environment:
    return Environment(field if field is not None else UniformCurrent(0.1, -0.05), LocalFrame(54.31612, 7.40984),
                       water_depth_m=45.0)


def _start(field: Any = None) -> tuple[SimDriver, Any, float]:
    """(driver, flight software, cycle s) of nsb3 as the runner starts it."""
    drv = SimDriver(comet(), _env(field), StartState(battpos_in=1.21))
    _, overrun = _latency_and_overrun(drv, None, None)
    fs = _start_flight_software(load_mission(NSB3), (), drv)
    return drv, fs, fs.u_cycle_time + overrun


def _cycle(drv: SimDriver, fs: Any, sent: dict[str, float], step_s: float) -> dict[str, float]:
    """One runner cycle (sense, flight software, the changed commands, advance); the readings."""
    s = drv.sense()
    cmds = fs.cycle(s)
    changed = {k: v for k, v in cmds.items() if sent.get(k) != v}
    sent.update(changed)
    if changed:
        drv.actuate(changed)
    drv.advance(step_s)
    return s


def _bits(xs: Any) -> list[str]:
    """Each float's exact bits as text (``float.hex``): -0.0 differs from 0.0, nan equals nan."""
    return [float(x).hex() for x in (xs.ravel().tolist() if isinstance(xs, np.ndarray) else xs)]


def _same(a: Any, b: Any) -> bool:
    """The same floats bit for bit (the sign of a zero included; nan equals nan)."""
    return _bits(a) == _bits(b)


@pytest.mark.parametrize("up", [True, False])
def test_steady_glide_balances_the_forces(up: bool) -> None:
    """The steady glide (glide_k.glide_tuple) against the force balance it solves: drag = |B| sin|gamma|,
    lift = |B| cos(gamma) with C_L = (a_w + a_h) alpha, C_D = Cd0 + Cd1 alpha^2; w = -U sin(gamma),
    uh = U cos(gamma); in the stall at zero pitch, broadside sinking or rising."""
    v = comet()
    drv = SimDriver(v, _env(), StartState())
    P, TA, TF = drv.P, drv.TA, drv.TF
    rho, S = P[L.RHO], P[L.S]
    rng = np.random.default_rng(7)
    pmin = P[L.MIN_PITCH]
    sign = 1.0 if up else -1.0
    for _ in range(200):
        b = rng.uniform(0.05, 3.0) * sign
        pitch = rng.uniform(pmin + 1e-3, 0.7) * sign
        U, gamma, alpha, w, uh, stalled = glide_tuple(P, TA, TF, b, pitch)
        assert stalled == 0.0 and (gamma > 0.0) == up
        q = 0.5 * rho * S * U * U
        assert abs(q * (v.cd0 + v.cd1_value * alpha * alpha) - abs(b) * math.sin(abs(gamma))) < 1e-3 * abs(b)
        assert abs(q * (v.aw + v.ah) * abs(alpha) - abs(b) * math.cos(gamma)) < 1e-3 * abs(b)  # (alpha interpolated in the table)
        assert abs(w + U * math.sin(gamma)) < 1e-15 and abs(uh - U * math.cos(gamma)) < 1e-15
    U, gamma, alpha, w, uh, stalled = glide_tuple(P, TA, TF, sign, 0.0)
    assert stalled == 1.0 and uh == 0.0 and abs(w + sign * math.sqrt(2.0 / (rho * P[L.SV]))) < 1e-15


def test_ddmm_compiled_is_the_python_and_the_array_form() -> None:
    """simstack.ddmm_k's DDMM.mmm, compiled (what the kernels call), is its Python form and simstack.geo's
    array form (an independent definition) bit for bit, and back to degrees within an ulp or two."""
    from simstack.ddmm_k import ddmm_to_deg_scalar, deg_to_ddmm_scalar
    from simstack.geo import ddmm_to_deg, deg_to_ddmm

    rng = np.random.default_rng(3)
    for deg in [*rng.uniform(-180.0, 180.0, 500).tolist(), 0.0, 54.5, -7.25, 89.999999, -0.5]:
        v = deg_to_ddmm_scalar(deg)
        assert v.hex() == getattr(deg_to_ddmm_scalar, "py_func", deg_to_ddmm_scalar)(deg).hex()
        assert v.hex() == float(deg_to_ddmm(deg)).hex()
        back = ddmm_to_deg_scalar(v)
        assert back.hex() == getattr(ddmm_to_deg_scalar, "py_func", ddmm_to_deg_scalar)(v).hex()
        assert back.hex() == float(ddmm_to_deg(v)).hex()
        assert abs(back - deg) <= 4e-16 * max(abs(deg), 1.0) * 100
    assert deg_to_ddmm_scalar(54.5) == 5430.0 and deg_to_ddmm_scalar(-7.25) == -715.0
    assert ddmm_to_deg_scalar(-7012.3) == pytest.approx(-70.205, abs=1e-12)


def test_sensors_read_the_truth() -> None:
    """The altimeter reads the height above the seafloor (-1 shallower than its minimum depth); the
    pressure is rho g z; the GPS fixes the true position only once on with the antenna out for
    gps_acquire_s."""
    drv = SimDriver(comet(), _env(), StartState(depth_m=40.0))
    r = drv.sense()
    assert r["m_altitude"] == 45.0 - 40.0 and r["m_water_depth"] == 45.0
    assert r["m_pressure"] == drv.P[L.RHO_G] * 40.0 * 1e-5 and r["m_gps_status"] == GPS_STATUS_NO_FIX
    drv.z = 0.5
    assert drv.sense()["m_altitude"] == -1.0  # too shallow
    drv.z = 0.0
    drv.actuate({"c_gps_on": 1.0})
    assert drv.sense()["m_gps_status"] == GPS_STATUS_NO_FIX  # not yet acquired
    drv.actuators.gps_up_s = drv.env.gps_acquire_s
    r = drv.sense()
    assert r["m_gps_status"] == GPS_STATUS_VALID
    assert abs(r["m_gps_lat"] - 5418.9672) < 1e-3 and abs(r["m_gps_lon"] - 724.5904) < 1e-3  # 54.31612 N 7.40984 E


def test_uniform_current_plan() -> None:
    """In a UniformCurrent the plan holds its (u, v) at every point and no depth gradient; the current at
    every sub-step is that (u, v); the field counts the plan's points as its own call would."""
    drv, fs, step = _start()
    sent: dict[str, float] = {}
    for _ in range(200):
        _cycle(drv, fs, sent, step)
    PLAN = drv.PLAN
    assert (PLAN[L.PLAN_U] == 0.1).all() and (PLAN[L.PLAN_V] == -0.05).all()
    assert (PLAN[L.PLAN_UZ] == 0.0).all() and (PLAN[L.PLAN_VZ] == 0.0).all()
    assert drv.uc == 0.1 and drv.vc == -0.05
    assert drv._field.calls == drv.current_points == 2 * drv.current_plan_points * drv.current_calls > 0


def _fly_truths(drv: SimDriver, fs: Any, step: float, sent: dict[str, float], n: int) -> list[Any]:
    """The readings and the truth of ``n`` cycles, names and exact bits."""
    out = []
    for _ in range(n):
        s = _cycle(drv, fs, sent, step)
        t = drv.truth()
        out.append((list(s), _bits(s.values()), list(t), _bits(t.values())))
    return out


@pytest.mark.parametrize("cycles", [1, 300, 655, 1480])
def test_pack_round_trip(cycles: int) -> None:
    """pack hands over the driver's own arrays; a driver given them -- a copy of itself, and a copy taken
    200 cycles earlier (every state field must live in the arrays or the queue) -- flies 100 cycles on
    in Python exactly as the original (readings and truth equal at every cycle)."""
    drv, fs, step = _start()
    sent: dict[str, float] = {}
    old = None
    for n in range(cycles):
        if n == cycles - 200:
            old = copy.deepcopy(drv)
        _cycle(drv, fs, sent, step)
    a = pack(drv)
    assert a.D is drv.D and a.P is drv.P and a.PLAN is drv.PLAN
    a_then = copy.deepcopy(a)  # (a is the driver's own state: it flies on below)
    rt = copy.deepcopy(drv)
    unpack(a, rt)
    b = pack(rt)
    for name in ("D", "P", "TA", "TF", "PLAN", "Q"):
        assert _same(getattr(a, name), getattr(b, name)), name
    assert [(due, list(c.items())) for due, c in rt.actuators.queue] == \
        [(due, list(c.items())) for due, c in drv.actuators.queue]  # the keys in the order Python built them
    assert rt._field.calls == drv._field.calls
    ref = _fly_truths(drv, *copy.deepcopy((fs, step, sent)), 100)
    assert _fly_truths(rt, *copy.deepcopy((fs, step, sent)), 100) == ref
    if old is not None:
        unpack(a_then, old)
        assert _fly_truths(old, *copy.deepcopy((fs, step, sent)), 100) == ref


def test_queue_commands_by_column() -> None:
    """A queued c_ballast_pumped is the pump's command (the column c_de_oil_vol shares): unpacked it is
    c_de_oil_vol, and the driver flies on the same; an entry holds only the commands sent in it."""
    drv = SimDriver(comet(), _env(), StartState(battpos_in=1.21))
    drv.set_command_latency(7.5)
    drv.actuate({"c_fin": 0.1, "c_ballast_pumped": -200.0})
    drv.advance(4.0)
    drv.actuate({"c_gps_on": 1.0})
    a = pack(drv)
    assert a.D[L.Q_LEN] == 2 and a.Q[0, L.Q_OIL] == -200.0 and a.Q[0, L.Q_DUE] == 3.5
    rt = copy.deepcopy(drv)
    unpack(a, rt)
    assert rt.actuators.queue == [[3.5, {"c_fin": 0.1, "c_de_oil_vol": -200.0}], [7.5, {"c_gps_on": 1.0}]]
    for d in (drv, rt):
        for _ in range(20):
            d.advance(4.466)
    assert _same(pack(rt).D, pack(drv).D)


def test_supported_and_refused() -> None:
    """What the kernel cannot fly is named; anything else is packed, any current field included."""
    env = _env()
    assert supported(SimDriver(comet(), env, StartState())) is None
    sum_field = SimDriver(comet(), _env(SumField(UniformCurrent(0.1, 0.0), UniformCurrent(0.0, -0.05))))
    assert supported(sum_field) is None and pack(sum_field).P[L.FIELD_KIND] == 1.0
    assert pack(SimDriver(comet(), env)).P[L.FIELD_KIND] == 0.0
    assert supported(SimDriver(comet().with_(pitch_wn_rad_s=0.0), env)) is None
    assert supported(SimDriver(comet().with_(flight_model="dynamic"), env)) is None
    refused = {
        "noise": SimDriver(comet(), env, noise=SensorNoise(depth_m=0.1)),
        "seafloor": SimDriver(comet(), Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.3, 7.4),
                                                   water_depth_m=lambda x, y: 45.0)),
    }
    for word, drv in refused.items():
        why = supported(drv)
        assert why is not None and word in why, (word, why)
        with pytest.raises(ValueError, match="cannot fly"):
            pack(drv)
    d = SimDriver(comet(), env)
    d.set_command_latency(1.0)
    for _ in range(L.Q_CAP + 1):  # the queue grows past its first rows
        d.actuate({"c_fin": 0.1})
    assert supported(d) is None and len(d.actuators.queue) == L.Q_CAP + 1 == d.D[L.Q_LEN]
    assert isinstance(pack(SimDriver(comet(), env)), DriverArrays)


def test_compiled_unless_told() -> None:
    """Compiled with numba, unless SIMSTACK_NO_NUMBA=1 asks for the plain functions (the subprocess)."""
    for f in (glide_tuple, flight, steady_transient, node_turn_rate, plan_current, current_at, sense, substep):
        assert hasattr(f, "py_func") == numba_enabled(), f


@pytest.mark.skipif(os.environ.get("SIMSTACK_NO_NUMBA", "") not in ("", "0"), reason="already uncompiled")
def test_uncompiled_agrees() -> None:
    """The same tests with SIMSTACK_NO_NUMBA=1: the kernel's plain Python functions (the reference the
    compiled code is held to) give the same floats too."""
    env = dict(os.environ, SIMSTACK_NO_NUMBA="1")
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", __file__,
                        "-k", "not uncompiled and not round_trip"], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert " passed" in r.stdout and "failed" not in r.stdout
