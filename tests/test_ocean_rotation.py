"""Grid-relative currents turned east/north (issue 25).

A polar-stereographic product (here EPSG:3413, built in the test with pyproj) stores the velocity along
its grid's x/y axes, 35-75 degrees off east/north in this window; read as east/north it sent a plan
31.7 km off its goal. The reference rotation is the projection's own geometry, written out by hand:
on a north polar stereographic grid of central meridian lon0 the grid's x axis points
``-(lon - lon0)`` counter-clockwise from east -- no pyproj, no finite differences.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from pyproj import CRS, Transformer

from simstack.cli import main
from simstack.ocean import open_currents

EAST, NORTH = 0.4, -0.25  # m/s, the same everywhere: what every reading must give back
LON0 = -45.0  # EPSG:3413's straight vertical longitude from the pole


def _polar_file(tmp_path: Path, how: str) -> Path:
    """A 33 x 33 node EPSG:3413 grid (25 km) around 70N 10E; the current's x/y components on it;
    ``how``: "grid_mapping" (CF crs variable), "lonlat" (only the 2-D lon/lat) or "angle" (a variable)."""
    crs = CRS.from_epsg(3413)
    to_xy = Transformer.from_crs(4326, crs, always_xy=True)
    to_ll = Transformer.from_crs(crs, 4326, always_xy=True)
    x0, y0 = to_xy.transform(10.0, 70.0)
    x = x0 + 25_000.0 * np.arange(-16, 17)
    y = y0 + 25_000.0 * np.arange(-16, 17)
    X, Y = np.meshgrid(x, y)
    lon, lat = to_ll.transform(X, Y)
    a = -np.radians(lon - LON0)  # the grid's x axis from east, by the projection's geometry
    ux = EAST * np.cos(a) + NORTH * np.sin(a)  # east/north into the grid's axes: the inverse rotation
    uy = -EAST * np.sin(a) + NORTH * np.cos(a)
    assert np.degrees(np.abs(a)).min() > 30.0  # far from east/north: a reader that does not turn fails
    names = ("sea_water_x_velocity", "sea_water_y_velocity") if how == "angle" else \
        ("x_sea_water_velocity", "y_sea_water_velocity")
    attrs = {"units": "m s-1"} | ({"grid_mapping": "crs"} if how == "grid_mapping" else {})
    ds = xr.Dataset(
        {"ux": (("time", "y", "x"), ux[None], attrs | {"standard_name": names[0]}),
         "uy": (("time", "y", "x"), uy[None], attrs | {"standard_name": names[1]})},
        coords={"time": ("time", [0.0], {"units": "hours since 2024-01-01", "standard_name": "time"}),
                "x": ("x", x, {"standard_name": "projection_x_coordinate", "units": "m"}),
                "y": ("y", y, {"standard_name": "projection_y_coordinate", "units": "m"}),
                "lon": (("y", "x"), lon, {"standard_name": "longitude", "units": "degrees_east"}),
                "lat": (("y", "x"), lat, {"standard_name": "latitude", "units": "degrees_north"})})
    if how == "grid_mapping":
        ds["crs"] = xr.DataArray(0, attrs=crs.to_cf())
    if how == "angle":
        ds["angle"] = (("y", "x"), np.degrees(a), {"units": "degrees"})
    out = tmp_path / f"polar_{how}.nc"
    ds.to_netcdf(out)
    return out


@pytest.mark.parametrize("how, said", [("grid_mapping", "grid_mapping 'crs' (stere"),
                                       ("lonlat", "the grid's 2-D lon/lat"), ("angle", "the grid's 'angle' variable")])
def test_grid_relative_vectors_are_turned_east_north(tmp_path, capsys, how, said):
    path = _polar_file(tmp_path, how)
    g = open_currents(path)
    lat = np.linspace(68.5, 71.5, 7)  # inside the grid's (turned) square by 150 km and more
    lon = np.linspace(5.0, 15.0, 9)
    La, Lo = np.meshgrid(lat, lon)
    x, y = g.frame.to_xy(La.ravel(), Lo.ravel())
    u, v = g.velocity(x, y, np.zeros(x.size), np.zeros(x.size))
    np.testing.assert_allclose(u, EAST, atol=2e-3)
    np.testing.assert_allclose(v, NORTH, atol=2e-3)
    # simstack currents says how, and the range of the grid's angle (here about -75..-35 degrees)
    assert main(["currents", str(path)]) == 0
    text = capsys.readouterr().out
    assert f"vectors: grid-relative x/y turned east/north by the angle from {said}" in text, text
    assert main(["currents", str(path), "--json"]) == 0
    lo, hi = json.loads(capsys.readouterr().out)["grid_angle_deg"]
    lon_all = xr.open_dataset(path)["lon"].values
    assert lo == pytest.approx(-(lon_all.max() - LON0), abs=0.5)
    assert hi == pytest.approx(-(lon_all.min() - LON0), abs=0.5)


def test_east_north_components_are_not_turned(tmp_path):
    """The same grid holding eastward/northward components (and its grid_mapping): read as they are."""
    path = _polar_file(tmp_path, "grid_mapping")
    ds = xr.open_dataset(path).load()
    ds["ux"] = ds["ux"] * 0 + EAST
    ds["uy"] = ds["uy"] * 0 + NORTH
    ds["ux"].attrs.update(standard_name="eastward_sea_water_velocity", units="m s-1", grid_mapping="crs")
    ds["uy"].attrs.update(standard_name="northward_sea_water_velocity", units="m s-1", grid_mapping="crs")
    out = tmp_path / "east_north.nc"
    ds.to_netcdf(out)
    g = open_currents(out)
    assert "rotation" not in g.describe()
    u, v = g.velocity(*g.frame.to_xy(70.0, 10.0), 0.0, 0.0)
    assert float(u) == pytest.approx(EAST, abs=1e-9) and float(v) == pytest.approx(NORTH, abs=1e-9)
