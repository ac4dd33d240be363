"""The pilot's run summary on a short real flight (comet's nsb3, 9 h, a uniform current), checked
against values derived by hand from the mission file, the recorded truth and the closed form."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.vehicle import comet
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame, ddmm_to_deg
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent
from simstack.glidersim.summary import PilotLog, goal_latlon, log_from_arrays, pilot_summary
from simstack.resources import REPO_ROOT
from simstack.textio import read_text

NSB3 = REPO_ROOT / "missions" / "comet" / "missions" / "nsb3.mi"
U, V = 0.1, 0.05


@pytest.fixture(scope="module")
def flight():
    env = Environment(UniformCurrent(U, V), LocalFrame(54.3161, 7.4098), water_depth_m=45.0)
    log = PilotLog()
    res = fly(load_mission(NSB3), vehicle=comet(), environment=env, observers=[log], record=True,
              max_mission_s=9 * 3600.0)
    return env, log, res


def test_the_true_current_of_each_segment_is_the_uniform_current(flight):
    env, log, res = flight
    s = pilot_summary(log, env)
    assert len(s.surfacing_log) >= 2
    for r in s.surfacing_log:
        assert r["current_true_mps"] == pytest.approx(math.hypot(U, V), abs=1e-12)
        assert r["current_est_mps"] is not None and r["dr_error_m"] > 0


def test_the_fix_is_where_the_glider_truly_was(flight):
    env, log, res = flight
    a = res.arrays
    for r in pilot_summary(log, env).surfacing_log:
        k = int(np.searchsorted(a["t_s"], r["time_s"]))
        k = min(k, len(a["t_s"]) - 1)
        # the GPS of the simulation is exact; the logged truth is in the glider's DDMM.mmm
        assert r["lat"] == pytest.approx(ddmm_to_deg(a["xs_lat"][k]), abs=2e-5)
        assert r["lon"] == pytest.approx(ddmm_to_deg(a["xs_lon"][k]), abs=2e-5)


def test_waypoints_are_when_the_waypoint_index_moves_on(flight):
    env, log, res = flight
    a = res.arrays
    idx = a["x_wpt_index"]
    moved = [float(a["t_s"][k]) for k in range(1, len(idx)) if idx[k] != idx[k - 1] and idx[k - 1] >= 0]
    got = [w["time_s"] for w in pilot_summary(log, env).waypoints_reached if w["time_s"] > 0]
    assert len(got) == len(moved)
    assert np.allclose(got, moved, atol=res.meta["u_cycle_time"] + 1.0)


def test_distance_to_goal_from_the_mission_files_last_waypoint(flight):
    env, log, res = flight
    text = read_text(REPO_ROOT / "missions" / "comet" / "mafiles" / "goto_l10.ma")
    rows = re.findall(r"^\s*(-?\d+\.\d+)\s+(-?\d+\.\d+)\s*$", text[text.index("<start:waypoints>"):], re.M)
    lon, lat = (float(v) for v in rows[-1])
    goal = (float(ddmm_to_deg(lat)), float(ddmm_to_deg(lon)))
    assert goal_latlon(load_mission(NSB3)) == pytest.approx(goal)
    end = res.summary()["final_true"]
    s = pilot_summary(log, env, goal=goal)
    gx, gy = env.frame.to_xy(*goal)
    assert s.distance_to_goal_m == pytest.approx(math.hypot(end["x_m"] - gx, end["y_m"] - gy), rel=1e-9)


def test_a_recorded_run_gives_the_same_summary_as_the_live_observer(flight):
    env, log, res = flight
    again = log_from_arrays(res.arrays, res.events)
    assert pilot_summary(again, env).as_dict() == pilot_summary(log, env).as_dict()
