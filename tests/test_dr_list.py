"""DR waypoint list (Table I), timed heading list, their files, the .ma, and the multi-leg jet path."""


import numpy as np
import pytest

from simstack.control.mission_file import parse_mission_text
from simstack.geo import LocalFrame
from simstack.guidance import (
    DRListFailed,
    GuidanceError,
    PathElement,
    create_dr_list,
    error_function,
    fly_dr_list,
    fly_heading_list,
    goto_list_ma,
    read_dr_list,
    read_heading_list,
    sim_heading,
)
from simstack.ocean import MeanderingJet, UniformCurrent
from simstack.path import PlannedPath
from simstack.guidance.examples import JET_PATH_XY, timed_path
from simstack.tactics import PAPER_DIMENSIONLESS, Tactics

@pytest.fixture(scope="module")
def jet_lists():
    jet = MeanderingJet()
    path = timed_path(jet, JET_PATH_XY, 0.0, PAPER_DIMENSIONLESS)
    lists = {m: create_dr_list(jet, path, PAPER_DIMENSIONLESS, m) for m in ("CALC", "SIM", "OPT")}
    return jet, path, lists


def test_table1_structure_and_simple_sim_reproduces_it(jet_lists):
    jet, path, lists = jet_lists
    for m, dr in lists.items():
        v = dr.v_dr_mps
        step = np.c_[np.cos(dr.headings_rad), np.sin(dr.headings_rad)] * (dr.t_travel_s * v)[:, None]
        assert np.allclose(np.diff(dr.xy_dr, axis=0), step, rtol=1e-12, atol=1e-12)
        assert np.allclose(dr.t_s, np.r_[0.0, np.cumsum(dr.t_travel_s)])
        assert len(dr.heading_results) == path.n_legs and all(h.method == m for h in dr.heading_results)
        s = fly_dr_list(jet, dr.xy_dr, dr.start_time_s, dr.v_dr_mps, dr.v_sim_mps, 0.0, 0.0)
        assert np.allclose(s.leg_end_xy, dr.sim_end_xy, rtol=0, atol=1e-9)
        hl = dr.heading_list()
        h = fly_heading_list(jet, hl.start_xy, hl.start_time_s, hl.t_s, hl.headings_rad, hl.end_t_s,
                             dr.v_sim_mps, 0.0, 0.0)
        assert np.allclose(h.leg_end_xy, dr.sim_end_xy, rtol=0, atol=1e-9)


def test_multi_leg_jet_ordering_of_methods(jet_lists):
    """Paper Table IX: CALC worst, OPT best. OPT's edge over SIM is small at the goal because
    what remains there is the along-track miss (the planned time holds the track; a constant
    heading cannot), which no heading removes."""
    jet, path, lists = jet_lists
    err = {m: dr.position_error for m, dr in lists.items()}
    assert err["OPT"] <= err["SIM"] < err["CALC"], err
    assert err["CALC"] < 0.01 * path.length_m          # all three reach the goal region
    # per element, from the same start, OPT's heading is never worse than SIM's
    dr = lists["OPT"]
    starts = np.vstack([path.xy_m[0], dr.sim_end_xy[:-1]])
    t_abs = dr.start_time_s + dr.t_s
    for i in range(path.n_legs):
        el = PathElement(tuple(starts[i]), tuple(path.xy_m[i + 1]), t_abs[i], t_abs[i + 1], 0.0, 0.0)
        e_opt = error_function(jet, el, dr.headings_rad[i], 0.5)
        e_sim = error_function(jet, el, sim_heading(jet, el, 0.5).heading_rad, 0.5)
        assert e_opt <= e_sim + 1e-12, i


def test_uniform_current_two_speeds_lands_on_every_waypoint():
    f = UniformCurrent(0.08, -0.12)
    tac = Tactics(v_sim_mps=0.382, v_dr_mps=0.342, climb_to_m=2.52, dive_to_m=102.48)
    xy = np.array([[0.0, 0.0], [10e3, 3e3], [18e3, 12e3], [9e3, 20e3]])
    path = timed_path(f, xy, 1000.0, tac)
    for m in ("CALC", "SIM", "OPT"):
        dr = create_dr_list(f, path, tac, m)
        s = fly_dr_list(f, dr.xy_dr, dr.start_time_s, tac.v_dr_mps, tac.v_sim_mps, 2.52, 102.48)
        legs = np.hypot(*np.diff(xy, axis=0).T)
        miss = np.hypot(*(s.leg_end_xy - xy[1:]).T)
        assert np.all(miss < 1e-6 * legs), (m, miss)
        assert abs(dr.time_delay_s) < 1e-6 * path.travel_time_s
        # the DR list is scaled by v_dr / v_sim and offset by the current: not the path itself
        assert np.hypot(*(dr.xy_dr[-1] - xy[-1])) > 1000.0


def test_files_round_trip(tmp_path, jet_lists):
    jet, path, lists = jet_lists
    dr = lists["OPT"]
    dr.origin = LocalFrame(36.0, -70.0)
    p = tmp_path / "dr.csv"
    dr.write(p)
    back = read_dr_list(p)
    assert np.array_equal(back.xy_dr, dr.xy_dr) and np.array_equal(back.t_s, dr.t_s)
    assert np.allclose(back.headings_rad, dr.headings_rad, atol=1e-7)
    assert back.v_dr_mps == dr.v_dr_mps and back.start_time_s == dr.start_time_s
    assert back.origin == dr.origin and back.method == "OPT" and back.meta["bracket"] == "brent"
    hp = tmp_path / "hl.csv"
    dr.heading_list().write(hp)
    hl = read_heading_list(hp)
    assert np.array_equal(hl.t_s, dr.t_s[:-1]) and hl.end_t_s == dr.t_s[-1]
    assert np.allclose(hl.headings_rad, dr.headings_rad, atol=1e-7)
    s = fly_heading_list(jet, hl.start_xy, hl.start_time_s, hl.t_s, hl.headings_rad, hl.end_t_s, 0.5, 0, 0)
    assert np.hypot(*(s.end_xy - dr.sim_end_xy[-1])) < 1e-5


def test_goto_list_ma_parses_as_a_real_mission(tmp_path):
    f = UniformCurrent(0.1, 0.0)
    tac = Tactics(v_sim_mps=0.382, v_dr_mps=0.342, climb_to_m=2.52, dive_to_m=102.48)
    path = timed_path(f, np.array([[0.0, 0.0], [12e3, -9e3], [30e3, -20e3]]), 0.0, tac)
    dr = create_dr_list(f, path, tac, "CALC")
    origin = LocalFrame(54.3, 7.5)
    ma = goto_list_ma(dr, origin)
    mi = "behavior: goto_list\n    b_arg: args_from_file(enum) 20\n"
    mission = parse_mission_text(mi, {"goto_l20.ma": ma}, name="drtest")
    (beh,) = mission.find("goto_list")
    assert beh["num_waypoints"] == 2 and beh["num_legs_to_run"] == 2
    assert beh["initial_wpt"] == 0 and beh["list_stop_when"] == 7
    assert 10 <= beh["list_when_wpt_dist"] <= 500
    lonlat = beh.waypoints_lonlat_deg()
    x, y = origin.to_xy(lonlat[:, 1], lonlat[:, 0])
    assert np.allclose(np.c_[x, y], dr.xy_dr[1:], atol=0.3)   # DDMM.mmmm: 0.0001' is 0.19 m
    with pytest.raises(GuidanceError, match="origin"):
        goto_list_ma(dr, None)


def test_impassable_path_fails_clearly():
    f = UniformCurrent(0.0, 0.6)
    tac = Tactics(0.5, 0.5, 0.0, 10.0)
    path = PlannedPath([[0.0, 0.0], [1000.0, 0.0]], [0.0, 3000.0])
    with pytest.raises(DRListFailed, match="element 1.*cannot hold"):
        create_dr_list(f, path, tac, "OPT")


@pytest.mark.parametrize(
    "text,match",
    [
        ("x_m,y_m\n0,0\n1,1\n", r"dr.csv:1: expected DR list header"),
        ("# v_dr_mps: 0.3\n# start_time_s: 0\nx_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m\n0,0,0,,,\n", "at least one waypoint"),
        ("# v_dr_mps: 0.3\n# start_time_s: 0\nx_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m\n0,0,0,,,\n0,0,5,90,0,10\n",
         r"dr.csv:5: DR waypoint repeats"),
        ("# v_dr_mps: 0.3\n# start_time_s: 0\nx_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m\n0,0,0,,,\nnan,0,5,90,0,10\n",
         r"dr.csv:5: x_m must be finite"),
        ("# v_dr_mps: 0.3\n# start_time_s: 0\nx_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m\n0,0,0,,,\n1,0,5,90,20,10\n",
         r"dr.csv:5: .*deeper"),
        ("# v_dr_mps: -1\n# start_time_s: 0\nx_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m\n0,0,0,,,\n1,0,5,90,0,10\n",
         r"dr.csv:1: v_dr_mps must be a positive"),
        ("# start_time_s: 0\nx_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m\n0,0,0,,,\n1,0,5,90,0,10\n",
         r"missing '# v_dr_mps"),
    ],
)
def test_bad_dr_list_files(tmp_path, text, match):
    p = tmp_path / "dr.csv"
    p.write_text(text)
    with pytest.raises(GuidanceError, match=match):
        read_dr_list(p)


def test_bad_heading_list_files(tmp_path):
    p = tmp_path / "hl.csv"
    head = "# start_time_s: 0\n# start_x_m: 0\n# start_y_m: 0\n"
    p.write_text(head + "# end_t_s: 100\nt_s,heading_deg\n5,90\n")
    with pytest.raises(GuidanceError, match=r"hl.csv:6: the first heading must start at t_s = 0"):
        read_heading_list(p)
    p.write_text(head + "# end_t_s: 10\nt_s,heading_deg\n0,90\n20,80\n")
    with pytest.raises(GuidanceError, match="end_t_s"):
        read_heading_list(p)
    p.write_text(head + "# end_t_s: 100\nt_s,heading_deg\n0,90\n0,80\n")
    with pytest.raises(GuidanceError, match=r"hl.csv:7: t_s must increase"):
        read_heading_list(p)
    p.write_text(head + "t_s,heading_deg\n")
    with pytest.raises(GuidanceError, match="no rows"):
        read_heading_list(p)


def test_table11_like_path_in_the_3d_jet_ordering():
    """Paper Table XII (Simple Simulator): CALC worst, then SIM, OPT best -- also here, on the
    hand-built 11-leg Table XI-like path; a length-weighted SIM mean closes SIM's gap (to within a
    few per cent of OPT: OPT minimises each element's miss from where the glider really is, which
    is not quite the end point's miss after the next elements)."""
    from simstack.guidance.examples import TABLE11_PATH_XY, TABLE11_START_S
    from simstack.ocean import paper_3d_jet
    from simstack.tactics import PAPER_TABLE11

    f = paper_3d_jet()
    path = timed_path(f, TABLE11_PATH_XY, TABLE11_START_S, PAPER_TABLE11)
    err = {m: create_dr_list(f, path, PAPER_TABLE11, m).position_error for m in ("CALC", "OPT")}
    err["SIM"] = create_dr_list(f, path, PAPER_TABLE11, "SIM", sim_mean="samples").position_error
    err["SIM-length"] = create_dr_list(f, path, PAPER_TABLE11, "SIM").position_error  # the default mean
    assert err["OPT"] < err["SIM"] < err["CALC"], err
    assert err["SIM-length"] < err["SIM"], err
    assert err["OPT"] < 1.05 * err["SIM-length"], err
    assert err["OPT"] < 0.001 * path.length_m


def test_format_ddmm_never_prints_60_minutes():
    from simstack.geo import ddmm_to_deg
    from simstack.geo import format_ddmm

    assert format_ddmm(35.0 + 59.999999 / 60) == "3600.0000"
    assert format_ddmm(-70.0 - 59.999999 / 60) == "-7100.0000"
    assert format_ddmm(-0.5) == "-30.0000" and format_ddmm(-1e-9) == "0.0000"
    for deg in (54.123456, -7.654321, 0.25, -179.99):
        assert ddmm_to_deg(float(format_ddmm(deg))) == pytest.approx(deg, abs=1e-4 / 60 / 2 + 1e-12)
