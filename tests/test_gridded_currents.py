"""The gridded-current reader on real HYCOM, CMEMS and HF-radar files.

Every expected value is read independently with netCDF4 (its own unpacking of
scale_factor / _FillValue), never from the reader; between nodes the
interpolation is compared with scipy's RegularGridInterpolator.
"""

from __future__ import annotations

import json
from pathlib import Path

import netCDF4
import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from simstack.geo import LocalFrame, metres_per_degree
from simstack.ocean import CurrentsError, open_currents
from simstack.ocean.gridded import OutsideField

DATA = Path(__file__).parent / "data" / "currents"
HATTERAS = DATA / "hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc"
GOM3D = DATA / "hycom_gom_3d_20201117T11.nc"
GOMSURF = DATA / "hycom_gom_surface_hourly_20201101-05.nc4"
HFR2019 = DATA / "hfradar_maracoos_6km_oi_20190101_hourly"
HFR2022 = DATA / "hfradar_maracoos_6km_oi_20220221T12.nc"
CMEMS = DATA / "cmems_glo12_anfc_P1D_20240101_natl_surface_extract.nc"
CMEMS5D = DATA / "cmems_glo12_anfc_2024-01_coarsened1deg_5day_global_extract.nc"

# file, u name, v name, factor to m/s, lat name, lon name
FILES = [
    (HATTERAS, "water_u", "water_v", 1.0, "lat", "lon"),
    (GOM3D, "water_u", "water_v", 1.0, "lat", "lon"),
    (GOMSURF, "water_u", "water_v", 1.0, "lat", "lon"),
    (HFR2022, "u", "v", 1.0, "lat", "lon"),
    (CMEMS, "uo", "vo", 1.0, "latitude", "longitude"),
    (CMEMS5D, "uo", "vo", 1.0, "latitude", "longitude"),
]


def _nc(path: Path, name: str) -> np.ndarray:
    """A variable as float64 with NaN for fill, unpacked by netCDF4 itself."""
    with netCDF4.Dataset(path) as d:
        a = d[name][...]
        return np.ma.filled(np.ma.asarray(a, dtype=np.float64), np.nan)


def _node_xy(g, lat, lon):
    m_lat, m_lon = metres_per_degree(g.frame.lat0_deg)
    return (lon - g.frame.lon0_deg) * m_lon, (lat - g.frame.lat0_deg) * m_lat


@pytest.mark.parametrize("path,un,vn,factor,latn,lonn", FILES, ids=lambda p: getattr(p, "name", None))
def test_nodes_match_netcdf4(path, un, vn, factor, latn, lonn):
    g = open_currents(path)
    d = g.describe()
    assert d["u"]["variable"] == un and d["v"]["variable"] == vn
    u = _nc(path, un).reshape(-1, *_nc(path, un).shape[-2:]) * factor  # (t*z, lat, lon)
    v = _nc(path, vn).reshape(u.shape) * factor
    lat, lon = _nc(path, latn), _nc(path, lonn)
    nt, nz = len(g.t_s), len(g.z_m)
    u = u.reshape(nt, nz, len(lat), len(lon))
    v = v.reshape(u.shape)
    # water at every node where netCDF4 has data at the top level at every time
    water = np.isfinite(u[:, 0]).all(axis=0)
    assert np.array_equal(g.water, water)
    rng = np.random.default_rng(1)
    jj, ii = np.nonzero(water)
    pick = rng.choice(len(jj), size=min(200, len(jj)), replace=False)
    x, y = _node_xy(g, lat[jj[pick]], lon[ii[pick]])
    for n in {0, nt - 1}:
        for k in {0, nz // 3}:
            ok = np.isfinite(u[n, k, jj[pick], ii[pick]])
            gu, gv = g.velocity(x[ok], y[ok], g.z_m[k], g.t_s[n])
            np.testing.assert_allclose(gu, u[n, k, jj[pick], ii[pick]][ok], rtol=0, atol=1e-6)
            np.testing.assert_allclose(gv, v[n, k, jj[pick], ii[pick]][ok], rtol=0, atol=1e-6)


def test_hfradar_hourly_files_are_cm_per_s_and_one_series():
    files = sorted(HFR2019.glob("*.nc"))
    assert len(files) == 24
    g = open_currents(HFR2019)
    assert g.describe()["u"]["units"] == "cm/s"
    # the hour in each file name is its time
    hours = np.array([int(f.stem[-7:-5]) for f in files])
    np.testing.assert_array_equal(g.t_s, hours * 3600.0)
    assert str(g.epoch) == "2019-01-01T00:00:00.000"
    # values: cm/s read with netCDF4 / 100, at a node with data at every hour
    lat, lon = _nc(files[0], "lat"), _nc(files[0], "lon")
    jj, ii = np.nonzero(g.water)
    j, i = jj[len(jj) // 2], ii[len(ii) // 2]
    x, y = _node_xy(g, lat[j], lon[i])
    for h in (0, 7, 23):
        raw_u = _nc(files[h], "u")[0, 0, j, i]
        raw_v = _nc(files[h], "v")[0, 0, j, i]
        gu, gv = g.velocity(x, y, 0.0, h * 3600.0)
        assert abs(gu - raw_u / 100.0) < 1e-9 and abs(gv - raw_v / 100.0) < 1e-9
    # the same list given as a glob and as comma-separated names
    g2 = open_currents(str(HFR2019 / "RU_MARA_20190101T0[0-2]*.nc"))
    g3 = open_currents(",".join(str(f) for f in files[:3]))
    assert len(g2.t_s) == len(g3.t_s) == 3
    np.testing.assert_array_equal(g2.u, g3.u)


def test_hycom_time_from_valid_time_not_tau_and_bottom():
    g = open_currents(HATTERAS)
    with netCDF4.Dataset(HATTERAS) as d:
        assert d["tau"].units == "hours since analysis"
        origin = np.datetime64(d["tau"].time_origin.replace(" ", "T"), "ms")
        tau_h = float(d["tau"][0])
    assert g.epoch == origin + np.timedelta64(int(tau_h * 3600_000), "ms")  # 12Z + 3 h
    assert g.steady and len(g.z_m) == 40
    # water depth: the deepest level with data in each column, read with netCDF4
    u = _nc(HATTERAS, "water_u")[0]
    depth = _nc(HATTERAS, "depth")
    kbot = np.isfinite(u).sum(axis=0) - 1
    np.testing.assert_array_equal(g.bottom_m, depth[kbot])
    lat, lon = _nc(HATTERAS, "lat"), _nc(HATTERAS, "lon")
    x, y = _node_xy(g, lat[5], lon[2])
    assert g.water_depth_m(float(x), float(y)) == pytest.approx(depth[kbot[5, 2]], abs=1e-6)
    # below the bottom the deepest valid value holds (the glider is never there; the driver stops it)
    deep = g.velocity(x, y, depth[kbot[5, 2]] + 30.0, 0.0)
    np.testing.assert_allclose(deep, (u[kbot[5, 2], 5, 2], _nc(HATTERAS, "water_v")[0, kbot[5, 2], 5, 2]), atol=1e-6)


def test_time_span_of_gom_hourly_is_its_data_not_its_name():
    g = open_currents(GOMSURF)
    assert g.describe()["times"]["first"].startswith("2020-11-01T12:00")
    assert g.describe()["times"]["last"].startswith("2020-11-05T12:00")


def _rgi(path, un, vn, g, k_slice=slice(None)):
    u = _nc(path, un)
    v = _nc(path, vn)
    lat, lon = _nc(path, "lat"), _nc(path, "lon")
    x, y = _node_xy(g, lat, lon)
    return u, v, x, y


def test_between_nodes_matches_regular_grid_interpolator_3d():
    """HYCOM Cape Hatteras: x, y, z linear against scipy (one time), where the cell is all water."""
    g = open_currents(HATTERAS)
    u, v, x, y = _rgi(HATTERAS, "water_u", "water_v", g)
    depth = _nc(HATTERAS, "depth")
    ru = RegularGridInterpolator((depth, y, x), u[0])
    rv = RegularGridInterpolator((depth, y, x), v[0])
    rng = np.random.default_rng(2)
    n = 4000
    P = np.column_stack([rng.uniform(0, 300, n), rng.uniform(y[0], y[-1], n), rng.uniform(x[0], x[-1], n)])
    eu, ev = ru(P), rv(P)
    ok = np.isfinite(eu) & np.isfinite(ev)  # scipy gives NaN where a corner is below the bottom
    assert ok.sum() > 1000
    gu, gv = g.velocity(P[ok, 2], P[ok, 1], P[ok, 0], 0.0)
    np.testing.assert_allclose(gu, eu[ok], rtol=0, atol=1e-9)
    np.testing.assert_allclose(gv, ev[ok], rtol=0, atol=1e-9)


def test_between_nodes_matches_regular_grid_interpolator_in_time():
    """HF radar, 24 hourly files: x, y, t linear against scipy."""
    g = open_currents(HFR2019)
    files = sorted(HFR2019.glob("*.nc"))
    u = np.stack([_nc(f, "u")[0, 0] for f in files]) / 100.0
    v = np.stack([_nc(f, "v")[0, 0] for f in files]) / 100.0
    gaps = ~(np.isfinite(u) & np.isfinite(v)).all(axis=0)  # a node without data at some hour is no data
    u[:, gaps] = np.nan
    v[:, gaps] = np.nan
    lat, lon = _nc(files[0], "lat"), _nc(files[0], "lon")
    x, y = _node_xy(g, lat, lon)
    t = np.arange(24) * 3600.0
    ru = RegularGridInterpolator((t, y, x), u)
    rv = RegularGridInterpolator((t, y, x), v)
    rng = np.random.default_rng(3)
    jj, ii = np.nonzero(g.water)
    n = 3000
    k = rng.integers(0, len(jj), n)
    P = np.column_stack([rng.uniform(0, t[-1], n), y[jj[k]] + rng.uniform(-3e3, 3e3, n),
                         x[ii[k]] + rng.uniform(-3e3, 3e3, n)])
    eu, ev = ru(P), rv(P)
    ok = np.isfinite(eu) & np.isfinite(ev)
    assert ok.sum() > 500
    gu, gv = g.velocity(P[ok, 2], P[ok, 1], 0.0, P[ok, 0])
    np.testing.assert_allclose(gu, eu[ok], rtol=0, atol=1e-9)
    np.testing.assert_allclose(gv, ev[ok], rtol=0, atol=1e-9)


def test_outside_is_an_error_naming_the_file():
    g = open_currents(HFR2019)
    x0, x1, y0, y1 = g.bounds_xy_m
    with pytest.raises(OutsideField, match="outside the grid") as e:
        g.velocity(x1 + 1000.0, y0, 0.0, 0.0)
    assert "RU_MARA_20190101T000000Z.nc" in str(e.value) and "\n" not in str(e.value)
    jj, ii = np.nonzero(g.water)
    xw, yw = g.x_m[ii[0]], g.y_m[jj[0]]
    with pytest.raises(OutsideField, match="outside the time span"):
        g.velocity(xw, yw, 0.0, 23 * 3600.0 + 1.0)
    land = np.argwhere(~g.water)[0]
    with pytest.raises(OutsideField, match="on land"):
        g.velocity(g.x_m[land[1]] if not g.water[land[0], max(land[1] - 1, 0)] else g.x_m[0], g.y_m[land[0]], 0, 0)
    h = open_currents(HATTERAS)
    with pytest.raises(OutsideField, match="deeper than the deepest level"):
        h.velocity(0.0, 0.0, 6000.0, 0.0)


def test_bad_files_give_one_line_errors(tmp_path):
    corrupt = tmp_path / "corrupt.nc"
    corrupt.write_bytes(HFR2022.read_bytes()[:5000])
    novel = tmp_path / "novel.nc"
    with netCDF4.Dataset(novel, "w") as d:
        d.createDimension("lat", 3)
        d.createDimension("lon", 4)
        d.createVariable("lat", "f8", ("lat",))[:] = [1, 2, 3]
        d.createVariable("lon", "f8", ("lon",))[:] = [1, 2, 3, 4]
        d.createVariable("temp", "f4", ("lat", "lon"))[:] = 1.0
    notime = tmp_path / "notime.nc"
    with netCDF4.Dataset(notime, "w") as d:
        d.createDimension("lat", 3)
        d.createDimension("lon", 4)
        d.createVariable("lat", "f8", ("lat",))[:] = [1, 2, 3]
        d.createVariable("lon", "f8", ("lon",))[:] = [1, 2, 3, 4]
        for n in ("uo", "vo"):
            var = d.createVariable(n, "f4", ("lat", "lon"))
            var.units = "m/s"
            var[:] = 0.1
    roms = tmp_path / "roms.nc"
    with netCDF4.Dataset(roms, "w") as d:
        for dim, n in (("s_rho", 3), ("eta_rho", 3), ("xi_rho", 4), ("ocean_time", 1)):
            d.createDimension(dim, n)
        d.createVariable("u", "f4", ("ocean_time", "s_rho", "eta_rho", "xi_rho"))[:] = 0.0
    badunits = tmp_path / "knots.nc"
    with netCDF4.Dataset(badunits, "w") as d:
        d.createDimension("time", 1)
        d.createDimension("lat", 2)
        d.createDimension("lon", 2)
        d.createVariable("time", "f8", ("time",)).units = "days since 2020-01-01"
        d.createVariable("lat", "f8", ("lat",))[:] = [1, 2]
        d.createVariable("lon", "f8", ("lon",))[:] = [1, 2]
        for n in ("u", "v"):
            var = d.createVariable(n, "f4", ("time", "lat", "lon"))
            var.units = "knots"
    cases = [(corrupt, "not a readable NetCDF"), (novel, "no velocity variable"), (notime, "no time coordinate"),
             (roms, "ROMS native output"), (badunits, "units 'knots'"), (tmp_path / "missing.nc", "no such file"),
             (str(tmp_path / "nothing*.nc"), "no file matches")]
    for path, what in cases:
        with pytest.raises(CurrentsError, match=what) as e:
            open_currents(path)
        msg = str(e.value)
        assert "\n" not in msg and Path(str(path)).name.replace("*", "") .split(".")[0] in msg


def test_separate_u_and_v_files_equal_one_file(tmp_path):
    """CMEMS uo and vo written into two files read as one field."""
    for name in ("uo", "vo"):
        with netCDF4.Dataset(CMEMS) as a, netCDF4.Dataset(tmp_path / f"{name}.nc", "w") as b:
            for dn, dim in a.dimensions.items():
                b.createDimension(dn, len(dim))
            for vn in ("time", "latitude", "longitude", name):
                var = a[vn]
                out = b.createVariable(vn, var.dtype, var.dimensions,
                                       fill_value=var.getncattr("_FillValue") if "_FillValue" in var.ncattrs() else None)
                out.setncatts({k: var.getncattr(k) for k in var.ncattrs() if k != "_FillValue"})
                out[...] = var[...]
    both = open_currents(CMEMS)
    split = open_currents([tmp_path / "uo.nc", tmp_path / "vo.nc"])
    np.testing.assert_array_equal(split.u, both.u)
    np.testing.assert_array_equal(split.v, both.v)
    with pytest.raises(CurrentsError, match=r"no northward \(v\) velocity"):
        open_currents(tmp_path / "uo.nc")


def test_curvilinear_rotated_grid_nemo_style(tmp_path):
    """A NEMO-style file: 2-D nav_lon/nav_lat on a grid rotated by 30 degrees, vectors grid-relative
    (with ``angle``). A uniform east/north current must come out east/north everywhere inside."""
    a = np.radians(30.0)
    ni, nj = 30, 25
    I, J = np.meshgrid(np.arange(ni), np.arange(nj))
    dl = 0.05
    lon = -70.0 + dl * (I * np.cos(a) - J * np.sin(a))
    lat = 38.0 + dl * (I * np.sin(a) + J * np.cos(a))
    ue, vn = 0.3, -0.2  # east, north m/s
    ugrid = ue * np.cos(a) + vn * np.sin(a)  # the east/north vector in grid axes
    vgrid = -ue * np.sin(a) + vn * np.cos(a)
    path = tmp_path / "nemo.nc"
    with netCDF4.Dataset(path, "w") as d:
        d.createDimension("time_counter", 2)
        d.createDimension("y", nj)
        d.createDimension("x", ni)
        t = d.createVariable("time_counter", "f8", ("time_counter",))
        t.units, t.standard_name = "seconds since 2024-01-01 00:00:00", "time"
        t[:] = [0.0, 3600.0]
        d.createVariable("nav_lon", "f4", ("y", "x"))[:] = lon
        d.createVariable("nav_lat", "f4", ("y", "x"))[:] = lat
        ang = d.createVariable("angle", "f8", ("y", "x"))
        ang.units = "radians"
        ang[:] = a
        for n, val in (("vozocrtx", ugrid), ("vomecrty", vgrid)):
            var = d.createVariable(n, "f4", ("time_counter", "y", "x"), fill_value=np.float32(1e20))
            var.units = "m/s"
            data = np.full((2, nj, ni), val, dtype=np.float32)
            data[:, :3, :3] = 1e20  # a land corner
            var[:] = data
    g = open_currents(path)
    assert "curvilinear" in g.describe()["grid"]["kind"] and "angle" in g.describe()["rotation"]
    jj, ii = np.nonzero(g.water)
    sel = slice(None, None, 7)
    uu, vv = g.velocity(g.x_m[ii[sel]], g.y_m[jj[sel]], 0.0, 1800.0)
    np.testing.assert_allclose(uu, ue, atol=2e-6)
    np.testing.assert_allclose(vv, vn, atol=2e-6)
    assert not g.is_water(*g.frame.to_xy(lat[1, 1], lon[1, 1]))[()]


def test_zarr_store_reads_like_its_netcdf(tmp_path):
    import xarray as xr

    with xr.open_dataset(GOMSURF, decode_times=False) as ds:
        ds.to_zarr(tmp_path / "gom.zarr", consolidated=False)
    a = open_currents(GOMSURF)
    b = open_currents(tmp_path / "gom.zarr")
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-7)  # int16 x scale_factor: float32 vs float64 decoding
    np.testing.assert_array_equal(a.t_s, b.t_s)


def test_frame_and_window():
    frame = LocalFrame(35.0, -75.0)
    g = open_currents(CMEMS, frame=frame, bbox=(34.0, 36.0, -76.0, -73.0))
    assert g.frame == frame
    assert g.lat_deg[0] <= 34.0 and g.lat_deg[-1] >= 36.0 and len(g.lat_deg) < 40
    full = open_currents(CMEMS, frame=frame)
    x, y = frame.to_xy(35.2, -74.1)
    np.testing.assert_allclose(g.velocity(x, y, 0, 0), full.velocity(x, y, 0, 0), atol=1e-12)
    moved = full.with_frame(LocalFrame(36.0, -74.0))
    x2, y2 = moved.frame.to_xy(35.2, -74.1)
    np.testing.assert_allclose(moved.velocity(x2, y2, 0, 0), full.velocity(x, y, 0, 0), atol=1e-9)


def test_currents_command(capsys, tmp_path):
    from simstack.cli import main

    assert main(["currents", str(HFR2019 / "*.nc"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["u"]["units"] == "cm/s" and d["times"]["n"] == 24 and len(d["files"]) == 24
    files = sorted(HFR2019.glob("*.nc"))
    u = np.stack([_nc(f, "u")[0, 0] for f in files])
    assert d["land_fraction"] == pytest.approx(1.0 - np.isfinite(u).all(axis=0).mean(), abs=1e-12)
    assert main(["currents", str(HATTERAS)]) == 0
    out = capsys.readouterr().out
    assert "water_u (standard_name eastward_sea_water_velocity)" in out and "40 level(s)" in out
    bad = tmp_path / "bad.nc"
    bad.write_text("not netcdf", encoding="utf-8")
    assert main(["currents", str(bad)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "bad.nc" in err


def test_water_depth_between_nodes_lies_between_its_water_corners():
    g = open_currents(GOM3D)
    u = _nc(GOM3D, "water_u")[0]
    depth = _nc(GOM3D, "depth")
    water = np.isfinite(u[0])
    bottom = np.where(water, depth[np.clip(np.isfinite(u).sum(axis=0) - 1, 0, None)], np.nan)
    lat, lon = _nc(GOM3D, "lat"), _nc(GOM3D, "lon")
    x, y = _node_xy(g, lat, lon)
    rng = np.random.default_rng(5)
    for _ in range(2000):
        i, j = rng.integers(0, len(x) - 1), rng.integers(0, len(y) - 1)
        fx, fy = rng.uniform(0, 1, 2)
        d = g.water_depth_m(x[i] + fx * (x[i + 1] - x[i]), y[j] + fy * (y[j + 1] - y[j]))
        ni, nj = i + (fx > 0.5), j + (fy > 0.5)
        corners = bottom[j:j + 2, i:i + 2]
        if not water[nj, ni]:
            assert d == 0.0
        else:
            assert np.nanmin(corners) - 1e-9 <= d <= np.nanmax(corners) + 1e-9


def test_time_window_keeps_the_bracketing_hours():
    g = open_currents(HFR2019, time_window=("2019-01-01T03:30:00Z", "2019-01-01T05:10:00Z"),
                      epoch="2019-01-01T00:00:00Z")
    np.testing.assert_array_equal(g.t_s / 3600.0, [3.0, 4.0, 5.0, 6.0])
    full = open_currents(HFR2019)
    jj, ii = np.nonzero(g.water & full.water)
    x, y = full.x_m[ii[:50]], full.y_m[jj[:50]]
    np.testing.assert_allclose(g.velocity(x, y, 0.0, 4.5 * 3600), full.velocity(x, y, 0.0, 4.5 * 3600), atol=1e-12)
