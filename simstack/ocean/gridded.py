"""Gridded ocean currents from forecast and observation files (HYCOM, CMEMS, HF radar, NEMO).

``open_currents(paths, frame=...)`` reads one file, a list, or a glob of
NetCDF (3 or 4) / Zarr files as one time series and returns a
:class:`GriddedCurrent`: the same ``CurrentField`` interface as the analytic
fields (``velocity(x, y, z, t) -> (u, v)``, x east / y north in the
``LocalFrame``'s metres, z depth m positive down, t s since the field's
``epoch``), linear in x, y, z and t.

Why the whole window is read into numpy once: a planner asks for a few
hundred thousand points, a Glider Simulator run for millions; lazy per-point
indexing through xarray/dask costs milliseconds a point (Parcels' lesson),
the compiled kernel (:mod:`simstack.ocean.grid_kernel`) well under a
microsecond. Give ``bbox``/``time_window`` to read a window of a large file.

What it handles (each choice is reported by ``describe()``):

- variables by CF ``standard_name`` first, then ``uo/vo``, ``water_u/water_v``,
  ``u/v``, ``U/V`` (:mod:`simstack.ocean.cf`); U and V may come from separate files;
- units m/s or cm/s (the 2019 MARACOOS HF-radar files are cm/s); packed integers
  (``scale_factor``/``add_offset``) and fill values decoded by xarray;
- land as NaN, as a mask variable, or as exact zeros at every time (0-filled
  land); for a time series a node counts as water only if it has data at every
  time (HF-radar coverage changes hourly: a node with gaps is "no data");
- the last valid level of each column is the water depth (``water_depth_m``),
  below it the deepest valid value holds;
- time decoded here, not by xarray, so HYCOM's ``tau`` ("hours since analysis")
  cannot break the file; a single time is a steady field;
- rectilinear lat/lon, or curvilinear 2-D (NEMO ``nav_lon``/``nav_lat``), which
  is resampled once onto a regular lat/lon grid at its own resolution (linear
  on the triangulated nodes; a level is kept only where the nodes around have
  data, so the seabed stays where it is); grid-relative vectors (CF
  ``sea_water_x_velocity`` and kin) are turned east/north first, by the grid's
  angle from an ``angle`` variable, its ``grid_mapping`` or its 2-D lon/lat
  (:mod:`simstack.ocean.rotation`);
- a bathymetry variable (``h``, ``deptho``, ``sea_floor_depth_below_geoid``...)
  is the water depth where it has one.

U and V on grids of their own (a staggered C-grid: NEMO's U and V files, each
with its ``nav_lon``/``nav_lat`` or ``glamu``/``gphiu``-style coordinates) are read
with V interpolated onto U's nodes (linear), before the vectors are turned.

Not supported, with a clear error: ROMS native s-coordinates / C-grid, calendars
outside CF's (a model calendar such as ``noleap`` or ``360_day`` is read as the elapsed
time from its reference date).

Outside the grid, below the deepest level, outside the time span or on land
``velocity`` raises :class:`OutsideField` -- never a silent extrapolation.
"""

from __future__ import annotations

import glob as _glob
from pathlib import Path
from typing import Sequence

import numpy as np

from simstack.geo import LocalFrame
from simstack.ocean import assemble, cf
from simstack.ocean.cf import CurrentsError
from simstack.ocean.gridded_field import GriddedCurrent, OutsideField
from simstack.ocean.reader import Part, read_file

__all__ = ["GriddedCurrent", "open_currents", "OutsideField", "CurrentsError", "expand_paths"]


def expand_paths(paths: str | Path | Sequence[str | Path]) -> list[Path]:
    """Files named by ``paths``: one path, a comma-separated list, a list, or globs; sorted per glob."""
    items: list[str] = []
    if isinstance(paths, (str, Path)):
        items = [p for p in str(paths).split(",") if p.strip()] if isinstance(paths, str) else [str(paths)]
    else:
        items = [str(p) for p in paths]
    out: list[Path] = []
    for it in items:
        it = it.strip()
        if any(c in it for c in "*?["):
            hits = sorted(_glob.glob(it))
            if not hits:
                raise CurrentsError(f"{it}: no file matches this pattern")
            out.extend(Path(h) for h in hits)
        else:
            p = Path(it)
            if p.is_dir() and not p.suffix == ".zarr":
                hits = sorted(list(p.glob("*.nc")) + list(p.glob("*.nc4")))
                if not hits:
                    raise CurrentsError(f"{p}: folder holds no .nc/.nc4 files")
                out.extend(hits)
            else:
                out.append(p)
    if not out:
        raise CurrentsError("no current file given")
    return out


def open_currents(paths: str | Path | Sequence[str | Path], *, frame: LocalFrame | None = None,
                  epoch: str | np.datetime64 | None = None, bbox: tuple[float, float, float, float] | None = None,
                  time_window: tuple[str, str] | None = None, land: str = "auto") -> GriddedCurrent:
    """Read current file(s) as one gridded field.

    ``paths``: a file, a comma-separated string, a list, globs or a folder of
    ``.nc`` files (one time series; U and V may be in separate files).
    ``frame``: the LocalFrame for x/y (default: the grid's centre; change later
    with ``with_frame``). ``epoch``: field time 0 (ISO 8601 UTC; default the
    first time in the data). ``bbox``: (lat_min, lat_max, lon_min, lon_max) to read
    only that window (plus one node around). ``time_window``: (first, last) ISO
    times to keep (plus the times around them). ``land``: ``"auto"`` (NaN, a
    mask variable, or 0-filled land when the file has no NaN and some nodes are
    exactly zero at every time), ``"nan"`` (only NaN is land) or ``"zero"``.
    Raises :class:`CurrentsError` naming the file for anything it cannot read.
    """
    if land not in ("auto", "nan", "zero"):
        raise CurrentsError(f"land must be 'auto', 'nan' or 'zero', got {land!r}")
    files = expand_paths(paths)
    window = None if time_window is None else tuple(cf.parse_iso_time(s, "time_window") for s in time_window)
    parts: list[Part] = []
    for f in files:
        parts.extend(read_file(f, bbox, window, used_bytes=sum(p.data.nbytes for p in parts)))
    tu, U, V, pu, pv = assemble.paired(parts, files, window)
    ref = pu[0]  # V is on its grid (staggered files: interpolated onto it)
    report = assemble.describe_parts(parts, ref, pv[0], len(tu))
    U, V = assemble.rotated(ref, pv[0], U, V, report)
    finite = assemble.land_mask(ref, U, V, land, report)
    lon, lat, U, V, finite, bathy = assemble.on_regular_grid(ref, U, V, finite, report)
    lon, lat, depth, U, V, finite, bathy = assemble.ascending(lon, lat, ref.depth, U, V, finite, bathy, ref.path)
    water, bottom, U, V = assemble.water_and_bottom(depth, U, V, finite, bathy, ref, report)
    ep = (cf.parse_iso_time(epoch, "epoch") if isinstance(epoch, str) else np.datetime64(epoch, "ms")) \
        if epoch is not None else tu[0]
    t_s = (tu - ep).astype("timedelta64[ms]").astype(np.int64) / 1000.0
    return GriddedCurrent(lon, lat, depth, t_s, U, V, water, frame=frame, epoch=ep, bottom_m=bottom,
                          sources=[str(f) for f in files], report=report)
