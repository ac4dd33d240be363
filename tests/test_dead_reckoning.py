"""Dead reckoning: closed forms on synthetic sensor streams, and the glider in still and moving water."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.vehicle import paper_glider
from simstack.control.dead_reckoning import (AWAITING_DIVE, AWAITING_FIX, AWAITING_POSTFIX, MISSION_START,
                                             UNDERWATER, DeadReckoning)
from simstack.geo import PAPER_ORIGIN
from simstack.glidersim.runner import fly
from simstack.glidersim.tactical import straight_mission, tactical_data
from simstack.ocean import UniformCurrent


def _glide(dr: DeadReckoning, n: int, dt: float, w: float, pitch: float, heading: float, z0: float = 10.0,
           cc: bool = False) -> float:
    z = z0
    for _ in range(n):
        dr.step(dt, z, z + w * dt, pitch, pitch, heading, heading, False, cc)
        z += w * dt
    return z


def test_steady_dive_closed_form():
    """Speed |w| / tan|pitch| along the compass heading: x = v sin(h) t, y = v cos(h) t."""
    dr = DeadReckoning()
    dr.fix(0.0, 0.0, 0.0, False)
    dr.ready_to_dive()
    dr.dived()
    w, pitch, h = 0.17, math.radians(-26.0), math.radians(128.0)
    _glide(dr, 250, 4.0, w, pitch, h)
    v = w / math.tan(math.radians(26.0))
    t = 1000.0
    assert dr.state == UNDERWATER
    assert dr.speed == pytest.approx(v, rel=1e-12)
    assert dr.x == pytest.approx(v * math.sin(h) * t, rel=1e-9)
    assert dr.y == pytest.approx(v * math.cos(h) * t, rel=1e-9)


def test_assumed_angle_of_attack_steepens_the_path():
    """m_speed = |w| / tan(|pitch| + u_angle_of_attack), as comet's logs show."""
    aoa = math.radians(2.5)
    dr = DeadReckoning(angle_of_attack_rad=-aoa)  # the sign is the glider's; the magnitude counts
    dr.fix(0.0, 0.0, 0.0, False)
    dr.ready_to_dive()
    dr.dived()
    _glide(dr, 10, 4.0, 0.17, math.radians(-26.0), 0.0)
    assert dr.speed == pytest.approx(0.17 / math.tan(math.radians(26.0) + aoa), rel=1e-12)


def test_climb_counts_like_a_dive_and_an_inflection_gives_no_speed():
    dr = DeadReckoning(min_pitch_rad=0.05)
    dr.fix(0.0, 0.0, 0.0, False)
    dr.ready_to_dive()
    dr.dived()
    _glide(dr, 10, 4.0, -0.2, math.radians(25.0), 0.0)
    v = 0.2 / math.tan(math.radians(25.0))
    assert dr.y == pytest.approx(v * 40.0, rel=1e-9)
    # an inflection: still nose-up but sinking -- no speed (comet logs m_speed 0 there), no movement
    _glide(dr, 2, 4.0, 0.05, math.radians(3.0), 0.0)
    assert dr.speed == 0.0
    assert dr.y == pytest.approx(v * 40.0, rel=1e-9)
    # no depth change: no speed
    _glide(dr, 1, 4.0, 0.0, math.radians(-20.0), 0.0)
    assert dr.speed == 0.0
    # too flat to trust
    _glide(dr, 1, 4.0, 0.01, math.radians(-2.0), 0.0)
    assert dr.speed == 0.0


def test_heading_is_averaged_across_north():
    """359 deg -> 1 deg over a cycle is a heading of 0 deg, not 180."""
    dr = DeadReckoning()
    dr.fix(0.0, 0.0, 0.0, False)
    dr.ready_to_dive()
    dr.dived()
    p = math.radians(-26.0)
    dr.step(4.0, 10.0, 10.8, p, p, math.radians(359.0), math.radians(1.0), False, False)
    assert dr.x == pytest.approx(0.0, abs=1e-9)
    assert dr.y > 0


def test_states_and_water_velocity_estimate():
    """fix -> dive -> surface -> fix: water velocity = (fix - DR) / time since the last fix."""
    dr = DeadReckoning()
    assert dr.state == MISSION_START
    dr.fix(100.0, 5.0, 7.0, False)
    assert dr.state == AWAITING_POSTFIX
    dr.ready_to_dive()
    assert dr.state == AWAITING_DIVE
    dr.dived()
    _glide(dr, 500, 4.0, 0.17, math.radians(-26.0), math.radians(90.0))
    dr.surfaced(2100.0)
    assert dr.state == AWAITING_FIX
    x_dr, y_dr = dr.x, dr.y
    first = dr.fix(2200.0, x_dr + 210.0, y_dr - 105.0, False)
    assert first and dr.state == AWAITING_POSTFIX
    assert dr.water_vx == pytest.approx(210.0 / 2100.0)
    assert dr.water_vy == pytest.approx(-105.0 / 2100.0)
    assert (dr.x, dr.y) == (x_dr + 210.0, y_dr - 105.0)
    # with current correction the next estimate adds to the old one
    dr.ready_to_dive()
    dr.dived()
    _glide(dr, 100, 4.0, 0.17, math.radians(-26.0), 0.0, cc=True)
    dr.surfaced(2600.0)
    x_dr, y_dr = dr.x, dr.y
    dr.fix(2700.0, x_dr + 50.0, y_dr, True)
    assert dr.water_vx == pytest.approx(0.1 + 50.0 / 500.0)
    assert dr.water_vy == pytest.approx(-0.05)


def test_no_fix_under_water():
    dr = DeadReckoning()
    dr.fix(0.0, 0.0, 0.0, False)
    dr.ready_to_dive()
    dr.dived()
    assert dr.fix(10.0, 99.0, 99.0, False) is False
    assert (dr.x, dr.y) == (0.0, 0.0)


# ------------------------------------------------------------------ with the driver

def _still(**kw):
    return Environment(UniformCurrent(0.0, 0.0), PAPER_ORIGIN, water_depth_m=1000.0, **kw)


@pytest.fixture(scope="module")
def straight_run():
    """8 h on a 30 deg course in still water (paper glider, [5, 100] m)."""
    return fly(straight_mission(heading_deg=30.0), vehicle=paper_glider(), environment=_still(),
               max_mission_s=8 * 3600.0)


def test_zero_current_dr_heading_equals_true_heading(straight_run):
    a = straight_run.arrays
    under = np.flatnonzero(a["x_dr_state"] == 1)
    i0, i1 = under[0], under[-1]
    h_dr = math.degrees(math.atan2(a["m_x_lmc"][i1] - a["m_x_lmc"][i0], a["m_y_lmc"][i1] - a["m_y_lmc"][i0]))
    h_true = math.degrees(math.atan2(a["xs_x_lmc"][i1] - a["xs_x_lmc"][i0], a["xs_y_lmc"][i1] - a["xs_y_lmc"][i0]))
    assert abs(h_dr - h_true) < 1.0
    assert abs(h_true - 30.0) < 1.0


def test_zero_current_distance_ratio_equals_tactical_speed_ratio(straight_run):
    """DR / true distance of one run = DR / true speed that the tactical analysis reports (another run)."""
    a = straight_run.arrays
    under = np.flatnonzero(a["x_dr_state"] == 1)
    i0, i1 = under[0], under[-1]
    d_dr = math.hypot(a["m_x_lmc"][i1] - a["m_x_lmc"][i0], a["m_y_lmc"][i1] - a["m_y_lmc"][i0])
    d_true = math.hypot(a["xs_x_lmc"][i1] - a["xs_x_lmc"][i0], a["xs_y_lmc"][i1] - a["xs_y_lmc"][i0])
    tr = tactical_data(hours=8.0)
    assert d_dr / d_true == pytest.approx(tr.v_dr_mps / tr.v_true_mps, rel=0.01)


def test_steady_dr_speed_is_the_pitch_not_the_path(straight_run):
    """In steady glide DR speed / true horizontal speed = tan(glide angle) / tan(|pitch| + u_angle_of_attack):
    the dead reckoning assumes the firmware's angle of attack, the glide has its own."""
    a = straight_run.arrays
    aoa_dr = dict(paper_glider().flight_settings)["u_angle_of_attack"]
    gamma, pitch = a["xs_glide_angle"], a["m_pitch"]
    steady = (a["x_dr_state"] == 1) & (a["m_depth"] > 20) & (a["m_depth"] < 85)
    steady[1:] &= np.abs(np.diff(pitch)) < 1e-6
    assert steady.sum() > 100
    u_true = a["xs_speed"][steady] * np.cos(gamma[steady])
    expected = np.tan(np.abs(gamma[steady])) / np.tan(np.abs(pitch[steady]) + aoa_dr)
    np.testing.assert_allclose(a["m_speed"][steady] / u_true, expected, rtol=2e-3)
    assert np.all(np.abs(a["xs_aoa"][steady]) > 0.005)  # the bias is there because the AoA is not zero


def test_uniform_current_cc_off_shifts_truth_by_current_times_time():
    """Current correction off, no surfacing: the DR track is the still-water one, truth moves by c t."""
    from simstack.glidersim.tactical import straight_mission as sm
    c = (0.12, -0.07)
    kw = dict(vehicle=paper_glider(), max_mission_s=6 * 3600.0)
    still = fly(sm(heading_deg=60.0), environment=_still(), **kw)
    moving = fly(sm(heading_deg=60.0), environment=Environment(UniformCurrent(*c), PAPER_ORIGIN,
                                                                water_depth_m=1000.0), **kw)
    a, b = still.arrays, moving.arrays
    i_dive = int(np.flatnonzero(a["x_dr_state"] == 1)[0])
    i0 = int(np.flatnonzero(b["m_gps_status"][:i_dive] == 0)[-1])  # the last fix: from then on DR is blind
    for k in ("m_x_lmc", "m_y_lmc"):
        np.testing.assert_allclose(b[k][i0:] - b[k][i0], a[k][i0:] - a[k][i0], atol=0.1)  # the bearing to a waypoint 500 km off differs by ~1e-6 rad
    # the last fix before the dive reset DR to the (drifted) truth; from then on the error grows as c t
    t_fix = b["t_s"][i0]
    s_m, s_s = moving.summary(), still.summary()
    t = s_m["end_t_s"] - t_fix
    for k, ck in (("x_m", c[0]), ("y_m", c[1])):
        err_m = s_m["end_true"][k] - s_m["end_dr"][k]
        err_s = s_s["end_true"][k] - s_s["end_dr"][k]
        assert err_m - err_s == pytest.approx(ck * t, rel=0.01)


def test_a_copy_of_the_flight_software_flies_its_own_state():
    """The attributes are views of ``F``: a deep copy (and its dead reckoning) must read and write its own
    copy of ``F``, not the original's."""
    import copy

    from simstack.control.flight import FlightSoftware
    from simstack.control.mission_file import load_mission

    nsb3 = Path(__file__).resolve().parents[1] / "missions" / "comet" / "missions" / "nsb3.mi"
    fs = FlightSoftware.from_mission(load_mission(str(nsb3)), initial_fix=(54.3, 7.4))
    fs.dr.x, fs.m_depth = 5.0, 2.0
    twin = copy.deepcopy(fs)
    twin.dr.x, twin.m_depth = 7.0, 3.0
    assert (fs.dr.x, fs.m_depth, twin.dr.x, twin.m_depth) == (5.0, 2.0, 7.0, 3.0)
    assert twin.dr.F is twin.F and twin.F is not fs.F
