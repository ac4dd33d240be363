"""The firmware's angle of attack: fitted on one of comet's files, checked on the others; the paper
glider's estimate gives the paper's DR speed below the truth from the unchanged physics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drivers.aoa import AOA_CLIP_RAD, COMET_K, PAPER_DR_AOA_RAD, PAPER_K, firmware_aoa, fit_aoa_k, flight_settings

dbdreader = pytest.importorskip("dbdreader")
COMET = Path(__file__).resolve().parents[1] / "data" / "comet"


def _glides(name: str):
    d = dbdreader.DBD(str(COMET / "from-glider" / name), cacheDir=str(COMET / "cac"))
    t, aoa, pitch, depth = d.get_sync("u_angle_of_attack", "m_pitch", "m_depth")
    w = np.gradient(depth, t)
    m = (np.abs(w) > 0.05) & (np.abs(pitch) > 0.1)  # gliding, not at the surface or inflecting
    return pitch[m], aoa[m], w[m]


def test_fitted_on_one_file_it_matches_the_others():
    p, a, _ = _glides("comet-2019-222-02-154.dbd")
    k = fit_aoa_k(p, a)
    assert k == pytest.approx(COMET_K, abs=2e-4)
    for name in ("comet-2019-222-02-156.dbd", "comet-2019-218-00-034.dbd"):
        p, a, w = _glides(name)
        est = firmware_aoa(p, k)
        assert np.median(np.abs(est - a)) < 0.0025, name
        assert np.median(est[w > 0]) == pytest.approx(np.median(a[w > 0]), abs=0.003)  # diving ~ -0.042
        assert np.median(est[w < 0]) == pytest.approx(np.median(a[w < 0]), abs=0.003)  # climbing ~ +0.044


def test_the_estimate_solves_the_glide_balance_and_clips_as_the_logs():
    p = np.array([-0.6, -0.45, 0.3, 0.45])
    a = firmware_aoa(p, COMET_K)
    assert np.all(np.sign(a) == np.sign(p))
    np.testing.assert_allclose(np.tan(np.abs(p) + np.abs(a)) * np.abs(a), COMET_K, rtol=1e-10)
    assert firmware_aoa(0.02, COMET_K) == pytest.approx(AOA_CLIP_RAD)
    assert firmware_aoa(-0.02, COMET_K) == pytest.approx(-AOA_CLIP_RAD)
    p, a, _ = _glides("comet-2019-222-02-154.dbd")
    assert np.max(np.abs(a)) == pytest.approx(AOA_CLIP_RAD, abs=1e-4)  # the firmware's own clip


def test_paper_glider_dr_below_truth_with_the_flag():
    from drivers.vehicle import paper_glider
    from simstack.glidersim.tactical import tactical_data

    assert flight_settings("paper", enabled=False) == {}  # off: u_angle_of_attack 0, as before
    s = flight_settings("paper", enabled=True)
    assert flight_settings("paper") == s and dict(paper_glider().flight_settings) == s  # on in the presets
    assert s["u_angle_of_attack"] == pytest.approx(PAPER_DR_AOA_RAD, rel=1e-9)
    assert PAPER_K > COMET_K  # the paper's firmware assumed a steeper path than comet's does
    off = tactical_data(paper_glider(), climb_to_m=5, dive_to_m=100, hours=6,
                        settings=[("u_angle_of_attack", 0.0, "aoa 0")])
    on = tactical_data(paper_glider(), climb_to_m=5, dive_to_m=100, hours=6,
                       settings=[(k, v, "firmware AoA") for k, v in s.items()])
    assert off.v_dr_mps > off.v_true_mps  # aoa 0: DR ahead of the truth (0.420 vs 0.381)
    assert on.v_true_mps == pytest.approx(off.v_true_mps, rel=1e-6)  # the same physics (DR steers only heading)
    assert on.v_dr_mps == pytest.approx(0.342, abs=0.002)  # the paper's 0.342 vs 0.382 m/s
