"""Checks on a current file's axes and declared sizes, made before its data is read.

Why a module of its own: the reader (:mod:`simstack.ocean.reader`) is the
one door through which ``simstack currents``, ``plan --field`` and
``run --field`` (and campaigns, ensembles, the DR list) open a file. A file
whose latitudes are all equal, or that declares sparse 18 GiB variables,
used to end in a ValueError deep in the grid or in a MemoryError; here it is
refused first, in one line that names the file, the variable and what was
expected -- and for a too-large file, how big it is and how to subset it.

Sizes are what the reader would hold: float64 (8 bytes a value, whatever the
file's own dtype), after the window (``bbox``/``time_window``) is applied.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from simstack.limits import CURRENT_MPS, WATER_DEPTH_M
from simstack.ocean.cf import CurrentsError

__all__ = ["MAX_FIELD_BYTES", "MAX_COORD_BYTES", "FLOAT_BYTES", "check_declared", "check_declared_velocity",
           "check_axis", "check_depth", "check_lon_lat", "check_budget", "check_speeds", "undeclared_fill", "separable",
           "resampled_shape", "gib"]

#: Float64 bytes of U and V together (all files, after the window) the reader accepts. Why 1 GiB: while
#: assembling, the reader holds about five such copies (raw + float64 + masks + the bottom gather; measured
#: by benchmarks/current_checks.py: 149 MiB of U+V -> 4.8x that in peak RSS above the interpreter), so 1 GiB
#: peaks near 5 GiB -- a workstation's share, not the whole machine. A larger file is refused with its size
#: and how to cut a window out of it.
MAX_FIELD_BYTES = 1 << 30
#: Float64 bytes of one coordinate (lon, lat, depth, time) read to find a window: decoding a
#: time axis holds about four copies of it, and no real grid has 16 million nodes along one axis.
MAX_COORD_BYTES = MAX_FIELD_BYTES // 8
FLOAT_BYTES = 8
#: Plausible horizontal coordinates (degrees); beyond them is a fill value read as a position.
LAT_RANGE_DEG = (-90.0, 90.0)
LON_RANGE_DEG = (-360.0, 360.0)
#: A raw velocity this large (any unit) is a fill value, not a measurement: models write 1e20, 1e30,
#: 9.97e36 for land, and a file that forgets its ``_FillValue`` hands them over as numbers.
UNDECLARED_FILL_MIN = 1e10

SUBSET_HINT = ("cut a window out of it first, e.g. `ncks -d time,0,23 -d lat,30.,35. -d lon,-80.,-75. IN.nc OUT.nc` "
               "or xarray's .sel(...).to_netcdf(...), or read one with "
               "simstack.ocean.open_currents(..., bbox=(lat_min, lat_max, lon_min, lon_max), time_window=(t0, t1))")


def gib(nbytes: float) -> str:
    """A byte count as pilots read it (GiB above 1 GiB, else MiB)."""
    return f"{nbytes / 2**30:.1f} GiB" if nbytes >= 2**30 else f"{nbytes / 2**20:.1f} MiB"


def _float_bytes(shape: Sequence[int]) -> int:
    return FLOAT_BYTES * math.prod(int(n) for n in shape)


def check_declared(ds, names: Sequence[str], where: str) -> None:
    """Refuse a coordinate (lon, lat, depth, time) whose declared size is over
    :data:`MAX_COORD_BYTES`.

    Checked on the declared shape, before ``.values`` reads it: an unwritten variable in NetCDF-4 is
    sparse, so a 44 kB file can declare gigabytes."""
    for n in dict.fromkeys(names):
        if n is None or n not in ds.variables:
            continue
        var = ds.variables[n]
        need = _float_bytes(var.shape)
        if need > MAX_COORD_BYTES:
            dims = " x ".join(f"{d} {s}" for d, s in zip(var.dims, var.shape))
            raise CurrentsError(f"{where}: coordinate {n!r} declares {dims} values ({gib(need)} as float64), over "
                                f"simstack's {gib(MAX_COORD_BYTES)} for one coordinate (MAX_COORD_BYTES); "
                                f"{SUBSET_HINT}")


def check_declared_velocity(ds, names: Sequence[str], used_bytes: int, where: str) -> None:
    """Without a window, the velocity variables' whole declared size against :data:`MAX_FIELD_BYTES` --
    before any coordinate is read, so a file of sparse gigabytes costs nothing to refuse."""
    names = [n for n in dict.fromkeys(names) if n is not None]
    need = sum(_float_bytes(ds.variables[n].shape) for n in names)
    v = ds.variables[names[0]]
    shape = " x ".join(f"{d} {s}" for d, s in zip(v.dims, v.shape))
    check_budget(need, used_bytes, where, f"{' and '.join(names)}: {shape}" + (" each" if len(names) > 1 else ""))


def _show(v: float) -> str:
    return f"{v:.6g}"


def check_axis(values: np.ndarray, name: str, what: str, where: str, *, lo: float | None = None,
               hi: float | None = None, min_len: int = 1, show=_show) -> np.ndarray:
    """``values`` (1-D) if finite, within [lo, hi] and strictly increasing or decreasing; else CurrentsError.

    The message says which: missing values, a value out of range, constant, a repeated value, or the
    index where the direction turns -- with the file and the variable's name."""
    a = np.asarray(values, dtype=float).ravel()
    label = f"{where}: {what} {name!r}"
    if len(a) < min_len:
        raise CurrentsError(f"{label} has {len(a)} value(s): a field needs at least {min_len} {what}s")
    bad = np.flatnonzero(~np.isfinite(a))
    if len(bad):
        raise CurrentsError(f"{label} has {len(bad)} missing or non-finite value(s) (first at index {bad[0]}): "
                            "expected a value at every node")
    if lo is not None and hi is not None:
        out = np.flatnonzero((a < lo) | (a > hi))
        if len(out):
            k = int(out[0])
            raise CurrentsError(f"{label} has {len(out)} value(s) outside {show(lo)}..{show(hi)} (first "
                                f"{show(a[k])} at index {k}; a fill value read as a coordinate?)")
    if len(a) < 2:
        return a
    d = np.diff(a)
    if np.all(d == 0):
        raise CurrentsError(f"{label} is constant (all {len(a)} values are {show(a[0])}): expected strictly "
                            "increasing or decreasing values")
    sign = 1.0 if d[np.flatnonzero(d)[0]] > 0 else -1.0
    wrong = np.flatnonzero(d * sign <= 0)
    if len(wrong):
        k = int(wrong[0])
        if d[k] == 0:
            raise CurrentsError(f"{label} repeats the value {show(a[k])} at indexes {k} and {k + 1}: expected "
                                "strictly increasing or decreasing values")
        turn = "falls" if sign > 0 else "rises"
        raise CurrentsError(f"{label} is not monotonic: it {turn} from {show(a[k])} to {show(a[k + 1])} at index "
                            f"{k + 1}: expected strictly increasing or decreasing values")
    return a


def check_depth(z: np.ndarray, name: str, where: str) -> np.ndarray:
    """Depth levels (m, positive down): finite, strictly monotonic, no deeper than the deepest ocean."""
    hi = WATER_DEPTH_M.hi
    return check_axis(z, name, "depth", where, lo=-hi, hi=hi)


def check_lon_lat(lon: np.ndarray, lat: np.ndarray, lon_name: str, lat_name: str, where: str) -> None:
    """Horizontal coordinates: 1-D axes each strictly monotonic with >= 2 nodes; a 2-D (curvilinear) grid
    finite, in range, at least 2 x 2, and varying along both of its dimensions."""
    if lon.ndim == 1:
        check_axis(lon, lon_name, "longitude", where, lo=LON_RANGE_DEG[0], hi=LON_RANGE_DEG[1], min_len=2)
        check_axis(lat, lat_name, "latitude", where, lo=LAT_RANGE_DEG[0], hi=LAT_RANGE_DEG[1], min_len=2)
        return
    for a, n, what, (lo, hi) in ((lon, lon_name, "longitude", LON_RANGE_DEG),
                                 (lat, lat_name, "latitude", LAT_RANGE_DEG)):
        if min(a.shape) < 2:
            raise CurrentsError(f"{where}: {what} {n!r} is a {a.shape[0]} x {a.shape[1]} grid: a field needs at "
                                "least 2 x 2 nodes")
        # finite and in range here; the order of a 2-D grid's nodes is checked by its spacing below
        bad = np.flatnonzero(~np.isfinite(a.ravel()))
        if len(bad):
            raise CurrentsError(f"{where}: {what} {n!r} has {len(bad)} missing or non-finite value(s) (first at "
                                f"flat index {bad[0]}): expected a position at every node (land too)")
        out = np.flatnonzero((a.ravel() < lo) | (a.ravel() > hi))
        if len(out):
            at = tuple(int(k) for k in np.unravel_index(int(out[0]), a.shape))
            raise CurrentsError(f"{where}: {what} {n!r} has {len(out)} value(s) outside {lo:g}..{hi:g} (first "
                                f"{a.ravel()[out[0]]:.6g} at index {at}; a fill value read as a coordinate?)")
    if separable(lon, lat):  # read as 1-D axes: the same checks as those
        check_axis(lon[0], lon_name, "longitude", where)
        check_axis(lat[:, 0], lat_name, "latitude", where)
    else:
        resampled_shape(lon, lat, lon_name, lat_name, where)


def separable(lon2: np.ndarray, lat2: np.ndarray) -> bool:
    """True if a 2-D lon/lat grid is rectilinear (lon constant down columns, lat along rows): read as 1-D."""
    return bool(np.allclose(lon2, lon2[:1, :], atol=1e-7) and np.allclose(lat2, lat2[:, :1], atol=1e-7))


def resampled_shape(lon: np.ndarray, lat: np.ndarray, lon_name: str, lat_name: str, where: str) -> tuple[int, int]:
    """(ny, nx) of the regular grid a 2-D lon/lat grid is resampled onto (its median spacing, as
    ``resample.resample_curvilinear`` does); CurrentsError if a spacing is 0 (a constant or degenerate grid)."""
    dlon = float(np.median(np.abs(np.diff(lon, axis=1))))
    dlat = float(np.median(np.abs(np.diff(lat, axis=0))))
    for step, n, what, along in ((dlon, lon_name, "longitude", "its last dimension"),
                                 (dlat, lat_name, "latitude", "its first dimension")):
        if not step > 0:
            raise CurrentsError(f"{where}: {what} {n!r} does not change along {along} (median step 0): expected a "
                                "grid whose longitude grows along x and latitude along y (a constant axis, or a "
                                "grid turned by 90 degrees, is not supported)")
    nx = int((float(lon.max()) - float(lon.min())) / dlon) + 1
    ny = int((float(lat.max()) - float(lat.min())) / dlat) + 1
    return ny, nx


def check_budget(need_bytes: int, used_bytes: int, where: str, detail: str) -> None:
    """Refuse reading ``need_bytes`` more (float64 U and V of one file) when it takes the total over
    :data:`MAX_FIELD_BYTES`; ``detail`` says what the count is made of."""
    if used_bytes + need_bytes <= MAX_FIELD_BYTES:
        return
    before = f", on top of {gib(used_bytes)} from the files before it" if used_bytes else ""
    raise CurrentsError(f"{where}: its velocity would take {gib(need_bytes)} in memory ({detail}, as float64){before}; "
                        f"simstack reads at most {gib(MAX_FIELD_BYTES)} of U and V (MAX_FIELD_BYTES); {SUBSET_HINT}")


def undeclared_fill(raw: np.ndarray) -> np.ndarray:
    """True where a raw velocity value (file units, after xarray's own masking) is at least
    :data:`UNDECLARED_FILL_MIN`: a land value the file does not declare as ``_FillValue``."""
    with np.errstate(invalid="ignore"):
        return np.abs(raw) >= UNDECLARED_FILL_MIN


def check_speeds(data: np.ndarray, name: str, units: str, where: str, dims: Sequence[str] = ()) -> None:
    """A velocity component (m/s, NaN = no data) no faster than :data:`limits.CURRENT_MPS` anywhere: a
    larger value is a fill value the file does not declare, or the wrong units -- never a current.
    The message names the first bad index (along ``dims``, the order ``data`` is in)."""
    finite = np.isfinite(data)
    hi = float(np.max(data, initial=-np.inf, where=finite))
    lo = float(np.min(data, initial=np.inf, where=finite))
    limit = CURRENT_MPS.hi
    if hi <= limit and lo >= -limit:
        return
    fast = np.abs(np.where(finite, data, 0.0)) > limit
    n = int(np.count_nonzero(fast))
    first = np.unravel_index(int(np.argmax(fast)), data.shape)
    at = ", ".join(f"{d} {int(k)}" for d, k in zip(dims, first)) if len(dims) == data.ndim else \
        str(tuple(int(k) for k in first))
    worst = hi if hi > -lo else lo
    raise CurrentsError(f"{where}: {name} has {n} value(s) faster than {limit:g} m/s (first {float(data[first]):.6g} "
                        f"m/s at index [{at}], up to {worst:.6g} m/s read as {units!r}; {CURRENT_MPS.why}): "
                        "a fill value without _FillValue, or the wrong units?")
