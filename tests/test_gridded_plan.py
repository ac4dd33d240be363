"""Planning and flying on real current files: Cape Hatteras (HYCOM 3-D, its shelf) and the
Mid-Atlantic Bight (24 hourly HF-radar files).

The planned travel times are re-costed independently: each edge's dive is
integrated with scipy's solve_ivp on the interpolated field (ds/dt = the
speed along the track that holds it, eqs 8-9), the depth linear in time over
a dive duration found by root finding -- not the planner's step-size scheme.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from simstack.cli import main
from simstack.ocean import open_currents
from simstack.guidance.field_mission import plan_on_field

DATA = Path(__file__).parent / "data" / "currents"
HATTERAS = DATA / "hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc"
HFR = DATA / "hfradar_maracoos_6km_oi_20190101_hourly"
GOM3D = DATA / "hycom_gom_3d_20201117T11.nc"

ROUTES = {
    "hatteras": (str(HATTERAS), (34.5, -75.1), (35.3, -74.5), "2019-03-07T15:00:00Z"),
    "mab": (str(HFR), (40.0, -73.0), (40.15, -72.8), "2019-01-01T00:00:00Z"),
}


def _edge_time_ivp(field, a, b, t0, v, zc, zd) -> float:
    """One dive a -> b holding the track, depth linear in time over its own duration (fixed point)."""
    L = math.hypot(b[0] - a[0], b[1] - a[1])
    ex, ey = (b[0] - a[0]) / L, (b[1] - a[1]) / L

    def duration(T):
        def rhs(tau, s):  # T None: depth linear in distance (the first guess of the duration)
            z = zc + (zd - zc) * (min(1.0, s[0] / L) if T is None else min(1.0, tau / T))
            cu, cv = field.velocity(a[0] + ex * s[0], a[1] + ey * s[0], z, t0 + tau)
            cp = ex * cu + ey * cv
            return [cp + math.sqrt(cp * cp + v * v - (cu * cu + cv * cv))]

        done = lambda tau, s: s[0] - L  # noqa: E731
        done.terminal = True
        r = solve_ivp(rhs, (0.0, 20 * L / v), [0.0], events=done, rtol=1e-8, atol=1e-4, max_step=L / v / 20)
        return float(r.t_events[0][0])

    if zc == zd or not field.depth_dependent:
        return duration(1.0)
    T1 = duration(None)
    return brentq(lambda T: duration(T) - T, 0.8 * T1, 1.25 * T1, xtol=1e-3)


@pytest.fixture(scope="module", params=sorted(ROUTES))
def route(request, tmp_path_factory):
    name = request.param
    spec, start, goal, when = ROUTES[name]
    out = tmp_path_factory.mktemp(name)
    fp = plan_on_field(spec, start, goal, when, out_dir=out, grid_km=3.0, sectors=2)
    return name, fp, out


def test_route_never_touches_land_or_the_shelf(route):
    name, fp, _ = route
    field = fp.field
    mwd = fp.plan.scenario.current["min_water_depth_m"]
    for which in ("unsmoothed", "smoothed"):
        p = getattr(fp.plan, which)
        xy = p.xy_m
        for a, b in zip(xy[:-1], xy[1:]):
            n = int(math.ceil(math.hypot(*(b - a)) / 100.0)) + 1  # every 100 m
            f = np.linspace(0, 1, n + 1)
            x, y = a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f
            assert field.is_water(x, y).all(), f"{name} {which}: a leg touches land / no data"
            if field.bottom_m is not None:
                assert (np.array([field.water_depth_m(float(u), float(w)) for u, w in zip(x, y)]) >= mwd - 1e-6).all()
    lat, lon = fp.frame.to_latlon(*fp.plan.unsmoothed.xy_m[-1])
    goal = ROUTES[name][2]
    assert abs(lat - goal[0]) < 0.02 and abs(lon - goal[1]) < 0.03  # the goal vertex (3 km grid)


def test_travel_times_recosted_by_independent_integration(route):
    name, fp, _ = route
    field = open_currents(ROUTES[name][0], frame=fp.frame)
    tac = fp.plan.scenario.tactics
    p = fp.plan.unsmoothed  # one edge = one dive
    t = float(p.t_s[0])
    ours = []
    for a, b in zip(p.xy_m[:-1], p.xy_m[1:]):
        dt = _edge_time_ivp(field, a, b, t, tac.v_sim_mps, tac.climb_to_m, tac.dive_to_m)
        ours.append(dt)
        t += dt
    np.testing.assert_allclose(p.leg_times_s, ours, rtol=0.01)
    assert abs(sum(ours) - p.travel_time_s) < 0.01 * p.travel_time_s


def test_json_keeps_plan_keys_and_adds_lat_lon(route, tmp_path, capsys):
    name, fp, _ = route
    spec, start, goal, when = ROUTES[name]
    rc = main(["plan", "--field", spec, "--start", f"{start[0]},{start[1]}", "--goal", f"{goal[0]},{goal[1]}",
               "--start-time", when, "--grid-km", "3", "--sectors", "2", "--out", str(tmp_path), "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("vertices", "edges", "cost_function_calls", "current_model_calls", "computing_time_s", "unsmoothed",
              "smoothed", "start_snap", "goal_snap"):
        assert k in d
    assert d["start"] == list(start) and d["goal"] == list(goal)
    pl = d["smoothed"]["path_lat_lon"]
    assert pl[0][:2] == pytest.approx(list(start), abs=1e-9) and pl[-1][2] == pytest.approx(d["smoothed"]["path"][-1][2])
    assert {Path(f).name for f in d["files"]} == {"path.csv", "dr_list.csv", "goto_l10.ma"}
    assert d["travel_time_s"] if "travel_time_s" in d else d["unsmoothed"]["travel_time_s"] == pytest.approx(
        fp.plan.unsmoothed.travel_time_s, rel=1e-12)


def test_glider_simulator_flies_the_goto_list_in_the_same_field(route, capsys):
    name, fp, out = route
    spec, start, goal, when = ROUTES[name]
    rc = main(["run", str(out / "goto_l10.ma"), "--origin", f"{start[0]},{start[1]}", "--field", spec,
               "--field-t0", repr(fp.plan.scenario.start_time_s / 86400.0), "--json", "--max-hours", "24"])
    assert rc == 0  # the first day of the route, asked for: not a failed run
    s = json.loads(capsys.readouterr().out)
    assert "beached" not in s["end_reason"] and "outside" not in s["end_reason"], s["end_reason"]
    assert s["mission_hours"] > 5.0
    # the glider really went with the water: true track and dead reckoning differ by the current's drift
    assert s["dr_error_m"] > 500.0
    # the DR list flies from the plan's start too (its own origin and field time): the first hour alike
    hour = []
    for mission in ([str(out / "dr_list.csv")], [str(out / "goto_l10.ma"), "--origin", f"{start[0]},{start[1]}",
                                                 "--field-t0", repr(fp.plan.scenario.start_time_s / 86400.0)]):
        assert main(["run", *mission, "--field", spec, "--json", "--max-hours", "1"]) == 0
        hour.append(json.loads(capsys.readouterr().out)["end_true"])
    assert hour[0]["lat"] == pytest.approx(hour[1]["lat"], abs=1e-6)
    assert hour[0]["lon"] == pytest.approx(hour[1]["lon"], abs=1e-6)


def test_a_glider_driven_onto_land_is_beached(tmp_path, capsys):
    """Gulf of Mexico HYCOM 3-D: a waypoint inland, yos 2-8 m over the 20+ m shelf; the run ends 'beached'
    (an event and the summary's end_reason), not a traceback, and exits 1."""
    g = open_currents(GOM3D)
    # a water node with land 10 nodes (~4 km) to the west on the same latitude row
    jj, ii = np.nonzero(g.water[:, 2:] & ~g.water[:, :-2] & (g.bottom_m[:, 2:] > 10.0))
    j, i = jj[len(jj) // 2], ii[len(ii) // 2] + 2
    lat0, lon0 = float(g.lat_deg[j]), float(g.lon_deg[i])
    ma = tmp_path / "goto_l10.ma"
    lon_w = float(g.lon_deg[i - 10])
    from simstack.geo import deg_to_ddmm

    ma.write_text("behavior_name=goto_list\n<start:b_arg>\n b_arg: start_when(enum) 0\n b_arg: num_waypoints(nodim) 1\n"
                  " b_arg: num_legs_to_run(nodim) 1\n b_arg: initial_wpt(enum) 0\n b_arg: list_stop_when(enum) 7\n"
                  " b_arg: list_when_wpt_dist(m) 10\n<end:b_arg>\n<start:waypoints>\n"
                  f"{deg_to_ddmm(lon_w):.4f} {deg_to_ddmm(lat0):.4f}\n<end:waypoints>\n", encoding="utf-8")
    rc = main(["run", str(ma), "--origin", f"{lat0},{lon0}", "--field", str(GOM3D), "--json", "--max-hours", "12",
               "--climb-to", "2", "--dive-to", "8"])
    out = capsys.readouterr()
    s = json.loads(out.out)
    assert s["end_reason"].startswith("beached"), s["end_reason"]
    # a run the world stopped failed: exit 1, the reason in --json and as one line on stderr
    assert rc == 1 and s["failed"] == s["end_reason"], (rc, s["failed"])
    assert out.err.strip() == f"simstack run: failed: {s['end_reason']}", out.err
    # a start on land is bad input: one line, exit 2
    jl, il = np.argwhere(~g.water)[0]
    rc = main(["run", str(ma), "--origin", f"{g.lat_deg[jl]},{g.lon_deg[il]}", "--field", str(GOM3D)])
    err = capsys.readouterr().err
    assert rc == 2 and "beached" in err and len(err.strip().splitlines()) == 1


def test_scenario_current_file_is_relative_to_the_scenario(tmp_path):
    import os

    from simstack.planner.plan import plan_scenario
    from simstack.planner.scenario import ScenarioError, load_scenario

    rel = os.path.relpath(HATTERAS, tmp_path)
    text = f"""format = "simstack-scenario-1"
name = "hatteras"
units = "m"
[area]
x_km = [-21.0, 57.0]
y_km = [-9.0, 90.0]
grid_km = 3.0
sectors = 2
[current]
file = "{rel}"
min_water_depth_m = 102.48
[tactics]
v_sim_mps = 0.382
v_dr_mps = 0.342
climb_to_m = 2.52
dive_to_m = 102.48
[mission]
start_time_s = 0.0
start_km = [0.0, 0.0]
goal_km = [54.0, 87.0]
[origin]
lat_deg = 34.5
lon_deg = -75.1
"""
    sc_file = tmp_path / "hatteras.toml"
    sc_file.write_text(text, encoding="utf-8")
    cwd = os.getcwd()
    os.chdir(tmp_path.parent)  # the file is found relative to the scenario, not to the working folder
    try:
        sc = load_scenario(sc_file)
        res = plan_scenario(sc, smooth=False)
    finally:
        os.chdir(cwd)
    f = sc.make_field()
    g = sc.make_graph()
    X, Y = np.meshgrid(g.xs, g.ys, indexing="ij")
    shallow = f.not_navigable(X, Y, 102.48)
    assert shallow.any() and np.array_equal(g.blocked, shallow)
    assert res.unsmoothed.travel_time_s > 0
    (tmp_path / "bad.toml").write_text(text.replace(rel, "missing.nc"), encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"bad.toml:\d+: \[current\] file: .*missing.nc: no such file"):
        load_scenario(tmp_path / "bad.toml")
    (tmp_path / "noorigin.toml").write_text(text.split("[origin]")[0], encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"needs \[origin\]"):
        load_scenario(tmp_path / "noorigin.toml")


def test_dr_list_and_simple_sim_take_the_file(route, tmp_path, capsys):
    """dr-list on the written path.csv (its origin from the file) and simple-sim of the result, both --field FILE."""
    name, fp, out = route
    spec = ROUTES[name][0]
    dr = tmp_path / "dr.csv"
    assert main(["dr-list", str(out / "path.csv"), "--field", spec, "-o", str(dr), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["position_error"] < 500.0  # the Simple Simulator's OPT end point near the planned goal (m)
    assert main(["simple-sim", str(dr), "--field", spec, "--path", str(out / "path.csv"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["position_error"] == pytest.approx(d["position_error"], abs=1.0)
    rc = main(["dr-list", str(out / "path.csv"), "--field", "nosuchfile.nc", "-o", str(dr)])
    assert rc == 2 and "nosuchfile.nc: no such file" in capsys.readouterr().err
