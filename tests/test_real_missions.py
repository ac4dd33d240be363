"""Real pilots' missions and the glider's whole vocabulary (issue 11).

Each behaviour's stop/end rule is checked against what the rule itself says
(hand-derived: a when_secs surfacing starts in the first cycle at or after
when_secs; drift_at_depth holds its depth +-2 m; goto_wpt ends within
when_wpt_dist of its point), and nsb3 copied as a glider or SFMC delivers it
(CRLF, upper-case 8.3 names, MAFILES/) flies bit-identically to the original.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from simstack.cli import main as cli_main
from simstack.control.flight import FlightSoftware, MissionConfigError
from simstack.control.mission_file import MissionFileError, load_mission, parse_mission_text
from simstack.control.vocabulary import sensor_vocabulary
from simstack.glidersim.runner import fly

ROOT = Path(__file__).resolve().parents[1]
COMET = ROOT / "missions" / "comet"
DATA = ROOT / "tests" / "data" / "missions"
VOC = sensor_vocabulary()

PTD = """behavior: prepare_to_dive
    b_arg: start_when(enum) 0
    b_arg: wait_time(s) 60
"""


def _yo(start_when: int = 2) -> str:
    return f"""behavior: yo
    b_arg: start_when(enum) {start_when}
    b_arg: num_half_cycles_to_do(nodim) -1
    b_arg: d_target_depth(m) 30
    b_arg: c_target_depth(m) 5
    b_arg: d_use_pitch(enum) 3
    b_arg: d_pitch_value(X) -0.4363
    b_arg: c_use_pitch(enum) 3
    b_arg: c_pitch_value(X) 0.4363
    b_arg: end_action(enum) 2
"""


def _parse(mi: str, name: str = "t") -> object:
    return parse_mission_text(mi, {}, name=name, known_sensors=VOC)


# ------------------------------------------------------------------ vocabulary

def test_vocabulary_holds_every_public_sensor_and_ignores_case():
    import csv

    from simstack.control import vocabulary

    with open(Path(vocabulary.__file__).parent / "data" / "sensors_seen.csv", newline="") as f:
        public = {row["sensor"].lower() for row in csv.DictReader(f)}
    assert len(public) == 3403  # 3615 names in the real sensor lists, 3403 once case is ignored
    missing = [n for n in public if n not in VOC]
    assert not missing, missing[:10]
    m = _parse("sensor: F_MAX_WORKING_DEPTH(m) 100\nsensor: c_science_on(bool) 1\n" + PTD + _yo())
    assert set(m.sensors) == {"f_max_working_depth", "c_science_on"}


def test_unknown_sensor_is_file_line_with_did_you_mean():
    with pytest.raises(MissionFileError, match=r"^t\.mi:2: .*unknown sensor 'u_use_curent_correction'.*"
                                               r"did you mean 'u_use_current_correction'"):
        _parse("# x\nsensor: u_use_curent_correction(nodim) 1\n" + _yo())


def test_wrong_unit_is_file_line():
    with pytest.raises(MissionFileError, match=r"^t\.mi:1: sensor f_max_working_depth: expected unit \(m\)"):
        _parse("sensor: f_max_working_depth(sec) 100\n" + _yo())


def test_unknown_behaviour_and_b_arg_are_file_line():
    with pytest.raises(MissionFileError, match=r"^t\.mi:1: expected a known behavior .*found unknown behavior 'yoyo'"):
        _parse("behavior: yoyo\n")
    with pytest.raises(MissionFileError, match=r"^t\.mi:3: behavior yo: .*unknown b_arg 'd_target_dpth'"):
        _parse("behavior: yo\n    b_arg: start_when(enum) 2\n    b_arg: d_target_dpth(m) 3\n")


def test_not_modelled_sensors_are_kept_and_listed_once():
    m = _parse("sensor: c_science_on(bool) 1\nsensor: C_SCIENCE_ON(bool) 0\nsensor: u_cycle_time(sec) 4\n"
               + PTD + _yo())
    fs = FlightSoftware.from_mission(m, initial_fix=(36.0, -70.0))
    assert fs.kept_settings == {"c_science_on": 0.0}
    r = fly(m, max_mission_s=120.0, record=False)
    assert r.summary()["not_modelled"] == ["c_science_on"]


def test_m_sensor_cannot_be_set():
    m = _parse("sensor: m_depth(m) 3\n" + _yo())
    with pytest.raises(MissionConfigError, match=r"t\.mi:1: sensor m_depth is measured"):
        FlightSoftware.from_mission(m, initial_fix=(36.0, -70.0))


# ------------------------------------------------------------------ files as they arrive

def _fly_arrays(mi: Path) -> dict:
    r = fly(load_mission(mi, known_sensors=VOC), max_mission_s=1800.0, record=True)
    return r.arrays


def test_crlf_and_upper_case_copies_of_nsb3_fly_bit_identically(tmp_path):
    ref = _fly_arrays(COMET / "missions" / "nsb3.mi")
    # CRLF, a BOM, tabs; upper-case 8.3 names in a MAFILES folder, as a dockserver may store them
    (tmp_path / "missions").mkdir()
    (tmp_path / "MAFILES").mkdir()
    mi = (COMET / "missions" / "nsb3.mi").read_text()
    (tmp_path / "missions" / "nsb3.mi").write_bytes(("\ufeff" + mi.replace("\n", "\r\n")).encode())
    for ma in (COMET / "mafiles").iterdir():
        (tmp_path / "MAFILES" / ma.name.upper()).write_bytes(ma.read_text().replace("\n", "\r\n").encode())
    got = _fly_arrays(tmp_path / "missions" / "nsb3.mi")
    assert set(got) == set(ref)
    for k in ref:
        assert np.array_equal(got[k], ref[k], equal_nan=True) if ref[k].dtype.kind == "f" else \
            (got[k] == ref[k]).all(), k


def test_missing_ma_names_the_args_from_file_line(tmp_path):
    shutil.copytree(COMET / "missions", tmp_path / "missions")
    (tmp_path / "Mafiles").mkdir()
    with pytest.raises(MissionFileError, match=r"nsb3\.mi:\d+: args_from_file of surface: expected the file"):
        load_mission(tmp_path / "missions" / "nsb3.mi", known_sensors=VOC)


# ------------------------------------------------------------------ behaviours' stop / end rules

def test_settings_only_mission_completes_at_once():
    r = fly(_parse("sensor: c_science_on(bool) 1\nsensor: u_use_current_correction(nodim) 0\n"),
            max_mission_s=3600.0, record=False)
    s = r.summary()
    assert s["mission_hours"] * 3600.0 <= 8.0 and "sensor settings" in s["end_reason"]


def test_surface_when_secs_fires_within_one_cycle():
    mi = ("behavior: surface\n    b_arg: start_when(enum) 9\n    b_arg: when_secs(sec) 600\n"
          "    b_arg: end_action(enum) 0\n    b_arg: gps_wait_time(s) 60\n" + PTD + _yo())
    r = fly(_parse(mi), max_mission_s=3600.0, record=False)
    t_act = [e[0] for e in r.events if e[1] == "behavior" and e[2]["name"] == "surface" and e[2]["state"] == "active"]
    cycle = r.meta["u_cycle_time"] + r.meta["cycle_overrun_s"]
    assert t_act and 600.0 <= t_act[0] < 600.0 + cycle + 1e-6
    assert r.summary()["end_reason"] == "surface end_action 0: quit at the surface"


def test_drift_at_depth_holds_its_depth_with_the_pump():
    mi = ("behavior: drift_at_depth\n    b_arg: start_when(enum) 0\n    b_arg: target_depth(m) 20\n"
          "    b_arg: target_deadband(m) 3\n    b_arg: stop_when_hover_for(sec) -1\n")
    r = fly(_parse(mi), max_mission_s=3 * 3600.0, record=5)
    t, z = r["t_s"], r["m_depth"]
    held = z[t > 3600.0]
    assert held.size > 100 and np.abs(held - 20.0).max() <= 2.0


def test_drift_at_depth_ends_after_stop_when_hover_for():
    mi = ("behavior: drift_at_depth\n    b_arg: start_when(enum) 0\n    b_arg: target_depth(m) 15\n"
          "    b_arg: target_deadband(m) 2\n    b_arg: stop_when_hover_for(sec) 600\n    b_arg: end_action(enum) 0\n")
    r = fly(_parse(mi), max_mission_s=3 * 3600.0, record=False)
    ev = [e for e in r.events if e[1] == "behavior" and e[2]["name"] == "drift_at_depth"]
    t_in = next(e[0] for e in ev if e[2]["state"] == "at_depth")
    t_done = next(e[0] for e in ev if e[2]["state"] == "complete")
    cycle = r.meta["u_cycle_time"] + r.meta["cycle_overrun_s"]
    assert 600.0 <= t_done - t_in < 600.0 + cycle + 1e-6
    assert "stack idle" in r.summary()["end_reason"]


def test_goto_wpt_reaches_its_point():
    mi = ("behavior: goto_wpt\n    b_arg: start_when(enum) 0\n    b_arg: stop_when(enum) 7\n"
          "    b_arg: when_wpt_dist(m) 25\n    b_arg: wpt_units(enum) 0\n    b_arg: wpt_x(X) 300\n"
          "    b_arg: wpt_y(X) 400\n    b_arg: end_action(enum) 0\n" + PTD + _yo(4))
    r = fly(_parse(mi), max_mission_s=4 * 3600.0, record=True)
    hits = [e for e in r.events if e[1] == "waypoint"]
    assert hits, "goto_wpt never reached its waypoint"
    t_hit = hits[0][0]
    i = int(np.searchsorted(r["t_s"], t_hit))
    assert math.hypot(r["m_x_lmc"][i] - 300.0, r["m_y_lmc"][i] - 400.0) < 25.0
    assert hits[0][2]["dist_m"] < 25.0


def test_nop_cmds_holds_the_heading_away_from_the_behaviours_below():
    mi = ("behavior: nop_cmds\n    b_arg: start_when(enum) 0\n    b_arg: nop_heading(bool) 1\n"
          "    b_arg: nop_pitch(bool) 0\n    b_arg: nop_bpump(bool) 0\n    b_arg: secs_to_run(s) 600\n"
          "behavior: set_heading\n    b_arg: start_when(enum) 0\n    b_arg: use_heading(bool) 1\n"
          "    b_arg: heading_value(X) 1.5708\n" + PTD + _yo(4))
    r = fly(_parse(mi), max_mission_s=1200.0, record=True)
    t, fin = r["t_s"], r["c_fin"]
    assert np.all(fin[t < 590.0] == 0.0) and np.any(fin[t > 620.0] != 0.0)


def test_abort_surfaces_and_ends_with_its_reason():
    mi = "behavior: abend\n    b_arg: overtime(s) 900\n" + PTD + _yo()
    r = fly(_parse(mi), max_mission_s=3 * 3600.0, record=False)
    s = r.summary()
    assert s["abort"] == "MS_ABORT_OVERTIME" and s["end_reason"] == "MS_ABORT_OVERTIME"
    kinds = [e[1] for e in r.events if e[0] >= 900.0]
    assert kinds.index("abort") < kinds.index("surfacing") < kinds.index("mission_end")


# ------------------------------------------------------------------ the shoebox simulator's settings, autoexec

def _run_json(capsys, *argv: str) -> dict:
    assert cli_main(["run", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out.strip().split("\n")[-1])


def test_s_ini_position_and_water_depth_are_honoured_and_options_override(tmp_path, capsys):
    mi = tmp_path / "shoebox.mi"
    mi.write_text("sensor: s_ini_lat(deg) 4130.000\nsensor: s_ini_lon(deg) -7040.000\n"
                  "sensor: s_water_depth_avg(m) 12\n" + PTD + _yo())
    s = _run_json(capsys, str(mi), "--max-hours", "0.5")
    assert abs(s["final_true"]["lat"] - 41.5) < 0.01 and abs(s["final_true"]["lon"] + 70.0 + 2 / 3) < 0.01
    assert s["not_modelled"] == []
    s2 = _run_json(capsys, str(mi), "--max-hours", "0.5", "--origin", "54.0,7.0", "--water-depth", "100")
    assert abs(s2["final_true"]["lat"] - 54.0) < 0.01
    assert s2["distance_true_m"] != s["distance_true_m"]  # 12 m of water: the yo hits bottom; 100 m: it does not


def test_s_water_speed_drifts_the_glider(tmp_path, capsys):
    mi = tmp_path / "current.mi"
    mi.write_text("sensor: s_water_speed(m/s) 0.5\nsensor: s_water_direction(rad) 1.5708\n" + PTD
                  + "behavior: surface\n    b_arg: start_when(enum) 0\n    b_arg: end_action(enum) 1\n"
                    "    b_arg: keystroke_wait_time(sec) 7200\n")
    s = _run_json(capsys, str(mi), "--max-hours", "0.5")
    assert s["final_true"]["x_m"] > 0.5 * 1800 * 0.8 and abs(s["final_true"]["y_m"]) < 50.0


def test_autoexec_settings_come_before_the_missions(tmp_path, capsys):
    auto = tmp_path / "autoexec.mi"
    auto.write_text("name testglider\ninstalled gps\nsensor: c_science_on(bool) 1\nsensor: u_cycle_time(sec) 2\n")
    mi = tmp_path / "m.mi"
    mi.write_text("sensor: u_cycle_time(sec) 4\n" + PTD + _yo())
    s = _run_json(capsys, str(mi), "--max-hours", "0.1", "--autoexec", str(auto))
    assert s["not_modelled"] == ["c_science_on"]
    assert abs(s["mission_hours"] * 3600.0 / s["cycles"] - 4.0) < 1.0  # the mission's 4 s wins over autoexec's 2 s
    auto.write_text("nmae testglider\n")
    assert cli_main(["run", str(mi), "--autoexec", str(auto)]) == 2
    assert "autoexec.mi:1: expected 'name NAME'" in capsys.readouterr().err


# ------------------------------------------------------------------ the public missions

@pytest.mark.parametrize("rel", [
    "dsor-isr+slocum_glider/slocum_glider_sim_driver/example_gliders/bear/flight/missions/inibox02.mi",
    "SWFSC+glider-lab/deployment-prep/calanus-202608xx-prep/deployment-files/Glider/Missions/od5.mi",
    "NOC-MDP+MammaMia/data/waypoints/missions/waypoints.mi",
])
def test_public_missions_parse_and_fly(rel):
    m = load_mission(DATA / rel, known_sensors=VOC)
    r = fly(m, max_mission_s=1800.0, record=False)
    assert r.summary()["mission_hours"] > 0.0


def test_box_of_heading_idle_set_headings_flies_in_the_pilots_order():
    """MIT-LL's inibox01: four set_heading (W, S, E top to bottom, then N starting at once), each
    start_when 3 (heading idle), stop_when 6 after 30 s. Its comment says the box goes N->E->S->W:
    the lowest waiting behaviour takes the idle heading first."""
    mi = DATA / "dsor-isr+slocum_glider/slocum_glider_sim_driver/example_gliders/bear/flight/missions/inibox01.mi"
    m = load_mission(mi, known_sensors=VOC)
    r = fly(m, max_mission_s=600.0, record=False)
    heads = {b.index: b["heading_value"] for b in m.behaviors if b.name == "set_heading"}
    ev = [(e[0], e[2]["index"], e[2]["state"]) for e in r.events
          if e[1] == "behavior" and e[2]["name"] == "set_heading"]
    starts = [(t, i) for t, i, st in ev if st == "active"]
    assert [round(heads[i], 2) for _, i in starts] == [0.0, 1.57, 3.14, 4.71]  # N, E, S, W
    cycle = r.meta["u_cycle_time"] + r.meta["cycle_overrun_s"]
    for t0, i in starts:
        t1 = next(t for t, j, st in ev if j == i and st == "complete" and t > t0)
        assert 30.0 <= t1 - t0 < 30.0 + cycle + 1e-6


def test_not_modelled_sensors_are_in_the_dinkum_logs(tmp_path):
    from simstack.dinkum.dba import read_dba
    from simstack.dinkum.observer import DinkumLogger

    log = DinkumLogger(dba_dir=tmp_path)
    m = _parse("sensor: c_science_on(bool) 1\nsensor: F_MAX_WORKING_DEPTH(m) 102\n" + PTD + _yo())
    fly(m, max_mission_s=600.0, record=False, observers=[log])
    part = read_dba(log.written_dba[0])
    names = [s.name for s in part.sensors]
    for name, value in (("c_science_on", 1.0), ("f_max_working_depth", 102.0)):
        assert np.all(part.data[:, names.index(name)] == value), name


def test_behaviours_use_only_the_declared_flight_interface():
    import re

    from simstack.control.behaviors.interface import FlightInterface

    declared = set(FlightInterface.__annotations__) | {n for n in vars(FlightInterface) if not n.startswith("_")}
    used = set()
    for f in (ROOT / "simstack" / "control" / "behaviors").glob("*.py"):
        if f.name == "interface.py":
            continue
        used |= set(re.findall(r"\bfs\.([A-Za-z_]\w*)", f.read_text()))
    assert used <= declared, f"behaviours use undeclared flight-software members: {sorted(used - declared)}"
    fs = FlightSoftware([], initial_fix=(36.0, -70.0))
    assert isinstance(fs, FlightInterface)


@pytest.mark.parametrize("call_s", [0.0, 600.0])
def test_surface_stay_includes_the_iridium_call(call_s):
    """end_action 2 (resume): the glider leaves the surface after the fix plus the Iridium session."""
    mi = (f"sensor: u_iridium_call_secs(sec) {call_s:g}\n"
          "behavior: surface\n    b_arg: start_when(enum) 9\n    b_arg: when_secs(sec) 900\n"
          "    b_arg: end_action(enum) 2\n    b_arg: gps_wait_time(s) 120\n" + PTD + _yo())
    r = fly(_parse(mi), max_mission_s=3600.0, record=False)
    ev = r.events
    t_fix = next(e[0] for e in ev if e[1] == "gps_fix" and e[0] > 900.0)
    t_done = next(e[0] for e in ev if e[1] == "behavior" and e[2]["name"] == "surface" and e[2]["state"] == "waiting")
    cycle = r.meta["u_cycle_time"] + r.meta["cycle_overrun_s"]
    assert call_s <= t_done - t_fix < call_s + cycle + 1e-6


def test_surface_when_utc_fires_within_one_cycle_of_that_time():
    """start_when 13 at when_utc_hour 0, when_utc_min 30: the default start is 2019-08-08 00:00 UTC."""
    import calendar
    import time as _t

    from drivers.state import StartState

    t0 = StartState().time_s
    assert _t.gmtime(t0)[3:6] == (0, 0, 0)
    mi = ("behavior: surface\n    b_arg: start_when(enum) 13\n    b_arg: when_utc_hour(hour) 0\n"
          "    b_arg: when_utc_min(min) 30\n    b_arg: end_action(enum) 0\n" + PTD + _yo())
    r = fly(_parse(mi), max_mission_s=3600.0, record=False)
    t_act = next(e[0] for e in r.events if e[1] == "behavior" and e[2]["name"] == "surface"
                 and e[2]["state"] == "active")
    cycle = r.meta["u_cycle_time"] + r.meta["cycle_overrun_s"]
    assert calendar.timegm((2019, 8, 8, 0, 30, 0)) - t0 == 1800.0
    assert 1800.0 <= t_act < 1800.0 + cycle + 1e-6


def test_goto_list_list_stop_when_passing_counts_a_waypoint_overshot():
    """list_stop_when 12 (NOC's files): a waypoint counts once the glider is past it along the leg, even
    outside list_when_wpt_dist (here 0 m: never within it); with 7 it never counts."""
    ma = ("behavior_name=goto_list\n<start:b_arg>\n b_arg: num_legs_to_run(nodim) -2\n b_arg: initial_wpt(enum) 0\n"
          " b_arg: list_stop_when(enum) {sw}\n b_arg: list_when_wpt_dist(m) 0\n b_arg: end_action(enum) 0\n"
          "<end:b_arg>\n<start:waypoints>\n-7000.000 3600.500\n<end:waypoints>\n")
    mi = "behavior: goto_list\n    b_arg: args_from_file(enum) 10\n" + PTD + _yo(4)
    hits = {}
    for sw in (7, 12):
        m = parse_mission_text(mi, {"goto_l10.ma": ma.format(sw=sw)}, name="t", known_sensors=VOC)
        r = fly(m, max_mission_s=2 * 3600.0, record=False)
        hits[sw] = [e for e in r.events if e[1] == "waypoint"]
    assert hits[7] == []
    assert len(hits[12]) == 1 and hits[12][0][2]["dist_m"] < 50.0  # passed close by, 926 m from the start


def test_overdepth_is_clipped_to_f_max_working_depth():
    """abend overdepth 50 m on a glider rated to 20 m (F_MAX_WORKING_DEPTH, set in any case), a yo to
    30 m: the abort comes at the first overdepth check deeper than 20 m, not 50."""
    mi = ("sensor: F_Max_Working_Depth(m) 20\nbehavior: abend\n    b_arg: overdepth(m) 50\n"
          "    b_arg: overdepth_sample_time(s) 10\n" + PTD + _yo())
    r = fly(_parse(mi), max_mission_s=3600.0, record=False)
    ab = next(e for e in r.events if e[1] == "abort")
    assert ab[2]["reason"] == "MS_ABORT_OVERDEPTH" and ab[2]["overdepth_m"] == 20.0
    assert 20.0 < ab[2]["m_depth"] < 20.0 + 10.0 * 0.5  # one 10 s check at < 0.5 m/s past the limit
    assert r.summary()["not_modelled"] == []


def test_surface_when_wpt_dist_starts_on_the_first_cycle_closer_than_it():
    """start_when 7: surface once m_dist_to_wpt < when_wpt_dist. The goto_list below sets the distance
    after the surface behaviour has looked, so it starts one cycle after the first record under 300 m."""
    ma = ("behavior_name=goto_list\n<start:b_arg>\n b_arg: initial_wpt(enum) 0\n b_arg: list_stop_when(enum) 7\n"
          " b_arg: list_when_wpt_dist(m) 10\n<end:b_arg>\n<start:waypoints>\n-7000.000 3600.500\n<end:waypoints>\n")
    mi = ("behavior: surface\n    b_arg: start_when(enum) 7\n    b_arg: when_wpt_dist(m) 300\n"
          "    b_arg: end_action(enum) 0\n    b_arg: gps_wait_time(s) 60\n"
          "behavior: goto_list\n    b_arg: args_from_file(enum) 10\n" + PTD + _yo(4))
    m = parse_mission_text(mi, {"goto_l10.ma": ma}, name="t", known_sensors=VOC)
    r = fly(m, max_mission_s=2 * 3600.0, record=True)
    t_act = next(e[0] for e in r.events if e[1] == "behavior" and e[2]["name"] == "surface"
                 and e[2]["state"] == "active")
    t, d = r["t_s"], r["m_dist_to_wpt"]
    first = int(np.flatnonzero((d >= 0.0) & (d < 300.0))[0])
    assert t[first + 1] == t_act


@pytest.mark.parametrize("auto", sorted(str(p.relative_to(Path(__file__).parent / "data" / "missions"))
                                         for p in (Path(__file__).parent / "data" / "missions").rglob("*.mi")
                                         if "autoexec" in p.name.lower()))
def test_an_autoexec_given_as_the_mission_is_applied_as_at_boot(auto, capsys):
    """A glider's autoexec.mi named as the mission (``ORIGNIAL_autoexec.mi`` in a deployment folder):
    its settings applied, no behaviour to fly, exit 0, and the output says what the file is."""
    path = Path(__file__).parent / "data" / "missions" / auto
    assert cli_main(["run", str(path), "--json", "--no-zenoh", "--no-mcap", "--max-hours", "0.5"]) == 0
    cap = capsys.readouterr()
    s = json.loads(cap.out)
    assert s["mission_hours"] * 3600.0 <= 8.0 and "sensor settings" in s["end_reason"]
    assert "an autoexec.mi (glider" in cap.err and "--autoexec" in cap.err
