"""Driver layer: interface, closed forms, seafloor, GPS (no mocks, real fields)."""

from __future__ import annotations

import math

import pytest

from drivers.environment import Environment
from drivers.sensing import SENSED
from drivers.simdrvr import SimDriver
from drivers.state import StartState
from drivers.vehicle import comet, paper_glider
from simstack.geo import LocalFrame
from simstack.ocean import UniformCurrent

FRAME = LocalFrame(54.0, 7.0)


def yo(d: SimDriver, n: int, dt: float, top: float = 5.0, bottom: float = 40.0, fin: float = 0.0):
    """A crude bang-bang yo controller (what the flight software does, minimally)."""
    d.actuate({"c_de_oil_vol": -230.0, "c_battpos": 0.42, "c_fin": fin})
    rows = []
    for _ in range(n):
        s = d.sense()
        if s["m_depth"] >= bottom and d.pump.target < 0:
            d.actuate({"c_de_oil_vol": 230.0})
        elif s["m_depth"] <= top and d.pump.target > 0:
            d.actuate({"c_de_oil_vol": -230.0})
        d.advance(dt)
        rows.append((d.t - d.t_start, d.z, d.x, d.y, d.psi))
    return rows


def test_interface_names():
    d = SimDriver(comet(), Environment(UniformCurrent(0, 0), FRAME, water_depth_m=100.0), StartState())
    s = d.sense()
    for k in ("m_present_time", "m_depth", "m_pressure", "m_pitch", "m_roll", "m_heading", "m_fin", "m_battpos",
              "m_de_oil_vol", "m_ballast_pumped", "m_altitude", "m_water_depth", "m_gps_lat", "m_gps_lon",
              "m_gps_status", "m_vacuum", "m_battery"):
        assert k in s and isinstance(s[k], float), k
    assert not any(k.startswith("xs_") for k in s)
    t = d.truth()
    for k in ("xs_present_time", "xs_lat", "xs_lon", "xs_x_lmc", "xs_y_lmc", "xs_depth", "xs_water_vx",
              "xs_water_vy", "xs_speed", "xs_w", "xs_glide_angle", "xs_aoa", "xs_water_depth"):
        assert k in t, k
    assert t["xs_lat"] == pytest.approx(5400.0) and t["xs_lon"] == pytest.approx(700.0)


def test_sense_gives_the_sensed_names_fresh_each_call_with_the_battery_it_charged():
    """sense() fills a copy of a template: the keys are SENSED in order, every call a new mapping (a caller
    may keep one), and its battery readings are the pack's own (the properties, an independent formula)."""
    d = SimDriver(comet(), Environment(UniformCurrent(0, 0), FRAME, water_depth_m=100.0), StartState())
    d.actuate({"c_de_oil_vol": -230.0, "c_battpos": 0.42, "c_fin": 0.2})
    kept = []
    for _ in range(30):
        s = d.sense()
        assert tuple(s) == SENSED
        b = d.battery
        assert (s["m_battery"], s["m_coulomb_amphr_total"], s["m_coulomb_current"],
                s["m_lithium_battery_relative_charge"]) == (b.m_battery, b.m_coulomb_amphr_total,
                                                           b.m_coulomb_current, b.m_lithium_battery_relative_charge)
        kept.append((s, dict(s)))
        d.advance(4.0)
    assert all(s == copy for s, copy in kept) and len({id(s) for s, _ in kept}) == len(kept)
    assert kept[-1][0]["m_coulomb_amphr_total"] > kept[1][0]["m_coulomb_amphr_total"] > 0.0


def test_uniform_current_closed_form():
    """Uniform current, zero fin: position = start + current*t + through-water track along a fixed heading."""
    u, v = 0.13, -0.07
    veh = comet().with_(roll_offset_rad=0.0)  # no heel: zero fin means no turn
    d = SimDriver(veh, Environment(UniformCurrent(u, v), FRAME, water_depth_m=1000.0),
                  StartState(heading_rad=math.radians(60.0)))
    d.actuate({"c_de_oil_vol": -230.0, "c_battpos": 0.42})
    for _ in range(500):
        d.advance(4.0)
    # the heading never changes with zero fin
    assert d.psi == pytest.approx(math.radians(60.0), abs=1e-12)
    # zero current run with the same vehicle gives the through-water part
    d0 = SimDriver(veh, Environment(UniformCurrent(0.0, 0.0), FRAME, water_depth_m=1000.0),
                   StartState(heading_rad=math.radians(60.0)))
    d0.actuate({"c_de_oil_vol": -230.0, "c_battpos": 0.42})
    for _ in range(500):
        d0.advance(4.0)
    T = d.t - d.t_start
    assert d.x - d0.x == pytest.approx(u * T, abs=1e-9)
    assert d.y - d0.y == pytest.approx(v * T, abs=1e-9)
    assert d.z == pytest.approx(d0.z, abs=1e-12)
    assert math.atan2(d0.x, d0.y) == pytest.approx(math.radians(60.0), abs=1e-9)


def test_seafloor_and_altimeter():
    d = SimDriver(comet(), Environment(UniformCurrent(0.1, 0), FRAME, water_depth_m=30.0), StartState())
    d.actuate({"c_de_oil_vol": -230.0, "c_battpos": 0.42})
    alts = []
    for _ in range(400):
        d.advance(4.0)
        assert d.z <= 30.0 + 1e-12
        alts.append(d.sense()["m_altitude"])
    assert d.z == pytest.approx(30.0)
    assert d.on_bottom
    x = d.x
    d.advance(4.0)
    assert d.x == x  # sitting on the bottom: no drift
    assert d.sense()["m_altitude"] == pytest.approx(0.0)
    assert alts[0] == -1.0  # shallower than the altimeter's minimum depth


def test_gps_only_at_surface_after_acquisition():
    env = Environment(UniformCurrent(0, 0), FRAME, water_depth_m=100.0, gps_acquire_s=40.0)
    d = SimDriver(comet(), env, StartState(x_m=100.0, y_m=-200.0))
    assert d.sense()["m_gps_status"] != 0
    d.actuate({"c_gps_on": 1})
    for _ in range(9):
        d.advance(4.0)
        assert d.sense()["m_gps_status"] != 0
    d.advance(4.0)
    s = d.sense()
    assert s["m_gps_status"] == 0
    lat, lon = FRAME.to_latlon(100.0, -200.0)
    from simstack.geo import ddmm_to_deg
    assert ddmm_to_deg(s["m_gps_lat"]) == pytest.approx(float(lat), abs=1e-9)
    assert ddmm_to_deg(s["m_gps_lon"]) == pytest.approx(float(lon), abs=1e-9)
    # dive: no fix under water
    d.actuate({"c_de_oil_vol": -230.0})
    for _ in range(30):
        d.advance(4.0)
    assert d.z > 1.0 and d.sense()["m_gps_status"] != 0


def test_bad_input_is_reported():
    d = SimDriver(comet(), Environment(UniformCurrent(0, 0), FRAME), StartState())
    with pytest.raises(ValueError, match="c_heading"):
        d.actuate({"c_heading": 1.0})
    with pytest.raises(ValueError, match="finite"):
        d.actuate({"c_fin": float("nan")})
    with pytest.raises(ValueError, match="dt"):
        d.advance(0.0)
    with pytest.raises(ValueError, match="water_depth_m"):
        Environment(UniformCurrent(0, 0), FRAME, water_depth_m=-5.0)


def test_presets_build():
    for v in (comet(), paper_glider()):
        assert v.glide_table().min_pitch_rad < math.radians(15)


def _yo_driver() -> SimDriver:
    d = SimDriver(comet(), Environment(UniformCurrent(0.1, 0.05), LocalFrame(54.3, 7.4), water_depth_m=200.0),
                  StartState(depth_m=30.0, pumped_cc=-233.0, battpos_in=0.405))
    d.actuate({"c_de_oil_vol": -233.0})
    return d


def test_advance_with_a_schedule_flies_as_advancing_to_each_command():
    """advance(dt, [(offset, commands)]) = advance(offset); actuate(commands); advance(rest), to a millimetre
    over half an hour of yos with a fin command every cycle and a pump flip every 60 (the boundary is an
    ordinary sub-step end instead of a full step's end: sub-millimetre differences, not none)."""
    a, b = _yo_driver(), _yo_driver()
    for k in range(400):
        cmds = {"c_fin": 0.05 * math.sin(k / 7.0)}
        if k % 60 == 30:
            cmds["c_de_oil_vol"] = 233.0 if (k // 60) % 2 == 0 else -233.0
        a.advance(4.466, [(3.03, cmds)])
        b.advance(3.03)
        b.actuate(cmds)
        b.advance(4.466 - 3.03)
    assert a.t == b.t
    assert abs(a.z - b.z) < 1e-3 and math.hypot(a.x - b.x, a.y - b.y) < 1e-2
    assert a.z != b.z or a.x != b.x  # two paths, really (not the same code)
    assert 20.0 < max(a.z, b.z) < 200.0


@pytest.mark.parametrize("schedule", [[(5.0, {"c_fin": 0.1})], [(-1.0, {"c_fin": 0.1})],
                                      [(3.0, {"c_fin": 0.1}), (1.0, {"c_fin": 0.0})]])
def test_advance_schedule_outside_the_step_is_refused(schedule):
    d = _yo_driver()
    before = (d.t, d.z, d.x, d.y, d.fin.target)
    with pytest.raises(ValueError, match="schedule offsets"):
        d.advance(4.0, schedule)
    assert (d.t, d.z, d.x, d.y, d.fin.target) == before  # nothing moved
