"""Other products' names and attributes (issue 25): GlobCurrent's variable names and its ``Unit``.

The real CMEMS extract, renamed the way GlobCurrent writes it (no standard_name, ``Unit`` for units):
the same field must come out.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from simstack.ocean import CurrentsError, open_currents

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


@pytest.mark.parametrize("calendar", ["noleap", "360_day", "julian"])
def test_model_calendars_are_read_as_elapsed_time(tmp_path, calendar):
    """The 5-day CMEMS extract's times with a model calendar: the same elapsed times (days since its
    reference), said in describe(); an unknown calendar is one line naming the CF ones."""
    src = DATA / "cmems_glo12_anfc_2024-01_coarsened1deg_5day_global_extract.nc"
    ref = open_currents(src)
    ds = xr.open_dataset(src, decode_times=False)
    ds["time"].attrs["calendar"] = calendar
    out = tmp_path / f"{calendar}.nc"
    ds.to_netcdf(out)
    g = open_currents(out)
    np.testing.assert_array_equal(g.t_s, ref.t_s)
    assert g.epoch == ref.epoch and f"calendar {calendar!r}: the elapsed time from" in g.describe()["time"]
    ds["time"].attrs["calendar"] = "mars_sol"
    bad = tmp_path / "mars.nc"
    ds.to_netcdf(bad)
    with pytest.raises(CurrentsError, match=r"has calendar 'mars_sol'; expected one of the CF calendars \(standard"):
        open_currents(bad)
