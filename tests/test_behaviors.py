"""Behaviours flown over the driver, from real mission-file text (parsed by the mission parser)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.vehicle import comet, paper_glider
from simstack.control.flight import FlightSoftware, MissionConfigError
from simstack.control.mission_file import parse_mission_text
from simstack.control.mission_writer import heading_list_mission
from simstack.geo import PAPER_ORIGIN, deg_to_ddmm
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent


def _env(u: float = 0.0, v: float = 0.0, depth: float = 1000.0, **kw) -> Environment:
    return Environment(UniformCurrent(u, v), PAPER_ORIGIN, water_depth_m=depth, **kw)


YO = """
behavior: yo
    b_arg: start_when(enum) 2
    b_arg: num_half_cycles_to_do(nodim) -1
    b_arg: d_target_depth(m) {dive}
    b_arg: d_target_altitude(m) {alt}
    b_arg: d_use_pitch(enum) 3
    b_arg: d_pitch_value(X) -0.4538
    b_arg: d_bpump_value(X) -1000
    b_arg: d_stop_when_hover_for(sec) {hover}
    b_arg: d_stop_when_stalled_for(sec) {hover}
    b_arg: c_target_depth(m) {climb}
    b_arg: c_use_pitch(enum) 3
    b_arg: c_pitch_value(X) 0.4538
    b_arg: c_bpump_value(X) 1000
    b_arg: end_action(enum) 2
behavior: prepare_to_dive
    b_arg: start_when(enum) 0
    b_arg: wait_time(s) 600
"""


def _yo(dive=60.0, climb=5.0, alt=-1.0, hover=120.0) -> str:
    return YO.format(dive=dive, climb=climb, alt=alt, hover=hover)


def _goto_ma(xy_m, radius: float) -> str:
    lat, lon = PAPER_ORIGIN.to_latlon(np.array([p[0] for p in xy_m]), np.array([p[1] for p in xy_m]))
    rows = "\n".join(f"{deg_to_ddmm(lo):.6f} {deg_to_ddmm(la):.6f}" for la, lo in zip(lat, lon))
    return f"""behavior_name=goto_list
<start:b_arg>
    b_arg: start_when(enum) 0
    b_arg: num_legs_to_run(nodim) -2
    b_arg: initial_wpt(enum) 0
    b_arg: list_stop_when(enum) 7
    b_arg: list_when_wpt_dist(m) {radius}
    b_arg: end_action(enum) 0
    b_arg: num_waypoints(nodim) {len(xy_m)}
<end:b_arg>
<start:waypoints>
{rows}
<end:waypoints>
"""


def _end_surface(gps_wait: float = 300) -> str:
    return f"""
behavior: surface
    b_arg: start_when(enum) 3
    b_arg: end_action(enum) 0
    b_arg: gps_wait_time(s) {gps_wait}
    b_arg: c_use_pitch(enum) 3
    b_arg: c_pitch_value(X) 0.4538
"""


# ---------------------------------------------------------------- heading list

def test_heading_list_switches_at_the_listed_times_to_the_cycle():
    t_rows, hd_rows = [0.0, 1000.0, 2300.0, 3100.0], [90.0, 180.0, 45.0, 300.0]
    mi, ma = heading_list_mission(t_rows, hd_rows, 4000.0, dive_to_m=60.0, climb_to_m=5.0)
    res = fly(parse_mission_text(mi, ma, name="hdg"), vehicle=paper_glider(), environment=_env())
    a = res.arrays
    t, ch = a["t_s"], np.degrees(a["c_heading"])
    owned = a["x_behavior"] == "heading_list"
    for k, (tk, hk) in enumerate(zip(t_rows, hd_rows)):
        if k == 0:
            continue
        i = int(np.searchsorted(t, tk))  # the first cycle at or after tk
        assert t[i] >= tk > t[i - 1]
        assert ch[i] == pytest.approx(hk % 360.0, abs=1e-9)
        assert ch[i - 1] == pytest.approx(hd_rows[k - 1] % 360.0, abs=1e-9)
    switch = [e for e in res.events if e[1] == "behavior" and e[2].get("state") == "heading"]
    assert [e[2]["row"] for e in switch] == [0, 1, 2, 3]
    # the list ends at end_secs: heading idle -> the surface behaviour (start_when 3) takes the glider up
    assert res.summary()["end_reason"].startswith("surface end_action 0")
    assert not owned[t > 4000.0 + 4.0].any()


# ---------------------------------------------------------------- heading hold

@pytest.mark.parametrize("vehicle, latency_s, limit_deg", [(paper_glider, None, 2.0), (comet, 0.0, 2.0),
                                                             (comet, None, 4.0)],
                         ids=["paper_glider", "comet_at_once", "comet_latency"])
def test_heading_hold_rms_below_2_deg_in_steady_flight(vehicle, latency_s, limit_deg):
    """The fin autopilot holds the commanded heading: < 2 deg rms when its commands act at once; with
    comet's 7.5 s command latency in the loop it still settles (< 4 deg rms, no growing swing)."""
    mi = """
behavior: set_heading
    b_arg: start_when(enum) 0
    b_arg: use_heading(enum) 1
    b_arg: heading_value(X) 4.0
    b_arg: stop_when(enum) 5
""" + _yo(dive=40.0, climb=5.0)
    res = fly(parse_mission_text(mi, {}, name="hold"), vehicle=vehicle(), environment=_env(depth=200.0),
              max_mission_s=4 * 3600.0, command_latency_s=latency_s)
    a = res.arrays
    e = np.degrees((a["c_heading"] - a["m_heading"] + np.pi) % (2 * np.pi) - np.pi)
    # steady flight: under water, not inflecting, after the first 20 minutes (the first turn)
    steady = (a["x_dr_state"] == 1) & (a["x_inflecting"] == 0) & (a["t_s"] > 1200.0)
    assert steady.sum() > 1000
    assert float(np.sqrt(np.mean(e[steady] ** 2))) < limit_deg
    # no growing swing: the last hour holds as well as the second
    t = a["t_s"]
    late, early = steady & (t > 3 * 3600.0), steady & (t > 3600.0) & (t < 2 * 3600.0)
    assert np.sqrt(np.mean(e[late] ** 2)) < 1.5 * np.sqrt(np.mean(e[early] ** 2)) + 0.5


@pytest.mark.parametrize("fin_rad, sign", [(0.2, 1.0), (-0.2, -1.0)])
def test_use_heading_4_holds_the_fin_and_turns_to_its_side(fin_rad, sign):
    """use_heading 4 is C_FIN as the masterdata numbers it (comet's spiral.mi, MIT-LL's backse01.mi:
    "C_FIN(rad), >0 turns to stbd"): the fin is held at heading_value and the glider circles that way."""
    mi = f"""
behavior: set_heading
    b_arg: start_when(enum) 0
    b_arg: use_heading(bool) 4
    b_arg: heading_value(X) {fin_rad}
    b_arg: stop_when(enum) 5
""" + _yo(dive=40.0, climb=5.0)
    res = fly(parse_mission_text(mi, {}, name="fin"), vehicle=paper_glider(), environment=_env(depth=200.0),
              max_mission_s=1800.0)
    a = res.arrays
    under = (a["x_dr_state"] == 1) & (a["t_s"] > 300.0)
    np.testing.assert_allclose(a["c_fin"][under], fin_rad)
    turned = np.unwrap(a["m_heading"][under])
    assert sign * (turned[-1] - turned[0]) > math.pi / 2  # circles to starboard (heading grows) or port


# ---------------------------------------------------------------- yo

def test_yo_inflects_at_the_first_cycle_past_the_targets_and_overshoots_by_pump_travel():
    mi = """
behavior: set_heading
    b_arg: use_heading(enum) 1
    b_arg: heading_value(X) 1.0
""" + _yo(dive=60.0, climb=8.0)
    res = fly(parse_mission_text(mi, {}, name="yo"), vehicle=paper_glider(), environment=_env(),
              max_mission_s=3 * 3600.0)
    a = res.arrays
    t, z = a["t_s"], a["m_depth"]
    infl = [e for e in res.events if e[1] == "inflection"]
    assert len(infl) >= 8
    for te, _, d in infl:
        i = int(np.searchsorted(t, te))
        if d["to"] == "climb":
            assert z[i] >= 60.0 > z[i - 1]
        else:
            assert z[i] <= 8.0 < z[i - 1]
    # overshoot: the glider keeps going while the pump moves (paper: 2.5 m at [5, 100] m)
    under = a["x_dr_state"] == 1
    assert z[under].max() > 60.5
    assert z[under & (t > 600)].min() < 7.5


def test_yo_altitude_target_keeps_the_glider_off_the_seafloor():
    mi = """
behavior: set_heading
    b_arg: use_heading(enum) 1
    b_arg: heading_value(X) 1.0
""" + _yo(dive=50.0, climb=3.0, alt=4.0)
    res = fly(parse_mission_text(mi, {}, name="alt"), vehicle=comet(), environment=_env(depth=45.0),
              max_mission_s=2 * 3600.0)
    a = res.arrays
    infl = [e for e in res.events if e[1] == "inflection" and e[2]["to"] == "climb"]
    assert len(infl) >= 5
    for te, _, d in infl:
        assert 45.0 - 4.0 <= d["depth_m"] < 45.0 - 4.0 + 1.5  # decided at altitude <= 4 m
    assert a["xs_depth"].max() < 45.0  # never touched the bottom


# ---------------------------------------------------------------- abend

def test_abend_samedepth_on_the_seafloor_aborts_and_surfaces():
    mi = """
behavior: abend
    b_arg: samedepth_for(s) 300
    b_arg: samedepth_for_sample_time(s) 30
behavior: set_heading
    b_arg: use_heading(enum) 1
    b_arg: heading_value(X) 1.0
""" + _yo(dive=80.0, climb=5.0, hover=-1)
    res = fly(parse_mission_text(mi, {}, name="bottom"), vehicle=comet(), environment=_env(depth=40.0),
              max_mission_s=6 * 3600.0)
    s = res.summary()
    assert s["abort"] == "MS_ABORT_SAMEDEPTH"
    a = res.arrays
    t_abort = next(e[0] for e in res.events if e[1] == "abort")
    t_bottom = a["t_s"][np.argmax(a["xs_depth"] >= 40.0 - 1e-9)]
    assert 300.0 <= t_abort - t_bottom <= 300.0 + 2 * 30.0 + 8.0
    assert a["m_depth"][-1] <= 2.0  # it came up before the mission ended
    assert [e[1] for e in res.events][-1] == "mission_end"


def test_abend_overtime():
    mi = """
behavior: abend
    b_arg: overtime(s) 1800
behavior: set_heading
    b_arg: use_heading(enum) 1
    b_arg: heading_value(X) 1.0
""" + _yo()
    res = fly(parse_mission_text(mi, {}, name="ot"), vehicle=paper_glider(), environment=_env(),
              max_mission_s=3 * 3600.0)
    t_abort = next(e[0] for e in res.events if e[1] == "abort")
    assert 1800.0 < t_abort <= 1804.0
    assert res.summary()["abort"] == "MS_ABORT_OVERTIME"


# ---------------------------------------------------------------- surface, prepare_to_dive, states

def test_periodic_surfacing_dr_states_and_gps_wait():
    mi = """
behavior: surface
    b_arg: start_when(enum) 9
    b_arg: when_secs(sec) 3600
    b_arg: end_action(enum) 1
    b_arg: gps_wait_time(s) 300
    b_arg: keystroke_wait_time(sec) 200
behavior: set_heading
    b_arg: use_heading(enum) 1
    b_arg: heading_value(X) 1.0
""" + _yo(dive=40.0)
    res = fly(parse_mission_text(mi, {}, name="surf"), vehicle=comet(), environment=_env(gps_acquire_s=45.0),
              max_mission_s=4 * 3600.0 - 60.0)
    a = res.arrays
    st = a["x_dr_state"].astype(int)
    changes = [int(st[0])] + [int(v) for i, v in enumerate(st[1:], 1) if v != st[i - 1]]
    assert changes[:6] == [3, 4, 1, 2, 3, 4]
    starts = [e[0] for e in res.events if e[1] == "behavior" and e[2]["name"] == "surface"
              and e[2]["state"] == "active"]
    # every when_secs from the prior start, at the first cycle after (comet's cycle: 4.466 s)
    assert len(starts) == 3 and 3600.0 <= starts[0] < 3600.0 + 4.5
    assert all(3600.0 <= b - a < 3600.0 + 4.5 for a, b in zip(starts[:-1], starts[1:]))
    assert res.summary()["surfacings"] == 3
    # at the surface: first fix gps_acquire_s after the antenna is out, resume keystroke_wait_time later
    surf = [e[0] for e in res.events if e[1] == "surfacing"]
    fixes = [e[0] for e in res.events if e[1] == "gps_fix" and e[2]["valid"] and e[0] > 100]
    resumes = [e[0] for e in res.events if e[1] == "behavior" and e[2]["name"] == "surface"
               and e[2]["state"] == "waiting"]
    for ts, tf, tr in zip(surf, fixes, resumes):
        assert 45.0 <= tf - ts <= 45.0 + 60.0  # + the rise from 2 m to antenna-out (0.5 m)
        assert 200.0 <= tr - tf < 200.0 + 4.5


def test_prepare_to_dive_waits_for_the_first_fix():
    res = fly(parse_mission_text("behavior: set_heading\n b_arg: heading_value(X) 1.0\n" + _yo(), {}, name="p"),
              vehicle=comet(), environment=_env(gps_acquire_s=90.0), max_mission_s=600.0)
    t_done = next(e[0] for e in res.events if e[1] == "behavior" and e[2]["name"] == "prepare_to_dive"
                  and e[2]["state"] == "complete")
    # the GPS is switched on by the first cycle's command (comet's latency later), has its fix
    # gps_acquire_s after that, and the next cycles see it (comet's cycle: 4.466 s)
    c = comet()
    assert 90.0 <= t_done <= 90.0 + c.command_latency_s + 2 * (4.0 + c.cycle_overrun_s)


# ---------------------------------------------------------------- goto_list and current correction

def _cc_mission(cc: int, radius: float) -> tuple[str, dict[str, str]]:
    mi = f"""
sensor: u_use_current_correction(nodim) {cc}
behavior: abend
    b_arg: max_wpt_distance(m) 50000
{_end_surface()}
behavior: surface
    b_arg: start_when(enum) 9
    b_arg: when_secs(sec) 3600
    b_arg: end_action(enum) 2
    b_arg: gps_wait_time(s) 300
behavior: goto_list
    b_arg: args_from_file(enum) 10
""" + _yo(dive=80.0)
    wpts = [(3000.0 * k, 0.0) for k in range(1, 4)]
    return mi, {"goto_l10.ma": _goto_ma(wpts, radius)}


def _waypoint_true_errors(res) -> list[tuple[float, float, float]]:
    """Per waypoint reached: (time, closest true approach on the leg to it, DR error then)."""
    a = res.arrays
    out = []
    t_prev = 0.0
    for t, kind, d in res.events:
        if kind == "waypoint":
            leg = (a["t_s"] >= t_prev) & (a["t_s"] <= t)
            dist = np.hypot(a["xs_x_lmc"][leg] - d["x_lmc"], a["xs_y_lmc"][leg] - d["y_lmc"])
            i = int(np.searchsorted(a["t_s"], t))
            out.append((t, float(dist.min()), float(a["x_dr_error_m"][i])))
            t_prev = t
    return out


def test_current_correction_reaches_waypoints_after_a_surfacing():
    """0.1 m/s across the track: with current correction the true position at each waypoint reached after
    the first surfacing is within list_when_wpt_dist; without it, it is not."""
    radius = 150.0
    kw = dict(vehicle=paper_glider(), environment=_env(0.0, 0.1), max_mission_s=12 * 3600.0)
    on = fly(parse_mission_text(*_cc_mission(1, radius), name="cc1"), **kw)
    off = fly(parse_mission_text(*_cc_mission(0, radius), name="cc0"), **kw)
    t_first_fix = next(e[0] for e in on.events if e[1] == "gps_fix" and e[2]["valid"] and e[0] > 1000)
    on_wp = [w for w in _waypoint_true_errors(on) if w[0] > t_first_fix]
    off_wp = _waypoint_true_errors(off)
    assert len(on_wp) == 3 and len(off_wp) == 3
    print("cc on (t, closest true approach, DR error):", on_wp, "\ncc off:", off_wp)
    # the leg ends when DR is inside the circle: the truth is there too, but for the small DR error
    assert max(d for _, d, _ in on_wp) < 1.05 * radius
    assert max(e for _, _, e in on_wp) < 0.1 * radius  # DR with the current estimate tracks the truth
    # the control: without correction every waypoint is missed, by the cross-current drift
    assert min(d for _, d, _ in off_wp) > 1.25 * radius
    est = on.summary()
    assert est["m_water_vy"] == pytest.approx(0.1, abs=0.02)
    assert on.summary()["end_reason"].startswith("surface end_action 0")


def test_goto_list_legs_and_waypoint_events():
    mi = _end_surface() + "behavior: goto_list\n    b_arg: args_from_file(enum) 10\n" + _yo(dive=40.0)
    wpts = [(1500.0, 0.0), (1500.0, 1500.0), (0.0, 1500.0)]
    res = fly(parse_mission_text(mi, {"goto_l10.ma": _goto_ma(wpts, 50.0)}, name="legs"),
              vehicle=paper_glider(), environment=_env(), max_mission_s=10 * 3600.0)
    wp = [e[2] for e in res.events if e[1] == "waypoint"]
    assert [w["index"] for w in wp] == [0, 1, 2]
    for w, (x, y) in zip(wp, wpts):
        assert (w["x_lmc"], w["y_lmc"]) == pytest.approx((x, y), abs=0.5)
        assert w["dist_m"] < 50.0
    assert res.summary()["surfacings"] == 1
    a = res.arrays
    assert set(np.unique(a["x_wpt_index"])) >= {0.0, 1.0, 2.0}


# ---------------------------------------------------------------- what cannot be flown is reported

def test_unflyable_argument_is_reported_with_file_and_line():
    mi = "behavior: set_heading\n    b_arg: start_when(enum) 16\n" + _yo()
    m = parse_mission_text(mi, {}, name="bad")
    with pytest.raises(MissionConfigError, match=r"bad\.mi:2: behavior set_heading: start_when 16"):
        FlightSoftware.from_mission(m, initial_fix=(36.0, -70.0))


def test_unknown_sensor_setting_is_reported():
    m = parse_mission_text("sensor: u_no_such_thing(nodim) 1\n" + _yo(), {}, name="bad")
    with pytest.raises(MissionConfigError, match=r"bad\.mi:1: sensor 'u_no_such_thing'"):
        FlightSoftware.from_mission(m, initial_fix=(36.0, -70.0))


def test_measured_sensors_cannot_be_set_by_a_mission():
    m = parse_mission_text("sensor: m_depth(m) 1\n" + _yo(), {}, name="bad")
    with pytest.raises(MissionConfigError, match=r"bad\.mi:1: sensor m_depth is measured"):
        FlightSoftware.from_mission(m, initial_fix=(36.0, -70.0))


def test_a_mission_without_prepare_to_dive_still_dead_reckons():
    mi = """
behavior: set_heading
    b_arg: use_heading(enum) 1
    b_arg: heading_value(X) 1.5708
behavior: yo
    b_arg: start_when(enum) 0
    b_arg: d_target_depth(m) 40
    b_arg: c_target_depth(m) 5
"""
    res = fly(parse_mission_text(mi, {}, name="noprep"), vehicle=paper_glider(), environment=_env(),
              max_mission_s=1800.0)
    a = res.arrays
    assert (a["x_dr_state"] == 1).sum() > 300
    assert a["m_x_lmc"][-1] > 300.0  # east, as set_heading asks
    assert abs(a["m_y_lmc"][-1]) < 0.05 * a["m_x_lmc"][-1]
    # (this yo's default d_use_pitch 1 reads -0.4538 as inches: a 9 deg glide, where the angle of attack makes
    # the zero-AoA dead reckoning much too fast -- the physics, not a bug)
    assert a["xs_x_lmc"][-1] > 200.0


def test_x_inflecting_marks_each_inflection_until_the_pump_arrives():
    res = fly(parse_mission_text(_yo(dive=40.0), {}, name="yoonly"), vehicle=paper_glider(), environment=_env(),
              max_mission_s=2 * 3600.0)
    a = res.arrays
    onsets = np.flatnonzero(np.diff(a["x_inflecting"]) == 1) + 1
    n_infl = sum(1 for e in res.events if e[1] == "inflection")
    assert len(onsets) == n_infl >= 6
    for k in onsets:  # each lasts until the pump has reached its new target
        end = k + int(np.argmax(a["x_inflecting"][k:] == 0))
        assert end > k + 3
        assert abs(a["m_de_oil_vol"][end] - a["c_de_oil_vol"][end]) < 15.0
