"""The compiled flight-software cycle against the Python one, cycle by cycle, on a real mission.

Why: the kernel (:mod:`simstack.control.kernel.cycle_k`) must be the Python
:meth:`FlightSoftware.cycle` bit for bit wherever it does not wake the Python code. nsb3 is flown by the
Python runner; at every cycle the flight software is packed, the kernel flies the cycle on a copy with
the same readings, the Python cycle flies it, and then: if the kernel did not WAKE, Python must have
reported no event but the kernel's own (the yo's inflections, in its event buffer), and the packed Python flight software must equal the kernel's ``F`` (``==``, nan ==
nan) and the commands the kernel's ``C``. Both compiled and uncompiled (``SIMSTACK_NO_NUMBA=1``, in a
subprocess: the switch is read when the kernels are defined).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a script (the uncompiled subprocess)
    sys.path.insert(0, str(REPO))

from drivers.environment import Environment  # noqa: E402
from drivers.state import StartState  # noqa: E402
from drivers.vehicle import comet  # noqa: E402
from simstack.control.kernel import fs_layout as L  # noqa: E402
from drivers.protocol import COMMANDS, C_SIZE, READINGS  # noqa: E402
from simstack.control.kernel.events_k import kernel_events  # noqa: E402
from simstack.control.kernel.pack_fs import (AP_ATTRS, DR_ATTRS, FS_ATTRS, OWNER_ATTRS, SV_ATTRS,  # noqa: E402
                                             new_event_buffer, pack_fs, supported_fs, unpack_fs)
from simstack.control.kernel import cycle_k  # noqa: E402
from simstack.control.mission_file import load_mission  # noqa: E402
from simstack.geo import LocalFrame  # noqa: E402
from simstack.glidersim.runner import _start_flight_software, fly, make_driver  # noqa: E402
from simstack.ocean import UniformCurrent  # noqa: E402

NSB3 = REPO / "missions" / "comet" / "missions" / "nsb3.mi"
HOURS = 3.3  #: nsb3 surfaces first at 3.0 h: the servo climb, the fixes at the surface and the next dive


MISSIONS = REPO / "tests" / "data" / "missions"
OTHERS = {  # real missions (tests/data/missions) that fly what nsb3 does not, 2 h each on the default driver
    "abort_climb": MISSIONS / "NOC-MDP+MammaMia/data/comet/spiral/missions/spiral.mi",  # aborts at 1000 m: 300 cycles up
    "heading_box": MISSIONS / "dsor-isr+slocum_glider/slocum_glider_extctl_sim/example_gliders/bear/flight/missions/"
                              "inibox01.mi",  # set_heading legs
    "od5": MISSIONS / "SWFSC+glider-lab/deployment-prep/calanus-202608xx-prep/deployment-files/Glider/Missions/od5.mi",
}


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal element by element, nan equal to nan (and -0.0 to 0.0, as ``==`` has it)."""
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


def _nsb3_flight(hours: float, check: Any | None, record: bool = False, mission: Path = NSB3) -> Any:
    """Fly nsb3 (comet, 45 m of water, battery at 1.21 in) -- or ``mission`` on the default driver -- with
    the Python runner, ``check(fs, s, cycle)`` called in place of every flight-software cycle (it must call
    ``cycle(s)`` and return its commands)."""
    if mission == NSB3:
        env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
        drv = make_driver(comet(), env, StartState(battpos_in=1.21))
    else:
        drv = make_driver()
    fs = _start_flight_software(load_mission(str(mission)), (), drv)
    assert supported_fs(fs) is None
    if check is not None:
        py_cycle = fs.cycle
        fs.cycle = lambda s: check(fs, s, py_cycle)  # the runner binds fs.cycle once, when it starts
    # the Python cycle is the one compared, every cycle: the Python engine flies
    return fly(fs, driver=drv, max_mission_s=hours * 3600.0, record=record, engine="python")


def compare_cycles(hours: float, mission: Path = NSB3) -> dict[str, int]:
    """The kernel and the Python cycle side by side over ``hours`` of nsb3 (or ``mission``); the counts."""
    n = {"cycles": 0, "wakes": 0, "event_cycles": 0, "compared": 0, "flown_event_cycles": 0,
         "pid": 0, "servo": 0, "dr_underwater": 0, "gps": 0}

    def check(fs: Any, s: Any, py_cycle: Any) -> dict[str, float]:
        a = pack_fs(fs)
        F = a.F.copy()
        R = np.array([s[k] for k in READINGS])
        C = np.full(C_SIZE, -7.0)
        BS = a.BS.copy()
        n_ev = len(fs.events)
        EV = new_event_buffer()
        rc = cycle_k.fs_cycle(F, R, C, a.BK, BS, a.BD, EV)
        cmds = py_cycle(s)
        events = fs.events[n_ev:]
        post = pack_fs(fs)
        n["cycles"] += 1
        n["event_cycles"] += bool(events)
        if rc == cycle_k.WAKE:
            n["wakes"] += 1
            return cmds
        assert rc == cycle_k.OK
        flown = kernel_events(EV, F, fs)  # (F[EV_LEN] back to 0, as in the pack of the Python objects)
        assert repr(flown) == repr(events), f"cycle {n['cycles']}: the kernel's events {flown}, Python's {events}"
        n["flown_event_cycles"] += bool(events)
        bad = [i for i in range(L.F_SIZE) if not _same(F[i:i + 1], post.F[i:i + 1])]
        assert not bad, f"cycle {n['cycles']}: F differs at {bad}: kernel {F[bad]}, python {post.F[bad]}"
        assert list(C) == [cmds[k] for k in COMMANDS], f"cycle {n['cycles']}: {C} vs {cmds}"
        assert _same(BS, post.BS) and np.array_equal(a.BK, post.BK) and _same(a.BD, post.BD), \
            f"cycle {n['cycles']}: the behaviours' state differs"
        n["compared"] += 1
        n["pid"] += F[L.HDG_OWNER] != -1.0 and F[L.WANT_FIN_VALUE] != F[L.WANT_FIN_VALUE]
        n["servo"] += F[L.PITCH_OWNER] != -1.0 and F[L.PITCH_MODE] != 1.0
        n["dr_underwater"] += F[L.DR_STATE] == 1.0
        n["gps"] += F[L.GPS_FIX] == 1.0
        return cmds

    _nsb3_flight(hours, check, mission=mission)
    return n


@pytest.mark.parametrize("name", ["nsb3", "abort_climb"])
def test_a_flight_on_the_kernel_between_wakes_is_the_python_flight(name):
    """The arrays carry the flight from WAKE to WAKE (packed only after a Python cycle, as the compiled
    loop does); unpacked after every kernel cycle so the runner records it. Every recorded field of
    every cycle, the events and the summary equal those of the Python flight: unpack_fs restores all the
    Python code reads, and the kernel's state carried over hundreds of cycles is Python's."""
    carried: dict[str, Any] = {"a": None, "wakes": 0, "kernel": 0}

    def check(fs: Any, s: Any, py_cycle: Any) -> dict[str, float]:
        a = carried["a"] if carried["a"] is not None else pack_fs(fs)
        F0, BS0 = a.F.copy(), a.BS.copy()
        C = np.zeros(C_SIZE)
        if cycle_k.fs_cycle(a.F, np.array([s[k] for k in READINGS]), C, a.BK, a.BS, a.BD, a.EV) == cycle_k.OK:
            fs.events.extend(kernel_events(a.EV, a.F, fs))  # the runner observes the cycle, as Python's
            unpack_fs(a, fs)
            carried["a"] = a
            carried["kernel"] += 1
            return dict(zip(COMMANDS, C.tolist()))
        a.F[:], a.BS[:] = F0, BS0  # the caller's roll back
        unpack_fs(a, fs)
        carried["a"] = None
        carried["wakes"] += 1
        return py_cycle(s)

    hours, mission = (HOURS, NSB3) if name == "nsb3" else (2.0, OTHERS[name])
    ref = _nsb3_flight(hours, None, record=True, mission=mission)
    got = _nsb3_flight(hours, check, record=True, mission=mission)
    assert carried["kernel"] > 0.95 * len(ref.arrays["m_depth"])
    assert sorted(got.arrays) == sorted(ref.arrays)
    for k, v in ref.arrays.items():
        w = got.arrays[k]
        same = np.array_equal(v, w) if v.dtype.kind not in "fc" else _same(v, w)
        assert same, f"record field {k} differs"
    assert repr(got.events) == repr(ref.events)
    sg, sr = got.summary(), ref.summary()
    differ = [k for k in sr if repr(sg[k]) != repr(sr[k])]
    assert sorted(sg) == sorted(sr) and differ == ["wall_s", "speedup"], differ  # the wall clock's alone


def test_pack_unpack_pack_is_the_identity_on_every_cycle():
    """pack -> unpack into the same flight software -> pack gives the same arrays, and the unpacked
    flight software flies on exactly as before (the flight below is the Python one, unpacked every cycle)."""
    n = [0]

    def types(fs: Any) -> list[tuple[str, type]]:
        parts = [(fs, FS_ATTRS + OWNER_ATTRS), (fs.dr, DR_ATTRS), (fs.ap, AP_ATTRS), (fs.servo, SV_ATTRS)]
        return [(a, type(getattr(o, a))) for o, attrs in parts for _, a in attrs]

    def check(fs: Any, s: Any, py_cycle: Any) -> dict[str, float]:
        a = pack_fs(fs)
        before = types(fs)
        unpack_fs(a, fs)
        assert types(fs) == before  # every attribute keeps the type the Python code gave it
        b = pack_fs(fs)
        assert _same(a.F, b.F) and _same(a.BS, b.BS) and _same(a.BD, b.BD) and np.array_equal(a.BK, b.BK)
        n[0] += 1
        return py_cycle(s)

    _nsb3_flight(HOURS, check)
    assert n[0] > 2000


def test_supported_fs_refuses_what_the_kernel_does_not_mirror():
    """A subclass of FlightSoftware or a replaced dead reckoning may fly differently: refused, saying why;
    nsb3's flight software as the runner builds it is accepted."""
    from simstack.control.dead_reckoning import DeadReckoning
    from simstack.control.flight import FlightSoftware

    fs = _fs_for(None, None)
    assert supported_fs(fs) is None

    class MyFlight(FlightSoftware):
        pass

    assert "MyFlight" in supported_fs(MyFlight.from_mission(load_mission(str(NSB3)), initial_fix=(54.3, 7.4)))

    class MyDR(DeadReckoning):
        pass

    fs.dr = MyDR()
    assert "fs.dr is a MyDR" in supported_fs(fs)


def _fs_for(ap: Any, sv: Any) -> Any:
    """A flight software of nsb3 with the given autopilot and servo (for their F fields)."""
    from simstack.control.flight import FlightSoftware

    fs = FlightSoftware.from_mission(load_mission(str(NSB3)), initial_fix=(54.3, 7.4))
    fs.ap, fs.servo = ap or fs.ap, sv or fs.servo
    return fs


def _report(n: dict[str, int], how: str) -> None:
    print(f"\n{how}: {n['cycles']} cycles, {n['compared']} compared bit for bit, {n['wakes']} WAKEs "
          f"({100.0 * n['wakes'] / n['cycles']:.2f} %), {n['event_cycles']} with Python events "
          f"({n['flown_event_cycles']} of them flown by the kernel); compared: "
          f"{n['pid']} on the heading PID, {n['servo']} on the pitch servo, {n['dr_underwater']} dead reckoning, "
          f"{n['gps']} GPS fixes")


def _check_counts(n: dict[str, int]) -> None:
    assert n["cycles"] > 2000
    assert n["compared"] > 0.9 * n["cycles"]
    # every branch is crossed: the PID and dead reckoning nearly always, the servo in the climb to the surface
    assert min(n["pid"], n["dr_underwater"]) > 0.5 * n["cycles"] and n["servo"] > 10 and n["gps"] > 10
    # every event cycle woke but those the kernel flew, its events equal to Python's (checked above)
    assert n["wakes"] >= n["event_cycles"] - n["flown_event_cycles"]
    assert n["wakes"] < 0.03 * n["cycles"]  # and little else did


def test_the_compiled_cycle_is_the_python_cycle_on_nsb3():
    n = compare_cycles(HOURS)
    _report(n, "compiled")
    _check_counts(n)


@pytest.mark.parametrize("name", sorted(OTHERS))
def test_the_compiled_cycle_is_the_python_cycle_on_other_missions(name):
    n = compare_cycles(2.0, OTHERS[name])
    _report(n, name)
    # every WAKE is an event cycle the kernel does not fly
    assert n["compared"] > 0 and n["wakes"] == n["event_cycles"] - n["flown_event_cycles"]


def test_the_uncompiled_cycle_is_the_python_cycle_on_nsb3_and_an_abort():
    env = {**os.environ, "SIMSTACK_NO_NUMBA": "1"}
    r = subprocess.run([sys.executable, __file__], env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["numba"] is False
    _report(out["nsb3"], "uncompiled")
    _check_counts(out["nsb3"])
    n = out["abort_climb"]
    _report(n, "uncompiled abort_climb")
    assert n["servo"] > 200 and n["wakes"] == n["event_cycles"] - n["flown_event_cycles"]


if __name__ == "__main__":  # the uncompiled run (SIMSTACK_NO_NUMBA=1), for the test above
    from simstack.jit import numba_enabled

    runs = {"nsb3": compare_cycles(HOURS), "abort_climb": compare_cycles(2.0, OTHERS["abort_climb"])}
    print(json.dumps({"numba": numba_enabled(), **{k: {f: int(v) for f, v in n.items()} for k, n in runs.items()}}))
