"""The yo's inflections flown by the compiled cycle, cycle by cycle against the Python flight software.

Why: an inflection is an event (``BehaviorInterface.inflection``), and ~270 of the ~300 cycles a day
that nsb3 handed back to Python were inflections. The kernel now flies them: the new leg's state in
``BS``, ``x_inflecting`` / ``t_inflection`` / ``m_tot_num_inflections`` in ``F``, the requests of the
cycle, and the event as a row of the event buffer ``EV``, which
:func:`simstack.control.kernel.events_k.kernel_events` turns into the tuple Python appends. Each
mission is flown by the Python runner; at every cycle the flight software is packed, ``fs_cycle``
flies the cycle on the copy, the Python cycle flies it, and: a cycle whose only events are the yo's
inflections (no behaviour changing state) must not wake; wherever the kernel did not wake, its arrays
must be the pack of the Python objects after Python's cycle (bit for bit), its commands Python's and
its events exactly Python's tuples (repr: the same floats to the last bit, the same types, keys in
the same order); every wake must be a cycle in which Python reports something the kernel does not fly.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel import cycle_k
from simstack.control.kernel import fs_layout as L
from simstack.control.kernel.events_k import kernel_events
from drivers.protocol import COMMANDS, C_SIZE, READINGS
from simstack.control.kernel.pack_fs import new_event_buffer, pack_fs, supported_fs, unpack_fs
from simstack.control.mission_file import load_mission, parse_mission_text
from simstack.control.vocabulary import sensor_vocabulary
from simstack.geo import LocalFrame
from simstack.glidersim.runner import _start_flight_software, fly, make_driver
from simstack.ocean import UniformCurrent

REPO = Path(__file__).resolve().parents[1]
NSB3 = "missions/comet/missions/nsb3.mi"

LEG = ("    b_arg: {p}target_depth(m) {z}\n    b_arg: {p}target_altitude(m) -1\n    b_arg: {p}use_bpump(enum) 2\n"
       "    b_arg: {p}bpump_value(X) {cc}\n    b_arg: {p}use_pitch(enum) 3\n    b_arg: {p}pitch_value(X) {rad}\n"
       "    b_arg: {p}stop_when_hover_for(sec) 180\n    b_arg: {p}stop_when_stalled_for(sec) 240\n")
PTD = "behavior: prepare_to_dive\n    b_arg: start_when(enum) 0\n    b_arg: wait_time(s) 60\n"
SURFACE = ("behavior: surface\n    b_arg: start_when(enum) 1\n    b_arg: end_action(enum) 0\n"
           "    b_arg: gps_wait_time(s) 60\n")


def _yo(half_cycles: int, end_action: int) -> str:
    return (f"behavior: yo\n    b_arg: start_when(enum) 4\n    b_arg: num_half_cycles_to_do(nodim) {half_cycles}\n"
            f"    b_arg: end_action(enum) {end_action}\n" + LEG.format(p="d_", z=30, cc=-1000, rad=-0.4363)
            + LEG.format(p="c_", z=5, cc=1000, rad=0.4363))


MISSIONS = {  # name: (.mi text or a mission file of the repository, hours)
    "nsb3": (NSB3, 24.0),
    "spiral_simstack": ("missions/comet/spiral/missions/spiral_simstack.mi", 3.0),
    "od5 (dive_to)": ("tests/data/missions/SWFSC+glider-lab/deployment-prep/calanus-202608xx-prep/deployment-files/"
                      "Glider/Missions/od5.mi", 3.0),
    # the yo restarting its count (end_action 2: no wake at the 4th inflection) and ending (end_action 0: a
    # wake, the yo completes and the surface behaviour takes over)
    "yo 4 half cycles, start over": (SURFACE + PTD + _yo(4, 2), 2.0),
    "yo 3 half cycles, then surface": (SURFACE + PTD + _yo(3, 0), 2.0),
    "climb_to+dive_to": (SURFACE + "behavior: climb_to\n    b_arg: start_when(enum) 9\n    b_arg: when_secs(sec) 400\n"
                         + LEG.format(p="", z=3, cc=1000, rad=0.4363) + "behavior: dive_to\n    b_arg: start_when(enum) 2\n"
                         + LEG.format(p="", z=40, cc=-1000, rad=-0.4363) + PTD, 2.0),
}


def _flyable(events: list, state_changed: bool) -> bool:
    """The cycle's only report is the yo's inflections into a next leg (what the kernel flies)."""
    return bool(events) and not state_changed and all(
        e[1] == "inflection" and e[2]["behavior"] == "yo" and e[2]["to"] != "end" for e in events)


def compare(mission: str, hours: float) -> dict[str, int]:
    """Fly ``mission`` (comet, 45 m of water, battery at 1.21 in) with the Python runner, every cycle also
    flown by ``fs_cycle`` on a packed copy; the counts."""
    n = {"cycles": 0, "wakes": 0, "flyable": 0, "inflections_flown": 0, "full_buffer_wakes": 0, "quiet_wakes": 0}
    if mission.endswith(".mi"):
        m = load_mission(str(REPO / mission))
    else:
        m = parse_mission_text(mission, {}, name="k", known_sensors=sensor_vocabulary())
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    drv = make_driver(comet(), env, StartState(battpos_in=1.21))
    fs = _start_flight_software(m, (), drv)
    assert supported_fs(fs) is None
    py_cycle = fs.cycle

    def check(s: Any) -> dict[str, float]:
        a = pack_fs(fs)
        F, BS = a.F.copy(), a.BS.copy()
        R = np.array([s[k] for k in READINGS])
        C = np.full(C_SIZE, -7.0)
        rc = cycle_k.fs_cycle(F, R, C, a.BK, BS, a.BD, a.EV)
        full = a.F.copy()  # the same cycle with a full event buffer (one row, in use)
        full[L.EV_LEN] = 1.0
        rc_full = cycle_k.fs_cycle(full, R, np.zeros(C_SIZE), a.BK, a.BS.copy(), a.BD, np.zeros((1, L.EV_COLS)))
        n_ev = len(fs.events)
        cmds = py_cycle(s)
        events = fs.events[n_ev:]
        post = pack_fs(fs)
        state_changed = not np.array_equal(a.BS[:, B.STATE], post.BS[:, B.STATE]) or fs.status != 0
        n["cycles"] += 1
        flyable = _flyable(events, state_changed)
        n["flyable"] += flyable
        if flyable:
            assert rc == cycle_k.OK, f"cycle {n['cycles']}: the kernel woke on {events}"
            assert rc_full == cycle_k.WAKE, f"cycle {n['cycles']}: an inflection into a full event buffer flown"
            n["full_buffer_wakes"] += 1
        else:
            assert rc_full == rc  # a full buffer changes nothing else
        if rc == cycle_k.WAKE:
            n["wakes"] += 1
            n["quiet_wakes"] += not events and not state_changed
            return cmds
        flown = kernel_events(a.EV, F, fs)  # F[EV_LEN] back to 0, as in the pack of the Python objects
        assert repr(flown) == repr(events), f"cycle {n['cycles']}: kernel {flown}, Python {events}"
        assert not state_changed
        n["inflections_flown"] += len(flown)
        bad = np.nonzero(np.ascontiguousarray(F).view(np.int64) != post.F.view(np.int64))[0]
        assert bad.size == 0, f"cycle {n['cycles']}: F differs at {bad.tolist()}: {F[bad]} vs {post.F[bad]}"
        assert np.array_equal(BS.view(np.int64), post.BS.view(np.int64)), f"cycle {n['cycles']}: BS differs"
        assert np.array_equal(a.BK, post.BK) and np.array_equal(a.BD, post.BD, equal_nan=True)
        assert C.tolist() == [cmds[k] for k in COMMANDS], f"cycle {n['cycles']}: {C} vs {cmds}"
        return cmds

    fs.cycle = check  # the runner binds fs.cycle once, when it starts
    fly(fs, driver=drv, max_mission_s=hours * 3600.0, record=False, engine="python")
    return n


@pytest.mark.parametrize("name", list(MISSIONS))
def test_the_kernel_flies_the_yo_inflections_as_python(name: str) -> None:
    n = compare(*MISSIONS[name])
    print(f"\n{name}: {n['cycles']} cycles, {n['wakes']} wakes, "
          f"{n['inflections_flown']} inflections flown by the kernel in {n['flyable']} cycles, "
          f"{n['quiet_wakes']} wakes without a report")
    assert n["quiet_wakes"] <= 1  # the first cycle (it sets the clock) reports nothing, and wakes
    assert n["inflections_flown"] >= n["flyable"] and n["full_buffer_wakes"] == n["flyable"]
    if "yo" in name or name in ("nsb3", "spiral_simstack"):
        assert n["flyable"] > 0
    if name == "nsb3":  # 273 inflections a day; 297-312 wakes before
        assert n["inflections_flown"] > 250 and n["wakes"] < 40


def test_a_flight_carried_by_the_kernel_with_its_events_drained_is_the_python_flight() -> None:
    """6 h of nsb3 with the arrays carried from wake to wake as the compiled loop carries them, the
    kernel's events drained into fs.events after each of its cycles (the runner then observes that
    cycle, as it does every cycle with events): every record field of every cycle, every event and
    the summary equal the Python flight's."""
    carried: dict[str, Any] = {"a": None, "wakes": 0, "kernel": 0, "events": 0}
    env = Environment(UniformCurrent(0.03, -0.02), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)

    def flight(kernel: bool) -> Any:
        drv = make_driver(comet(), env, StartState(battpos_in=1.21))
        fs = _start_flight_software(load_mission(str(REPO / NSB3)), (), drv)
        py_cycle = fs.cycle

        def check(s: Any) -> dict[str, float]:
            a = carried["a"] if carried["a"] is not None else pack_fs(fs)
            F0, BS0 = a.F.copy(), a.BS.copy()
            C = np.zeros(C_SIZE)
            if cycle_k.fs_cycle(a.F, np.array([s[k] for k in READINGS]), C, a.BK, a.BS, a.BD, a.EV) == cycle_k.OK:
                ev = kernel_events(a.EV, a.F, fs)
                carried["events"] += len(ev)
                fs.events.extend(ev)
                unpack_fs(a, fs)
                carried["a"] = a
                carried["kernel"] += 1
                return dict(zip(COMMANDS, C.tolist()))
            a.F[:], a.BS[:] = F0, BS0  # the caller's roll back
            unpack_fs(a, fs)
            carried["a"] = None
            carried["wakes"] += 1
            return py_cycle(s)

        if kernel:
            fs.cycle = check
        return fly(fs, driver=drv, max_mission_s=6 * 3600.0, record=True, engine="python")

    ref, got = flight(False), flight(True)
    print(f"\nnsb3 6 h carried: {carried['kernel']} kernel cycles, {carried['wakes']} wakes, "
          f"{carried['events']} events drained")
    assert carried["events"] > 50 and carried["wakes"] < 15
    for k, v in ref.arrays.items():
        w = got.arrays[k]
        same = np.array_equal(v, w, equal_nan=v.dtype.kind in "fc")
        assert same, f"record field {k} differs"
    assert repr(got.events) == repr(ref.events)
    sg, sr = got.summary(), ref.summary()
    assert [k for k in sr if repr(sg[k]) != repr(sr[k])] == ["wall_s", "speedup"]


def test_unpack_refuses_events_not_drained() -> None:
    """Events left in the buffer would be lost by an unpack: a clear error instead."""
    fs = _start_flight_software(load_mission(str(REPO / NSB3)), (), make_driver(comet()))
    a = pack_fs(fs)
    a.F[L.EV_LEN] = 1.0
    with pytest.raises(RuntimeError, match="not drained"):
        unpack_fs(a, fs)
    assert kernel_events(new_event_buffer(), pack_fs(fs).F, fs) == []
