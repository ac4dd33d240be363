"""Tactical data (paper VI.C): the profile analysis on a closed-form saw-tooth, and the simulator's numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simstack.glidersim.tactical import profile_tactics, tactical_data
from simstack.tactics import PAPER_TABLE11


def _sawtooth(v_dr: float, v_true: float, heading_deg: float = 30.0, period_s: float = 800.0,
              z_top: float = 2.5, z_bottom: float = 102.5, hours: float = 6.0) -> dict[str, np.ndarray]:
    t = np.arange(0.0, hours * 3600.0, 4.0)
    mid, amp = 0.5 * (z_top + z_bottom), 0.5 * (z_bottom - z_top)
    z = mid - amp * np.cos(2 * np.pi * t / period_s)  # peaks at t = period/2 + k period (on the 4 s grid)
    h = math.radians(heading_deg)
    return {"t_s": t, "m_depth": z, "x_dr_state": np.ones_like(t),
            "m_x_lmc": v_dr * t * math.sin(h), "m_y_lmc": v_dr * t * math.cos(h),
            "xs_x_lmc": v_true * t * math.sin(h) + 0.05 * t, "xs_y_lmc": v_true * t * math.cos(h)}


def test_profile_analysis_on_a_closed_form_sawtooth():
    a = _sawtooth(0.342, 0.382)
    tr = profile_tactics(a)
    assert tr.dive_to_m == pytest.approx(102.5, abs=1e-9)
    assert tr.climb_to_m == pytest.approx(2.5, abs=1e-9)
    assert tr.v_dr_mps == pytest.approx(0.342, rel=1e-9)
    h = math.radians(30.0)
    v_true = math.hypot(0.382 * math.sin(h) + 0.05, 0.382 * math.cos(h))  # over ground, as the paper measured
    assert tr.v_true_mps == pytest.approx(v_true, rel=1e-9)
    assert tr.n_peaks == 27 - 1  # 27 peaks in 6 h, the first dropped
    np.testing.assert_allclose(np.diff(tr.peak_t_s), 800.0)


def test_profile_analysis_needs_peaks():
    a = _sawtooth(0.3, 0.3, hours=0.2)
    with pytest.raises(ValueError, match="at least 2 dive-to peaks"):
        profile_tactics(a)


@pytest.fixture(scope="module")
def paper_tactics():
    return tactical_data(hours=8.0)


def test_commanded_band_is_overshot_by_the_pump_travel(paper_tactics):
    """Commanded [5, 100] m; the turn comes later, while the pump crosses neutral (paper: [2.52, 102.48] m)."""
    tr = paper_tactics
    assert tr.climb_to_m < 5.0 and tr.dive_to_m > 100.0


def test_dr_speed_bias_is_the_angle_of_attack(paper_tactics):
    """With u_angle_of_attack 0 the DR speed is off by tan(|pitch| + AoA) / tan(|pitch|) in steady glide;
    telling dead reckoning the true angle of attack removes most of the bias (inflections remain)."""
    tr = tactical_data(hours=8.0, settings=[("u_angle_of_attack", 0.0, "test")])
    assert tr.v_dr_mps / tr.v_true_mps > 1.05
    fixed = tactical_data(hours=8.0, settings=[("u_angle_of_attack", tr.true_aoa_rad, "test")])
    assert fixed.v_dr_mps / fixed.v_true_mps == pytest.approx(1.0, abs=0.03)
    assert abs(fixed.v_dr_mps / fixed.v_true_mps - 1) < abs(tr.v_dr_mps / tr.v_true_mps - 1) / 3


def test_paper_tactics_with_the_papers_dead_reckoning_angle():
    """The paper's Table XI tactical data -- [2.52, 102.48] m, DR 0.342 m/s, true 0.382 m/s -- from the paper
    glider when dead reckoning assumes an angle of attack of 5.2 deg (the true one is ~2.3 deg)."""
    tr = tactical_data(hours=8.0, settings=[("u_angle_of_attack", 0.0908, "test")])
    assert tr.climb_to_m == pytest.approx(PAPER_TABLE11.climb_to_m, abs=0.5)
    assert tr.dive_to_m == pytest.approx(PAPER_TABLE11.dive_to_m, abs=0.5)
    assert tr.v_dr_mps == pytest.approx(PAPER_TABLE11.v_dr_mps, rel=0.03)
    assert tr.v_true_mps == pytest.approx(PAPER_TABLE11.v_sim_mps, rel=0.03)
