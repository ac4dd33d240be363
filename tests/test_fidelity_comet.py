"""Fidelity to a real glider: nsb3.mi flown from comet's start against comet's own .dbd files."""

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
    """The benchmark's table: the sim's column read back from its own .dbd files, like comet's.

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
def test_sim_within_10_percent_of_comet(table, name):
    """The issue's rows (inflection depths, vertical speeds, pitch) and the timing rows, within 10 % of comet.

    The command latency was fitted on the two inflection-depth rows (one
    parameter for two rows); the timing rows were not used in any fit.
    """
    rows, summary, _ = table
    assert summary["abort"] is None
    r = rows[name]
    assert r.n_sim >= 20 and r.n_real >= 20
    assert abs(r.rel_diff) < 0.10, f"{r.label}: sim {r.sim_median:.3f} vs comet {r.real_median:.3f} {r.unit}"
