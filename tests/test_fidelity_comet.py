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
    """The benchmark's table: the sim's column read back from its own .dbd files, like comet's."""
    d = tmp_path_factory.mktemp("fidelity_dbd")
    from simstack.control.mission_file import load_mission

    overrun = bench.comet_cycle_overrun_s(comet_record, load_mission(bench.MISSION))
    assert 0.4 < overrun < 0.55  # comet's 4.47 s cycles for u_cycle_time 4 s
    latency, top, bottom = bench.comet_command_latency_s(comet_record.files)
    arrays, summary, _, files = bench.fly_sim(comet_record, dbd_dir=d, cycle_overrun_s=overrun,
                                              command_latency_s=latency)
    sim = bench.stats_of(*bench.read_profile(files, d / "cache"))
    # reading the .dbd back changes nothing but float32 rounding
    direct = stats_from_arrays(arrays)
    np.testing.assert_allclose(sim.dive_inflection_depth_m, direct.dive_inflection_depth_m, rtol=1e-6)
    real = bench.real_stats(comet_record)
    return {r.name: r for r in compare_stats(sim, real)}, summary, arrays


def _pump_moved_at_first_cycle(t_cmd, cmd, t_pump, pump, command_row_offset):
    """Median cc the pump had moved by the first reading after each flip of the command (top, bottom).

    ``command_row_offset``: 1 where the log shows the new command in the
    deciding cycle's row (the runner), 0 where it shows it one row later (comet).
    """
    top, bottom = [], []
    for j in range(1, len(cmd)):
        if cmd[j] == 0.0 or np.sign(cmd[j]) == np.sign(cmd[j - 1]):
            continue
        i = int(np.searchsorted(t_pump, t_cmd[j])) + command_row_offset
        if 1 <= i < len(pump):
            (top if cmd[j] < 0 else bottom).append(abs(pump[i] - pump[i - 1]))
    return float(np.median(top)), float(np.median(bottom))


def test_comet_preset_carries_the_latency_its_logs_show(bench, comet_record):
    from drivers.vehicle import comet

    latency, _, _ = bench.comet_command_latency_s(comet_record.files)
    assert comet().command_latency_s == pytest.approx(latency, abs=0.01)


def test_measured_latency_moves_the_pump_as_far_as_comets(bench, comet_record, table):
    """With the latency measured on comet's logs, the sim's pump has moved as far as comet's by the next reading.

    comet's side is read straight from its .dbd files (not through the latency
    function): at its first logged cycle of a new c_ballast_pumped the pump has
    moved ~24 cc at the top and ~36 cc at the bottom. With no latency the
    sim's pump would have run a whole cycle (~200 cc) by then; with a latency
    of a whole cycle, 0 cc.
    """
    latency, top, bottom = bench.comet_command_latency_s(comet_record.files)
    assert 0.0 < bottom < top < 4.8  # within one (inflecting) cycle of comet's
    d = dbdreader.MultiDBD(filenames=[str(bench.COMET_LOGS / f) for f in comet_record.files],
                           cacheDir=str(COMET / "cac"))
    (tc, c), (tm, mb) = d.get("c_ballast_pumped", "m_ballast_pumped")
    d.close()
    real_top, real_bottom = _pump_moved_at_first_cycle(tc, c, tm, mb, 0)
    _, _, arrays = table
    t = arrays["m_present_time"]
    sim_top, sim_bottom = _pump_moved_at_first_cycle(t, arrays["c_de_oil_vol"], t, arrays["m_ballast_pumped"], 1)
    assert 10.0 < real_top < 60.0 and 10.0 < real_bottom < 60.0
    # one latency serves both turns: each within 25 cc (~0.6 s of pumping) of comet's
    assert abs(sim_top - real_top) < 25.0 and abs(sim_bottom - real_bottom) < 25.0, (sim_top, real_top,
                                                                                       sim_bottom, real_bottom)


@pytest.mark.parametrize(
    "name",
    ["dive_inflection_depth_m", "dive_w_m_s", "climb_w_m_s", "dive_pitch_deg", "climb_pitch_deg", "cycle_s"],
)
def test_sim_within_10_percent_of_comet(table, name):
    rows, summary, _ = table
    assert summary["abort"] is None
    r = rows[name]
    assert r.n_sim >= 20 and r.n_real >= 20
    assert abs(r.rel_diff) < 0.10, f"{r.label}: sim {r.sim_median:.3f} vs comet {r.real_median:.3f} {r.unit}"


@pytest.mark.xfail(reason="comet climbs faster in its last 3 m (0.149 m/s by its CTD vs 0.127-0.137 below) and "
                          "turns at a median 0.8 m; the sim climbs at 0.130 m/s to the end and turns at ~1.2 m",
                   strict=False)
def test_climb_inflection_depth_within_10_percent(table):
    rows, _, _ = table
    assert abs(rows["climb_inflection_depth_m"].rel_diff) < 0.10
