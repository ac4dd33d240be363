"""Vehicle model: the glide equations against an independent solve and gliderflight,
the motors against closed forms, the pitch oscillator against solve_ivp, and the
presets against comet's own logs and the paper's figures."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from drivers.bench_pilot import YoPilot, fly
from drivers.environment import Environment
from drivers.flight import G, steady_glide
from drivers.motors import Motor, MotorConfig
from simstack.dinkum.yo_figures import yo_medians
from drivers.simdrvr import SimDriver
from drivers.state import StartState
from drivers.vehicle import comet, deep_pump, paper_glider
from simstack.geo import LocalFrame
from simstack.ocean import UniformCurrent

ROOT = Path(__file__).resolve().parents[1]


def force_balance(v, b_n, pitch, rho=1025.0):
    """Solve the 2-D force balance for (U, gamma) directly (no eq. (i)/(ii) algebra)."""
    a = v.aw + v.ah

    def f(xv):
        U, gam = xv
        alpha = gam - pitch
        q = 0.5 * rho * v.area_m2 * U * U
        L = q * a * alpha
        D = q * (v.cd0 + v.cd1_value * alpha**2)
        fx = -math.cos(gam) * D + math.sin(gam) * L
        fz = -math.cos(gam) * L - math.sin(gam) * D + b_n
        return [fx, fz]

    g0 = pitch * 1.1
    U, gam = fsolve(f, [0.3, g0], xtol=1e-13)
    return U, gam


@pytest.mark.parametrize("b_n,pitch_deg", [(-2.0, -25.8), (2.3, 25.1), (-3.5, -35.0), (1.0, 18.0), (-0.5, -45.0)])
def test_steady_glide_matches_force_balance(b_n, pitch_deg):
    v = comet()
    s = steady_glide(v.glide_table(), b_n, math.radians(pitch_deg), 1025.0, v.area_m2, v.broadside_cd_area_m2)
    U, gam = force_balance(v, b_n, math.radians(pitch_deg))
    assert not s.stalled
    assert s.speed_mps == pytest.approx(U, rel=1e-4)
    assert s.glide_angle_rad == pytest.approx(gam, abs=1e-5)
    assert s.aoa_rad == pytest.approx(gam - math.radians(pitch_deg), abs=1e-5)
    assert s.w_mps == pytest.approx(-U * math.sin(gam), rel=1e-4)
    # the path is steeper than the body: |gamma| > |pitch|
    assert abs(s.glide_angle_rad) > abs(math.radians(pitch_deg))


def test_steady_glide_matches_gliderflight():
    gf = pytest.importorskip("gliderflight")
    v = comet()
    m = gf.SteadyStateGliderModel(rho0=1025.0)
    m.define(mg=v.mass_kg, Vg=v.volume_m3, Cd0=v.cd0, epsilon=v.compressibility_per_pa,  # 1.2: SI (1/Pa)
             AR=v.aspect_ratio, Omega=v.sweep_rad, S=v.area_m2, ah=v.ah, eOsborne=v.oswald, Cd1_hull=v.cd1_hull)
    n = 40
    pitch = np.radians(np.where(np.arange(n) % 2 == 0, -1, 1) * np.linspace(15, 40, n))
    vbp_cc = np.where(pitch < 0, -1.0, 1.0) * np.linspace(120, 233, n)
    p_bar = np.linspace(0.5, 4.0, n)
    data = dict(time=np.arange(n) * 4.0, pressure=p_bar, pitch=pitch, buoyancy_change=vbp_cc,
                density=np.full(n, 1025.0), dhdt=np.zeros(n))
    m.solve(data)
    tab = v.glide_table()
    for i in range(n):
        z = p_bar[i] * 1e5 / (1025.0 * G)
        fb = G * 1025.0 * (v.volume_m3 * (1 - v.compressibility_per_pa * p_bar[i] * 1e5) + vbp_cc[i] * 1e-6)
        s = steady_glide(tab, fb - v.mass_kg * G, pitch[i], 1025.0, v.area_m2, v.broadside_cd_area_m2)
        assert z > 0
        # gliderflight interpolates its own alpha table (100 nodes): agree to its accuracy
        assert s.speed_mps == pytest.approx(m.U[i], rel=2e-3)
        assert s.aoa_rad == pytest.approx(m.alpha[i], abs=2e-4)


def test_motor_rates_deadband_stop_distance():
    cfg = MotorConfig("pump", -233, 233, 35.0, deadband=5.0, rate_minus=44.0, stop_distance=2.5)
    m = Motor(cfg, -230.5)
    m.command(-227.0)  # inside the deadband: stays off
    assert not m.moving
    m.command(233.0)
    assert m.time_to_target(0.0) == pytest.approx((233 - 2.5 + 230.5) / 35.0)
    t = 0.0
    while m.moving:
        t += m.step(0.3, 0.0)
    assert m.position == pytest.approx(230.5)
    assert t == pytest.approx(461.0 / 35.0)
    m.command(-233.0)
    assert m.time_to_target(0.0) == pytest.approx(461.0 / 44.0)
    dcfg = deep_pump()
    deep = Motor(dcfg, dcfg.minimum)
    deep.command(dcfg.maximum)
    assert deep.rate_at(+1, 10.0) == pytest.approx(dcfg.rate / (1.0 + 10.0 / dcfg.rate_halving_pressure_bar))
    assert deep.rate_at(+1, 10.0) < deep.rate_at(+1, 0.0)  # slower at 100 m
    assert deep.rate_at(-1, 10.0) == pytest.approx(dcfg.rate_minus)
    assert Motor(cfg, 999.0).position == 233.0  # clipped to the limits


def test_pitch_oscillator_matches_solve_ivp():
    """The exact per-step pitch solution against an RK45 integration of the same ODE."""
    v = comet()
    env = Environment(UniformCurrent(0, 0), LocalFrame(54, 7), water_depth_m=1000.0)
    d = SimDriver(v, env, StartState(pumped_cc=233.0, battpos_in=0.42))
    d.actuate({"c_de_oil_vol": -233.0})
    ts, ps = [0.0], [d.pitch]
    for _ in range(40):
        d.advance(2.0)
        ts.append(d.t - d.t_start)
        ps.append(d.pitch)
    wn, zeta = v.pitch_wn_rad_s, v.pitch_zeta

    def pump(t):  # the pump's closed-form position (in at 44 cc/s, stops 2.5 cc short)
        return max(233.0 - 44.0 * t, -230.5)

    def rhs(t, y):
        th_s = v.pitch_rad(pump(t), 0.42)
        return [y[1], wn * wn * (th_s - y[0]) - 2 * zeta * wn * y[1]]

    sol = solve_ivp(rhs, (0, ts[-1]), [ps[0], 0.0], t_eval=ts, rtol=1e-10, atol=1e-12, max_step=0.05)
    # the driver holds the static pitch constant over each 1 s sub-step (midpoint): second order
    assert np.max(np.abs(np.array(ps) - sol.y[0])) < math.radians(0.3)
    assert ps[-1] == pytest.approx(v.pitch_rad(-230.5, 0.42), abs=math.radians(0.5))
    assert min(ps) < v.pitch_rad(-230.5, 0.42)  # it overshoots, like comet does


def _comet_logs():
    dbdreader = pytest.importorskip("dbdreader")
    d = dbdreader.MultiDBD(pattern=str(ROOT / "data/comet/from-glider/comet-2019-222-02-15*.dbd"),
                           cacheDir=str(ROOT / "data/comet/cac"))
    t, dep, pit = d.get_sync("m_depth", "m_pitch")
    return yo_medians(t, dep, pit), dep


def test_comet_preset_flies_like_comet():
    """nsb3's yo (50 m or 4 m altitude, climb 3 m, battery 0.405 in, pump +-233 cc) in 42 m of water."""
    data, dep = _comet_logs()
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.2, 7.0), water_depth_m=42.0)
    drv = SimDriver(comet(), env, StartState(pumped_cc=233.0, battpos_in=0.405))
    pilot = YoPilot(dive_to_m=50.0, climb_to_m=3.0, pump_cc=233.0, battpos_in=0.405, altitude_m=4.0)
    out = fly(drv, pilot, 2 * 3600.0, 4.47, keys=("m_depth", "m_pitch", "m_battpos", "m_ballast_pumped"))
    model = yo_medians(out["t"], out["m_depth"], out["m_pitch"])
    for k in data:
        assert model[k] == pytest.approx(data[k], rel=0.10), k
    z = np.array(out["m_depth"])
    assert 40.0 <= z.max() <= 42.6
    assert max(out["m_ballast_pumped"]) == pytest.approx(230.5)
    assert min(out["m_ballast_pumped"]) == pytest.approx(-230.5)


def test_paper_glider_overshoot_and_speeds():
    """Commanded [5, 100] m -> ~[2.5, 102.5] m at 0.382 m/s true, flown by the full simulator
    (the flight software's yo and dead reckoning) as the paper measured them; the DR/true gap
    comes from the angle of attack."""
    tactical = pytest.importorskip("simstack.glidersim.tactical")
    r = tactical.tactical_data(paper_glider(), climb_to_m=5.0, dive_to_m=100.0, hours=8.0,
                               settings=[("u_angle_of_attack", 0.0, "a DR that takes the body for the path")])
    assert r.dive_to_m == pytest.approx(102.48, abs=0.6)
    assert r.climb_to_m == pytest.approx(2.52, abs=0.6)
    assert r.v_true_mps == pytest.approx(0.382, rel=0.03)
    # physics: the path is steeper than the body (alpha ~ 2.4 deg), so a DR from
    # depth rate / tan(pitch) OVER-estimates the horizontal speed
    assert 0.03 < r.true_aoa_rad < 0.05
    assert r.v_dr_mps > r.v_true_mps


def test_dr_with_the_true_angle_of_attack_is_exact():
    """On the straight legs |w| / tan(|pitch| + |alpha|) is the true horizontal speed (closed form)."""
    v = paper_glider()
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(36.0, -70.0), water_depth_m=4000.0)
    drv = SimDriver(v, env, StartState(pumped_cc=340.0))
    pilot = YoPilot(dive_to_m=100.0, climb_to_m=5.0, pump_cc=340.0, battpos_in=None, pitch_rad=math.radians(26))
    out = fly(drv, pilot, 2 * 3600.0, 4.0)
    legs = [r for r in out["truth"] if 20 < r["xs_depth"] < 80 and abs(r["xs_pitch"]) > 0.3]
    assert len(legs) > 500
    for r in legs[::25]:
        uh = abs(r["xs_w"]) / math.tan(abs(r["xs_pitch"]) + abs(r["xs_aoa"]))
        assert uh == pytest.approx(r["xs_u_horizontal"], rel=1e-6)
        assert abs(r["xs_w"]) / math.tan(abs(r["xs_pitch"])) > r["xs_u_horizontal"]
