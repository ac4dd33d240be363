"""The parts read from current files (:mod:`simstack.ocean.reader`) made one grid, step by step:
U and V paired in time, turned east/north, land found, regular lat/lon axes, ascending, water and
bottom. Each step records what it chose in the ``describe()`` report.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from simstack.ocean import validate
from simstack.ocean.cf import CurrentsError
from simstack.ocean.reader import Part
from simstack.ocean.resample import onto_grid, resample_curvilinear
from simstack.ocean.rotation import to_east_north


def same_axis(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.allclose(a, b, rtol=0, atol=1e-6)


def stack_in_time(parts: list[Part], kind: str) -> tuple[np.ndarray, np.ndarray, list[Part]]:
    ps = [p for p in parts if p.kind == kind]
    times = np.concatenate([p.times for p in ps])
    data = np.concatenate([p.data for p in ps], axis=0)
    order = np.argsort(times, kind="stable")
    times, data = times[order], data[order]
    dup = np.flatnonzero(np.diff(times.astype(np.int64)) == 0)
    if len(dup):
        raise CurrentsError(f"{ps[0].path}: time {times[dup[0]]} appears in more than one file ({kind})")
    return times, data, ps



def paired(parts: list[Part], files: list[Path], window):
    """(times, U, V, U parts, V parts): U and V stacked in time, on one grid, cut to ``window``."""
    kinds = {p.kind for p in parts}
    if kinds != {"u", "v"}:
        missing = "northward (v)" if "v" not in kinds else "eastward (u)"
        raise CurrentsError(f"{files[0]}: no {missing} velocity in {len(files)} file(s) (give the U and V files)")
    tu, U, pu = stack_in_time(parts, "u")
    tv, V, pv = stack_in_time(parts, "v")
    ref = pu[0]
    if not np.array_equal(tu, tv):
        raise CurrentsError(f"{ref.path}: U and V have different times ({len(tu)} vs {len(tv)})")
    for p in pu[1:] + pv:
        if not same_axis(p.depth, ref.depth):
            raise CurrentsError(f"{p.path}: its depth levels differ from {ref.path}'s (files from different "
                                "products?)")
        if not (same_axis(p.lon, ref.lon) and same_axis(p.lat, ref.lat)) and (p.kind == "u" or not same_axis(p.lon, pv[0].lon)
                                                                      or not same_axis(p.lat, pv[0].lat)):
            raise CurrentsError(f"{p.path}: its grid differs from {(ref if p.kind == 'u' else pv[0]).path}'s "
                                "(files of one component from different grids or products)")
    if not (same_axis(pv[0].lon, ref.lon) and same_axis(pv[0].lat, ref.lat)):  # staggered (C-grid): V onto U's nodes
        V = onto_grid(pv[0].lon, pv[0].lat, V, ref.lon, ref.lat, ref.path, pv[0].path)
        ref.staggered = f"V interpolated onto U's nodes (linear; V's grid in {pv[0].path.name})"
    if U.shape != V.shape:
        raise CurrentsError(f"{ref.path}: U {U.shape} and V {V.shape} differ in shape")
    if window is not None:
        a, b = window
        keep = np.flatnonzero((tu >= a) & (tu <= b))
        lo = max(int(np.searchsorted(tu, a, "right")) - 1, 0)
        hi = min(int(np.searchsorted(tu, b, "left")) + 1, len(tu))
        sl = slice(min(lo, keep.min()) if len(keep) else lo, max(hi, keep.max() + 1) if len(keep) else hi)
        tu, U, V = tu[sl], U[sl], V[sl]
    return tu, U, V, pu, pv



def describe_parts(parts: list[Part], ref: Part, vref: Part, nt: int) -> dict:
    """The describe() lines on what was read: decoding notes, variables, time, depth."""
    notes = list(dict.fromkeys(n for p in parts for n in p.notes))
    return {
        **({"decoding": "; ".join(notes[:5]) + (f"; +{len(notes) - 5} more" if len(notes) > 5 else "")}
           if notes else {}),
        "u": {"variable": ref.choice.name, "how": ref.choice.how, "units": ref.units},
        "v": {"variable": vref.choice.name, "how": vref.choice.how, "units": vref.units},
        "time": ref.time_how + ("" if nt > 1 else "; one time: held steady"),
        "depth": f"{ref.depth_name!r}, positive down" if ref.depth_name else "none (surface field, any depth)",
        **({"staggered": ref.staggered} if ref.staggered else {}),
    }


def rotated(ref: Part, vref: Part, U, V, report: dict):
    """Grid-relative U, V turned east/north by the grid's angle (:mod:`simstack.ocean.rotation`)."""
    if ref.grid_relative != vref.grid_relative:
        raise CurrentsError(f"{ref.path}: one velocity component is grid-relative ({ref.choice.name if ref.grid_relative else vref.choice.name}) "
                            "and the other is not: expected both east/north or both along the grid's x/y")
    if not ref.grid_relative or ref.angle is None:
        return U, V
    a = ref.angle
    report["rotation"] = (f"grid-relative x/y turned east/north by the angle from {ref.rotation_how}; "
                          f"grid x axis {np.degrees(np.nanmin(a)):.1f}..{np.degrees(np.nanmax(a)):.1f} deg "
                          "from east (counter-clockwise)")
    report["grid_angle_deg"] = [float(np.degrees(np.nanmin(a))), float(np.degrees(np.nanmax(a)))]
    return to_east_north(U, V, a)


def land_mask(ref: Part, U, V, land: str, report: dict) -> np.ndarray:
    """Where U and V have data (nt, nz, ny, nx): finite, in the mask, not 0-filled land."""
    finite = np.isfinite(U) & np.isfinite(V)
    how_land = "NaN (fill values)"
    if ref.mask is not None and land == "auto":
        finite &= ref.mask[None, None]
        how_land = ref.mask_how
    zero = (U == 0) & (V == 0)
    zero_all_t = zero.all(axis=0, keepdims=True)
    if land == "zero" or (land == "auto" and finite.all() and zero_all_t[:, 0].mean() > 0.001):
        finite &= ~zero_all_t
        how_land = "exact zeros at every time (0-filled land)"
    report["land"] = how_land
    return finite


def on_regular_grid(ref: Part, U, V, finite, report: dict):
    """(lon, lat 1-D, U, V, finite, bathymetry or None) on a regular lat/lon grid: a 2-D grid that is
    rectilinear read as such, a curvilinear one resampled (keeping its land and its bottom)."""
    lon, lat = ref.lon, ref.lat
    bathy = None if ref.bathymetry is None else ref.bathymetry[0]
    if lon.ndim == 1:
        report["grid_kind"] = "rectilinear lat/lon"
    elif validate.separable(lon, lat):
        lon, lat = lon[0], lat[:, 0]
        report["grid_kind"] = "2-D lon/lat that is rectilinear"
    else:
        valid = finite.all(axis=0)  # (nz, ny, nx): data at every time
        lon, lat, U, V, _valid1, ex = resample_curvilinear(lon, lat, np.where(finite, U, np.nan),
                                                            np.where(finite, V, np.nan), valid,
                                                            () if bathy is None else (bathy,))
        bathy = ex[0] if ex else None
        finite = np.isfinite(U) & np.isfinite(V)
        report["grid_kind"] = "curvilinear 2-D lon/lat, resampled once onto a regular lat/lon grid (linear)"
    return lon, lat, U, V, finite, bathy


def ascending(lon, lat, depth, U, V, finite, bathy, path):
    """Every axis ascending (longitudes in -180..180), the arrays flipped alike."""
    lon = np.where(lon > 180.0, lon - 360.0, lon) if lon.max() > 180.0 else lon
    if len(lon) > 1 and lon[0] > lon[-1]:
        lon, U, V, finite = lon[::-1], U[..., ::-1], V[..., ::-1], finite[..., ::-1]
        bathy = None if bathy is None else bathy[:, ::-1]
    if len(lat) > 1 and lat[0] > lat[-1]:
        lat, U, V, finite = lat[::-1], U[..., ::-1, :], V[..., ::-1, :], finite[..., ::-1, :]
        bathy = None if bathy is None else bathy[::-1]
    if len(depth) > 1 and depth[0] > depth[-1]:
        depth, U, V, finite = depth[::-1], U[:, ::-1], V[:, ::-1], finite[:, ::-1]
    if len(lon) > 1 and not np.all(np.diff(lon) > 0):
        raise CurrentsError(f"{path}: longitudes are not monotonic (a grid across the dateline is not supported)")
    return lon, lat, depth, U, V, finite, bathy


def water_and_bottom(depth, U, V, finite, bathy, ref: Part, report: dict):
    """(water (ny, nx), water depth (ny, nx) m or None, U, V): water has data at the top level at every
    time; the water depth is the bathymetry variable's where it has one, else the last level with data;
    below it the deepest valid value holds; land is 0."""
    water = finite[:, 0].all(axis=0)
    some = finite[:, 0].any(axis=0) & ~water
    if some.any():
        report["coverage"] = (f"{int(some.sum())} nodes have data at some times only: counted as no data "
                              f"(water at every time: {int(water.sum())} of {water.size})")
    bottom = None
    if len(depth) > 1:
        valid_col = finite.all(axis=0)  # (nz, ny, nx)
        first_gap = np.where(valid_col.all(axis=0), len(depth), np.argmin(valid_col, axis=0))
        kbot = np.clip(first_gap - 1, 0, len(depth) - 1)
        bottom = np.where(water, depth[kbot], np.nan)
        ks = np.arange(len(depth))[:, None, None]
        src = np.minimum(ks, kbot[None])  # below the bottom: the deepest valid level's value
        jj, ii = np.meshgrid(np.arange(U.shape[2]), np.arange(U.shape[3]), indexing="ij")
        U = U[:, src, jj[None], ii[None]]
        V = V[:, src, jj[None], ii[None]]
        report["bottom"] = "the last level with data in each column is the water depth"
    if bathy is not None:
        have = water & np.isfinite(bathy)
        bottom = np.where(have, bathy, np.nan if bottom is None else bottom)
        report["bottom"] = (f"{ref.bathymetry[1]} is the water depth ({int(have.sum())} of {int(water.sum())} "
                            "water nodes" + (", the others the last level with data)" if len(depth) > 1 else ")"))
    U = np.where(water[None, None], np.nan_to_num(U, nan=0.0), 0.0)
    V = np.where(water[None, None], np.nan_to_num(V, nan=0.0), 0.0)
    return water, bottom, U, V

