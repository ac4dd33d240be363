"""The goal is the goal (issue 25): a plan on a current file ends at the goal itself, not at the grid
vertex nearest it, and its travel time includes that last leg.

Off Cape Hatteras at the default settings (2 km, 3 sectors) the plan stopped up to 0.7 grid steps short;
flying the missing leg cost +10.8 % over an exact-goal reference. The reference here is the exhaustive
time-dependent Dijkstra (no heuristic) at twice the resolution, ending at the goal; each path is
re-costed leg by leg with the edge cost from the plan's start time.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from simstack.guidance.field_mission import plan_on_field
from simstack.ocean import UniformCurrent
from simstack.path import PlannedPath
from simstack.planner.astar import _to_exact_goal, astar_tve, make_edge_cost
from simstack.planner.field_plan import field_scenario
from simstack.planner.graph import GridGraph
from simstack.planner.smoothing import path_times

HATTERAS = Path(__file__).parent / "data" / "currents" / "hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc"
START, GOAL, WHEN = (34.5, -75.1), (35.3, -74.5), "2019-03-07T15:00:00Z"


def _cost(sc):
    tac = sc.tactics
    return make_edge_cost(sc.make_field(), tac.v_sim_mps, tac.climb_to_m, tac.dive_to_m, sc.n_segments, sc.accuracy,
                          depth_profile=sc.depth_profile)


def test_cape_hatteras_ends_at_the_goal_within_1_percent_of_the_exact_goal_reference(tmp_path):
    fp = plan_on_field(str(HATTERAS), START, GOAL, WHEN, out_dir=tmp_path)
    sc = fp.plan.scenario
    goal = np.array(sc.goal_m)
    assert fp.plan.unsmoothed.extra["goal_snap"] > 100.0  # the goal is not on a vertex of this grid
    graph = sc.make_graph()
    cost = _cost(sc)
    max_edge = float(np.max(graph.offset_lengths))
    for p in (fp.plan.unsmoothed, fp.plan.smoothed):
        np.testing.assert_array_equal(p.xy_m[-1], goal)
        t = path_times(cost, p.xy_m, float(p.t_s[0]), max_edge, sc.n_segments)  # re-costed leg by leg
        assert t[-1] - t[0] == pytest.approx(p.travel_time_s, rel=1e-9)  # the last leg is in the time
    # the reference: exhaustive Dijkstra at 1 km
    rsc, _ = field_scenario(str(HATTERAS), START, GOAL, WHEN, grid_km=1.0)
    rgraph = rsc.make_graph()
    tac = rsc.tactics
    ref = astar_tve(rgraph, rsc.make_field(), rsc.start_m, rsc.goal_m, rsc.start_time_s, tac.v_sim_mps,
                    tac.climb_to_m, tac.dive_to_m, n_segments=rsc.n_segments, accuracy=rsc.accuracy,
                    heuristic=False, edge_cost=_cost(rsc))
    np.testing.assert_array_equal(ref.xy_m[-1], goal)
    assert abs(fp.plan.smoothed.travel_time_s / ref.travel_time_s - 1.0) < 0.01
    assert abs(fp.plan.unsmoothed.travel_time_s / ref.travel_time_s - 1.0) < 0.01
    # what the glider gets: path.csv ends at the goal; the DR list's last arrival is the path's
    path = PlannedPath.read(fp.files["path"])
    np.testing.assert_allclose(path.xy_m[-1], goal, atol=1e-6)
    rows = [ln.split(",") for ln in Path(fp.files["dr_list"]).read_text().splitlines()
            if ln and not ln.startswith("#") and not ln.startswith("x_m")]
    assert float(rows[-1][2]) == pytest.approx(fp.plan.smoothed.travel_time_s, rel=0.01)


def test_an_unflyable_last_leg_ends_at_the_vertex_and_says_how_far():
    """A 0.6 m/s current east (faster than the 0.382 m/s glider) and a goal west of every vertex the
    path's last leg could start from: no leg reaches it; the path is kept, the miss reported."""
    graph = GridGraph((0.0, 20_000.0), (-4_000.0, 4_000.0), 2_000.0, sectors=2)
    cost = make_edge_cost(UniformCurrent(0.6, 0.0), 0.382, 2.52, 102.48)
    xy = np.array([[x, 0.0] for x in (10_000.0, 12_000.0, 14_000.0, 16_000.0, 18_000.0, 20_000.0)])
    t = path_times(cost, xy, 0.0, float(np.max(graph.offset_lengths)), 1)
    assert np.all(np.isfinite(t))
    goal = np.array([9_000.0, 0.0])
    out_xy, out_t, info = _to_exact_goal(graph, cost, xy, t, goal, 1)
    np.testing.assert_array_equal(out_xy, xy)
    np.testing.assert_array_equal(out_t, t)
    assert info["goal_reached"] is False and info["goal_miss_m"] == pytest.approx(11_000.0)
    assert "not flyable" in info["goal_note"] and "11000 m from the goal" in info["goal_note"]
    # the same path with the goal downstream of its last vertex: the last leg is flown
    goal = np.array([20_000.0, 900.0])
    out_xy, out_t, info = _to_exact_goal(graph, cost, xy, t, goal, 1)
    np.testing.assert_array_equal(out_xy[-1], goal)
    assert info["goal_reached"] is True and math.isfinite(out_t[-1]) and out_t[-1] > t[len(out_xy) - 2]
