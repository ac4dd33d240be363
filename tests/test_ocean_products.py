"""Other products' names and attributes (issue 25): GlobCurrent's variable names and its ``Unit``.

The real CMEMS extract, renamed the way GlobCurrent writes it (no standard_name, ``Unit`` for units):
the same field must come out.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from simstack.ocean import open_currents

DATA = Path(__file__).parent / "data" / "currents"
CMEMS = DATA / "cmems_glo12_anfc_P1D_20240101_natl_surface_extract.nc"


def test_globcurrent_names_and_unit_attribute(tmp_path):
    ref = open_currents(CMEMS)
    ds = xr.open_dataset(CMEMS)
    ds = ds.rename({"uo": "eastward_eulerian_current_velocity", "vo": "northward_eulerian_current_velocity",
                    "latitude": "lat", "longitude": "lon"})
    for n in ("eastward_eulerian_current_velocity", "northward_eulerian_current_velocity"):
        ds[n].attrs = {"Unit": "cm/s", "long_name": n.replace("_", " ")}
        ds[n] = ds[n] * 100.0
        ds[n].attrs = {"Unit": "cm/s"}
    out = tmp_path / "globcurrent_style.nc"
    ds.to_netcdf(out)
    g = open_currents(out)
    d = g.describe()
    assert d["u"] == {"variable": "eastward_eulerian_current_velocity",
                      "how": "variable name eastward_eulerian_current_velocity", "units": "cm/s"}
    np.testing.assert_array_equal(g.water, ref.water)
    np.testing.assert_allclose(g.u, ref.u, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(g.v, ref.v, rtol=1e-6, atol=1e-7)
