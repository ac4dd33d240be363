"""The compiled behaviours against the Python ones, cycle by cycle, on real missions.

Why this test: :func:`simstack.control.kernel.behaviors_k.behaviors_step` must do in every cycle where
nothing is reported exactly what FlightSoftware._behaviors_step does -- the same requests, the same
per-behaviour numbers, bit for bit -- and must WAKE wherever Python reports an event or changes a
behaviour's state. The Python runner flies the mission; before each Python behaviours step the flight
software's fields and its behaviours are packed and the kernel runs on the copy; after the Python step
both are compared.
"""

from __future__ import annotations

import copy

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.flight import FlightSoftware
from simstack.control.kernel import behaviors_layout as B
from simstack.control.behaviors import SetHeading
from simstack.control.kernel.behavior_start_k import utc_fields
from simstack.control.kernel.behaviors_k import OK, WAKE, behaviors_step
from simstack.control.kernel.pack_behaviors import (kind_of, owner_code, owner_from_code, pack_behaviors,
                                                    supported_behaviors, unpack_behaviors)
from simstack.control.kernel.events_k import kernel_events
from simstack.control.kernel.pack_fs import pack_fs, unpack_fs
from simstack.control.mission_file import load_mission, parse_mission_text
from simstack.control.mission_writer import heading_list_mission
from simstack.control.vocabulary import sensor_vocabulary
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent

ROOT = Path(__file__).resolve().parents[1]

def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.int64)


class _Compare:
    """Wraps FlightSoftware._behaviors_step: the kernel on packed copies, then the Python step, then ==."""

    def __init__(self) -> None:
        self.cycles = self.wakes = self.event_cycles = self.quiet_wakes = self.flown_events = 0
        self.kinds_stepped: set[int] = set()

    def step(self, fs: FlightSoftware, python_step: Any) -> None:
        a = pack_fs(fs)  # fs.F and fs.BS themselves: the kernel flies copies (a stray write of the kernel shows)
        F, BK, BS, BD = a.F.copy(), a.BK, a.BS.copy(), a.BD
        active = {int(BK[j]) for j in range(len(BK)) if BS[j, B.STATE] == B.ACTIVE}
        rc = behaviors_step(F, BK, BS, BD, a.EV)
        n_ev = len(fs.events)
        python_step(fs)
        new_events = fs.events[n_ev:]
        a2 = pack_fs(fs)
        F2, BK2, BS2, BD2 = a2.F, a2.BK, a2.BS, a2.BD
        self.cycles += 1
        changed = bool(new_events) or fs.status != 0 or fs._abort_phase != 0 \
            or not np.array_equal(BS[:, B.STATE], BS2[:, B.STATE])
        self.event_cycles += changed
        if rc == WAKE:
            self.wakes += 1
            self.quiet_wakes += not changed
            return
        assert rc == OK
        self.kinds_stepped |= active
        flown = kernel_events(a.EV, F, fs)  # the yo's inflections: the very tuples Python appended
        assert repr(flown) == repr(new_events), f"cycle {fs.cycle_index}: kernel {flown}, Python {new_events}"
        self.flown_events += len(flown)
        changed = fs.status != 0 or fs._abort_phase != 0 or not np.array_equal(BS[:, B.STATE], BS2[:, B.STATE])
        assert not changed, f"cycle {fs.cycle_index}: the kernel flew a cycle with {new_events}"
        bad = np.nonzero(_bits(F) != _bits(F2))[0]
        assert bad.size == 0, f"cycle {fs.cycle_index}: F fields {bad.tolist()} differ: {F[bad]} vs {F2[bad]}"
        assert np.array_equal(BK, BK2)
        badr, badc = np.nonzero(_bits(BS) != _bits(BS2))
        assert badr.size == 0, f"cycle {fs.cycle_index}: BS [{badr.tolist()}, {badc.tolist()}] differ: " \
                               f"{BS[badr, badc]} vs {BS2[badr, badc]}"
        assert np.array_equal(_bits(BD), _bits(BD2))


def _fly(mission: Any, hours: float) -> Any:
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    m = load_mission(str(ROOT / mission)) if isinstance(mission, str) else mission
    return fly(m, vehicle=comet(), environment=env, start=StartState(battpos_in=1.21), max_mission_s=hours * 3600.0,
               record=False, engine="python")  # the Python cycle is the one compared, every cycle


def _fly_compared(monkeypatch: pytest.MonkeyPatch, mission: Any, hours: float) -> _Compare:
    """Fly ``mission`` (a path under the repository, or a parsed Mission) ``hours`` with the Python
    runner, every behaviours step compared with the kernel's."""
    cmp = _Compare()
    python_step = FlightSoftware._behaviors_step
    monkeypatch.setattr(FlightSoftware, "_behaviors_step", lambda fs: cmp.step(fs, python_step))
    _fly(mission, hours)
    return cmp


def test_nsb3_behaviours_match_python_cycle_by_cycle(monkeypatch: pytest.MonkeyPatch) -> None:
    """24 h of nsb3: the 3- and 12-hourly surfacings, the waypoint list, ~270 inflections; every quiet cycle equal."""
    cmp = _fly_compared(monkeypatch, "missions/comet/missions/nsb3.mi", 24.0)
    print(f"nsb3: {cmp.cycles} cycles, {cmp.wakes} wakes ({100.0 * cmp.wakes / cmp.cycles:.2f} %), "
          f"{cmp.event_cycles} with events or state changes, {cmp.quiet_wakes} wakes without, "
          f"{cmp.flown_events} inflections flown by the kernel")
    assert cmp.cycles > 19000
    assert cmp.flown_events > 200  # the yo's inflections (~270 a day) no longer wake Python
    assert {B.KIND_ABEND, B.KIND_SURFACE, B.KIND_GOTO_LIST, B.KIND_YO, B.KIND_PREPARE_TO_DIVE} <= cmp.kinds_stepped
    assert cmp.quiet_wakes == 0  # every wake is a cycle in which Python reports or a behaviour changes state
    assert cmp.wakes < 0.05 * cmp.cycles


def _kernel_flight_is_python_flight(monkeypatch: pytest.MonkeyPatch, mission: Any, hours: float) -> tuple[int, int]:
    """Fly ``mission`` twice: in Python, then with the kernel's behaviours step unpacked into the objects
    wherever it did not wake. The flights must be the same: every event with its depths and positions
    (repr: nan == nan, every float to the last bit) and the summary. Returns (kernel steps, Python steps)."""
    ref = _fly(mission, hours)
    python_step = FlightSoftware._behaviors_step
    flown = [0, 0]

    def kernel_step(fs: FlightSoftware) -> None:
        arrays = pack_fs(fs)
        F0, BS0 = arrays.F.copy(), arrays.BS.copy()
        if behaviors_step(arrays.F, arrays.BK, arrays.BS, arrays.BD, arrays.EV) == OK:
            fs.events.extend(kernel_events(arrays.EV, arrays.F, fs))
            unpack_fs(arrays, fs)  # F and, through unpack_behaviors, the behaviours
            flown[0] += 1
        else:
            fs.F[:] = F0  # (the caller's roll back: the kernel may have half written fs.F and fs.BS)
            fs.BS[:] = BS0
            python_step(fs)
            flown[1] += 1

    monkeypatch.setattr(FlightSoftware, "_behaviors_step", kernel_step)
    got = _fly(mission, hours)
    monkeypatch.undo()
    assert repr(got.events) == repr(ref.events)
    clock = ("wall_s", "speedup")
    assert {k: v for k, v in got.summary().items() if k not in clock} == \
        {k: v for k, v in ref.summary().items() if k not in clock}
    return flown[0], flown[1]


def test_nsb3_flown_by_the_compiled_behaviours_is_the_python_flight(monkeypatch: pytest.MonkeyPatch) -> None:
    """6 h of nsb3 with the kernel's behaviours between the wakes: the very same flight as Python's."""
    k, p = _kernel_flight_is_python_flight(monkeypatch, "missions/comet/missions/nsb3.mi", 6.0)
    print(f"nsb3 6 h: {k} behaviours steps by the kernel, {p} by Python")
    assert k > 50 * p


PTD = "behavior: prepare_to_dive\n    b_arg: start_when(enum) 0\n    b_arg: wait_time(s) 60\n"
LEG = ("    b_arg: {p}target_depth(m) {z}\n    b_arg: {p}target_altitude(m) -1\n    b_arg: {p}use_bpump(enum) 2\n"
       "    b_arg: {p}bpump_value(X) {cc}\n    b_arg: {p}use_pitch(enum) 3\n    b_arg: {p}pitch_value(X) {rad}\n"
       "    b_arg: {p}stop_when_hover_for(sec) 180\n    b_arg: {p}stop_when_stalled_for(sec) 240\n")
YO = ("behavior: yo\n    b_arg: start_when(enum) 4\n    b_arg: num_half_cycles_to_do(nodim) -1\n"
      "    b_arg: end_action(enum) 2\n" + LEG.format(p="d_", z=30, cc=-1000, rad=-0.4363)
      + LEG.format(p="c_", z=5, cc=1000, rad=0.4363))
MISSIONS = {  # name: (.mi text, hours, the kinds that must have been stepped by the kernel)
    "goto_wpt": ("behavior: goto_wpt\n    b_arg: start_when(enum) 0\n    b_arg: stop_when(enum) 7\n"
                 "    b_arg: when_wpt_dist(m) 25\n    b_arg: wpt_units(enum) 0\n    b_arg: wpt_x(X) 300\n"
                 "    b_arg: wpt_y(X) 400\n    b_arg: end_action(enum) 0\n" + PTD + YO,
                 4.0, {B.KIND_GOTO_WPT, B.KIND_YO, B.KIND_PREPARE_TO_DIVE}),
    "nop_cmds+set_heading": ("behavior: nop_cmds\n    b_arg: start_when(enum) 0\n    b_arg: nop_heading(bool) 1\n"
                             "    b_arg: nop_pitch(bool) 1\n    b_arg: nop_bpump(bool) 0\n    b_arg: secs_to_run(s) 600\n"
                             "behavior: set_heading\n    b_arg: start_when(enum) 0\n    b_arg: use_heading(bool) 1\n"
                             "    b_arg: heading_value(X) 1.5708\n" + PTD + YO, 2.0, {B.KIND_NOP_CMDS, B.KIND_SET_HEADING}),
    "drift_at_depth": ("behavior: drift_at_depth\n    b_arg: start_when(enum) 0\n    b_arg: target_depth(m) 15\n"
                       "    b_arg: target_deadband(m) 2\n    b_arg: stop_when_hover_for(sec) 600\n"
                       "    b_arg: end_action(enum) 0\n", 3.0, {B.KIND_DRIFT_AT_DEPTH}),
    "surface at minute 30 (start_when 13)": ("behavior: surface\n    b_arg: start_when(enum) 13\n"
                                              "    b_arg: when_utc_min(min) 30\n    b_arg: end_action(enum) 1\n"
                                              "    b_arg: gps_wait_time(s) 60\n    b_arg: keystroke_wait_time(s) 60\n"
                                              + PTD + YO, 3.0, {B.KIND_SURFACE, B.KIND_YO}),
    "climb_to+dive_to": ("behavior: surface\n    b_arg: start_when(enum) 1\n    b_arg: end_action(enum) 0\n"
                         "    b_arg: gps_wait_time(s) 60\nbehavior: climb_to\n    b_arg: start_when(enum) 9\n"
                         "    b_arg: when_secs(sec) 400\n" + LEG.format(p="", z=3, cc=1000, rad=0.4363)
                         + "behavior: dive_to\n    b_arg: start_when(enum) 2\n"
                         + LEG.format(p="", z=40, cc=-1000, rad=-0.4363) + PTD, 2.0,
                         {B.KIND_CLIMB_TO, B.KIND_DIVE_TO, B.KIND_SURFACE}),
}
FILES = {  # name: (mission file, hours, kinds stepped)
    "spiral_simstack": ("missions/comet/spiral/missions/spiral_simstack.mi", 3.0, {B.KIND_SET_HEADING, B.KIND_YO}),
    "od5": ("tests/data/missions/SWFSC+glider-lab/deployment-prep/calanus-202608xx-prep/deployment-files/Glider/"
            "Missions/od5.mi", 3.0, {B.KIND_ABEND, B.KIND_NOP_CMDS, B.KIND_DIVE_TO}),
}


def _check(name: str, cmp: _Compare, kinds: set[int]) -> None:
    print(f"{name}: {cmp.cycles} cycles, {cmp.wakes} wakes, {cmp.event_cycles} with events, "
          f"kinds stepped {sorted(cmp.kinds_stepped)}")
    assert cmp.cycles > 50 and cmp.quiet_wakes == 0 and kinds <= cmp.kinds_stepped


@pytest.mark.parametrize("name", sorted(MISSIONS))
def test_other_behaviours_match_python(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    """goto_wpt, set_heading, nop_cmds, drift_at_depth, dive_to, climb_to in small missions (45 m of water)."""
    mi, hours, kinds = MISSIONS[name]
    _check(name, _fly_compared(monkeypatch, parse_mission_text(mi, {}, name="k", known_sensors=sensor_vocabulary()),
                               hours), kinds)


@pytest.mark.parametrize("name", sorted(FILES))
def test_mission_files_match_python(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    """The repository's spiral (set_heading on the fin) and a public mission with dive_to / nop_cmds."""
    path, hours, kinds = FILES[name]
    _check(name, _fly_compared(monkeypatch, path, hours), kinds)


def test_heading_list_matches_python(monkeypatch: pytest.MonkeyPatch) -> None:
    """simstack's heading_list (the mission writer's timed headings, then a surfacing)."""
    mi, ma = heading_list_mission([0.0, 1000.0, 2300.0, 3100.0], [90.0, 180.0, 45.0, 300.0], 4000.0,
                                  dive_to_m=30.0, climb_to_m=5.0)
    _check("heading_list", _fly_compared(monkeypatch, parse_mission_text(mi, ma, name="hdg"), 2.0),
           {B.KIND_HEADING_LIST, B.KIND_SURFACE})


def test_utc_fields_are_gmtimes() -> None:
    """start_when 13's UTC fields (the kernel's civil calendar) are time.gmtime's, on whole minutes of
    1970-2100 and a second or less off them (every field crossed)."""
    rng = np.random.default_rng(14)
    for _ in range(20000):
        t_abs = float(rng.integers(0, 68_000_000)) * 60.0 + float(rng.choice([0.0, -0.5, 0.25, 59.9]))
        tm = time.gmtime(t_abs)
        assert utc_fields(t_abs) == (tm.tm_min, tm.tm_hour, tm.tm_mday, tm.tm_mon), t_abs


def test_start_conditions_by_the_clock_and_the_waypoint() -> None:
    """start_when 12 (since the last comms), 9 (since the prior start), 6 (since the end), 7 (within
    when_wpt_dist), 8 (a waypoint hit), 13 (fires on the first matching check only), as the masterdata
    says; stop_when 6 times from the activation."""
    t_abs = 1_700_000_000.0
    tm = time.gmtime(t_abs)
    codes = (12, 9, 6, 7, 8, 13)
    behs = [SetHeading({"start_when": float(c), "when_secs": 50.0, "when_wpt_dist": 30.0,
                        **({"when_utc_hour": float(tm.tm_hour)} if c == 13 else {})}, index=k)
            for k, c in enumerate(codes)]
    fs = FlightSoftware(behs, initial_fix=(54.3, 7.4))
    fs.m_present_time, fs.t, fs.t_last_comms, fs.m_dist_to_wpt, fs.x_hit_a_waypoint = t_abs, 100.0, 60.0, 40.0, False
    for b in behs:
        b.t_prior_start, b.t_ended, b.t_started = 40.0, 49.0, 60.0
    assert [b.ready(fs) for b in behs] == [False, True, True, False, False, True]
    assert behs[-1].ready(fs) is False  # matched already: 13 fires once per match
    fs.t_last_comms, fs.m_dist_to_wpt, fs.x_hit_a_waypoint = 50.0, 29.9, True
    behs[1].t_prior_start, behs[2].t_ended = 50.1, 50.1
    fs.m_present_time = t_abs + 3600.0  # the hour no longer matches
    assert [b.ready(fs) for b in behs] == [True, False, False, True, True, False]
    fs.m_present_time = t_abs
    assert behs[-1].ready(fs) is True  # a new match fires again
    assert behs[0].stop_condition(fs, 6) is False  # 40 s since its activation
    fs.t = 110.0
    assert behs[0].stop_condition(fs, 6) is True


def _missions() -> dict[str, tuple[Any, float]]:
    """Every mission above, parsed, with its hours."""
    voc = sensor_vocabulary()
    out: dict[str, tuple[Any, float]] = {n: (parse_mission_text(mi, {}, name="k", known_sensors=voc), h)
                                         for n, (mi, h, _) in MISSIONS.items()}
    out.update({n: (path, h) for n, (path, h, _) in FILES.items()})
    mi, ma = heading_list_mission([0.0, 1000.0, 2300.0, 3100.0], [90.0, 180.0, 45.0, 300.0], 4000.0,
                                  dive_to_m=30.0, climb_to_m=5.0)
    out["heading_list"] = (parse_mission_text(mi, ma, name="hdg"), 2.0)
    return out


@pytest.mark.parametrize("name", sorted([*MISSIONS, *FILES, "heading_list"]))
def test_missions_flown_by_the_compiled_behaviours_are_the_python_flights(monkeypatch: pytest.MonkeyPatch,
                                                                         name: str) -> None:
    """Each mission above flown with the kernel's behaviours between the wakes (unpack_behaviors of
    every kind in the loop): the very same flight as Python's."""
    mission, hours = _missions()[name]
    k, p = _kernel_flight_is_python_flight(monkeypatch, mission, hours)
    print(f"{name}: {k} behaviours steps by the kernel, {p} by Python")
    assert k > 0


def test_behaviours_are_views_of_the_flight_softwares_rows() -> None:
    """The behaviours' numbers are their rows of fs.BS (for every kind nsb3 and spiral fly): a write to
    either side shows on the other; a deep copy views its own copy; owner codes map back."""
    for mission in ("missions/comet/missions/nsb3.mi", "missions/comet/spiral/missions/spiral_simstack.mi"):
        fs = FlightSoftware.from_mission(load_mission(str(ROOT / mission)), initial_fix=(54.3, 7.4))
        for b in fs.cycle_list:  # activate each as the flight software would, so every leg field exists
            b.activate(fs)
        BK, BS, BD = pack_behaviors(fs)
        assert BS is fs.BS and B.KIND_UNKNOWN not in BK.tolist()
        BS[:, B.T_ENDED] = 12.5
        assert all(b.t_ended == 12.5 for b in fs.cycle_list)
        for j, b in enumerate(fs.cycle_list):
            b.activations = 7 + j
        assert BS[:, B.ACTIVATIONS].tolist() == [7.0 + j for j in range(len(BK))]
        fs2 = copy.deepcopy(fs)
        fs2.BS[:, B.T_ENDED] = 1.0
        assert all(b.t_ended == 1.0 for b in fs2.cycle_list) and all(b.t_ended == 12.5 for b in fs.cycle_list)
        unpack_behaviors(BK, BS, BD, fs)  # nothing to copy back: the arrays are fs's own
        with pytest.raises(ValueError):
            unpack_behaviors(fs2.BK, fs2.BS, BD, fs)
        assert supported_behaviors(fs) is None
        assert [kind_of(b) for b in fs.cycle_list] == BK.tolist()
        for b in [None, *fs.cycle_list]:
            assert owner_from_code(fs.cycle_list, owner_code(fs.cycle_list, b)) is b
