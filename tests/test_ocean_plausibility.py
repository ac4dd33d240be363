"""Implausible values in a current file, and a run the world stopped (issue 25).

A land value of 1e30 written without ``_FillValue`` used to read as "0 % land, max speed 1.4e30 m/s",
a latitude of 95 or a 50 m/s current passed, and a run that left the field exited 0. The files are
real (the CMEMS extract), edited here with xarray/netCDF4 the way a careless export writes them.
"""

from __future__ import annotations

import json
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

from simstack.cli import main
from simstack.ocean import CurrentsError, open_currents
from simstack.ocean.reader import UndeclaredFill

DATA = Path(__file__).parent / "data" / "currents"
CMEMS = DATA / "cmems_glo12_anfc_P1D_20240101_natl_surface_extract.nc"


def _without_fill_value(tmp_path: Path, fill: float = 1e30) -> Path:
    """The CMEMS extract with its NaN land written as ``fill`` and no ``_FillValue`` attribute."""
    ds = xr.open_dataset(CMEMS)
    for n in ("uo", "vo"):
        ds[n] = ds[n].fillna(fill)
        ds[n].encoding.update(_FillValue=None)
        ds[n].attrs.pop("_FillValue", None)
    out = tmp_path / "no_fill_value.nc"
    ds.to_netcdf(out)
    ds.close()
    with netCDF4.Dataset(out) as d:
        d.set_auto_mask(False)
        assert "_FillValue" not in d["uo"].ncattrs() and float(np.max(d["uo"][...])) == np.float32(fill)
    return out


def test_an_undeclared_fill_value_is_land_with_a_warning(tmp_path, capsys):
    ref = open_currents(CMEMS)
    path = _without_fill_value(tmp_path)
    with pytest.warns(UndeclaredFill, match=r"no_fill_value.nc: values of magnitude >= 1e\+10 with no _FillValue "
                                            r"declaring them \(uo has \d+, first at \[time 0, latitude \d+, "
                                            r"longitude \d+\]; vo has \d+.*\): read as land"):
        g = open_currents(path)
    np.testing.assert_array_equal(g.water, ref.water)  # the same land as the NaN the original declares
    assert 0.1 < 1.0 - g.water.mean() < 0.9
    assert g.max_speed() == pytest.approx(ref.max_speed(), rel=1e-12) and g.max_speed() < 3.0
    # on the command line: one warning line on stderr, the land fraction as the original's
    assert main(["currents", str(path), "--json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["land_fraction"] == pytest.approx(1.0 - ref.water.mean())
    lines = [ln for ln in out.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("simstack currents: warning: ") and "Traceback" not in out.err


def test_a_current_over_10_mps_is_refused_naming_variable_and_first_index(tmp_path):
    ds = xr.open_dataset(CMEMS)
    j, i = (int(k) for k in np.argwhere(np.isfinite(ds["vo"].values[0]))[10])
    ds["vo"].values[0, j, i] = 50.0
    path = tmp_path / "fast.nc"
    ds.to_netcdf(path)
    ds.close()
    with pytest.raises(CurrentsError, match=rf"fast.nc: vo has 1 value\(s\) faster than 10 m/s \(first 50 m/s at "
                                            rf"index \[time 0, latitude {j}, longitude {i}\]"):
        open_currents(path)


def test_a_latitude_beyond_90_is_refused_naming_variable_and_index(tmp_path):
    ds = xr.open_dataset(CMEMS)
    lat = ds["latitude"].values.copy()
    lat[-1] = 95.0
    ds = ds.assign_coords(latitude=lat)
    path = tmp_path / "lat95.nc"
    ds.to_netcdf(path)
    ds.close()
    with pytest.raises(CurrentsError, match=rf"lat95.nc: latitude 'latitude' has 1 value\(s\) outside -90..90 "
                                            rf"\(first 95 at index {len(lat) - 1}"):
        open_currents(path)
    # on a 2-D grid the index is (row, column)
    ds = xr.open_dataset(CMEMS)
    lon2, lat2 = np.meshgrid(ds["longitude"].values, ds["latitude"].values)
    lat2 = lat2 + 0.001 * lon2  # not separable: read as curvilinear
    lat2[3, 7] = -95.0
    ds2 = xr.Dataset({n: (("time", "y", "x"), ds[n].values, ds[n].attrs) for n in ("uo", "vo")},
                     coords={"time": ds["time"], "lon": (("y", "x"), lon2, {"units": "degrees_east"}),
                             "lat": (("y", "x"), lat2, {"units": "degrees_north"})})
    path = tmp_path / "lat2d.nc"
    ds2.to_netcdf(path)
    with pytest.raises(CurrentsError, match=r"lat2d.nc: latitude 'lat' has 1 value\(s\) outside -90..90 \(first -95 "
                                            r"at index \(3, 7\)"):
        open_currents(path)


def _goto_ma(path: Path, lat: float, lon: float) -> Path:
    from simstack.geo import deg_to_ddmm

    path.write_text("behavior_name=goto_list\n<start:b_arg>\n b_arg: start_when(enum) 0\n b_arg: num_waypoints(nodim) 1\n"
                    " b_arg: num_legs_to_run(nodim) 1\n b_arg: initial_wpt(enum) 0\n b_arg: list_stop_when(enum) 7\n"
                    " b_arg: list_when_wpt_dist(m) 10\n<end:b_arg>\n<start:waypoints>\n"
                    f"{deg_to_ddmm(lon):.4f} {deg_to_ddmm(lat):.4f}\n<end:waypoints>\n", encoding="utf-8")
    return path


def test_a_run_that_leaves_the_field_exits_1_saying_why(tmp_path, capsys):
    """From a water node 2 rows below the file's northern edge toward a waypoint 1 degree north of it:
    the glider leaves the grid within hours; exit 1, the reason on stderr and in --json."""
    g = open_currents(CMEMS)
    ii = np.flatnonzero(g.water[-3])
    lat0, lon0 = float(g.lat_deg[-3]), float(g.lon_deg[ii[len(ii) // 2]])
    ma = _goto_ma(tmp_path / "goto_l10.ma", lat0 + 1.0, lon0)
    rc = main(["run", str(ma), "--origin", f"{lat0},{lon0}", "--field", str(CMEMS), "--json", "--max-hours", "12"])
    out = capsys.readouterr()
    s = json.loads(out.out)
    assert rc == 1, (rc, s["end_reason"])
    assert "outside" in s["failed"] and s["failed"] == s["end_reason"], s["failed"]
    assert out.err.strip() == f"simstack run: failed: {s['failed']}"
    assert s["end_true"]["lat"] > g.lat_deg[-1] - 0.05


def test_the_runners_own_time_limit_fails_the_run_but_the_pilots_does_not():
    from simstack.glidersim.summary import run_failure

    ended = {"end_reason": "max_mission_s reached (86400 s)"}
    assert "did not finish" in run_failure(ended, [], time_limit_chosen=False)
    assert run_failure(ended, [], time_limit_chosen=True) is None
    assert run_failure({"end_reason": "mission complete"}, [], time_limit_chosen=False) is None
    beached = [(10.0, "environment_limit", {"reason": "beached: ..."})]
    assert run_failure({"end_reason": "beached: ..."}, beached, time_limit_chosen=True) == "beached: ..."
