"""Dinkum files mark a sensor updated only in the cycles the glider sets it, as comet's own files do."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.vehicle import comet
from simstack.control.mission_file import load_mission
from simstack.dinkum.observer import DinkumLogger, mark_updates
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent
from simstack.resources import REPO_ROOT

dbdreader = pytest.importorskip("dbdreader")
COMET = REPO_ROOT / "data" / "comet"
REAL = ("comet-2019-222-02-154.dbd", "comet-2019-222-02-156.dbd", "comet-2019-218-00-034.dbd")
EVERY_CYCLE = ("m_present_time", "m_depth", "m_pitch", "m_roll", "m_heading", "m_battpos", "m_fin",
               "m_ballast_pumped", "x_dr_state")
#: set when something happens: updates per cycle, simulated vs comet's, within a factor 4
ON_EVENT = ("m_gps_lat", "m_gps_lon", "m_water_vx", "m_water_vy", "m_tot_num_inflections")


def _rates(files, cache) -> tuple[dict[str, float], int]:
    counts: dict[str, int] = {}
    cycles = 0
    for f in files:
        d = dbdreader.DBD(str(f), cacheDir=str(cache))
        cycles += len(d.get("m_present_time")[0])
        for n in EVERY_CYCLE + ON_EVENT + ("c_wpt_lat",):
            counts[n] = counts.get(n, 0) + len(d.get(n)[0])
    return {n: c / cycles for n, c in counts.items()}, cycles


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("dbd")
    env = Environment(UniformCurrent(0.1, 0.05), LocalFrame(54.3161, 7.4098), water_depth_m=45.0)
    fly(load_mission(REPO_ROOT / "missions" / "comet" / "missions" / "nsb3.mi"), vehicle=comet(), environment=env,
        observers=[DinkumLogger(dbd_dir=out)], record=False, max_mission_s=9 * 3600.0)
    return _rates(sorted(out.glob("*.dbd")), out / "cache")


def test_update_counts_per_sensor_as_comets_files(simulated):
    sim, n_sim = simulated
    real, n_real = _rates([COMET / "from-glider" / f for f in REAL], COMET / "cac")
    assert n_sim > 5000 and n_real > 6000
    for n in EVERY_CYCLE:
        assert sim[n] == 1.0 and real[n] > 0.97, n
    for n in ON_EVENT:
        assert 0.25 < sim[n] / real[n] < 4.0, (n, sim[n], real[n])
    assert sim["m_gps_lat"] < 0.05  # was 0.999: every cycle looked like a new fix
    assert round(sim["c_wpt_lat"] * n_sim) == round(real["c_wpt_lat"] * n_real) == 1  # one waypoint commanded


def test_mark_updates_keeps_the_cycles_that_set_a_sensor():
    cols = {"m_gps_lat": np.array([1.0, 1.0, 2.0, 2.0, 2.0, 3.0]), "m_depth": np.array([5.0, 5.0, 5, 5, 5, 5])}
    got = mark_updates(cols, {"m_gps_lat": 1.0})
    assert np.array_equal(np.isfinite(got["m_gps_lat"]), [False, False, True, False, False, True])
    assert got["m_depth"] is cols["m_depth"]
    first = mark_updates(cols, {})
    assert np.isfinite(first["m_gps_lat"][0])
