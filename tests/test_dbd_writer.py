"""Dinkum binary files: comet's CRCs reproduced, and what we write reads back through dbdreader."""

from __future__ import annotations

import calendar
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_dinkum_synthetic import T0, drive, expected_arrays, synthetic_states  # noqa: E402

from simstack.dinkum.dbd import KNOWN_BYTES, write_dbd  # noqa: E402
from simstack.dinkum.names import DinkumName, fileopen_time_str  # noqa: E402
from simstack.dinkum.observer import DinkumLogger, mark_updates, table_sensors  # noqa: E402
from simstack.dinkum.sensor_list import DinkumSensor, SensorList, parse_cac, sensor_list_crc  # noqa: E402
from simstack.geo import ddmm_to_deg  # noqa: E402

import dbdreader  # noqa: E402  (a test dependency: a missing install must fail, not skip)

REPO = Path(__file__).resolve().parents[1]
COMET = REPO / "data" / "comet"
LATLON = set(dbdreader.dbdreader.LATLON_PARAMS)


_TABLE = {d.name: d for d in table_sensors()[0]}  # the flight software's sensor table and the truth


def as_stored(name: str, values: np.ndarray) -> np.ndarray:
    """What a file of this sensor's byte size holds (float32 for 4-byte sensors)."""
    nb = _TABLE[name].nbytes
    return values.astype(np.float32).astype(float) if nb == 4 else values


@pytest.mark.parametrize("cac", sorted((COMET / "cac").glob("*.cac")), ids=lambda p: p.stem)
def test_crc_of_comets_cache_files_is_their_name(cac):
    """comet named its cache files by the CRC of their text; our sensor list text and CRC match."""
    text = cac.read_bytes()
    assert sensor_list_crc(text) == cac.stem
    sl = parse_cac(text.decode("ascii"), source=str(cac))
    assert sl.cac_text().encode("ascii") == text  # we format the list exactly as the glider did
    assert sl.crc == cac.stem


def test_comet_header_layout_is_ours():
    """Our header has comet's 14 tags in comet's order, and our known-bytes cycle is comet's."""
    real = (COMET / "from-glider" / "comet-2019-222-02-154.dbd").read_bytes()
    real_lines = real.split(b"\n")[:14]
    real_keys = [ln.split(b":")[0].decode() for ln in real_lines]
    sl = SensorList([DinkumSensor("m_present_time", "timestamp", 8), DinkumSensor("m_depth", "m", 4)])
    from simstack.dinkum.dbd import dbd_header

    ours = dbd_header(sl, DinkumName("sim", T0), extension="dbd", mission_name="nsb3.mi", fileopen_s=T0, factored=True)
    assert [ln.split(":")[0] for ln in ours.splitlines()] == real_keys
    off = len(b"\n".join(real_lines)) + 1  # factored: binary right after the header
    assert real[off : off + len(KNOWN_BYTES)] == KNOWN_BYTES
    assert real[off + len(KNOWN_BYTES) : off + len(KNOWN_BYTES) + 1] == b"d"


@pytest.fixture(scope="module")
def run_files(tmp_path_factory):
    states, events = synthetic_states()
    out = tmp_path_factory.mktemp("dinkum")
    inline = DinkumLogger(dbd_dir=out / "inline", sbd_sensors=["m_depth", "m_lat", "m_lon", "xs_lat", "xs_lon"])
    drive(inline, states, events)
    factored = DinkumLogger(dbd_dir=out / "factored", factored=True)
    drive(factored, states, events)
    return states, events, inline, factored


def test_segments_follow_surfacings_and_dives(run_files):
    states, events, inline, _ = run_files
    dbds = [w for w in inline.written if w.path.suffix == ".dbd"]
    assert len(dbds) == len(events) + 1
    assert sum(w.cycles for w in dbds) == len(states)
    names = [w.path.name for w in dbds]
    # comet_sim started its mission on 2019-08-21 = day 232 counted from 0
    assert names[0] == "comet_sim-2019-232-00-000.dbd" and names[-1].endswith(f"-{len(dbds) - 1:03d}.dbd")


def test_every_sensor_reads_back_with_dbdreader(run_files):
    """Each segment, opened alone with dbdreader.DBD, gives back exactly the logged values."""
    states, events, inline, _ = run_files
    expect = mark_updates(expected_arrays(states), {})
    bounds = [0] + [i for i, _ in events] + [len(states)]
    dbds = [w for w in inline.written if w.path.suffix == ".dbd"]
    checked = 0
    for seg, w in enumerate(dbds):
        d = dbdreader.DBD(str(w.path), cacheDir=str(w.cac_path.parent))
        assert d.headerInfo["encoding_ver"] == 5
        assert d.headerInfo["sensor_list_factored"] == 0
        assert d.headerInfo["sensor_list_crc"] == w.crc
        assert d.get_fileopen_time() == int(states[bounds[seg]]["m_present_time"])
        assert d.get_mission_name() == "nsb3.mi"
        sl = slice(bounds[seg], bounds[seg + 1])
        t_exp = expect["m_present_time"][sl]
        for name in d.parameterNames:
            t, v = d.get(name, decimalLatLon=False, discardBadLatLon=False)
            want = expect[name][sl]
            ok = np.isfinite(want)
            np.testing.assert_array_equal(t, t_exp[ok], err_msg=name)
            np.testing.assert_array_equal(v, as_stored(name, want[ok]), err_msg=name)
            checked += 1
        d.close()
    assert checked > 100 * len(dbds) - 1


def test_lat_lon_become_decimal_degrees(run_files):
    """dbdreader turns the DDMM.mmm lat/lon (m_lat, m_gps_lat, c_wpt_lat, xs_lat ...) into degrees."""
    states, _, inline, _ = run_files
    expect = mark_updates(expected_arrays(states), {})
    w = inline.written[0]
    d = dbdreader.DBD(str(w.path), cacheDir=str(w.cac_path.parent))
    n = w.cycles
    for name in ("m_lat", "m_lon", "m_gps_lat", "m_gps_lon", "xs_lat", "xs_lon", "c_wpt_lat"):
        assert name in LATLON
        t, v = d.get(name)
        want = expect[name][:n]
        want = want[np.isfinite(want)]
        np.testing.assert_allclose(v, ddmm_to_deg(want), rtol=0, atol=1e-12, err_msg=name)
    t, lat = d.get("m_lat")
    assert 54.3 < lat.min() and lat.max() < 54.33


def test_multidbd_reads_the_run_as_one(run_files):
    states, _, inline, factored = run_files
    expect = mark_updates(expected_arrays(states), {})
    for logger in (inline, factored):
        d = logger.dbd_dir
        m = dbdreader.MultiDBD(pattern=str(d / "*.dbd"), cacheDir=str(d / "cache"))
        for name in ("m_depth", "xs_lat", "x_dr_error_m", "x_dr_state", "x_wpt_index", "m_present_secs_into_mission"):
            t, v = m.get(name, decimalLatLon=False)
            want = expect[name]
            ok = np.isfinite(want)
            np.testing.assert_array_equal(t, expect["m_present_time"][ok], err_msg=name)
            np.testing.assert_array_equal(v, as_stored(name, want[ok]), err_msg=name)
        t, z, zs = m.get_sync("m_depth", "xs_depth")
        np.testing.assert_allclose(zs - z, 0.01, atol=1e-5)  # truth beside the glider's view, one file
        m.close()


def test_factored_files_need_their_cache_file(run_files, tmp_path):
    _, _, inline, factored = run_files
    w = factored.written[0]
    assert w.factored and w.cac_path.name == f"{w.crc}.cac"
    head = w.path.read_bytes()[:800]
    assert b"sensor_list_factored:    1" in head and b"s: T" not in head
    # same sensor list as the inline files: same CRC, one .cac
    assert w.crc == inline.written[0].crc
    empty = tmp_path / "nocache"
    empty.mkdir()
    with pytest.raises(dbdreader.DbdError):
        dbdreader.DBD(str(w.path), cacheDir=str(empty))
    d = dbdreader.DBD(str(w.path), cacheDir=str(w.cac_path.parent))
    assert len(d.get("m_depth")[0]) == w.cycles


def test_sbd_subset(run_files):
    states, _, inline, _ = run_files
    expect = mark_updates(expected_arrays(states), {})
    sbds = [w for w in inline.written if w.path.suffix == ".sbd"]
    w = sbds[0]
    d = dbdreader.DBD(str(w.path), cacheDir=str(w.cac_path.parent))
    assert b"all_sensors:    F\n" in w.path.read_bytes()[:400]
    assert sorted(d.parameterNames) == sorted(["m_present_time", "m_depth", "m_lat", "m_lon", "xs_lat", "xs_lon"])
    assert d.headerInfo["total_num_sensors"] == len(_TABLE)
    assert w.crc != inline.written[0].crc
    t, z = d.get("m_depth")
    np.testing.assert_array_equal(z, as_stored("m_depth", expect["m_depth"][: w.cycles]))
    assert d.get("m_pitch")[0].size == 0  # in the sensor list, flagged F: known, but not in this file
    with pytest.raises(dbdreader.DbdError):
        d.get("m_not_a_sensor")


def test_pure_python_reader_agrees(run_files):
    """dbdreader's pure-Python decoder (no C extension) reads the same values (dbdreader >= 0.6 has one;
    0.5, the one numpy 1.26 can have, has only the C reader, which the other tests read with)."""
    pure = pytest.importorskip("dbdreader._dbdreader", reason="dbdreader < 0.6 has no pure-Python decoder")

    states, _, inline, _ = run_files
    w = [w for w in inline.written if w.path.suffix == ".dbd"][1]
    d = dbdreader.DBD(str(w.path), cacheDir=str(w.cac_path.parent))
    names = ["m_depth", "m_lat", "x_dr_state", "x_wpt_index", "m_gps_lat"]
    ti = d.parameterNames.index("m_present_time")
    vi = tuple(sorted(d.parameterNames.index(n) for n in names))
    err, r = pure.get(d.n_state_bytes, d.headerInfo["sensors_per_cycle"], d.fp_binary_start, d.byteSizes,
                      str(w.path), ti, vi, 0, 1, 0)
    assert err == 0
    for k, idx in enumerate(vi):
        name = d.parameterNames[idx]
        t, v = d.get(name, decimalLatLon=False, discardBadLatLon=False)
        np.testing.assert_array_equal(np.asarray(r[k]), t, err_msg=name)
        np.testing.assert_array_equal(np.asarray(r[len(vi) + k]), v, err_msg=name)


def test_plain_arrays_and_bad_values(tmp_path):
    sl = SensorList([
        DinkumSensor("m_present_time", "timestamp", 8),
        DinkumSensor("x_dr_state", "enum", 1),
        DinkumSensor("x_wpt_index", "nodim", 2),
    ])
    t = T0 + 4.0 * np.arange(5)
    name = DinkumName("sim", T0)
    w = write_dbd(tmp_path, sl, {"m_present_time": t, "x_dr_state": [1, 1, 2, 2, 1], "x_wpt_index": [0] * 5}, name)
    d = dbdreader.DBD(str(w.path), cacheDir=str(w.cac_path.parent))
    np.testing.assert_array_equal(d.get("x_dr_state")[1], [1, 1, 2, 2, 1])
    with pytest.raises(ValueError, match=r"x_dr_state \(1-byte integer\) cannot hold 300"):
        write_dbd(tmp_path, sl, {"m_present_time": t, "x_dr_state": [1, 300, 2, 2, 1]}, name)
    with pytest.raises(ValueError, match=r"x_wpt_index .* cannot hold 1.5"):
        write_dbd(tmp_path, sl, {"m_present_time": t, "x_wpt_index": [0, 1.5, 2, 2, 1]}, name)
    with pytest.raises(ValueError, match="not in the sensor list: m_speeed"):
        write_dbd(tmp_path, sl, {"m_present_time": t, "m_speeed": t}, name)
    with pytest.raises(ValueError, match="needs m_present_time"):
        SensorList([DinkumSensor("m_depth", "m", 4)])
    with pytest.raises(ValueError, match="unknown sensor"):
        SensorList(sl.sensors, ["m_present_time", "m_nope"])
    with pytest.raises(ValueError, match="nbytes 3"):
        DinkumSensor("m_depth", "m", 3)
    with pytest.raises(ValueError, match="science file"):
        write_dbd(tmp_path, sl, {"m_present_time": t}, name, extension="tbd")


def test_names_and_times():
    # 2019-07-30 is day 211 of 2019 counting 1 January as 1, so 210 in the glider's count from 0
    n = DinkumName("comet", calendar.timegm((2019, 7, 30, 0, 0, 0)), mission_number=196, segment=154)
    assert n.full_filename == "comet-2019-210-196-154" and n.the8x3_filename == "01960154"
    assert DinkumName("comet", n.mission_start_s, 2, 4).padded_filename == "comet-2019-210-02-004"
    # as in comet's 2019-218 sbd header: space-padded day, underscores
    assert fileopen_time_str(calendar.timegm((2019, 8, 9, 12, 27, 6))) == "Fri_Aug__9_12:27:06_2019"
    with pytest.raises(ValueError, match="letters"):
        DinkumName("co-met", T0)


def test_second_run_in_the_same_directory_gets_the_next_mission_number(tmp_path):
    states, events = synthetic_states(n=40, surface_every=1000)
    first, second = DinkumLogger(dbd_dir=tmp_path), DinkumLogger(dbd_dir=tmp_path)
    drive(first, states, events)
    drive(second, states, events)
    assert [w.path.name for w in first.written] == ["comet_sim-2019-232-00-000.dbd", "comet_sim-2019-232-00-001.dbd"]
    assert [w.path.name for w in second.written] == ["comet_sim-2019-232-01-000.dbd", "comet_sim-2019-232-01-001.dbd"]
    assert b"the8x3_filename:    00010000" in second.written[0].path.read_bytes()[:300]
