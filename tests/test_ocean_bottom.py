"""The seabed on curvilinear grids, and water depth from a bathymetry variable (issue 25).

Resampling a curvilinear 3-D grid turned the NaN below the seabed into 0: every column read as deep as
the deepest level and ``--min-water-depth`` did nothing. Here the real HYCOM Cape Hatteras forecast
(4-3000 m of water, NaN below the seabed) is put on a sheared -- curvilinear -- 2-D lon/lat grid, the
same values at the same nodes: its seabed must stay where the rectilinear file has it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from simstack.ocean import open_currents

DATA = Path(__file__).parent / "data" / "currents"
HATTERAS = DATA / "hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc"
SHEAR_DEG = 0.004  # latitude added per column: ~5 % of a cell, enough to make the grid curvilinear


def _sheared(tmp_path: Path, h: np.ndarray | None = None) -> tuple[Path, np.ndarray, np.ndarray]:
    ds = xr.open_dataset(HATTERAS, decode_times=False)
    lon, lat = ds["lon"].values, ds["lat"].values
    # the file's own axes made exactly uniform (they are to ~1e-6 deg): the grid is affine in its indexes
    lon = np.linspace(lon[0], lon[-1], len(lon))
    lat = np.linspace(lat[0], lat[-1], len(lat))
    i = np.arange(len(lon))
    lon2 = np.broadcast_to(lon, (len(lat), len(lon))).copy()
    lat2 = lat[:, None] + SHEAR_DEG * i[None, :]
    data = {n: (("time", "depth", "y", "x"), ds[n].values, {"units": ds[n].attrs.get("units", "m/s")})
            for n in ("water_u", "water_v")}
    if h is not None:
        data["h"] = (("y", "x"), h, {"units": "m", "long_name": "bathymetry"})
    out = xr.Dataset(data, coords={
        "time": ("time", ds["time"].values, ds["time"].attrs), "depth": ("depth", ds["depth"].values, ds["depth"].attrs),
        "lon": (("y", "x"), lon2, {"units": "degrees_east"}), "lat": (("y", "x"), lat2, {"units": "degrees_north"})})
    path = tmp_path / "hatteras_sheared.nc"
    out.to_netcdf(path)
    return path, lon2, lat2


def test_the_seabed_stays_on_a_curvilinear_grid(tmp_path):
    rect = open_currents(HATTERAS)
    path, _lon2, _lat2 = _sheared(tmp_path)
    g = open_currents(path)
    assert g.report["grid_kind"].startswith("curvilinear")
    # each resampled water node's depth lies within the depths of the rectilinear nodes around it
    # (the sheared grid's node at row j, column i sits SHEAR_DEG * i north of the rectilinear one)
    jj, ii = np.nonzero(g.water)
    checked = 0
    for j, i in zip(jj, ii):
        lon, lat = g.lon_deg[i], g.lat_deg[j]
        ci = int(np.argmin(np.abs(rect.lon_deg - lon)))
        cj = int(np.argmin(np.abs(rect.lat_deg - (lat - SHEAR_DEG * ci))))
        box = rect.bottom_m[max(cj - 1, 0):cj + 2, max(ci - 1, 0):ci + 2]
        assert np.nanmin(box) - 1e-9 <= g.bottom_m[j, i] <= np.nanmax(box) + 1e-9, (j, i, g.bottom_m[j, i], box)
        checked += 1
    assert checked > 300
    assert np.nanmin(g.bottom_m) < 20.0 and np.nanmax(g.bottom_m) == 3000.0
    # the shelf is impassable to a glider that needs 100 m of water, the deep sea is not
    x, y = g.frame.to_xy(g.lat_deg[jj], g.lon_deg[ii])
    shallow = g.bottom_m[jj, ii] < 100.0
    assert shallow.any() and (~shallow).any()
    np.testing.assert_array_equal(g.not_navigable(x, y, min_water_depth_m=100.0), shallow)
    assert not g.not_navigable(x, y).any()
    # below the seabed the deepest valid value holds (as on the rectilinear file)
    k = int(np.flatnonzero(g.z_m > 100.0)[0])
    j, i = jj[shallow][0], ii[shallow][0]
    kb = int(np.flatnonzero(g.z_m == g.bottom_m[j, i])[0])
    assert g.u[0, k, j, i] == g.u[0, kb, j, i]


def test_a_bathymetry_variable_is_the_water_depth(tmp_path):
    """An ``h`` affine in the grid's indexes is affine in lon/lat on the sheared grid: linear resampling
    gives it back exactly, and it is the water depth (not the coarser last level with data)."""
    ny, nx = 33, 18
    jg, ig = np.mgrid[0:ny, 0:nx]
    h = 50.0 + 7.0 * ig + 3.0 * jg
    path, lon2, lat2 = _sheared(tmp_path, h)
    g = open_currents(path)
    assert "bathymetry variable 'h'" in g.report["bottom"]
    dlon = lon2[0, 1] - lon2[0, 0]
    dlat = lat2[1, 0] - lat2[0, 0]
    jj, ii = np.nonzero(g.water & np.isfinite(g.bottom_m))
    fi = (g.lon_deg[ii] - lon2[0, 0]) / dlon  # the sheared grid's fractional indexes of each node
    fj = (g.lat_deg[jj] - lat2[0, 0] - SHEAR_DEG * fi) / dlat
    np.testing.assert_allclose(g.bottom_m[jj, ii], 50.0 + 7.0 * fi + 3.0 * fj, rtol=0, atol=1e-6)
    assert len(jj) > 300
    # on the rectilinear file itself: h as it is
    ds = xr.open_dataset(HATTERAS, decode_times=False)
    ds["h"] = (("lat", "lon"), h, {"units": "m", "standard_name": "sea_floor_depth_below_geoid"})
    rect_path = tmp_path / "hatteras_h.nc"
    ds.to_netcdf(rect_path)
    r = open_currents(rect_path)
    np.testing.assert_array_equal(r.bottom_m, np.where(r.water, h, np.nan))
    assert r.water_depth_m(*r.frame.to_xy(r.lat_deg[5], r.lon_deg[4])) == pytest.approx(h[5, 4])


def test_the_resampling_is_scipys_linear_interpolation(tmp_path):
    """The regular grid's values are those of scipy's LinearNDInterpolator on the same triangulation
    (the reader locates the nodes itself: scipy's transforms took seconds on float32 HYCOM axes)."""
    from scipy.interpolate import LinearNDInterpolator
    from scipy.spatial import Delaunay

    from simstack.ocean.resample import resample_curvilinear

    path, lon2, lat2 = _sheared(tmp_path)
    ds = xr.open_dataset(path, decode_times=False)
    b = (slice(None), slice(0, 8), slice(8, 22), slice(2, 16))  # a 14 x 14 block: scipy's side is slow
    u, v = ds["water_u"].values[b].astype(float), ds["water_v"].values[b].astype(float)
    lon2, lat2 = lon2[b[2:]], lat2[b[2:]]
    valid = np.isfinite(u[0]) & np.isfinite(v[0])
    lon1, lat1, uu, vv, valid1, _ = resample_curvilinear(lon2, lat2, u, v, valid)
    tri = Delaunay(np.column_stack([lon2.ravel(), lat2.ravel()]))
    Lo, La = np.meshgrid(lon1, lat1)
    ref = LinearNDInterpolator(tri, np.nan_to_num(u).reshape(8, -1).T)(Lo, La)
    ref = np.moveaxis(ref, -1, 0)[None]
    ok = valid1[None] & np.isfinite(ref)
    # the same nodes, but for some on the grid's outer edge (the hull) that scipy's tolerance leaves out
    assert ok.sum() > 500 and not (ok & ~np.isfinite(uu)).any()
    _t, _k, jx, ix = np.nonzero(np.isfinite(uu) & ~ok)
    assert np.all((jx == 0) | (jx == len(lat1) - 1) | (ix == 0) | (ix == len(lon1) - 1))
    np.testing.assert_allclose(uu[ok], ref[ok], rtol=0, atol=1e-12)
