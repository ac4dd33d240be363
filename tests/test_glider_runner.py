"""The runner: observers, records, cancel, pacing options, summary; and the ``simstack run`` command."""

from __future__ import annotations

import json
import math
import threading

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.simdrvr import SimDriver
from drivers.vehicle import comet, paper_glider
from simstack.cli import main
from simstack.control.mission_file import load_mission
from drivers.sensing import TRUTH_FIELDS
from simstack.control.sensors import SENSORS
from simstack.cycle_schema import FIELDS_BY_NAME, FLIGHT_SOFTWARE, STATE_KEYS
from simstack.geo import LocalFrame, PAPER_ORIGIN
from simstack.glidersim.runner import RECORD_FIELDS, RunnerError, fly
from simstack.glidersim.tactical import straight_mission
from simstack.observer import NullObserver
from simstack.ocean import UniformCurrent

NSB3 = "missions/comet/missions/nsb3.mi"
COMET_START = (54.31612, 7.40984)  # comet's first GPS fix in data/comet/from-glider/comet-2019-222-02-152

#: The per-cycle state every observer gets: the one cycle schema's keys (see simstack/cycle_schema.py).
INTERFACE_KEYS = STATE_KEYS

EVENT_KINDS = {"behavior", "waypoint", "surfacing", "gps_fix", "dive", "inflection", "abort", "mission_end"}


class Collect(NullObserver):
    def __init__(self):
        self.meta = None
        self.cycles = []
        self.events = []
        self.summary = None

    def on_start(self, meta):
        self.meta = dict(meta)

    def on_cycle(self, t_s, state):
        self.cycles.append((t_s, dict(state)))

    def on_event(self, t_s, kind, detail):
        self.events.append((t_s, kind, detail))

    def on_end(self, summary):
        self.summary = summary


class Broken(NullObserver):
    def on_cycle(self, t_s, state):
        raise RuntimeError("disk full")


def _comet_env(**kw):
    return Environment(UniformCurrent(0.0, 0.0), LocalFrame(*COMET_START), water_depth_m=45.0, **kw)


@pytest.fixture(scope="module")
def nsb3_observed():
    obs = Collect()
    res = fly(load_mission(NSB3), vehicle=comet(), environment=_comet_env(), observers=[obs, Broken()],
              max_mission_s=4 * 3600.0)
    return res, obs


def test_observers_get_start_every_cycle_events_and_end(nsb3_observed):
    res, obs = nsb3_observed
    assert obs.meta["mission"] == "nsb3" and obs.meta["vehicle"] == "comet"
    assert len(obs.cycles) == res.summary()["cycles"]
    for k in INTERFACE_KEYS:
        assert k in obs.cycles[0][1], k
    assert isinstance(obs.cycles[-1][1]["x_behavior"], str)
    ts = [t for t, _ in obs.cycles]
    assert ts == sorted(ts) and ts[0] == 0.0
    assert {k for _, k, _ in obs.events} <= EVENT_KINDS
    assert {"behavior", "inflection", "surfacing", "gps_fix", "dive"} <= {k for _, k, _ in obs.events}
    assert obs.summary["cycles"] == res.summary()["cycles"]


def test_a_failing_observer_is_dropped_and_the_flight_goes_on(nsb3_observed):
    res, obs = nsb3_observed
    assert len(res.observer_errors) == 1 and "Broken.on_cycle: RuntimeError: disk full" in res.observer_errors[0]
    assert res.summary()["mission_hours"] == pytest.approx(4.0, abs=0.01)


def test_state_matches_the_record_and_the_sensor_table(nsb3_observed):
    res, obs = nsb3_observed
    a = res.arrays
    for k in ("m_depth", "m_x_lmc", "xs_x_lmc", "c_heading", "x_dr_error_m"):
        np.testing.assert_array_equal(a[k], [s[k] for _, s in obs.cycles])
    assert list(a["x_behavior"]) == [s["x_behavior"] for _, s in obs.cycles]
    for k in RECORD_FIELDS:  # the flight software's fields are in its sensor table, the truth is not
        if FIELDS_BY_NAME[k].visibility == FLIGHT_SOFTWARE:
            assert k == "t_s" or k in SENSORS, f"{k} missing from the sensor table"
        else:
            assert k not in SENSORS and (k in TRUTH_FIELDS or k == "x_dr_error_m"), k
    # DR error is the distance between believed and true position of the same instant
    np.testing.assert_allclose(a["x_dr_error_m"], np.hypot(a["m_x_lmc"] - a["xs_x_lmc"], a["m_y_lmc"] - a["xs_y_lmc"]))


def test_lat_lon_are_ddmm_of_the_lmc_position(nsb3_observed):
    res, _ = nsb3_observed
    a = res.arrays
    frame = LocalFrame(*COMET_START)
    lat, lon = frame.to_latlon(a["m_x_lmc"], a["m_y_lmc"])
    from simstack.geo import deg_to_ddmm
    np.testing.assert_allclose(a["m_lat"], deg_to_ddmm(lat), atol=1e-7)
    np.testing.assert_allclose(a["m_lon"], deg_to_ddmm(lon), atol=1e-7)


def test_record_false_and_every_nth():
    m = straight_mission()
    kw = dict(vehicle=paper_glider(), max_mission_s=3600.0)
    full = fly(m, **kw)
    none = fly(m, record=False, **kw)
    third = fly(m, record=3, **kw)
    assert len(none.arrays["t_s"]) == 0
    np.testing.assert_array_equal(third.arrays["m_depth"], full.arrays["m_depth"][::3])
    assert none.summary()["end_dr"] == full.summary()["end_dr"]


def test_cancel_and_paced_speed_stop_cleanly():
    ev = threading.Event()

    class CancelAt(NullObserver):
        def on_cycle(self, t_s, state):
            if t_s >= 400.0:
                ev.set()

    res = fly(straight_mission(), vehicle=paper_glider(), observers=[CancelAt()], cancel=ev, speed=1e7)
    s = res.summary()
    assert s["end_reason"] == "cancelled" and 400.0 <= s["mission_hours"] * 3600 <= 404.0
    with pytest.raises(RunnerError, match="speed"):
        fly(straight_mission(), speed=-1)


def test_a_run_stopped_before_its_first_cycle_says_where_the_glider_is():
    """Ctrl-C (or the service's cancel) in the very first sensor read: the run still ends with a
    summary, its positions the start's (the service once failed such a cancel with a TypeError)."""
    from drivers.state import StartState

    class StopsAtOnce(SimDriver):
        def sense(self):
            raise KeyboardInterrupt

    ends = []

    class End(NullObserver):
        def on_end(self, summary):
            ends.append(summary)

    frame = PAPER_ORIGIN
    drv = StopsAtOnce(paper_glider(), Environment(UniformCurrent(0.0, 0.0), frame), StartState(x_m=250.0, y_m=-40.0))
    with pytest.raises(KeyboardInterrupt):
        fly(straight_mission(), driver=drv, observers=[End()])
    (s,) = ends
    assert s["end_reason"] == "interrupted" and s["cycles"] == 0
    lat, lon = frame.to_latlon(250.0, -40.0)
    assert math.isclose(s["final_true"]["lat"], lat, abs_tol=1e-9) and math.isclose(s["final_true"]["lon"], lon, abs_tol=1e-9)


def test_cycle_time_and_overrun():
    res = fly(straight_mission(), vehicle=paper_glider(), max_mission_s=1200.0,
              settings=[("u_cycle_time", 2.0, "test")], cycle_overrun_s=0.465)
    dt = np.diff(res.arrays["m_present_time"])
    np.testing.assert_allclose(dt, 2.465, atol=1e-6)


def test_nsb3_summary_fields():
    s = fly(NSB3, vehicle=comet(), environment=_comet_env(), max_mission_s=3600.0, record=False).summary()
    for k in ("mission_hours", "wall_s", "cycles", "end_true", "end_dr", "dr_error_m", "surfacings"):
        assert k in s
    for p in (s["end_true"], s["end_dr"]):
        assert set(p) >= {"lat", "lon", "x_m", "y_m"}
        assert abs(p["lat"] - COMET_START[0]) < 0.1 and abs(p["lon"] - COMET_START[1]) < 0.1


# ------------------------------------------------------------------ the command

def _quiet() -> list[str]:
    """Switch off the observers other packages add to ``simstack run`` by default (Zenoh, MCAP)."""
    from simstack.cli import build_parser
    run = build_parser()._subparsers._group_actions[0].choices["run"]
    opts = {o for a in run._actions for o in a.option_strings}
    return [o for o in ("--no-zenoh", "--no-mcap") if o in opts]


def test_cli_run_json(capsys):
    rc = main(["run", NSB3, "--origin", f"{COMET_START[0]},{COMET_START[1]}", "--water-depth", "45",
               "--max-hours", "1", "--json", "--cycle", "4", *_quiet()])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    for k in ("mission_hours", "wall_s", "cycles", "end_true", "end_dr", "dr_error_m", "surfacings"):
        assert k in s
    assert s["mission_hours"] == pytest.approx(1.0, abs=0.01)
    assert {"lat", "lon", "x_m", "y_m"} <= set(s["end_true"])


def _turn_depths(arrays):
    """Median true depth (m) at the bottom and at the top of each yo: the extremes between pump flips."""
    z, c = arrays["xs_depth"], arrays["c_de_oil_vol"]
    flips = np.flatnonzero(np.sign(c[1:]) != np.sign(c[:-1])) + 1
    bottoms, tops = [], []
    for a, b in zip(flips[:-1], flips[1:]):
        seg = z[a:b + 4]  # the turn completes a few cycles after the next flip
        (tops if c[a] < 0 else bottoms).append(seg.min() if c[a] < 0 else seg.max())
    return float(np.median(bottoms[1:])), float(np.median(tops[1:]))


def test_dynamic_flight_model_carries_the_glider_further_through_turns():
    """Inertia: the dynamic glide keeps going while the pump crosses neutral, the steady one stops at once.

    Same mission, same commands: the dynamic model's yos turn deeper at the
    bottom and shallower at the top (comet's logs: 2.3 m and 1.9 m past the
    deciding reading, more than the steady model's).
    """
    mission = load_mission(NSB3)
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(*COMET_START), water_depth_m=45.0)
    depths = {}
    for fm in ("steady", "dynamic"):
        res = fly(mission, vehicle=comet().with_(flight_model=fm), environment=env, max_mission_s=2 * 3600.0)
        depths[fm] = _turn_depths(res.arrays)
    (bs, ts), (bd, td) = depths["steady"], depths["dynamic"]
    assert bd > bs + 0.2 and td < ts - 0.2, depths


@pytest.mark.parametrize("latency_s", [2.0, 6.7, 11.0])
def test_command_latency_holds_the_pump_that_long_even_past_a_cycle(latency_s):
    """Commands act ``command_latency_s`` after the deciding reading, in a later cycle if it is longer.

    The pump's logged position (read at each cycle start) stays put until
    the command is due, then has moved the pump's speed times the time since:
    comet's shallow pump, 35 cc/s out (buoyant, at the bottom) and 44 cc/s in.
    """
    mission = load_mission(NSB3)
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(*COMET_START), water_depth_m=45.0)
    v = comet()
    drv = SimDriver(v, env)
    res = fly(mission, driver=drv, max_mission_s=1800.0, command_latency_s=latency_s)
    a = res.arrays
    t, c, pumped = a["m_present_time"], a["c_de_oil_vol"], a["m_ballast_pumped"]
    flips = np.flatnonzero(np.sign(c[1:]) != np.sign(c[:-1])) + 1
    assert len(flips) >= 4
    for k in flips[1:]:  # the first one starts the mission's first dive from the surface
        due = t[k] + latency_s
        later = np.flatnonzero(t > due)
        j = later[0]
        assert np.all(pumped[k:j] == pumped[k])  # nothing before the command is due
        rate = v.pump.rate if c[k] > 0 else v.pump.rate_minus
        assert abs(pumped[j] - pumped[k]) == pytest.approx(rate * (t[j] - due), abs=1.0)


def test_cli_run_flight_model_reaches_the_vehicle(capsys):
    ends = {}
    for fm in ("steady", "dynamic"):
        assert main(["run", NSB3, "--water-depth", "45", "--max-hours", "1", "--json", "--flight-model", fm,
                     *_quiet()]) == 0
        ends[fm] = json.loads(capsys.readouterr().out)["end_true"]
    assert ends["steady"] != ends["dynamic"]


def test_cli_run_text_summary(capsys):
    assert main(["run", NSB3, "--water-depth", "45", "--max-hours", "0.5", "--field", "uniform:0.1,0",
                 *_quiet()]) == 0
    out = capsys.readouterr().out
    assert "mission nsb3" in out and "DR error" in out and "surfacings" in out


@pytest.mark.parametrize("argv, msg", [
    (["run", "no/such.mi"], "no such file"),
    (["run", NSB3, "--field", "gulf"], "unknown --field"),
    (["run", NSB3, "--speed", "fast"], "--speed"),
    (["run", NSB3, "--origin", "north"], "--origin"),
    (["run", NSB3, "--max-hours", "-1"], "--max-hours"),
    (["run", NSB3, "--vehicle", "seaglider"], "--vehicle"),
    (["run", NSB3, "--flight-model", "fast"], "--flight-model"),
])
def test_cli_bad_input_is_one_line_exit_2(capsys, argv, msg):
    assert main([*argv, *_quiet()]) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1


def test_cli_run_bad_mission_names_file_and_line(tmp_path, capsys):
    (tmp_path / "missions").mkdir()
    p = tmp_path / "missions" / "bad.mi"
    p.write_text("behavior: yo\n  b_arg: d_target_depth(m) 50\nbehavior: loiter\n")
    assert main(["run", str(p), *_quiet()]) == 2
    assert "bad.mi:3" in capsys.readouterr().err


def test_cli_run_heading_list_csv(tmp_path, capsys):
    p = tmp_path / "h.csv"
    p.write_text("# simstack heading list v1\n# start_time_s: 0.0\n# end_t_s: 3000.0\n# start_x_m: 0.0\n"
                 "# start_y_m: 0.0\nt_s,heading_deg\n0.0,90.0\n1500.0,180.0\n")
    assert main(["run", str(p), "--json", "--dive-to", "60", *_quiet()]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["end_reason"].startswith("surface end_action 0")
    # east for 1500 s, then south: the DR end is south-east of the start
    assert s["end_dr"]["x_m"] > 300 and s["end_dr"]["y_m"] < -200


def test_cli_tactical_json(capsys):
    assert main(["tactical", "--json", "--hours", "4"]) == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("climb_to_m", "dive_to_m", "v_dr_mps", "v_true_mps"):
        assert math.isfinite(d[k])
    assert d["climb_to_m"] < 5.0 < 100.0 < d["dive_to_m"]


def test_cli_run_guidance_goto_list_ma(tmp_path, capsys):
    """A goto_list .ma from the guidance (simstack dr-list --ma) flies from --origin and ends at its last waypoint."""
    from simstack.guidance.goto_ma import goto_list_ma
    from simstack.guidance.lists import DRList

    xy = np.array([[0.0, 0.0], [2000.0, 0.0], [2000.0, -2000.0]])
    d = np.diff(xy, axis=0)
    dr = DRList(xy_dr=xy, t_s=np.array([0.0, 5000.0, 10000.0]), headings_rad=np.arctan2(d[:, 1], d[:, 0]),
                t_travel_s=np.hypot(d[:, 0], d[:, 1]) / 0.4, climb_to_m=np.array([5.0, 5.0]),
                dive_to_m=np.array([100.0, 100.0]), start_time_s=0.0, v_dr_mps=0.4, origin=PAPER_ORIGIN)
    p = tmp_path / "goto_l20.ma"
    p.write_text(goto_list_ma(dr, PAPER_ORIGIN, 30.0))
    assert main(["run", str(p), "--origin", "36.0,-70.0", "--json", *_quiet()]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["end_reason"].startswith("surface end_action 0")
    # reached within 30 m, then the climb to the surface (up to ~100 m of depth at 26 deg)
    assert math.hypot(s["end_dr"]["x_m"] - 2000.0, s["end_dr"]["y_m"] + 2000.0) < 30.0 + 250.0
    assert main(["run", str(p), "--json", *_quiet()]) == 2  # no start position
    assert "--origin" in capsys.readouterr().err


def test_cli_run_reports_a_sensor_in_the_wrong_unit(tmp_path, capsys):
    (tmp_path / "missions").mkdir()
    p = tmp_path / "missions" / "unit.mi"
    p.write_text("sensor: u_cycle_time(m) 4\nbehavior: yo\n  b_arg: d_target_depth(m) 50\n")
    assert main(["run", str(p), *_quiet()]) == 2
    err = capsys.readouterr().err
    assert "unit.mi:1" in err and "u_cycle_time" in err


def test_ctrl_c_still_ends_the_observers():
    obs = Collect()

    class CtrlC(NullObserver):
        def on_cycle(self, t_s, state):
            if t_s >= 100.0:
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        fly(straight_mission(), vehicle=paper_glider(), observers=[obs, CtrlC()])
    assert obs.summary is not None and obs.summary["end_reason"] == "interrupted"
    assert 100.0 <= obs.summary["mission_hours"] * 3600.0 < 108.0


def test_cli_set_sensor(capsys):
    """--set reaches the flight software: an assumed angle of attack larger than the true one slows DR."""
    assert main(["tactical", "--json", "--hours", "3", "--set", "u_angle_of_attack=0.0908"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["v_dr_mps"] < d["v_true_mps"]
    assert main(["tactical", "--hours", "1", "--set", "u_nope=1"]) == 2
    assert "u_nope" in capsys.readouterr().err
    assert main(["run", NSB3, "--set", "u_cycle_time", *_quiet()]) == 2
    assert "SENSOR=NUMBER" in capsys.readouterr().err


def test_setting_precedence_vehicle_then_mission_then_caller():
    from simstack.control.mission_file import parse_mission_text

    veh = paper_glider()
    object.__setattr__(veh, "flight_settings", {"u_cycle_time": 3.0, "u_angle_of_attack": 0.05})
    yo = "behavior: yo\n  b_arg: d_target_depth(m) 30\n  b_arg: c_target_depth(m) 5\n"
    m = parse_mission_text("sensor: u_cycle_time(sec) 2\n" + yo, {}, name="prec")
    r = fly(m, vehicle=veh, max_mission_s=60.0, cycle_overrun_s=0.0)
    assert np.diff(r.arrays["m_present_time"])[0] == pytest.approx(2.0)  # the mission beats the vehicle
    r = fly(m, vehicle=veh, max_mission_s=60.0, cycle_overrun_s=0.0, settings=[("u_cycle_time", 5.0, "caller")])
    assert np.diff(r.arrays["m_present_time"])[0] == pytest.approx(5.0)  # the caller beats the mission
    from simstack.control.flight import FlightSoftware
    from simstack.glidersim.runner import _factory_settings
    fs = FlightSoftware.from_mission(m, initial_fix=(36.0, -70.0), vehicle_settings=_factory_settings(veh))
    assert fs.dr.aoa == pytest.approx(0.05) and fs.pump_max == pytest.approx(-veh.pump.minimum)
