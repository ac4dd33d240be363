"""Every compiled behaviour's step against the Python one, over random states (all their branches).

Why: the mission flights of tests/test_kernel_behaviors.py cross the branches those missions reach;
here each behaviour class is put in random states (its own counters and timers, the readings, the
dead reckoning, the previous owners) and one behaviours step is made by the kernel and by Python.
Where the kernel did not WAKE, Python must have reported nothing and changed no state, and every
field of F and BS must be equal bit for bit; a WAKE must be a cycle Python reports on.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from simstack.control.flight import FlightSoftware
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.behaviors_k import OK, behaviors_step
from simstack.control.kernel.events_k import kernel_events
from simstack.control.kernel.pack_fs import pack_fs
from simstack.control.mission_file import parse_mission_text
from simstack.control.vocabulary import sensor_vocabulary

_LEG = ("    b_arg: {p}target_depth(m) {z}\n    b_arg: {p}target_altitude(m) {alt}\n    b_arg: {p}use_bpump(enum) {ub}\n"
        "    b_arg: {p}bpump_value(X) {cc}\n    b_arg: {p}use_pitch(enum) {up}\n    b_arg: {p}pitch_value(X) 0.4363\n"
        "    b_arg: {p}stop_when_hover_for(sec) {hov}\n    b_arg: {p}stop_when_stalled_for(sec) -1\n")


def _leg(rng: np.random.Generator, p: str, z: float) -> str:
    return _LEG.format(p=p, z=z, alt=rng.choice([-1, 4]), ub=rng.choice([0, 2]), cc=rng.choice([-1000, 300]),
                       up=rng.choice([1, 3]), hov=rng.choice([-1, 120]))


def _mission(kind: str, rng: np.random.Generator) -> str | tuple[str, dict[str, str]]:
    """A one-behaviour mission of ``kind`` with random arguments (and its .ma files, for the lists)."""
    c = rng.choice
    if kind == "abend":
        return "behavior: abend\n" + "".join(f"    b_arg: {a}({unit}) {c(v)}\n" for a, unit, v in (
            ("overtime", "s", [-1, 300]), ("overdepth", "m", [-1, 20]), ("samedepth_for", "s", [-1, 100]),
            ("max_wpt_distance", "m", [-1, 50]), ("stalled_for", "s", [-1, 100]), ("undervolts", "volts", [-1, 10]),
            ("remaining_charge_min", "%", [-1, 10]), ("overdepth_sample_time", "s", [0, 10]),
            ("undervolts_sample_time", "s", [-5, 60])))
    if kind == "surface":
        return (f"behavior: surface\n    b_arg: start_when(enum) 12\n    b_arg: end_action(enum) {c([0, 1, 2, 3, 4, 5])}\n"
                f"    b_arg: c_use_bpump(enum) {c([0, 2])}\n    b_arg: end_wpt_dist(m) 30\n"
                f"    b_arg: keystroke_wait_time(s) {c([0, 100])}\n    b_arg: gps_wait_time(s) 100\n")
    if kind == "goto_list":
        return (f"behavior: goto_list\n    b_arg: list_stop_when(enum) {c([7, 8])}\n    b_arg: list_when_wpt_dist(m) 20\n"
                "    b_arg: initial_wpt(enum) 0\n    b_arg: num_waypoints(nodim) 3\n    b_arg: args_from_file(enum) 10\n",
                {"goto_l10.ma": "behavior_name=goto_list\n<start:b_arg>\n    b_arg: num_waypoints(nodim) 3\n<end:b_arg>\n"
                                "<start:waypoints>\n724.02 5418.01\n724.05 5417.98\n723.97 5418.03\n<end:waypoints>\n"})
    if kind == "yo":
        return (f"behavior: yo\n    b_arg: num_half_cycles_to_do(nodim) {c([-1, 2])}\n    b_arg: end_action(enum) {c([0, 2])}\n"
                + _leg(rng, "d_", 30) + _leg(rng, "c_", 5))
    if kind in ("dive_to", "climb_to"):
        return f"behavior: {kind}\n" + _leg(rng, "", 30 if kind == "dive_to" else 5)
    if kind == "goto_wpt":
        return (f"behavior: goto_wpt\n    b_arg: stop_when(enum) {c([5, 7, 8])}\n    b_arg: when_wpt_dist(m) 20\n"
                "    b_arg: wpt_x(X) 40\n    b_arg: wpt_y(X) -30\n")
    if kind == "set_heading":
        return (f"behavior: set_heading\n    b_arg: use_heading(bool) {c([1, 4])}\n    b_arg: heading_value(X) 7.0\n"
                f"    b_arg: stop_when(enum) {c([0, 1, 2, 5, 6, 7, 8, 12])}\n    b_arg: when_secs(s) 100\n"
                "    b_arg: when_wpt_dist(m) 30\n")
    if kind == "heading_list":
        return ("behavior: heading_list\n    b_arg: args_from_file(enum) 10\n",
                {"headin10.ma": f"behavior_name=heading_list\n<start:b_arg>\n    b_arg: time_base(enum) {c([0, 1])}\n"
                                f"    b_arg: end_secs(s) {c([-1, 300])}\n    b_arg: num_headings(nodim) 3\n<end:b_arg>\n"
                                "<start:headings>\n0 90\n100 180\n200 270\n<end:headings>\n"})
    if kind == "drift_at_depth":
        return (f"behavior: drift_at_depth\n    b_arg: target_depth(m) 15\n    b_arg: target_deadband(m) 3\n"
                f"    b_arg: stop_when_hover_for(sec) {c([-1, 100])}\n    b_arg: use_pitch(enum) {c([1, 3, 5])}\n")
    if kind == "nop_cmds":
        return "behavior: nop_cmds\n" + "".join(f"    b_arg: {a}(bool) {c([0, 1])}\n" for a in
                                                 ("nop_heading", "nop_pitch", "nop_bpump")) + \
            f"    b_arg: secs_to_run(s) {c([-1, 200])}\n"
    assert kind == "prepare_to_dive"
    return "behavior: prepare_to_dive\n    b_arg: wait_time(s) 200\n"


def _randomise(b: Any, fs: FlightSoftware, rng: np.random.Generator) -> None:
    """Random readings, dead reckoning, owners and per-behaviour timers around the clock ``fs.t``."""
    u = rng.uniform
    t = fs.t = float(u(0.0, 400.0))
    fs.dt = float(rng.choice([0.0, 4.0]))
    fs.cycle_index = int(rng.choice([0, 5]))
    fs.m_depth, fs.m_altitude = float(u(0.0, 35.0)), float(rng.choice([-1.0, 2.0, 10.0]))
    fs.m_battery, fs.m_lithium_battery_relative_charge = float(u(5.0, 15.0)), float(u(0.0, 20.0))
    fs.gps_fix = bool(rng.integers(0, 2))
    fs.m_dist_to_wpt = float(rng.choice([-1.0, 10.0, 40.0, 100.0]))
    fs.t_last_comms = float(u(0.0, t))
    dr = fs.dr
    dr.x, dr.y = float(u(-80.0, 80.0)), float(u(-80.0, 80.0))
    dr.state, dr.speed = int(rng.choice([1, 4])), float(rng.choice([0.0, 0.3]))
    dr.avg_speed, dr.water_vx, dr.water_vy = float(rng.choice([0.0, 0.3])), float(u(-0.4, 0.4)), float(u(-0.4, 0.4))
    fs.use_cc = bool(rng.integers(0, 2))
    for attr in ("prev_hdg_owner", "prev_pitch_owner", "prev_bpump_owner"):
        setattr(fs, attr, b if rng.integers(0, 2) else None)
    b.t_started = float(u(0.0, t))
    timers = [a for a in vars(b) if a.startswith(("t_next", "t_ref", "t_moving", "t_surface", "t_fix", "t_in", "t_leg"))]
    for a in timers:
        setattr(b, a, float(rng.choice([-1.0, u(0.0, t), t])))
    for a in ("z_ref", "z_prev"):
        if hasattr(b, a):
            setattr(b, a, float(u(0.0, 35.0)))
    for a, vals in (("phase", [0, 1]), ("half_done", [0, 1, 2]), ("dir", [1, -1]), ("k", [-1, 0, 1, 2]),
                    ("i", [0, 1, 2]), ("neutral", [0.0, 50.0])):
        if hasattr(b, a):
            setattr(b, a, type(getattr(b, a))(rng.choice(vals)))
    if hasattr(b, "leg_from"):
        b.leg_from = (float(u(-80.0, 80.0)), float(u(-80.0, 80.0)))


KINDS = ["abend", "surface", "goto_list", "yo", "dive_to", "climb_to", "goto_wpt", "set_heading", "heading_list",
         "drift_at_depth", "nop_cmds", "prepare_to_dive"]


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.int64)


@pytest.mark.parametrize("kind", KINDS)
def test_random_states_step_like_python(kind: str) -> None:
    rng = np.random.default_rng(KINDS.index(kind))
    voc = sensor_vocabulary()
    flown = wakes = quiet = inflections = 0
    for _ in range(400):
        mi = _mission(kind, rng)
        mi, ma = mi if isinstance(mi, tuple) else (mi, {})
        fs = FlightSoftware.from_mission(parse_mission_text(mi, ma, name="r", known_sensors=voc),
                                         initial_fix=(54.3, 7.4))
        (b,) = fs.cycle_list
        b.activate(fs)
        fs.events.clear()
        _randomise(b, fs, rng)
        a = pack_fs(fs)
        F, BS = a.F.copy(), a.BS.copy()  # (a.F, a.BS are fs.F, fs.BS: the kernel flies copies)
        rc = behaviors_step(F, a.BK, BS, a.BD, a.EV)
        state = b.state
        fs._behaviors_step()
        changed = bool(fs.events) or b.state != state or fs.status != 0 or fs._abort_phase != 0
        if rc != OK:
            wakes += 1
            quiet += not changed
            continue
        flown += 1
        ev = kernel_events(a.EV, F, fs)  # the yo's inflections are the kernel's own (F[EV_LEN] back to 0)
        assert repr(ev) == repr(fs.events), f"{kind}: kernel events {ev}, Python's {fs.events}"
        inflections += len(ev)
        changed = b.state != state or fs.status != 0 or fs._abort_phase != 0
        assert not changed, f"{kind}: the kernel flew a step Python reported on: {fs.events}"
        a2 = pack_fs(fs)
        bad = np.nonzero(_bits(F) != _bits(a2.F))[0]
        assert bad.size == 0, f"{kind}: F {bad.tolist()}: {F[bad]} vs {a2.F[bad]}"
        bad = np.nonzero(_bits(BS) != _bits(a2.BS))[1]
        assert bad.size == 0, f"{kind}: BS columns {bad.tolist()}: {BS[0, bad]} vs {a2.BS[0, bad]}"
    print(f"{kind}: {flown} steps flown by the kernel ({inflections} inflections), {wakes} woken "
          f"({quiet} of them with nothing reported)")
    assert flown >= 40 and wakes >= 10 and quiet == 0
    assert kind != "yo" or inflections > 50  # the inflections the kernel flies, each equal to Python's
