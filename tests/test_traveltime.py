"""TRAVELTIME against closed forms and an independent high-accuracy integration.

References that do not share code with the scheme under test:
- uniform current: t = |d| / (c·ê + sqrt(V^2 - (c×ê)^2)), heading from eq 10
  (both depth profiles: depth cannot matter there);
- the 3-D jet, depth linear in distance: scipy's solve_ivp (rtol 1e-10) of
  dt/ds = 1 / v_path_ef(s, t) along the segment, split at the 15 m kink of
  the wind layer;
- the 3-D jet, depth linear in time (the default): solve_ivp (rtol 1e-10) of
  ds/dt = v_path_ef(s, z(t), t) with z(t) = zc + (zd - zc) (t - t_k) / T,
  and the dive duration T found by root finding (brentq) so that the dive
  ends exactly at the segment end: the exact time-linear dive, no fixed point.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from simstack.ocean import UniformCurrent, paper_3d_jet
from simstack.planner.traveltime import (
    DEFAULT_ACCURACY,
    depth_matters,
    element_travel_time,
    segment_travel_time,
)
from simstack.tactics import PAPER_TABLE11, Tactics

DAY = 86_400.0
V = PAPER_TABLE11.v_sim_mps
ZC, ZD = PAPER_TABLE11.climb_to_m, PAPER_TABLE11.dive_to_m


def closed_form_time(d, c, v):
    d = np.asarray(d, float)
    L = np.hypot(*d)
    e = d / L
    along = e @ c
    cross = e[0] * c[1] - e[1] * c[0]
    return L / (along + math.sqrt(v * v - cross * cross))


def _true_speed(u, v, e, V):
    """v_path_ef written independently: along + sqrt(V^2 - cross^2)."""
    along = e[0] * u + e[1] * v
    cross = e[0] * v - e[1] * u
    return along + math.sqrt(V * V - cross * cross)


def reference_element_time(field, x0, x1, t0, V, zc, zd, n_segments=1, z_kink=15.0):
    """solve_ivp of dt/ds along each segment; the wind-layer kink is a breakpoint."""
    x0, x1 = np.asarray(x0, float), np.asarray(x1, float)
    D = x1 - x0
    L = float(np.hypot(*D))
    e = D / L
    Ls = L / n_segments
    t = float(t0)
    for k in range(n_segments):

        def rhs(s, tt, k=k):
            frac = (k + s / Ls) / n_segments
            p = x0 + frac * D
            z = zc + (zd - zc) * (s / Ls)
            u, v = field._velocity(*np.broadcast_arrays(*(np.float64(a) for a in (p[0], p[1], z, tt[0]))))
            return [1.0 / _true_speed(float(u), float(v), e, V)]

        pieces = [0.0, Ls]
        if zc < z_kink < zd:
            pieces = [0.0, (z_kink - zc) / (zd - zc) * Ls, Ls]
        for a, b in zip(pieces[:-1], pieces[1:]):
            sol = solve_ivp(rhs, (a, b), [t], rtol=1e-10, atol=1e-6)
            assert sol.success
            t = float(sol.y[0, -1])
    return t - t0


@pytest.mark.parametrize(
    "d, c",
    [
        ((5000.0, 0.0), (0.2, 0.0)),
        ((5000.0, 0.0), (-0.3, 0.1)),
        ((-15000.0, 10000.0), (-0.25, 0.2)),
        ((-15000.0, 10000.0), (0.15, -0.1)),  # head current, still passable
        ((3000.0, -9000.0), (0.0, 0.37)),
        ((1.0, 1.0), (-0.1, -0.1)),
    ],
)
@pytest.mark.parametrize("profile", ["time", "distance"])
def test_uniform_current_matches_closed_form(d, c, profile):
    field = UniformCurrent(*c)
    x0 = np.array([1234.0, -567.0])
    r = segment_travel_time(field, x0, x0 + d, 2.378 * DAY, V, ZC, ZD, depth_profile=profile)
    assert r.passable
    expected = closed_form_time(d, np.array(c), V)
    assert r.t_travel_s == pytest.approx(expected, rel=1e-9)
    # heading (eq 10-11): the water velocity V(cos phi, sin phi) plus the current
    # must point along the track with the closed-form ground speed
    L = math.hypot(*d)
    e = np.array(d) / L
    for phi in r.headings_rad:
        ground = V * np.array([math.cos(phi), math.sin(phi)]) + np.array(c)
        assert np.allclose(ground, e * L / expected, atol=1e-12)
    assert r.current_calls == field.calls == 1 + r.n_accepted + r.n_rejected
    # an element cut into dives: same total in a uniform current
    tac = Tactics(v_sim_mps=V, v_dr_mps=0.342, climb_to_m=ZC, dive_to_m=ZD)
    el = element_travel_time(field, x0, x0 + d, 2.378 * DAY, tac, n_segments=7, depth_profile=profile)
    assert el.t_travel_s == pytest.approx(expected, rel=1e-9)
    assert el.segment_times_s.shape == (7,)
    assert np.allclose(el.segment_times_s, expected / 7, rtol=1e-9)
    assert len(el.headings_rad) == sum(len(h) for h in el.segment_headings_rad)


def _jet_edges(n, seed):
    """Random Table XI-like edges (5 km grid offsets, 3-sector) in the 3-D jet."""
    rng = np.random.default_rng(seed)
    offs = [(1, 0), (1, 1), (3, 2), (2, -3), (-1, 3), (3, -1), (0, -1), (-2, -1)]
    out = []
    field = paper_3d_jet()
    while len(out) < n:
        p = rng.uniform([-100e3, -100e3], [150e3, 50e3])
        q = p + 5000.0 * np.array(offs[len(out) % len(offs)])
        t0 = 2.378 * DAY + rng.uniform(0, 2) * DAY
        if element_travel_time(field, p, q, t0, PAPER_TABLE11).passable:
            out.append((p, q, t0))
    return out


def reference_time_linear(field, x0, x1, t0, V, zc, zd, n_segments=1, z_kink=15.0):
    """The exact time-linear dives: per segment, solve_ivp of ds/dt with depth
    linear in time over T, and brentq for the T at which the dive ends at the
    segment end (the wind-layer kink, reached at a known time, is a breakpoint)."""
    x0, x1 = np.asarray(x0, float), np.asarray(x1, float)
    D = x1 - x0
    L = float(np.hypot(*D))
    e = D / L
    Ls = L / n_segments
    t = float(t0)
    for k in range(n_segments):
        pk = x0 + (k / n_segments) * D

        def arrival(T, tk=t, pk=pk):
            def rhs(tt, y):
                z = zc + (zd - zc) * min(1.0, (tt - tk) / T)
                p = pk + min(y[0], Ls) * e
                u, v = field._velocity(*np.broadcast_arrays(*(np.float64(a) for a in (p[0], p[1], z, tt))))
                return [_true_speed(float(u), float(v), e, V)]

            def end(tt, y):
                return y[0] - Ls

            end.terminal = True
            y, ta = [0.0], tk
            tb = tk + (z_kink - zc) / (zd - zc) * T if zc < z_kink < zd else tk
            for a, b in ((ta, tb), (tb, tk + 3.0 * T)):
                if b <= a:
                    continue
                sol = solve_ivp(rhs, (a, b), y, rtol=1e-10, atol=1e-6, events=end)
                assert sol.status >= 0
                if sol.t_events[0].size:
                    return float(sol.t_events[0][0]) - tk
                y = sol.y[:, -1]
            raise AssertionError("segment end not reached in 3 T")

        # bracket around the distance-linear dive's duration: the profiles differ by a few per cent
        T_guess = reference_element_time(field, pk, pk + D / n_segments, t, V, zc, zd, z_kink=z_kink)
        lo, hi = 0.8 * T_guess, 1.25 * T_guess
        T = brentq(lambda T: arrival(T) - T, lo, hi, xtol=1e-7, rtol=1e-13)
        t += T
    return t - t0


def test_jet_default_accuracy_against_solve_ivp():
    """Default accuracy, depth linear in distance: every edge within 1e-3 relative."""
    field = paper_3d_jet()
    errs = []
    for p, q, t0 in _jet_edges(10, seed=1):
        ref = reference_element_time(field, p, q, t0, V, ZC, ZD)
        r = element_travel_time(field, p, q, t0, PAPER_TABLE11, depth_profile="distance")
        errs.append(abs(r.t_travel_s / ref - 1))
    assert max(errs) < 1e-3


def test_jet_converges_to_solve_ivp_with_tight_tolerance():
    """Tight eps and small steps: agreement to 1e-6; the scheme converges to the truth."""
    field = paper_3d_jet()
    for p, q, t0 in _jet_edges(3, seed=2):
        for n in (1, 3):
            ref = reference_element_time(field, p, q, t0, V, ZC, ZD, n_segments=n)
            r = element_travel_time(field, p, q, t0, PAPER_TABLE11, n_segments=n,
                                    eps=1e-5, h_min=1e-4, h0=0.05, h_max=0.05, depth_profile="distance")
            assert abs(r.t_travel_s / ref - 1) < 1e-6


def test_time_linear_default_accuracy_against_exact_dive():
    """Default profile and accuracy: every edge within 1e-3 relative of the exact
    time-linear dive (measured max about 8e-4: the scheme's ~1e-4 to 7e-4 plus the
    fixed point's ~1e-4), and the distance profile is measurably different."""
    field = paper_3d_jet()
    errs, gaps = [], []
    for p, q, t0 in _jet_edges(10, seed=1):
        ref = reference_time_linear(field, p, q, t0, V, ZC, ZD)
        r = element_travel_time(field, p, q, t0, PAPER_TABLE11)
        errs.append(abs(r.t_travel_s / ref - 1))
        gaps.append(abs(reference_element_time(field, p, q, t0, V, ZC, ZD) / ref - 1))
    assert max(errs) < 1e-3
    assert max(gaps) > 5e-3  # the profiles differ by more than the tolerance, so the test can tell them apart


def test_time_linear_converges_to_exact_dive():
    """Tight steps and more fixed-point passes: agreement to 1e-5; the scheme converges."""
    field = paper_3d_jet()
    for p, q, t0 in _jet_edges(2, seed=2):
        for n in (1, 3):
            ref = reference_time_linear(field, p, q, t0, V, ZC, ZD, n_segments=n)
            r = element_travel_time(field, p, q, t0, PAPER_TABLE11, n_segments=n, time_passes=4,
                                    eps=1e-5, h_min=1e-4, h0=0.05, h_max=0.05)
            assert abs(r.t_travel_s / ref - 1) < 1e-5


def test_depth_matters_only_where_the_band_reaches_the_wind_layer():
    jet = paper_3d_jet()
    assert depth_matters(jet, ZC, ZD)
    assert not depth_matters(jet, 20.0, 100.0)  # below the 15 m layer
    assert not depth_matters(jet, 5.0, 5.0)  # no dive
    assert not depth_matters(UniformCurrent(0.1, 0.2), ZC, ZD)
    # where it does not matter, the time profile is the one-pass scheme: same numbers, same calls
    p, q, t0 = _jet_edges(1, seed=3)[0]
    a = element_travel_time(paper_3d_jet(), p, q, t0, Tactics(V, 0.342, 20.0, 100.0))
    b = element_travel_time(paper_3d_jet(), p, q, t0, Tactics(V, 0.342, 20.0, 100.0), depth_profile="distance")
    assert a.t_travel_s == b.t_travel_s and a.current_calls == b.current_calls
    # where it does, the time profile costs two passes (pass 1 distance-linear, pass 2 time-linear)
    c = element_travel_time(paper_3d_jet(), p, q, t0, PAPER_TABLE11)
    d = element_travel_time(paper_3d_jet(), p, q, t0, PAPER_TABLE11, depth_profile="distance")
    assert d.current_calls < c.current_calls <= 2 * d.current_calls


def test_cross_current_too_strong_is_impassable_not_nan():
    field = UniformCurrent(0.0, 0.5)  # 0.5 m/s northward, vehicle 0.382 m/s, track east
    r = segment_travel_time(field, (0.0, 0.0), (5000.0, 0.0), 0.0, V, ZC, ZD)
    assert not r.passable and r.t_travel_s == math.inf
    assert "cannot hold the track" in r.message


def test_head_current_too_strong_is_impassable():
    field = UniformCurrent(-0.5, 0.0)
    r = segment_travel_time(field, (0.0, 0.0), (5000.0, 0.0), 0.0, V, ZC, ZD)
    assert not r.passable and r.t_travel_s == math.inf
    el = element_travel_time(field, (0.0, 0.0), (5000.0, 0.0), 0.0, PAPER_TABLE11, n_segments=3)
    assert not el.passable and el.t_travel_s == math.inf
    assert el.segment_times_s[-1] == math.inf


def test_impassable_part_way_along_the_jet():
    """Crossing the jet core northward: its ~1 m/s eastward core beats 0.382 m/s."""
    field = paper_3d_jet()
    r = segment_travel_time(field, (0.0, -150e3), (0.0, 150e3), 2.378 * DAY, V, ZC, ZD)
    assert not r.passable and r.t_travel_s == math.inf
    assert r.n_accepted > 0  # it got some way before the core


def test_bad_arguments_are_reported():
    field = UniformCurrent(0.0, 0.0)
    with pytest.raises(ValueError, match="zero length"):
        segment_travel_time(field, (1.0, 1.0), (1.0, 1.0), 0.0, V, ZC, ZD)
    with pytest.raises(ValueError, match="v_mps"):
        segment_travel_time(field, (0.0, 0.0), (1.0, 1.0), 0.0, -1.0, ZC, ZD)
    with pytest.raises(ValueError, match="h_min"):
        segment_travel_time(field, (0.0, 0.0), (1.0, 1.0), 0.0, V, ZC, ZD, h_min=0.5, h_max=0.1, h0=0.1)
    with pytest.raises(ValueError, match="eps"):
        segment_travel_time(field, (0.0, 0.0), (1.0, 1.0), 0.0, V, ZC, ZD, eps=0.0)
    with pytest.raises(ValueError, match="n_segments"):
        element_travel_time(field, (0.0, 0.0), (1.0, 1.0), 0.0, PAPER_TABLE11, n_segments=0)
    with pytest.raises(ValueError, match="depth_profile"):
        segment_travel_time(field, (0.0, 0.0), (1.0, 1.0), 0.0, V, ZC, ZD, depth_profile="linear")
    with pytest.raises(ValueError, match="time_passes"):
        element_travel_time(field, (0.0, 0.0), (1.0, 1.0), 0.0, PAPER_TABLE11, time_passes=1)
    assert set(DEFAULT_ACCURACY) == {"h0", "h_min", "h_max", "eps", "tau"}


def test_accuracy_is_one_settings_object():
    """The keywords of every TRAVELTIME function are ``Accuracy``'s: checked there, defaults there."""
    from simstack.planner.traveltime import Accuracy

    assert DEFAULT_ACCURACY == {"h0": 0.25, "h_min": 0.01, "h_max": 0.25, "eps": 0.01, "tau": 0.9}
    with pytest.raises(ValueError, match="h_min <= h0 <= h_max"):
        Accuracy(h0=0.3)
    with pytest.raises(ValueError, match="tau must be in"):
        Accuracy(tau=1.5)
    field = UniformCurrent(0.1, 0.0)
    with pytest.raises(TypeError, match="h_mn"):
        segment_travel_time(field, (0.0, 0.0), (1000.0, 0.0), 0.0, V, ZC, ZD, h_mn=0.1)
    # a uniform current along the track: the time is exact whatever the accuracy, the steps are not
    coarse = segment_travel_time(field, (0.0, 0.0), (1000.0, 0.0), 0.0, V, ZC, ZD, h0=0.5, h_max=0.5)
    fine = segment_travel_time(field, (0.0, 0.0), (1000.0, 0.0), 0.0, V, ZC, ZD, h0=0.05, h_max=0.05)
    assert coarse.t_travel_s == pytest.approx(1000.0 / (V + 0.1), rel=1e-12) == fine.t_travel_s
    assert (coarse.n_accepted, fine.n_accepted) == (2, 20)


def test_both_step_controls_are_checked_by_one_rule():
    """TRAVELTIME's Accuracy and the Simple Simulator's StepControl refuse the same settings, each in its
    own words and exception (simstack.limits.check_step_control)."""
    from simstack.guidance.common import GuidanceError
    from simstack.guidance.simple_sim import StepControl
    from simstack.planner.traveltime import Accuracy

    for bad in (dict(h0=0.5, h_min=0.01, h_max=0.25), dict(h_min=0.3, h0=0.2, h_max=0.25), dict(tau=1.2),
                dict(eps=float("nan")), dict(h_max=1.5, h0=0.25)):
        with pytest.raises(ValueError) as a:
            Accuracy(**bad)
        with pytest.raises(GuidanceError) as s:
            StepControl(**bad)
        assert str(a.value).startswith("TRAVELTIME accuracy ") and str(s.value).startswith("step control ")
        assert str(a.value)[len("TRAVELTIME accuracy "):].split(" (")[0].split(", got")[0] == \
            str(s.value)[len("step control "):].split(" (")[0].split(", got")[0]
    Accuracy(h0=1.0, h_min=1.0, h_max=1.0, tau=1.0)  # the edges are allowed
    StepControl(h0=1.0, h_min=1.0, h_max=1.0, tau=1.0)
