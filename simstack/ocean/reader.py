"""Reading one current file: its velocity components, axes, land mask and grid angle, checked first.

Why a module of its own: what one file holds (and whether it may be read at
all) is decided here, once for every command -- the axes and the size of what
would be read are checked (:mod:`simstack.ocean.validate`) before any data
variable is read; :mod:`simstack.ocean.gridded` assembles the parts of one or
many files into a field.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from simstack.ocean import cf, rotation, validate
from simstack.errors import UserNote
from simstack.ocean.cf import CurrentsError

__all__ = ["Part", "read_file", "UndeclaredFill"]


class UndeclaredFill(UserNote):
    """Values a file uses for land without declaring them as ``_FillValue``: read as land, said once."""


def _at(dims, mask: np.ndarray) -> str:
    """The first True index of ``mask`` as ``[dim k, ...]``."""
    first = np.unravel_index(int(np.argmax(mask)), mask.shape)
    return "[" + ", ".join(f"{d} {int(k)}" for d, k in zip(dims, first)) + "]"


@dataclass
class Part:
    """One velocity component read from one file, on its native grid."""

    kind: str  # "u" or "v"
    path: Path
    choice: cf.Choice
    units: str
    times: np.ndarray  # datetime64[ms], (nt,)
    time_how: str
    data: np.ndarray  # (nt, nz, ny, nx) m/s, NaN = no data
    lon: np.ndarray  # (nx,) or (ny, nx)
    lat: np.ndarray
    depth: np.ndarray  # (nz,) m, positive down (one 0 for a surface field)
    depth_name: str | None
    grid_relative: bool  # True: turned east/north by ``angle`` when assembled
    angle: np.ndarray | None  # (ny, nx) radians from east of the grid's x axis (simstack.ocean.rotation)
    mask: np.ndarray | None  # (ny, nx) True = water
    mask_how: str
    notes: tuple[str, ...] = ()  # what the decoders warned about (xarray, numpy), for describe()
    rotation_how: str = ""
    bathymetry: tuple[np.ndarray, str] | None = None  # (water depth (ny, nx) m, how) from a bathymetry variable
    staggered: str = ""  # how V was put on this (U) part's grid, if it had its own


def _open_kwargs(opener) -> dict:
    """No default indexes where xarray can skip them (2025.07+): an index reads its coordinate whole at open,
    before :func:`validate.check_declared` could refuse a sparse coordinate of gigabytes."""
    import inspect

    return {"create_default_indexes": False} if "create_default_indexes" in inspect.signature(opener).parameters else {}


def _open(path: Path):
    import xarray as xr

    if not path.exists():
        raise CurrentsError(f"{path}: no such file")
    try:
        if path.is_dir():
            consolidated = (path / ".zmetadata").exists() or (path / "zarr.json").exists() and \
                '"consolidated_metadata"' in (path / "zarr.json").read_text(encoding="utf-8")
            return xr.open_zarr(path, decode_times=False, consolidated=consolidated, **_open_kwargs(xr.open_zarr))
        return xr.open_dataset(path, decode_times=False, **_open_kwargs(xr.open_dataset))
    except Exception as e:  # any backend's failure to parse is one bad-input line
        msg = str(e).splitlines()[0].split(". ")[0] if str(e) else type(e).__name__
        raise CurrentsError(f"{path}: not a readable NetCDF/Zarr file ({msg})") from None


def _window_isel(ds, lon_name, lat_name, lon, lat, bbox) -> dict:
    """isel over the 1-D lon/lat dims that keeps bbox = (lat_min, lat_max, lon_min, lon_max) plus one node."""
    if bbox is None or lon.ndim != 1:
        return {}
    lat_min, lat_max, lon_min, lon_max = bbox
    sel = {}
    for name, a, lo, hi in ((lon_name, lon, lon_min, lon_max), (lat_name, lat, lat_min, lat_max)):
        idx = np.flatnonzero((a >= lo) & (a <= hi))
        if len(idx) == 0:
            inside = np.flatnonzero(a <= hi)
            idx = inside[-1:] if len(inside) else np.array([0])
        i0, i1 = max(int(idx.min()) - 1, 0), min(int(idx.max()) + 2, len(a))
        sel[ds[name].dims[0]] = slice(i0, i1)
    return sel


def _time_slice(times: np.ndarray, window: tuple[np.datetime64, np.datetime64] | None) -> slice | None:
    """The times of one file (monotonic) that a ``time_window`` needs: those inside it and the nearest one
    on each side -- a superset of what :func:`open_currents` keeps of all files, read before the data."""
    if window is None or len(times) < 2:
        return None
    a, b = window
    idx = list(np.flatnonzero((times >= a) & (times <= b)))
    before, after = np.flatnonzero(times < a), np.flatnonzero(times > b)
    if len(before):
        idx.append(int(before[np.argmax(times[before])]))
    if len(after):
        idx.append(int(after[np.argmin(times[after])]))
    return slice(min(idx), max(idx) + 1)


def _show_ms(v: float) -> str:
    return str(np.datetime64(int(v), "ms")) + "Z"


@dataclass
class _Component:
    """What one velocity variable of a file will be read as, decided before its data is read."""

    kind: str
    choice: cf.Choice
    units: str
    factor: float
    tdim: str | None
    zdim: str | None
    zname: str | None
    times: np.ndarray
    time_how: str
    tsel: slice | None
    shape: tuple[int, int, int, int]  # (nt, nz, ny, nx) as it will be read


def read_file(path: Path, bbox=None, time_window=None, used_bytes: int = 0) -> list[Part]:
    """The velocity parts of one file. Its axes and the size of what it would read are checked
    (:mod:`simstack.ocean.validate`) before any data variable is read; ``used_bytes`` is what the
    files before it took, so a glob of many files meets the same budget as one.

    The decoders' warnings (xarray's "multiple fill values", numpy's overflow in a scale_factor) are
    kept as the parts' ``notes`` for ``describe()`` instead of a multi-line warning on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parts = _read_checked(path, bbox, time_window, used_bytes)
    for w in caught:  # said to the user, not only kept for describe()
        if issubclass(w.category, UserNote):
            warnings.warn(w.message, w.category, stacklevel=2)
    notes = tuple(dict.fromkeys(f"{path.name}: {str(w.message).splitlines()[0]}" for w in caught))
    for p in parts:
        p.notes = notes
    return parts


def _read_checked(path: Path, bbox, time_window, used_bytes: int) -> list[Part]:
    ds = _open(path)
    try:
        where = str(path)
        cf.refuse_roms(ds, where)
        cu, cv = cf.find_velocity(ds, where)
        if cu is None and cv is None:
            raise CurrentsError(f"{where}: no velocity variable (expected standard_name "
                                "eastward/northward_sea_water_velocity, or uo/vo, water_u/water_v, u/v, U/V)")
        if bbox is None and time_window is None:
            validate.check_declared_velocity(ds, [c.name for c in (cu, cv) if c is not None], used_bytes, where)
        ds, grid = _grid(ds, bbox, where, (cu or cv).name)
        comps = [_component(ds, kind, ch, grid, time_window, where) for kind, ch in (("u", cu), ("v", cv))
                 if ch is not None]
        _check_size(comps, grid.lon, grid.lat, grid.lon_name, grid.lat_name, used_bytes, where)
        mask, mask_how = _mask(ds, grid.ydim, grid.xdim)
        bathy = _bathymetry(ds, grid.ydim, grid.xdim, where)
        parts, fills = [], []
        for c in comps:
            part, fill = _read_component(ds, path, c, grid, where)
            part.mask, part.mask_how, part.bathymetry = mask, mask_how, bathy
            parts.append(part)
            fills.extend(fill)
        if fills:
            warnings.warn(f"{where}: values of magnitude >= {validate.UNDECLARED_FILL_MIN:g} with no _FillValue "
                          f"declaring them ({'; '.join(fills)}): read as land / no data", UndeclaredFill)
        return parts
    finally:
        ds.close()


@dataclass
class _Grid:
    """The horizontal grid of a file: coordinate names, values (after the window) and dims."""

    lon_name: str
    lat_name: str
    lon: np.ndarray
    lat: np.ndarray
    xdim: str
    ydim: str


def _grid(ds, bbox, where: str, velocity: str):
    """(the dataset cut to ``bbox``, its :class:`_Grid`), the coordinates checked."""
    lon_name, lat_name = cf.find_lon_lat(ds, where, velocity)
    validate.check_declared(ds, [lon_name, lat_name], where)
    lon = np.asarray(ds[lon_name].values, dtype=float)
    lat = np.asarray(ds[lat_name].values, dtype=float)
    if lon.ndim == 1 and lat.ndim == 1 and ds[lon_name].dims[0] != ds[lat_name].dims[0]:
        xdim, ydim = ds[lon_name].dims[0], ds[lat_name].dims[0]
    elif lon.ndim == 2 and lat.shape == lon.shape and ds[lon_name].dims == ds[lat_name].dims:
        ydim, xdim = ds[lon_name].dims
    else:
        raise CurrentsError(f"{where}: longitude {lon_name!r} {ds[lon_name].dims} / latitude {lat_name!r} "
                            f"{ds[lat_name].dims} must be 1-D along two dimensions or the same 2-D grid "
                            "(tracks and unstructured meshes are not supported)")
    validate.check_lon_lat(lon, lat, lon_name, lat_name, where)
    isel = _window_isel(ds, lon_name, lat_name, lon, lat, bbox)
    if isel:
        ds = ds.isel(isel)
        lon = np.asarray(ds[lon_name].values, dtype=float)
        lat = np.asarray(ds[lat_name].values, dtype=float)
    return ds, _Grid(lon_name, lat_name, lon, lat, xdim, ydim)


def _component(ds, kind: str, ch: cf.Choice, grid: _Grid, time_window, where: str) -> _Component:
    """What one velocity variable will be read as -- units, time, depth, shape -- before its data is read."""
    xdim, ydim = grid.xdim, grid.ydim
    var = ds[ch.name]
    units = cf.velocity_units(var)
    factor = cf.speed_factor(units, f"{where}: {ch.name}")
    dims = var.dims
    if xdim not in dims or ydim not in dims:
        raise CurrentsError(f"{where}: {ch.name} has dims {dims}, not the lon/lat dims ({ydim}, {xdim})")
    zname = cf.find_depth(ds, dims, where)
    zdim = ds[zname].dims[0] if zname is not None else None
    tname = cf.find_time(ds, dims, where)
    if tname is None:
        raise CurrentsError(f"{where}: no time coordinate for {ch.name} (expected a variable with "
                            "standard_name time or units '<unit> since <date>', e.g. time, time_counter)")
    validate.check_declared(ds, [zname, tname], where)
    times, time_how = cf.decode_time(ds[tname], where)
    validate.check_axis(times.astype(np.int64), tname, "time", where, show=_show_ms)
    others = [n for n, tv in ds.variables.items() if n != tname and " since " in cf.attr(tv, "units")]
    if others:
        time_how += "; not used: " + ", ".join(f"{n!r} ({cf.attr(ds[n], 'units')})" for n in others)
    tdim = ds[tname].dims[0] if ds[tname].ndim == 1 else None
    for d in dims:
        if d not in (xdim, ydim, zdim, tdim) and var.sizes[d] != 1:
            raise CurrentsError(f"{where}: {ch.name} has an extra dimension {d!r} of size {var.sizes[d]} "
                                "(expected time, depth, lat, lon)")
    if tdim in dims and var.sizes[tdim] != len(times):
        raise CurrentsError(f"{where}: {len(times)} times but {ch.name} has {var.sizes[tdim]}")
    tsel = _time_slice(times, time_window) if tdim in dims else None
    nt = (tsel.stop - tsel.start) if tsel is not None else (var.sizes[tdim] if tdim in dims else 1)
    nz = var.sizes[zdim] if zdim in dims else 1
    return _Component(kind, ch, units, factor, tdim, zdim, zname, times, time_how, tsel,
                      (nt, nz, var.sizes[ydim], var.sizes[xdim]))


def _mask(ds, ydim: str, xdim: str) -> tuple[np.ndarray | None, str]:
    """(water mask (ny, nx), how) from a mask variable, or (None, "")."""
    for n, var in ds.variables.items():
        sn = cf.attr(var, "standard_name")
        if (sn in cf.MASK_STANDARD_NAMES or n in cf.MASK_NAMES) and set(var.dims) >= {ydim, xdim}:
            m = var
            for d in var.dims:
                if d not in (ydim, xdim):
                    m = m.isel({d: 0})
            m = np.asarray(m.transpose(ydim, xdim).values, dtype=float) > 0
            water_is_one = cf.MASK_STANDARD_NAMES.get(sn, True)
            return (m if water_is_one else ~m), f"mask variable {n!r}" + (f" ({sn})" if sn else "")
    return None, ""


def _bathymetry(ds, ydim: str, xdim: str, where: str) -> tuple[np.ndarray, str] | None:
    """(water depth (ny, nx) m positive down, NaN on land, how) from a bathymetry variable, or None."""
    name = cf.find_bathymetry(ds, ydim, xdim)
    if name is None:
        return None
    var = ds[name]
    for d in var.dims:
        if d not in (ydim, xdim):
            var = var.isel({d: 0})
    h = np.asarray(var.transpose(ydim, xdim).values, dtype=float)
    if cf.attr(ds[name], "positive").lower() == "up" or np.nanmedian(h) < 0:
        h = -h
    with np.errstate(invalid="ignore"):
        h = np.where(validate.undeclared_fill(h) | ~(h > 0), np.nan, h)
    bad = np.flatnonzero(h.ravel() > validate.WATER_DEPTH_M.hi)
    if len(bad):
        raise CurrentsError(f"{where}: bathymetry {name!r} has {len(bad)} depth(s) over "
                            f"{validate.WATER_DEPTH_M.hi:g} m (first {h.ravel()[bad[0]]:.6g} at index "
                            f"{tuple(int(k) for k in np.unravel_index(int(bad[0]), h.shape))})")
    return h, f"bathymetry variable {name!r}"


def _read_component(ds, path: Path, c: _Component, grid: _Grid, where: str) -> tuple[Part, list[str]]:
    """One component's data (m/s, (nt, nz, ny, nx)) read and checked, as a :class:`Part`; and what it
    held of undeclared fill values (for the file's one warning)."""
    xdim, ydim = grid.xdim, grid.ydim
    var = ds[c.choice.name]
    times = c.times
    if c.tsel is not None:
        var, times = var.isel({c.tdim: c.tsel}), times[c.tsel]
    for d in var.dims:
        if d not in (xdim, ydim, c.zdim, c.tdim):
            var = var.isel({d: 0})
    order = [d for d in (c.tdim, c.zdim, ydim, xdim) if d is not None and d in var.dims]
    data = np.asarray(var.transpose(*order).values, dtype=np.float64)
    fill = validate.undeclared_fill(data)
    fills = []
    if fill.any():
        data[fill] = np.nan
        fills.append(f"{c.choice.name} has {int(fill.sum())}, first at {_at(order, fill)}")
    data *= c.factor
    validate.check_speeds(data, c.choice.name, c.units, where, order)
    if c.tdim is None or c.tdim not in order:
        data = data[None]
    if c.zdim is None or c.zdim not in order:
        data = data[:, None]
    depth = np.zeros(1)
    if c.zname is not None and c.zdim in order:
        depth = validate.check_depth(cf.depth_values(ds[c.zname], where), c.zname, where)
    if len(times) != data.shape[0]:
        raise CurrentsError(f"{where}: {len(times)} times but {c.choice.name} has {data.shape[0]}")
    angle, how = None, ""
    if cf.attr(var, "standard_name") in cf.GRID_RELATIVE or c.choice.name in rotation.GRID_RELATIVE_NAMES:
        angle, how = rotation.grid_angle(ds, var, grid.lon, grid.lat, ydim, xdim, where)
    elif not c.choice.how.startswith("standard_name"):  # u/v by name only: turned if the grid has an angle
        angle, how = rotation.grid_angle(ds, var, grid.lon, grid.lat, ydim, xdim, where) \
            if rotation.has_angle_variable(ds, ydim, xdim) else (None, "")
    part = Part(c.kind, path, c.choice, c.units, times, c.time_how, data, grid.lon, grid.lat, depth, c.zname,
                angle is not None, angle, None, "", rotation_how=how)
    return part, fills


def _check_size(comps: list[_Component], lon, lat, lon_name: str, lat_name: str, used_bytes: int,
                where: str) -> None:
    """The float64 bytes the components will take -- on a curvilinear grid also its regular resampling --
    against the budget, before their data is read."""
    need = sum(validate.FLOAT_BYTES * math.prod(c.shape) for c in comps)
    nt, nz, ny, nx = comps[0].shape
    detail = (f"{' and '.join(c.choice.name for c in comps)}: {nt} time(s) x {nz} level(s) x {ny} x {nx} nodes"
              + (" each" if len(comps) > 1 else ""))
    if lon.ndim == 2 and not validate.separable(lon, lat):
        ry, rx = validate.resampled_shape(lon, lat, lon_name, lat_name, where)
        need += sum(validate.FLOAT_BYTES * c.shape[0] * c.shape[1] * ry * rx for c in comps)
        detail += f", resampled onto {ry} x {rx} regular nodes"
    validate.check_budget(need, used_bytes, where, detail)
