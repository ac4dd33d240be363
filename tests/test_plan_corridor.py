"""The graph covers a corridor around start and goal, not the file (issue 25).

A Long Island route on the full CMEMS North Atlantic file built the graph over 661 x 1441 nodes and was
killed after 22 minutes. Here on the CMEMS extract (1000 x 1000 km around the Gulf Stream), a 60 km route
off Nantucket: the corridor's graph is a small fraction of the file's, and its plan is the plan made
over the whole file; a corridor too narrow for the route grows until the path no longer runs along a side.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from simstack.guidance.field_mission import plan_on_field
from simstack.planner import field_plan
from simstack.planner.astar import astar_tve, make_edge_cost
from simstack.planner.graph import grid_shape

CMEMS = Path(__file__).parent / "data" / "currents" / "cmems_glo12_anfc_P1D_20240101_natl_surface_extract.nc"
START, GOAL, WHEN = (40.3, -70.2), (40.6, -69.6), "2024-01-01T00:00:00Z"


def test_the_graph_follows_the_route_and_plans_as_over_the_whole_file():
    fp = plan_on_field(str(CMEMS), START, GOAL, WHEN, out_dir=None, grid_km=4.0, smooth=False)
    c = fp.corridor
    assert c["tries"] == 1 and not c["whole_file"]
    sc_all, field = field_plan.field_scenario(str(CMEMS), START, GOAL, WHEN, grid_km=4.0, smooth=False)
    nx, ny = grid_shape(sc_all.x_range_m, sc_all.y_range_m, sc_all.grid_m)
    assert fp.plan.vertices < 0.05 * nx * ny  # the corridor, not the file
    graph = sc_all.make_graph()
    tac = sc_all.tactics
    cost = make_edge_cost(sc_all.make_field(), tac.v_sim_mps, tac.climb_to_m, tac.dive_to_m, sc_all.n_segments,
                          sc_all.accuracy, depth_profile=sc_all.depth_profile)
    whole = astar_tve(graph, sc_all.make_field(), sc_all.start_m, sc_all.goal_m, sc_all.start_time_s,
                      tac.v_sim_mps, tac.climb_to_m, tac.dive_to_m, n_segments=sc_all.n_segments,
                      accuracy=sc_all.accuracy, edge_cost=cost)
    assert fp.plan.unsmoothed.travel_time_s == pytest.approx(whole.travel_time_s, rel=1e-9)


def test_a_corridor_too_narrow_grows(monkeypatch):
    wide = plan_on_field(str(CMEMS), START, GOAL, WHEN, out_dir=None, grid_km=4.0, smooth=False)
    monkeypatch.setattr(field_plan, "CORRIDOR_MARGIN", 0.0)
    monkeypatch.setattr(field_plan, "CORRIDOR_MIN_STEPS", 1)
    fp = plan_on_field(str(CMEMS), START, GOAL, WHEN, out_dir=None, grid_km=4.0, smooth=False)
    assert fp.corridor["tries"] > 1 and fp.corridor["margin_m"] > 4000.0
    assert fp.plan.unsmoothed.travel_time_s == pytest.approx(wide.plan.unsmoothed.travel_time_s, rel=1e-9)


def test_an_edge_that_clips_a_land_cells_corner_is_blocked():
    """A leg passing 35 m inside the corner of a land cell of the CMEMS extract (its nearest-node cell):
    sampling every 500 m missed it and the Long Island path crossed land twice; each cell the leg
    crosses is tested now. The truth: the same leg sampled every metre."""
    import numpy as np

    from simstack.ocean import open_currents
    from simstack.planner.graph import GridGraph
    from simstack.planner.scenario import land_obstacles

    g = open_currents(CMEMS)
    w = g.water
    jj, ii = np.nonzero(~w[:-1, :-1] & w[1:, :-1] & w[:-1, 1:] & w[1:, 1:])  # land with water N, E, NE
    j, i = jj[len(jj) // 2], ii[len(ii) // 2]
    cx, cy = 0.5 * (g.x_m[i] + g.x_m[i + 1]), 0.5 * (g.y_m[j] + g.y_m[j + 1])  # the land cell's NE corner
    a, b = np.array([cx - 1000.0, cy + 965.0]), np.array([cx + 3965.0, cy - 4000.0])  # x + y = cx + cy - 35 m
    f = np.linspace(0.0, 1.0, 4001)
    fine = g.is_water(a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f)
    assert fine[0] and fine[-1] and not fine.all()  # on land for a few metres only
    f = np.linspace(0.0, 1.0, 13)  # every ~590 m: all in water
    assert g.is_water(a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f).all()
    x0, x1, y0, y1 = g.bounds_xy_m
    graph = GridGraph((x0, x1), (y0, y1), 20_000.0, sectors=1, obstacles=land_obstacles(g))
    assert graph.segment_blocked(a, b)
    assert not graph.segment_blocked(a + 50.0, b + 50.0)  # 100 m further out: x + y = cx + cy + 65 m
