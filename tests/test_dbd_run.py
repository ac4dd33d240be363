"""A real Glider Simulator run (comet's nsb3.mi) logged as Dinkum files and read back with dbdreader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.dinkum.dba import read_dba
from simstack.dinkum.observer import DinkumLogger, mark_updates, table_sensors
from simstack.geo import LocalFrame, ddmm_to_deg
from simstack.glidersim.runner import fly
from simstack.observer import NullObserver
from simstack.ocean import UniformCurrent

import dbdreader  # noqa: E402  (a test dependency: a missing install must fail, not skip)

REPO = Path(__file__).resolve().parents[1]
NSB3 = REPO / "missions" / "comet" / "missions" / "nsb3.mi"
T0 = 1566395739.0  # comet's first fix of 2019-08-21
LAT0, LON0 = 54.31612, 7.40984
SBD = ["m_depth", "m_pitch", "m_lat", "m_lon", "m_gps_lat", "m_gps_lon", "xs_lat", "xs_lon", "x_dr_error_m"]


_NBYTES = {d.name: d.nbytes for d in table_sensors()[0]}  # the flight software's sensors and the truth


def stored(name: str, v: np.ndarray) -> np.ndarray:
    nb = _NBYTES.get(name, 8)
    return v.astype(np.float32).astype(float) if nb == 4 else v


class AsDict(NullObserver):
    """Hands another observer each cycle's state as a plain dict (the logger's general path, not the
    runner's row it reads directly)."""

    def __init__(self, inner: DinkumLogger) -> None:
        self.inner = inner

    def on_start(self, meta):
        self.inner.on_start(meta)

    def on_cycle(self, t_s, state):
        self.inner.on_cycle(t_s, dict(state))

    def on_event(self, t_s, kind, detail):
        self.inner.on_event(t_s, kind, detail)

    def on_end(self, summary):
        self.inner.on_end(summary)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    inline = DinkumLogger(dbd_dir=out / "dbd", dba_dir=out / "dba", sbd_sensors=SBD, glider="comet_sim")
    factored = DinkumLogger(dbd_dir=out / "factored", factored=True, glider="comet_sim")
    from_dict = DinkumLogger(dbd_dir=out / "from_dict", dba_dir=out / "dba_from_dict", sbd_sensors=SBD,
                             glider="comet_sim")
    env = Environment(UniformCurrent(0.05, -0.02), LocalFrame(LAT0, LON0), water_depth_m=42.0)
    result = fly(NSB3, vehicle=comet(), environment=env, start=StartState(time_s=T0),
                 observers=[inline, factored, AsDict(from_dict)], max_mission_s=3.6 * 3600)
    assert not result.observer_errors, result.observer_errors
    _FED_DICTS["logger"] = from_dict
    return result, inline, factored


_FED_DICTS: dict[str, DinkumLogger] = {}  # the run fixture's logger fed plain dicts


def test_the_row_path_writes_what_the_mapping_path_writes(run):
    """The logger reads the runner's row directly (one gather per cycle); fed the same cycles as plain
    dicts (a look-up per sensor) it writes the same files, byte for byte."""
    _, inline, _ = run
    other = _FED_DICTS["logger"]
    a = sorted(p for p in inline.dbd_dir.rglob("*") if p.is_file() and "cache" not in p.parts)
    b = sorted(p for p in other.dbd_dir.rglob("*") if p.is_file() and "cache" not in p.parts)
    assert [p.name for p in a] == [p.name for p in b] and len(a) >= 3
    for x, y in zip(a, b):
        assert x.read_bytes() == y.read_bytes(), x.name


def test_run_is_segmented_at_surfacings_and_dives(run):
    result, inline, _ = run
    kinds = [k for _, k, _ in result.events]
    assert "dive" in kinds and "surfacing" in kinds
    dbds = [w for w in inline.written if w.path.suffix == ".dbd"]
    assert len(dbds) >= 3
    assert sum(w.cycles for w in dbds) == len(result.arrays["m_present_time"])
    assert all(w.path.name.startswith("comet_sim-2019-232-00-") for w in dbds)


@pytest.mark.parametrize("which", ["inline", "factored"])
def test_every_logged_sensor_reads_back(run, which):
    """MultiDBD over the run's segments returns, for every sensor, exactly the values the runner recorded."""
    result, inline, factored = run
    logger = inline if which == "inline" else factored
    d = logger.dbd_dir
    m = dbdreader.MultiDBD(pattern=str(d / "*.dbd"), cacheDir=str(d / "cache"))
    a = mark_updates(result.arrays, {})  # event-set sensors: only the cycles that set them
    names = sorted(m.parameterNames["eng"])
    assert {"m_depth", "m_lat", "xs_lat", "xs_x_lmc", "x_dr_error_m", "x_dr_state", "m_present_secs_into_mission"} <= set(names)
    for name in names:
        if name in logger._consts:  # a setting the mission made that the simulation keeps: logged as set
            t, v = m.get(name, decimalLatLon=False, discardBadLatLon=False)
            assert np.all(v == stored(name, np.array([logger._consts[name]]))[0]), name
            continue
        want = a["t_s"] if name == "m_present_secs_into_mission" else a[name]
        t, v = m.get(name, decimalLatLon=False, discardBadLatLon=False)
        ok = np.isfinite(want)
        np.testing.assert_array_equal(t, a["m_present_time"][ok], err_msg=name)
        np.testing.assert_array_equal(v, stored(name, want[ok]), err_msg=name)
    m.close()


def test_lat_lon_in_decimal_degrees(run):
    result, inline, _ = run
    d = inline.dbd_dir
    m = dbdreader.MultiDBD(pattern=str(d / "*.dbd"), cacheDir=str(d / "cache"))
    a = mark_updates(result.arrays, {})  # event-set sensors: only the cycles that set them
    for name in ("m_lat", "m_lon", "xs_lat", "xs_lon", "m_gps_lat", "m_gps_lon", "c_wpt_lat", "c_wpt_lon"):
        t, v = m.get(name)  # dbdreader's default: decimal degrees, bad values dropped
        want = a[name]
        good = np.isfinite(want) & (np.abs(want) <= (9000 if "lat" in name else 18000))
        np.testing.assert_allclose(v, ddmm_to_deg(want[good]), rtol=0, atol=1e-12, err_msg=name)
    t, lat = m.get("m_lat")
    assert abs(lat[0] - LAT0) < 1e-4  # starts at comet's fix
    m.close()


def test_sbd_subset_reads_back(run):
    result, inline, _ = run
    d = inline.dbd_dir
    m = dbdreader.MultiDBD(pattern=str(d / "*.sbd"), cacheDir=str(d / "cache"))
    assert sorted(m.parameterNames["eng"]) == sorted(["m_present_time", *SBD])
    t, z = m.get("m_depth")
    np.testing.assert_array_equal(z, stored("m_depth", result.arrays["m_depth"]))
    m.close()


def test_dba_reads_back(run):
    result, inline, _ = run
    a = mark_updates(result.arrays, {})  # event-set sensors: only the cycles that set them
    parts = [read_dba(p) for p in inline.written_dba]
    names = [s.name for s in parts[0].sensors]
    assert all([s.name for s in p.sensors] == names for p in parts)
    data = np.concatenate([p.data for p in parts])
    assert data.shape == (len(a["m_present_time"]), len(names))
    for j, s in enumerate(parts[0].sensors):
        if s.name in inline._consts:  # a mission setting the simulation keeps: every row holds it
            const = np.full(len(data), float(inline._consts[s.name]))
            np.testing.assert_allclose(data[:, j], stored(s.name, const), rtol=6e-7 if s.nbytes == 4 else 1e-14,
                                       err_msg=s.name)  # as its byte size stores it
            continue
        want = a["t_s"] if s.name == "m_present_secs_into_mission" else a[s.name]
        got = data[:, j]
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=s.name)
        ok = np.isfinite(want)
        rtol = 1e-14 if s.nbytes == 8 else (6e-7 if s.nbytes == 4 else 0)
        np.testing.assert_allclose(got[ok], stored(s.name, want[ok]), rtol=rtol, atol=1e-30, err_msg=s.name)
