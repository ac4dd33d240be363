"""The compiled driver's glide, current, sensing, battery and pack against the Python driver, bit for bit.

Why these states: they are those of a real flight -- nsb3 on comet in 45 m of water from
``StartState(battpos_in=1.21)`` (as the speed benchmark flies it), here in a UniformCurrent(0.1, -0.05)
so the current plan is not trivially zero -- recorded at every call the Python driver makes
(``_flight``, ``_steady_transient``, ``_node_turn_rate``, ``glide_tuple``, ``sense``,
``_plan_current``, ``_current_at``) over 4 h (dives, climbs, inflections, stalls, a surfacing with
GPS fixes), plus snapshots of that flight taken to the surface, the seafloor and through the stall's
pitches. The kernel must give the same floats (``==``; nan equals nan) compiled and, in a
subprocess, with ``SIMSTACK_NO_NUMBA=1`` (the very same functions uncompiled).
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import drivers.glide_model as glide_model
from drivers.environment import Environment
from drivers.kernel import layout as L
from drivers.kernel.current_k import current_at, plan_current
from drivers.kernel.glide_k import buoyancy, flight, glide_tuple, node_turn_rate, static_pitch, steady_transient
from drivers.kernel.pack import DriverArrays, _state, pack, supported, unpack
from drivers.kernel.sense_k import sense
from drivers.sensing import SENSED, SensorNoise
from drivers.simdrvr import SimDriver
from drivers.state import StartState
from drivers.vehicle import comet
from drivers.protocol import R_SIZE, READINGS
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.jit import numba_enabled
from simstack.glidersim.runner import _latency_and_overrun, _start_flight_software
from simstack.ocean import SumField, UniformCurrent

ROOT = Path(__file__).resolve().parents[1]
NSB3 = ROOT / "missions" / "comet" / "missions" / "nsb3.mi"
HOURS = 4.0
SNAP_EVERY = 60  #: cycles between the snapshots the variants start from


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


def _plan(drv: SimDriver) -> np.ndarray:
    return np.array([drv._plan_x, drv._plan_y, drv._plan_z, drv._plan_u, drv._plan_v, drv._plan_uz, drv._plan_vz])


class _Recorder:
    """Wraps the Python driver's methods on the instance (and glide_tuple in its module): every call's
    state before, arguments, result and state after."""

    def __init__(self, drv: SimDriver) -> None:
        self.drv = drv
        self.calls: dict[str, list[tuple[Any, ...]]] = {k: [] for k in (
            "flight", "transient", "turn", "glide", "sense", "plan", "current")}
        for name in ("_flight", "_steady_transient", "_node_turn_rate", "sense", "_plan_current", "_current_at"):
            setattr(drv, name, getattr(self, name.lstrip("_"))(getattr(drv, name)))

    def flight(self, f: Any) -> Any:
        def w(pitch: float, z_buoyancy: float | None = None, pumped_cc: float | None = None) -> None:
            d = self.drv
            zb = d.z if z_buoyancy is None else z_buoyancy
            vp = d.pump.position if pumped_cc is None else pumped_cc
            before = _state(d)
            f(pitch, z_buoyancy, pumped_cc)
            self.calls["flight"].append((before, pitch, zb, vp, _state(d)))
        return w

    def steady_transient(self, f: Any) -> Any:
        def w(*args: float) -> tuple[float, ...]:
            before = _state(self.drv)
            r = f(*args)
            self.calls["transient"].append((before, args, r))
            return r
        return w

    def node_turn_rate(self, f: Any) -> Any:
        def w(*args: Any) -> float:
            r = f(*args)
            self.calls["turn"].append((args, r))
            return r
        return w

    def sense(self, f: Any) -> Any:
        def w() -> dict[str, float]:
            before = _state(self.drv)
            r = f()
            self.calls["sense"].append((before, [r[k] for k in SENSED], _state(self.drv)))
            return r
        return w

    def plan_current(self, f: Any) -> Any:
        def w() -> None:
            before = _state(self.drv)
            f()
            self.calls["plan"].append((before, _state(self.drv), _plan(self.drv)))
        return w

    def current_at(self, f: Any) -> Any:
        def w(*args: float) -> None:
            before, plan0 = _state(self.drv), _plan(self.drv)
            f(*args)
            self.calls["current"].append((before, plan0, args, _state(self.drv), _plan(self.drv)))
        return w


@pytest.fixture(scope="module")
def record() -> dict[str, Any]:
    """4 h of nsb3 with every driver call recorded, the snapshots, the kernel's constant arrays."""
    drv, fs, step = _start()
    arrays = pack(drv)
    rec = _Recorder(drv)
    orig = glide_model.glide_tuple

    def glide(tab: Any, b: float, pitch: float, *rest: float) -> tuple[Any, ...]:
        r = orig(tab, b, pitch, *rest)
        rec.calls["glide"].append((b, pitch, r))
        return r

    glide_model.glide_tuple = glide
    snaps = []
    sent: dict[str, float] = {}
    try:
        for n in range(int(HOURS * 3600.0 / step)):
            if n % SNAP_EVERY == 0:
                snaps.append(copy.deepcopy(drv))
            _cycle(drv, fs, sent, step)
    finally:
        glide_model.glide_tuple = orig
    for s in snaps:
        for name in ("_flight", "_steady_transient", "_node_turn_rate", "sense", "_plan_current", "_current_at"):
            s.__dict__.pop(name, None)  # the copies fly unrecorded
    return {"calls": rec.calls, "snaps": snaps, "P": arrays.P, "TA": arrays.TA, "TF": arrays.TF}


def _bits(xs: Any) -> list[str]:
    """Each float's exact bits as text (``float.hex``): -0.0 differs from 0.0, nan equals nan."""
    return [float(x).hex() for x in (xs.ravel().tolist() if isinstance(xs, np.ndarray) else xs)]


def _same(a: Any, b: Any) -> bool:
    """The same floats bit for bit (the sign of a zero included; nan equals nan)."""
    return _bits(a) == _bits(b)


def _diff(a: Any, b: Any) -> list[int]:
    """The indices whose floats differ (bit for bit)."""
    return [i for i, (x, y) in enumerate(zip(_bits(a), _bits(b))) if x != y]


def test_flight_covers_the_cases(record: dict[str, Any]) -> None:
    """The recorded flight crosses what the kernel must get right: stalls, the surface, GPS fixes,
    transients (motors moving, the pitch swinging), steep and broadside glides."""
    calls = record["calls"]
    after = np.array([c[4] for c in calls["flight"]])
    assert after[:, L.STALLED].sum() > 100 and after[:, L.AT_SURFACE].sum() > 50
    assert after[:, L.PITCH_SETTLING].sum() > 500 and (after[:, L.PUMP_MOVING] + after[:, L.BATT_MOVING]).sum() > 500
    assert len(calls["transient"]) > 1000 and len(calls["plan"]) > 100
    assert sum(1 for _, r, _ in calls["sense"] if r[SENSED.index("m_gps_status")] == 0.0) > 10
    assert {bool(r[5]) for _, _, r in calls["glide"]} == {True, False}


def test_glide_tuple(record: dict[str, Any]) -> None:
    """Every glide_tuple of the flight (sign-of-B nodes of the transients included), and a sweep
    through the stall's pitches (-pmin .. 0 .. pmin, both signs of zero) at both signs of B."""
    P, TA, TF = record["P"], record["TA"], record["TF"]
    calls = list(record["calls"]["glide"])
    tab = record["snaps"][0].table
    pm = tab.min_pitch_rad
    sweep = [k * pm for k in (-1.5, -1.0, -0.999, -0.5, -1e-9, 0.5, 0.999, 1.0, 1.001, 3.0)] + [0.0, -0.0, 1.4, -1.4]
    for b in (1.0, -1.0, 0.0, 2.5e-3, -0.37):
        for p in sweep:
            calls.append((b, p, glide_model.glide_tuple(tab, b, p, P[L.RHO], P[L.S], P[L.SV])))
    bad = [(b, p) for b, p, r in calls if not _same(glide_tuple(P, TA, TF, b, p), r)]
    assert not bad, f"{len(bad)} of {len(calls)} differ, e.g. {bad[:3]}"


def test_node_turn_rate(record: dict[str, Any]) -> None:
    P = record["P"]
    calls = record["calls"]["turn"]
    assert len(calls) > 1000
    bad = [a for a, r in calls if not _same([node_turn_rate(P, a[0], a[1], a[2], float(a[3]), a[4])], [r])]
    assert not bad, f"{len(bad)} of {len(calls)} differ, e.g. {bad[:3]}"


def test_flight_along_the_track(record: dict[str, Any]) -> None:
    """_flight at every call of the flight: the whole D after it (glide, buoyancy, SS, flags)."""
    P, TA, TF = record["P"], record["TA"], record["TF"]
    bad = []
    for before, pitch, zb, vp, after in record["calls"]["flight"]:
        D = before.copy()
        flight(D, P, TA, TF, pitch, zb, vp)
        if not _same(D, after):
            bad.append(_diff(D, after))
    assert not bad, f"{len(bad)} differ, fields {bad[:3]}"


def _variants(snap: SimDriver) -> list[tuple[float, float, float]]:
    """(z, pitch, pump cc) of a snapshot: its own, at the surface and the seafloor, through the stall."""
    pm = snap.table.min_pitch_rad
    pump = snap.pump
    out = []
    for z in (snap.z, 0.0, snap.water_depth_m):
        for p in (snap.pitch, -1.2 * pm, -pm, -0.3 * pm, 0.0, -0.0, 0.3 * pm, pm, 1.2 * pm, 0.45):
            for v in (pump.position, pump.cfg.minimum, pump.cfg.maximum):
                out.append((z, p, v))
    return out


def test_flight_surface_bottom_stall(record: dict[str, Any]) -> None:
    """_flight from the snapshots moved to the surface and the seafloor, at stalled and steep pitches,
    the pump at either end: resting, floating, stalled broadside both ways."""
    P, TA, TF = record["P"], record["TA"], record["TF"]
    bad, flags = [], np.zeros(L.D_SIZE)
    lagged = 0
    for j, snap in enumerate(record["snaps"]):
        drv = copy.deepcopy(snap)
        for z, p, v in _variants(drv):
            drv.z = z
            # every other snapshot with a lag kept after a dynamic glide's snap (the steady glide plus it)
            drv._lag_u, drv._lag_w = (3e-4, -2e-4) if j % 2 else (0.0, 0.0)
            before = _state(drv)
            drv._flight(p, z, v)
            after = _state(drv)
            lagged += j % 2 == 1 and after[L.AT_SURFACE] == after[L.ON_BOTTOM] == 0.0
            D = before.copy()
            flight(D, P, TA, TF, p, z, v)
            flags += after
            if not _same(D, after):
                bad.append(_diff(D, after))
    assert flags[L.ON_BOTTOM] > 100 and flags[L.AT_SURFACE] > 100 and flags[L.STALLED] > 100 and lagged > 100
    assert not bad, f"{len(bad)} differ, fields {bad[:3]}"


def test_steady_transient_along_the_track(record: dict[str, Any]) -> None:
    P, TA, TF = record["P"], record["TA"], record["TF"]
    calls = record["calls"]["transient"]
    bad = [args for before, args, r in calls if not _same(steady_transient(before.copy(), P, TA, TF, *args), r)]
    assert not bad, f"{len(bad)} of {len(calls)} differ, e.g. {bad[:3]}"


def test_steady_transient_through_the_stall(record: dict[str, Any]) -> None:
    """_steady_transient from snapshots with the pitch crossing the stall's kinks and B changing a lot
    within the sub-step (the exact sqrt|B| moments) or little (Simpson's weights)."""
    P, TA, TF = record["P"], record["TA"], record["TF"]
    n, bad = 0, []
    for snap in record["snaps"]:
        drv = copy.deepcopy(snap)
        pm = drv.table.min_pitch_rad
        pos = drv.pump.position
        for p0, p1 in ((-1.2 * pm, -0.8 * pm), (-0.2 * pm, 0.3 * pm), (0.9 * pm, 1.5 * pm), (drv.pitch, -drv.pitch)):
            for pump0, h in ((pos, 1.0), (pos - 40.0, 0.5), (pos + 2.0, 2.0)):
                drv._flight(0.5 * (p0 + p1), drv.z, 0.5 * (pump0 + pos))
                if drv.net_buoyancy_n == 0.0 or drv.at_surface or drv.on_bottom:
                    continue
                args = (h, pump0, p0, p1, drv.fin.position - 0.05, drv.fin.position - 0.02)
                before = _state(drv)
                n += 1
                if not _same(steady_transient(before, P, TA, TF, *args), drv._steady_transient(*args)):
                    bad.append(args)
    assert n > 300 and not bad, f"{len(bad)} of {n} differ, e.g. {bad[:3]}"


def test_static_pitch_and_buoyancy(record: dict[str, Any]) -> None:
    P = record["P"]
    for snap in record["snaps"]:
        D = _state(snap)
        assert static_pitch(D, P) == snap._static_pitch()
        for z, v in ((snap.z, snap.pump.position), (0.0, -233.0), (45.0, 260.0)):
            assert buoyancy(P, z, v) == snap._buoyancy(z, v)


def test_sense(record: dict[str, Any]) -> None:
    """Every reading of the flight (GPS fixes, the altimeter in and out of range, the battery from its
    first, clock-starting call on) and D after it (the fix, the battery's state)."""
    P = record["P"]
    assert READINGS == SENSED
    bad = []
    for before, readings, after in record["calls"]["sense"]:
        D, R = before.copy(), np.zeros(R_SIZE)
        sense(D, P, R)
        if not (_same(R, readings) and _same(D, after)):
            bad.append((_diff(R, np.array(readings)), _diff(D, after)))
    assert not bad, f"{len(bad)} differ: (readings, D fields) {bad[:3]}"


def test_plan_current_uniform(record: dict[str, Any]) -> None:
    """Each re-plan of the flight: the plan, its span and the call counters (UniformCurrent(0.1, -0.05))."""
    P = record["P"]
    calls = record["calls"]["plan"]
    n = int(P[L.PLAN_POINTS])
    for before, after, plan in calls:
        D, PLAN = before.copy(), np.zeros((L.PLAN_ROWS, n))
        assert plan_current(D, P, PLAN) == L.OK
        assert _same(D, after) and _same(PLAN, plan)
    assert plan[L.PLAN_U].tolist() == [0.1] * n and plan[L.PLAN_V].tolist() == [-0.05] * n


def test_plan_current_at_the_surface_and_seafloor(record: dict[str, Any]) -> None:
    """Re-plans from the snapshots moved within a plan's reach of the surface and the seafloor, at
    every heading rate of the fin: the predicted depths clamp there as Python's do."""
    P = record["P"]
    n, clamped = int(P[L.PLAN_POINTS]), 0
    for snap in record["snaps"]:
        drv = copy.deepcopy(snap)
        for z, w, fin in ((1.0, -0.2, 0.3), (44.0, 0.2, -0.3), (0.0, 0.15, 0.0), (45.0, -0.1, 0.1)):
            drv.z, drv.w, drv.fin.position = z, w, fin
            D, PLAN = _state(drv), np.zeros((L.PLAN_ROWS, n))
            drv._plan_current()
            assert plan_current(D, P, PLAN) == L.OK
            assert _same(D, _state(drv)) and _same(PLAN, _plan(drv))
            clamped += int(np.sum((PLAN[L.PLAN_Z] == 0.0) | (PLAN[L.PLAN_Z] == 45.0)))
    assert clamped > 1000


def test_current_at(record: dict[str, Any]) -> None:
    """Each sub-step's current of the flight (re-plans included); with the field marked non-uniform
    the kernel hands back (WAKE, the re-plan asked of Python with the track Python's plan holds)
    exactly the calls where Python re-planned, and flies the rest the same."""
    P = record["P"]
    P1 = P.copy()
    P1[L.FIELD_KIND] = 1.0
    calls = record["calls"]["current"]
    wakes = replans = 0
    for before, plan0, args, after, plan1 in calls:
        D, PLAN = before.copy(), plan0.copy()
        assert current_at(D, P, PLAN, *args) == L.OK
        assert _same(D, after) and _same(PLAN, plan1)
        D, PLAN = before.copy(), np.zeros((L.PLAN_ALL_ROWS, plan0.shape[1]))
        PLAN[:L.PLAN_ROWS] = plan0
        woke = current_at(D, P1, PLAN, *args) == L.WAKE
        replanned = after[L.CURRENT_CALLS] != before[L.CURRENT_CALLS]
        assert woke == replanned
        # a re-plan is asked of Python: the predicted track Python's own plan holds
        assert (PLAN[L.PLAN_REQ, 0] == L.REQ_ASKED) == woke
        if woke:
            assert _same(PLAN[L.PLAN_RX], plan1[L.PLAN_X]) and _same(PLAN[L.PLAN_RZ], plan1[L.PLAN_Z])
        wakes += woke
        replans += replanned
        if not woke:
            assert _same(D, after)
    assert len(calls) > 5000 and wakes == replans > 100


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
    """pack -> unpack -> pack gives the same arrays; a driver unpacked from the pack -- into a copy of
    itself, and into a copy taken 200 cycles earlier (every field must be restored) -- flies 100 cycles
    on in Python exactly as the original (readings and truth equal at every cycle)."""
    drv, fs, step = _start()
    sent: dict[str, float] = {}
    old = None
    for n in range(cycles):
        if n == cycles - 200:
            old = copy.deepcopy(drv)
        _cycle(drv, fs, sent, step)
    a = pack(drv)
    rt = copy.deepcopy(drv)
    unpack(a, rt)
    b = pack(rt)
    for name in ("D", "P", "TA", "TF", "PLAN", "Q"):
        assert _same(getattr(a, name), getattr(b, name)), name
    assert [(due, list(c.items())) for due, c in rt.actuators.queue] == \
        [(due, list(c.items())) for due, c in drv.actuators.queue]  # the keys in the order Python built them
    assert rt._field.calls == drv._field.calls
    c = pack(drv, into=pack(SimDriver(comet(), _env(), StartState(battpos_in=1.0))))  # another state's arrays
    for name in ("D", "P", "TA", "TF", "PLAN", "Q"):
        assert _same(getattr(a, name), getattr(c, name)), name
    ref = _fly_truths(drv, *copy.deepcopy((fs, step, sent)), 100)
    assert _fly_truths(rt, *copy.deepcopy((fs, step, sent)), 100) == ref
    if old is not None:
        unpack(copy.deepcopy(a), old)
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
    refused = {
        "dynamic": SimDriver(comet().with_(flight_model="dynamic"), env),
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
    for _ in range(L.Q_CAP + 1):
        d.actuate({"c_fin": 0.1})
    assert "latency queue" in (supported(d) or "")
    assert isinstance(pack(SimDriver(comet(), env)), DriverArrays)


def test_compiled_unless_told() -> None:
    """Compiled with numba, unless SIMSTACK_NO_NUMBA=1 asks for the plain functions (the subprocess)."""
    for f in (glide_tuple, flight, steady_transient, node_turn_rate, plan_current, current_at, sense):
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
