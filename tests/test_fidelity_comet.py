"""Fidelity to a real glider: comet's vehicle, fitted on its nsb3 mission, checked on its spiral mission.

Two kinds of test, named as such:

- ``test_calibration_regression_*``: nsb3 (2019-222) flown against the logs its
  vehicle numbers were fitted on (benchmarks/fidelity_comet.py FITTED). These
  only show the fit still holds -- a regression test, not evidence.
- ``test_validation_spiral_*``: the spiral mission (2019-218), held out:
  nothing fitted on it, the same vehicle and the same statistics, the same
  10 % criterion. Rows that miss it are strict xfails with the miss written
  down (docs/dinkum.md), so a change that fixes or breaks them is seen.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from simstack.dinkum.profile_stats import compare_stats, stats_from_arrays
from simstack.geo import LocalFrame

import dbdreader  # noqa: E402  (a test dependency: a missing install must fail, not skip)

REPO = Path(__file__).resolve().parents[1]
COMET = REPO / "data" / "comet"


def _bench():
    spec = importlib.util.spec_from_file_location("fidelity_comet", REPO / "benchmarks" / "fidelity_comet.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def bench():
    return _bench()


@pytest.fixture(scope="module")
def comet_record(bench):
    return bench.load_comet()


@pytest.fixture(scope="module")
def spiral_record(bench):
    return bench.load_comet(bench.SPIRAL_PATTERN)


def test_start_is_comets_first_fix(comet_record):
    d = dbdreader.DBD(str(COMET / "from-glider" / "comet-2019-222-02-154.dbd"), cacheDir=str(COMET / "cac"))
    t, lat = d.get("m_gps_lat")
    _, lon = d.get("m_gps_lon")
    d.close()
    assert comet_record.start_time_s == t[0]
    assert comet_record.start_lat_deg == lat[0] and comet_record.start_lon_deg == lon[0]
    assert 54.0 < lat[0] < 54.6 and 7.0 < lon[0] < 7.6  # German Bight, as comet's mission says


def test_water_depth_is_comets_on_its_track(bench, comet_record):
    rec = comet_record
    frame = LocalFrame(rec.start_lat_deg, rec.start_lon_deg)
    wd = bench.water_depth_function(rec, frame)
    x, y = frame.to_xy(rec.water_depth_lat_deg, rec.water_depth_lon_deg)
    idx = np.linspace(0, len(x) - 1, 25).astype(int)
    # on comet's own track points the nearest reading is (one of) its own
    for i in idx:
        same_place = (np.abs(x - x[i]) < 1e-6) & (np.abs(y - y[i]) < 1e-6)
        assert wd(x[i], y[i]) in set(rec.water_depth_m[same_place])
    assert 30.0 < np.median(rec.water_depth_m) < 45.0


@pytest.fixture(scope="module")
def table(bench, comet_record, tmp_path_factory):
    """The benchmark's nsb3 table (calibration): the sim's column read back from its own .dbd files.

    Flown as the benchmark flies it: comet's preset (its command latency
    included), the dynamic flight model, comet's cycle overrun measured here.
    """
    d = tmp_path_factory.mktemp("fidelity_dbd")
    from simstack.control.mission_file import load_mission

    overrun = bench.comet_cycle_overrun_s(comet_record, load_mission(bench.MISSION))
    assert 0.4 < overrun < 0.55  # comet's 4.47 s cycles for u_cycle_time 4 s
    arrays, summary, _, files = bench.fly_sim(comet_record, dbd_dir=d, cycle_overrun_s=overrun)
    sim = bench.stats_of(*bench.read_profile(files, d / "cache"))
    # reading the .dbd back changes nothing but float32 rounding
    direct = stats_from_arrays(arrays)
    np.testing.assert_allclose(sim.dive_inflection_depth_m, direct.dive_inflection_depth_m, rtol=1e-6)
    real = bench.real_stats(comet_record)
    return {r.name: r for r in compare_stats(sim, real)}, summary, arrays


def test_logged_pump_moves_within_a_cycle_of_the_decision(bench, comet_record):
    """comet's logged pump position starts moving 3.5 s (bottom) / 4.3 s (top) after the deciding reading."""
    _, top, bottom = bench.comet_pump_log_delay_s(comet_record.files)
    assert 3.0 < bottom < top < 4.8  # within one (inflecting) cycle of comet's


def test_comets_buoyancy_answers_seconds_after_its_logged_pump(bench, comet_record):
    """Independent of the simulator: when does comet's buoyancy really change?

    gliderflight's dynamic model (Merckelbach et al.'s reference code), fed
    comet's own logged pitch and pump, explains its 1 Hz CTD vertical speed
    through the bottom turns better with the pump 4 s later than logged than
    as logged; so the command latency is the logged-pump delay plus seconds,
    which is what the preset's 7.5 s (fitted on the turn depths) says too.
    """
    from drivers.vehicle import comet

    assert 1.0 < bench.ctd_clock_lag_s(comet_record.files) < 2.5
    (_, rms0), (_, rms4) = bench.pump_lag_study(comet_record.files, lags_s=(0.0, 4.0), dt_s=1.0)
    assert rms4 < 0.95 * rms0, (rms0, rms4)
    _, _, bottom = bench.comet_pump_log_delay_s(comet_record.files)
    assert 2.0 < comet().command_latency_s - bottom < 6.0


@pytest.mark.parametrize(
    "name",
    ["dive_inflection_depth_m", "climb_inflection_depth_m", "dive_w_m_s", "climb_w_m_s", "dive_pitch_deg",
     "climb_pitch_deg", "cycle_s", "inflection_interval_s", "dive_duration_s", "climb_duration_s"],
)
def test_calibration_regression_nsb3_within_10_percent(table, name):
    """CALIBRATION REGRESSION, not validation: nsb3 rows within 10 % of the comet logs they were fitted on.

    The mass and drag were fitted on the vertical-speed rows, the command
    latency on the two inflection-depth rows, the cycle overrun on the cycle
    row; the others follow from those on the same record. A failure means the
    simulator no longer reproduces its own calibration.
    """
    rows, summary, _ = table
    assert summary["abort"] is None
    r = rows[name]
    assert r.n_sim >= 20 and r.n_real >= 20
    assert abs(r.rel_diff) < 0.10, f"{r.label}: sim {r.sim_median:.3f} vs comet {r.real_median:.3f} {r.unit}"


def test_nothing_was_fitted_on_the_spiral(bench):
    rows = bench.fitted_numbers()
    assert {"mass m_g", "parasitic drag Cd0", "command latency", "cycle overrun"} <= {r.name for r in rows}
    assert not [r for r in rows if "218" in r.fitted_on or "spiral" in r.fitted_on.lower()]


def test_ctd_density_is_an_input_measured_on_each_record(bench, comet_record, spiral_record):
    """The water, not the vehicle: comet's CTD (TEOS-10) gives each record's density."""
    rho_nsb3 = bench.ctd_density_kg_m3(comet_record)
    rho_spiral = bench.ctd_density_kg_m3(spiral_record)
    assert 1023.5 < rho_nsb3 < 1024.5 and 1024.5 < rho_spiral < 1025.5  # German Bight, August 2019


@pytest.fixture(scope="module")
def spiral_table(bench, comet_record, spiral_record, tmp_path_factory):
    """The held-out spiral flown as the benchmark flies it: comet's preset unchanged, nsb3's overrun,
    the spiral's own start, water depth and CTD density (relative to nsb3's, as the mass was fitted)."""
    from simstack.control.mission_file import load_mission

    overrun = bench.comet_cycle_overrun_s(comet_record, load_mission(bench.MISSION))
    density = 1025.0 + bench.ctd_density_kg_m3(spiral_record) - bench.ctd_density_kg_m3(comet_record)
    mission, _note = bench.spiral_mission()
    d = tmp_path_factory.mktemp("spiral_dbd")
    rows, summary, _, _, files = bench.sim_table(
        spiral_record, bench.real_stats(spiral_record), d,
        cycle_overrun_s=overrun, mission_path=mission, density_kg_m3=density)
    rates = bench.heading_rates(files, d / "cache"), bench.heading_rates(bench._paths(spiral_record.files),
                                                                        bench.COMET_CAC)
    return {r.name: r for r in rows}, summary, rates


#: spiral rows that miss the 10 % criterion today, and how (docs/dinkum.md, "validation on the spiral")
SPIRAL_MISSES = {
    "climb_w_m_s": "comet climbs 0.169 m/s, the sim 0.150 (-11 %): pitch 26.8 vs 25.1 deg on climbs",
    "climb_duration_s": "follows from the climb speed: 246 vs 216 s (+14 %)",
    "climb_inflection_depth_m": "0.4 vs 0.1 m: a relative difference of depths near 0 (+0.3 m)",
    "climb_onset_depth_m": "comet's x_inflecting comes on at 0.5 m on climbs, the sim's at 2.6 m",
}


@pytest.mark.parametrize(
    "name",
    ["dive_inflection_depth_m", "climb_inflection_depth_m", "dive_w_m_s", "climb_w_m_s", "dive_pitch_deg",
     "climb_pitch_deg", "dive_battpos_in", "climb_battpos_in", "dive_ballast_cc", "climb_ballast_cc", "cycle_s",
     "inflection_interval_s", "dive_duration_s", "climb_duration_s", "dive_onset_depth_m", "climb_onset_depth_m"],
)
def test_validation_spiral_within_10_percent(spiral_table, name, request):
    """VALIDATION on held-out data: every row of the spiral table, the same 10 % as the calibration."""
    if name in SPIRAL_MISSES:
        request.applymarker(pytest.mark.xfail(strict=True, reason=SPIRAL_MISSES[name]))
    rows, summary, _ = spiral_table
    assert summary["abort"] is None
    r = rows[name]
    assert r.n_sim >= 15 and r.n_real >= 15
    assert abs(r.rel_diff) < 0.10, f"{r.label}: sim {r.sim_median:.3f} vs comet {r.real_median:.3f} {r.unit}"


@pytest.mark.parametrize("phase", [
    pytest.param(0, marks=pytest.mark.xfail(strict=True, reason="sim turns 0.0223 rad/s on dives, comet 0.0162 (+37 %)")),
    pytest.param(1, marks=pytest.mark.xfail(strict=True, reason="sim turns 0.0087 rad/s on climbs, comet 0.0102 (-15 %)")),
], ids=["dives", "climbs"])
def test_validation_spiral_heading_rate_within_10_percent(spiral_table, phase):
    """VALIDATION of the turn model (fin and heel gains fitted on nsb3): the spiral holds the fin at 0.2 rad."""
    _, _, (sim, real) = spiral_table
    assert real[phase] > 0.005  # comet really circles, clockwise, on dives and climbs
    assert abs(sim[phase] - real[phase]) < 0.10 * abs(real[phase]), (sim, real)
