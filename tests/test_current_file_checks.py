"""Current files checked before they are read (issue 23): axes, declared sizes, ``plan --field``'s grid.

Each case went to a traceback before: a file whose latitudes are all equal
(ValueError deep in the grid, in ``currents``, ``plan`` and ``run``), a file
declaring sparse 18.6 GiB variables (MemoryError in all three) and
``plan --field --grid-km 0.01`` (a 4.3 GiB allocation). The commands run
in-process (``main(argv)``), under an address-space cap a few GiB above
what the interpreter holds, so a check that stopped working ends in a
MemoryError here -- not in a machine swapping its RAM away.
"""

from __future__ import annotations

import contextlib
import re
import resource
from pathlib import Path

import netCDF4
import numpy as np
import pytest

from simstack.cli import main
from simstack.ocean import CurrentsError, open_currents

DATA = Path(__file__).parent / "data" / "currents"
HATTERAS = DATA / "hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc"
GOMSURF = DATA / "hycom_gom_surface_hourly_20201101-05.nc4"
HFR2019 = DATA / "hfradar_maracoos_6km_oi_20190101_hourly"
NSB3 = Path(__file__).resolve().parents[1] / "missions" / "comet" / "missions" / "nsb3.mi"

#: what a refused file may make the process hold beyond its size now (the sparse file declares 18.6 GiB)
HEADROOM_BYTES = 3 << 30


@contextlib.contextmanager
def address_space_cap(headroom: int = HEADROOM_BYTES):
    """RLIMIT_AS at the current virtual size + ``headroom`` for the block: an allocation of the file's
    declared size fails with MemoryError instead of taking the machine's memory."""
    with open("/proc/self/status", encoding="ascii") as f:
        vm = next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmSize:"))
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = vm + headroom if hard == resource.RLIM_INFINITY else min(vm + headroom, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def copy_with(src: Path, dst: Path, values: dict | None = None, dims: dict | None = None,
              unwritten: tuple[str, ...] = ()) -> Path:
    """A copy of a NetCDF file, raw (packed ints, fill values and attributes as stored), with some
    variables' values replaced (``values``: name -> array), dimensions resized (``dims``) and some
    variables left unwritten -- sparse, as a file declaring gigabytes in kilobytes is."""
    values, dims = values or {}, dims or {}
    with netCDF4.Dataset(src) as a, netCDF4.Dataset(dst, "w") as b:
        a.set_auto_maskandscale(False)
        for n, d in a.dimensions.items():
            b.createDimension(n, dims.get(n, len(d)))
        for n, var in a.variables.items():
            fill = var.getncattr("_FillValue") if "_FillValue" in var.ncattrs() else None
            out = b.createVariable(n, var.dtype, var.dimensions, fill_value=fill)
            out.setncatts({k: var.getncattr(k) for k in var.ncattrs() if k != "_FillValue"})
            out.set_auto_maskandscale(False)
            if n in unwritten:
                continue
            out[...] = values[n] if n in values else var[...]
    return dst


def sparse_file(path: Path) -> Path:
    """A 60 kB file whose u and v each declare 2,000 hourly times x 1,000 x 1,250 float32 (18.6 GiB),
    never written (``benchmarks/current_checks.py`` times the refusal on the same file)."""
    with netCDF4.Dataset(path, "w") as d:
        for n, size in (("time", 2000), ("lat", 1000), ("lon", 1250)):
            d.createDimension(n, size)
        t = d.createVariable("time", "f8", ("time",))
        t.units = "hours since 2020-11-01 00:00:00"
        t[:] = np.arange(2000.0)
        d.createVariable("lat", "f8", ("lat",))[:] = np.linspace(20.0, 30.0, 1000)
        d.createVariable("lon", "f8", ("lon",))[:] = np.linspace(-98.0, -88.0, 1250)
        for n in ("water_u", "water_v"):
            d.createVariable(n, "f4", ("time", "lat", "lon"), fill_value=np.float32(np.nan)).units = "m/s"
    return path


def _refused(capsys, argv: list[str], *needles: str) -> str:
    with address_space_cap():
        rc = main(argv)  # an exception escaping here is the traceback the issue saw
    err = capsys.readouterr().err.strip()
    assert rc == 2, (argv, rc, err)
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for s in needles:
        assert s in err, (s, err)
    return err


def _commands(path: Path) -> list[list[str]]:
    """``currents``, ``plan --field`` and ``run --field`` on one file (the three the issue named)."""
    return [["currents", str(path)],
            ["plan", "--field", str(path), "--start", "25.0,-95.0", "--goal", "25.5,-94.5",
             "--start-time", "2020-11-02T00:00:00Z", "--no-write"],
            ["run", str(NSB3), "--field", str(path), "--no-zenoh", "--no-mcap", "--max-hours", "0.01"]]


def test_equal_latitudes_are_refused_naming_file_and_variable(tmp_path, capsys):
    with netCDF4.Dataset(GOMSURF) as d:
        ny = len(d["lat"])
    bad = copy_with(GOMSURF, tmp_path / "flat_lat.nc", values={"lat": np.full(ny, 25.0)})
    for argv in _commands(bad):
        _refused(capsys, argv, "flat_lat.nc", "latitude 'lat' is constant", "strictly increasing or decreasing")


def test_sparse_gigabyte_variables_are_refused_before_they_are_read(tmp_path, capsys):
    """u and v each declare 2,000 hourly times x 1,000 x 1,250 float32 (18.6 GiB in a 60 kB file)."""
    path = sparse_file(tmp_path / "sparse.nc")
    assert path.stat().st_size < 1 << 20
    declared = 2 * 2000 * 1000 * 1250 * 4
    assert declared / 2**30 == pytest.approx(18.6, abs=0.05)
    for argv in _commands(path):
        err = _refused(capsys, argv, "sparse.nc", "MAX_FIELD_BYTES", "ncks", "time_window")
        need = float(re.search(r"would take ([\d.]+) GiB", err).group(1))
        assert need == pytest.approx(2 * declared / 2**30, abs=0.1)  # float64, as the reader holds it


def test_a_coordinate_declaring_gigabytes_is_refused_before_it_is_read(tmp_path, capsys):
    """A 500-million-node longitude, unwritten: xarray's default index alone would read 3.7 GiB. Without a
    window the velocity's declared size is refused first; with one, the coordinate's own."""
    path = tmp_path / "longlon.nc"
    with netCDF4.Dataset(path, "w") as d:
        for n, size in (("time", 2), ("lat", 4), ("lon", 500_000_000)):
            d.createDimension(n, size)
        t = d.createVariable("time", "f8", ("time",))
        t.units = "hours since 2020-11-01 00:00:00"
        t[:] = [0.0, 1.0]
        d.createVariable("lat", "f8", ("lat",))[:] = [20.0, 21.0, 22.0, 23.0]
        d.createVariable("lon", "f8", ("lon",))
        for n in ("u", "v"):
            d.createVariable(n, "f4", ("time", "lat", "lon")).units = "m/s"
    _refused(capsys, ["currents", str(path)], "longlon.nc", "time 2 x lat 4 x lon 500000000 each", "MAX_FIELD_BYTES")
    with address_space_cap(), pytest.raises(CurrentsError, match=r"longlon.nc: coordinate 'lon' declares lon "
                                                                 r"500000000 values .* \(MAX_COORD_BYTES\)"):
        open_currents(path, bbox=(20.0, 21.0, -80.0, -79.0))  # a window: the coordinate must be read to find it


def test_plan_field_takes_the_scenarios_vertex_cap(tmp_path, capsys):
    """--grid-km 0.01 over the Cape Hatteras corridor is 176 million vertices (4.3 GiB): refused, exit 2, with
    the spacing that fits; that spacing is accepted, and the same cap refuses a scenario."""
    argv = ["plan", "--field", str(HATTERAS), "--start", "34.5,-75.1", "--goal", "35.3,-74.5",
            "--start-time", "2019-03-07T15:00:00Z", "--no-write", "--grid-km"]
    # the graph covers the corridor around start and goal (here most of the file, 123.9 x 142 km)
    err = _refused(capsys, argv + ["0.01"], "--grid-km 0.01 over the corridor around start and goal in",
                   "hycom_glby0.08", "12387 x 14200 = 175895400 vertices", "<= 1e+06")
    coarser = float(re.search(r"use --grid-km ([\d.]+) or coarser", err).group(1))
    for g in ("1e-300", "1e-320", "1e308"):  # the option's own range says it first (a scenario's below: the cap)
        _refused(capsys, argv + [g], "--grid-km", "expected a grid spacing >= 0.01 and <= 1000 km")
    _refused(capsys, argv + ["1000"], "expected at least 2 x 2")
    from simstack.limits import GRID_VERTICES
    from simstack.planner.field_plan import field_scenario

    sc, _ = field_scenario(str(HATTERAS), (34.5, -75.1), (35.3, -74.5), "2019-03-07T15:00:00Z", grid_km=coarser)
    from simstack.planner.graph import grid_shape

    nx, ny = grid_shape(sc.x_range_m, sc.y_range_m, sc.grid_m)
    assert 0.5 * GRID_VERTICES.hi < nx * ny <= GRID_VERTICES.hi  # the suggestion fits, and is not far too coarse
    toml = (Path(__file__).resolve().parents[1] / "missions" / "table11.toml").read_text(encoding="utf-8")
    fine = tmp_path / "fine.toml"
    fine.write_text(re.sub(r"(?m)^grid_km\s*=.*$", "grid_km = 1e-300", toml), encoding="utf-8")
    _refused(capsys, ["plan", str(fine), "--no-write"], "fine.toml:", "grid vertices", "<= 1e+06")


@pytest.mark.parametrize("src,var,edit,message", [
    (GOMSURF, "lat", lambda a: np.r_[a[:10], a[9], a[11:]],
     r"latitude 'lat' repeats the value [\d.]+ at indexes 9 and 10"),
    (GOMSURF, "lon", lambda a: np.r_[a[:20], a[20:][::-1]],
     r"longitude 'lon' is not monotonic: it falls .* at index 21"),
    (GOMSURF, "lon", lambda a: np.where(np.arange(len(a)) == 5, np.nan, a), "longitude 'lon' has 1 missing"),
    (GOMSURF, "lat", lambda a: np.where(np.arange(len(a)) == 0, 9.96921e36, a), r"outside -90\.\.90"),
    (GOMSURF, "time", lambda a: np.r_[a[:30], a[29], a[31:]],
     r"time 'time' repeats the value \S+Z at indexes 29 and 30"),
    (GOMSURF, "time", lambda a: np.r_[a[:30], a[50], a[31:50], a[30], a[51:]], "time 'time' is not monotonic"),
    (GOMSURF, "time", lambda a: np.where(np.arange(len(a)) == 3, 9.96921e36, a), "more than 10,000 years"),
    (HATTERAS, "depth", lambda a: np.r_[a[:5], a[7], a[6], a[5], a[8:]], "depth 'depth' is not monotonic"),
    (HATTERAS, "depth", lambda a: a * 1000.0, r"depth 'depth' has \d+ value\(s\) outside -11000\.\.11000"),
], ids=["lat-repeat", "lon-turns", "lon-nan", "lat-fill", "time-repeat", "time-shuffled", "time-fill",
        "depth-shuffled", "depth-km-as-m"])
def test_bad_axes_name_the_axis_and_what_was_expected(tmp_path, src, var, edit, message):
    with netCDF4.Dataset(src) as d:
        d.set_auto_maskandscale(False)
        a = np.asarray(d[var][...])
    path = copy_with(src, tmp_path / f"bad_{var}.nc", values={var: edit(a)})
    with pytest.raises(CurrentsError, match=message) as e:
        open_currents(path)
    assert str(e.value).startswith(f"{path}: ") and "\n" not in str(e.value)


def test_reversed_axes_read_as_the_same_field(tmp_path):
    """Descending latitudes and times (both CF-legal) give the field of the ascending file."""
    with netCDF4.Dataset(GOMSURF) as d:
        d.set_auto_maskandscale(False)
        raw = {n: np.asarray(d[n][...]) for n in ("lat", "time", "water_u", "water_v")}
    flipped = {"lat": raw["lat"][::-1], "time": raw["time"][::-1],
               **{n: raw[n][::-1, :, ::-1] for n in ("water_u", "water_v")}}
    a = open_currents(GOMSURF)
    b = open_currents(copy_with(GOMSURF, tmp_path / "flipped.nc", values=flipped))
    np.testing.assert_array_equal(a.lat_deg, b.lat_deg)
    np.testing.assert_array_equal(a.t_s, b.t_s)
    np.testing.assert_array_equal(a.u, b.u)
    np.testing.assert_array_equal(a.v, b.v)


def test_speeds_beyond_any_ocean_current_are_refused(tmp_path):
    """cm/s data labelled m/s (a Gulf of Mexico surface field x 100) is not a current of 100 m/s."""
    path = copy_with(GOMSURF, tmp_path / "fast.nc")
    with netCDF4.Dataset(path, "a") as d:
        d["water_u"].setncattr("scale_factor", float(d["water_u"].getncattr("scale_factor")) * 100.0)
    with pytest.raises(CurrentsError, match=r"fast.nc: water_u has \d+ value\(s\) faster than 10 m/s .* wrong units"):
        open_currents(path)


def test_the_budget_counts_the_window_and_every_file(tmp_path, monkeypatch):
    """With the budget just under the Gulf file's 97 hours, the whole file is refused but a 3-hour
    time_window is read -- the same values as the full read; a glob counts the files before it."""
    from simstack.ocean import validate

    full, hfr = open_currents(GOMSURF), open_currents(HFR2019)
    per_hour = 2 * validate.FLOAT_BYTES * full.u[0].size
    monkeypatch.setattr(validate, "MAX_FIELD_BYTES", 96 * per_hour)
    with pytest.raises(CurrentsError, match=r"water_u and water_v: time 97 x depth 1 x lat 51 x lon 64 each"):
        open_currents(GOMSURF)
    w = open_currents(GOMSURF, time_window=("2020-11-02T10:30:00Z", "2020-11-02T12:00:00Z"),
                      epoch=str(full.epoch))
    assert len(w.t_s) == 3
    k = int(np.searchsorted(full.t_s, w.t_s[0]))
    np.testing.assert_array_equal(w.u, full.u[k:k + 3])
    monkeypatch.setattr(validate, "MAX_FIELD_BYTES", 10 * 2 * validate.FLOAT_BYTES * hfr.u[0].size)
    with pytest.raises(CurrentsError, match=r"RU_MARA_20190101T100000Z\.nc: .* on top of .* from the files before it"):
        open_currents(HFR2019)
