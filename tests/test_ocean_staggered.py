"""NEMO-style staggered U and V files (issue 25): each component on its own grid, half a cell apart.

They were refused ("staggered grids are not supported"). Built here from the real CMEMS extract: U
sampled half a cell east of its nodes, V half a cell north (scipy's RegularGridInterpolator), written
as NEMO writes them -- ``vozocrtx``/``vomecrty`` on ``time_counter``, 2-D ``nav_lon``/``nav_lat`` of
their own points, ``depthu``/``depthv`` -- and read as one field.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from simstack.ocean import CurrentsError, open_currents

CMEMS = Path(__file__).parent / "data" / "currents" / "cmems_glo12_anfc_P1D_20240101_natl_surface_extract.nc"


def _nemo(tmp_path: Path, name: str, var: str, values: np.ndarray, lon: np.ndarray, lat: np.ndarray, zname: str,
          coord_names=("nav_lon", "nav_lat")) -> Path:
    lon2, lat2 = np.meshgrid(lon, lat)
    xn, yn = coord_names
    ds = xr.Dataset({var: (("time_counter", zname, "y", "x"), values[None, None], {"units": "m/s",
                                                                                   "coordinates": f"{xn} {yn}"})},
                    coords={"time_counter": ("time_counter", [0.0], {"units": "seconds since 2024-01-01 00:00:00"}),
                            zname: (zname, [0.494], {"units": "m", "positive": "down"}),
                            xn: (("y", "x"), lon2, {"units": "degrees_east"}),
                            yn: (("y", "x"), lat2, {"units": "degrees_north"})})
    out = tmp_path / name
    ds.to_netcdf(out)
    return out


def _affine(lon, lat):
    """A current linear in lon/lat: every linear interpolation of it is exact, so V carried onto U's
    nodes must come out as the formula at U's nodes (and not as V half a cell away)."""
    return (0.3 + 0.02 * (lon + 70.0) - 0.01 * (lat - 38.0), -0.1 + 0.015 * (lon + 70.0) + 0.04 * (lat - 38.0))


@pytest.mark.parametrize("coords", [("nav_lon", "nav_lat"), ("glamu", "gphiu")])
def test_nemo_u_and_v_on_their_own_grids_read_as_one_field(tmp_path, coords):
    """On the real extract's nodes and land: U half a cell east, V half a cell north of them."""
    src = xr.open_dataset(CMEMS)
    lon, lat = src["longitude"].values.astype(float), src["latitude"].values.astype(float)
    land = ~np.isfinite(src["uo"].values[0])
    dlon, dlat = lon[1] - lon[0], lat[1] - lat[0]
    lon_u, lat_v = lon[:-1] + dlon / 2, lat[:-1] + dlat / 2
    # a U node is land if either T node beside it is (NEMO's umask), a V node likewise
    lo, la = np.meshgrid(lon_u, lat)
    U = np.where(land[:, :-1] | land[:, 1:], np.nan, _affine(lo, la)[0])
    lo, la = np.meshgrid(lon, lat_v)
    V = np.where(land[:-1] | land[1:], np.nan, _affine(lo, la)[1])
    fu = _nemo(tmp_path, "grid_U.nc", "vozocrtx", U, lon_u, lat, "depthu", coords)
    fv = _nemo(tmp_path, "grid_V.nc", "vomecrty", V, lon, lat_v, "depthv",
               ("glamv", "gphiv") if coords[0] == "glamu" else coords)
    g = open_currents([fu, fv])
    assert "V interpolated onto U's nodes" in g.report["staggered"]
    np.testing.assert_allclose(g.lon_deg, lon_u, atol=1e-9)  # U's nodes
    # at U's nodes with water all around: the formula, both components
    w = g.water
    inner = w[1:-1, 1:-1] & w[:-2, 1:-1] & w[2:, 1:-1] & w[1:-1, :-2] & w[1:-1, 2:]
    jj, ii = np.nonzero(inner)
    jj, ii = jj + 1, ii + 1
    assert len(jj) > 5000 and (~g.water).sum() > 1000
    eu, ev = _affine(g.lon_deg[ii], g.lat_deg[jj])
    np.testing.assert_allclose(g.u[0, 0, jj, ii], eu, atol=1e-6)
    np.testing.assert_allclose(g.v[0, 0, jj, ii], ev, atol=1e-6)
    # land: a U node whose V neighbours are land reads as land
    assert not g.water[np.isnan(U)].any()


def test_u_and_v_of_different_areas_are_refused(tmp_path):
    lon, lat = np.linspace(-70, -69, 13), np.linspace(40, 41, 13)
    fu = _nemo(tmp_path, "u.nc", "vozocrtx", np.zeros((13, 13)), lon, lat, "depthu")
    fv = _nemo(tmp_path, "v.nc", "vomecrty", np.zeros((13, 13)), lon + 5.0, lat, "depthv")
    with pytest.raises(CurrentsError, match=r"v.nc: its grid does not overlap .*u.nc's"):
        open_currents([fu, fv])
