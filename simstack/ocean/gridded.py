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
import math
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from simstack.geo import LocalFrame, metres_per_degree
from simstack.ocean import cf, validate
from simstack.ocean.base import CurrentField, EnvironmentLimit
from simstack.ocean.cf import CurrentsError
from simstack.ocean.grid_kernel import STATUS_TEXT, grid_bottom, grid_uv_many, pack
from simstack.ocean.reader import Part, read_file
from simstack.ocean.rotation import to_east_north

__all__ = ["GriddedCurrent", "open_currents", "OutsideField", "CurrentsError", "expand_paths"]


class OutsideField(CurrentsError, EnvironmentLimit):
    """A point the field has no data for (outside the grid or time span, too deep, on land)."""

    def __init__(self, message: str, status: int = 0) -> None:
        super().__init__(message)
        self.status = status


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


# ---------------------------------------------------------------------------- the field

class GriddedCurrent(CurrentField):
    """A current on a lat/lon(/depth/time) grid, linear in x, y, z, t (see the module docstring).

    Attributes: ``lon_deg`` (nx,), ``lat_deg`` (ny,), ``z_m`` (nz,), ``t_s``
    (nt,) s since ``epoch`` (numpy datetime64, UTC), ``u``/``v`` (nt, nz, ny,
    nx) m/s with land 0, ``water`` (ny, nx) bool, ``bottom_m`` (ny, nx) water
    depth (m, NaN on land) or None for a surface-only field, ``frame``, ``sources``.
    """

    #: The planner's edge cost runs this field inside its compiled kernel (``codes``/``params``).
    grid_kernel = True

    def __init__(self, lon_deg, lat_deg, z_m, t_s, u, v, water, *, frame: LocalFrame | None = None,
                 epoch: np.datetime64 | None = None, bottom_m=None, sources: Sequence[str] = (),
                 report: dict | None = None) -> None:
        super().__init__()
        self.lon_deg = np.asarray(lon_deg, dtype=float)
        self.lat_deg = np.asarray(lat_deg, dtype=float)
        self.z_m = np.asarray(z_m, dtype=float)
        self.t_s = np.asarray(t_s, dtype=float)
        self.u = np.ascontiguousarray(u, dtype=float)
        self.v = np.ascontiguousarray(v, dtype=float)
        self.water = np.asarray(water, dtype=bool)
        self.bottom_m = None if bottom_m is None else np.asarray(bottom_m, dtype=float)
        self._bottom_flat = None if bottom_m is None else np.ascontiguousarray(np.nan_to_num(self.bottom_m, nan=0.0)).ravel()
        self.epoch = np.datetime64(epoch, "ms") if epoch is not None else np.datetime64("1970-01-01", "ms")
        self.sources = tuple(str(s) for s in sources)
        self.report = dict(report or {})
        shape = (len(self.t_s), len(self.z_m), len(self.lat_deg), len(self.lon_deg))
        if self.u.shape != shape or self.v.shape != shape or self.water.shape != shape[2:]:
            raise ValueError(f"grid shapes disagree: u {self.u.shape}, v {self.v.shape}, water {self.water.shape}, "
                             f"axes {shape}")
        for name, a in (("lon", self.lon_deg), ("lat", self.lat_deg), ("depth", self.z_m), ("time", self.t_s)):
            if len(a) > 1 and not np.all(np.diff(a) > 0):
                raise ValueError(f"{name} axis must be strictly ascending")
        if frame is None:
            frame = LocalFrame(float(np.mean(self.lat_deg[[0, -1]])), float(np.mean(self.lon_deg[[0, -1]])))
        self._set_frame(frame)
        self._max_speed = float(np.max(np.hypot(self.u, self.v))) if self.u.size else 0.0

    # -- frame and time -------------------------------------------------------------------
    def _set_frame(self, frame: LocalFrame) -> None:
        self.frame = frame
        m_lat, m_lon = metres_per_degree(frame.lat0_deg)
        self.x_m = (self.lon_deg - frame.lon0_deg) * m_lon
        self.y_m = (self.lat_deg - frame.lat0_deg) * m_lat
        self.codes, self.params = pack(self.x_m, self.y_m, self.z_m, self.t_s, self.u, self.v, self.water)

    def with_frame(self, frame: LocalFrame) -> "GriddedCurrent":
        """The same data in another LocalFrame (x/y axes recomputed; u/v shared), with its own ``calls``."""
        g = object.__new__(GriddedCurrent)
        g.__dict__.update(self.__dict__)
        g.calls = 0
        if frame != self.frame:
            g._set_frame(frame)
        return g

    def time_s(self, when: str | np.datetime64) -> float:
        """Field time (s since ``epoch``) of an ISO 8601 UTC time or datetime64."""
        t = cf.parse_iso_time(when) if isinstance(when, str) else np.datetime64(when, "ms")
        return float((t - self.epoch) / np.timedelta64(1, "ms")) / 1000.0

    def datetime(self, t_s: float) -> np.datetime64:
        return self.epoch + np.timedelta64(int(round(t_s * 1000.0)), "ms")

    @property
    def steady(self) -> bool:
        return len(self.t_s) == 1

    @property
    def depth_dependent(self) -> bool:
        return len(self.z_m) > 1

    @property
    def time_span_s(self) -> tuple[float, float]:
        """(first, last) field time with data; (-inf, inf) for a steady field."""
        return (-math.inf, math.inf) if self.steady else (float(self.t_s[0]), float(self.t_s[-1]))

    @property
    def bounds_xy_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the grid in the frame's metres."""
        return float(self.x_m[0]), float(self.x_m[-1]), float(self.y_m[0]), float(self.y_m[-1])

    # -- the CurrentField interface -------------------------------------------------------
    def _velocity(self, x, y, z, t):
        shape = x.shape
        xs, ys, zs, ts = (np.asarray(a, dtype=np.float64).flatten() for a in (x, y, z, t))  # fresh, writeable
        u = np.empty(xs.shape)
        v = np.empty(xs.shape)
        st = np.empty(xs.shape, dtype=np.int64)
        bad = grid_uv_many(self.codes, self.params, xs, ys, zs, ts, u, v, st)
        if bad:
            k = int(np.flatnonzero(st)[0])
            raise self.outside_error(float(xs[k]), float(ys[k]), float(zs[k]), float(ts[k]), int(st[k]), bad)
        return u.reshape(shape), v.reshape(shape)

    def outside_error(self, x: float, y: float, z: float, t: float, status: int, n: int = 1) -> OutsideField:
        lat, lon = self.frame.to_latlon(x, y)
        src = self.sources[0] + (f" (+{len(self.sources) - 1} files)" if len(self.sources) > 1 else "") \
            if self.sources else "gridded field"
        span = (f"lat {self.lat_deg[0]:.3f}..{self.lat_deg[-1]:.3f}, lon {self.lon_deg[0]:.3f}..{self.lon_deg[-1]:.3f}, "
                f"depth to {self.z_m[-1]:g} m"
                + ("" if self.steady else f", {self.datetime(self.t_s[0])}..{self.datetime(self.t_s[-1])} UTC"))
        more = f" ({n} points)" if n > 1 else ""
        return OutsideField(f"{src}: point lat {float(lat):.4f}, lon {float(lon):.4f}, depth {z:g} m, "
                            f"{self.datetime(t)} UTC is {STATUS_TEXT[status]}{more}; the field covers {span}", status)

    def max_speed(self) -> float:
        return self._max_speed

    # -- land and bottom ------------------------------------------------------------------
    def _nearest(self, x, y):
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        inside = (x >= self.x_m[0]) & (x <= self.x_m[-1]) & (y >= self.y_m[0]) & (y <= self.y_m[-1])
        i = np.clip(np.searchsorted(self.x_m, x), 1, max(len(self.x_m) - 1, 1))
        i = np.where(np.abs(x - self.x_m[i - 1]) <= np.abs(self.x_m[np.minimum(i, len(self.x_m) - 1)] - x), i - 1, i)
        j = np.clip(np.searchsorted(self.y_m, y), 1, max(len(self.y_m) - 1, 1))
        j = np.where(np.abs(y - self.y_m[j - 1]) <= np.abs(self.y_m[np.minimum(j, len(self.y_m) - 1)] - y), j - 1, j)
        return np.clip(i, 0, len(self.x_m) - 1), np.clip(j, 0, len(self.y_m) - 1), inside

    def is_water(self, x, y) -> np.ndarray:
        """True where the nearest grid node is water (inside the grid); the planner's land test."""
        i, j, inside = self._nearest(x, y)
        return inside & self.water[j, i]

    def not_navigable(self, x, y, min_water_depth_m: float = 0.0) -> np.ndarray:
        """True where the planner must not go: land / no data at the nearest node, outside the grid, or
        (3-D fields) a water depth there below ``min_water_depth_m``."""
        i, j, inside = self._nearest(x, y)
        bad = ~(inside & self.water[j, i])
        if min_water_depth_m > 0.0 and self.bottom_m is not None:
            with np.errstate(invalid="ignore"):
                bad |= ~(self.bottom_m[j, i] >= min_water_depth_m)
        return bad

    def cell_lines_m(self) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) midlines between the nodes (m, in the frame): the sides of the cells over which
        :meth:`is_water` / :meth:`not_navigable` (nearest node) are constant."""
        return 0.5 * (self.x_m[:-1] + self.x_m[1:]), 0.5 * (self.y_m[:-1] + self.y_m[1:])

    @property
    def node_spacing_m(self) -> float:
        """The smallest node spacing in x or y (m): the resolution land is sampled at."""
        d = [np.min(np.diff(a)) for a in (self.x_m, self.y_m) if len(a) > 1]
        return float(min(d)) if d else math.inf

    def water_depth_m(self, x: float, y: float) -> float:
        """Water depth (m) at LMC (x, y): the last valid level, linear between water nodes.

        0.0 on land (the nearest node is land) or outside the grid. For the
        driver's seafloor and altimeter (``drivers.environment.Environment``),
        compiled: it is called every sub-step."""
        if self.bottom_m is None:
            raise CurrentsError("the field has one depth level: it does not know the water depth")
        return float(grid_bottom(self.codes, self.params, self._bottom_flat, float(x), float(y)))

    # -- what was read --------------------------------------------------------------------
    def describe(self) -> dict:
        """What the reader found: variables and how, units, grid, levels, times, land, speeds."""
        d = {k: v for k, v in self.report.items() if k != "grid_kind"}
        d.update({
            "files": list(self.sources),
            "grid": {"kind": self.report.get("grid_kind", "rectilinear lat/lon"), "nx": len(self.lon_deg), "ny": len(self.lat_deg),
                     "lon_deg": [float(self.lon_deg[0]), float(self.lon_deg[-1])],
                     "lat_deg": [float(self.lat_deg[0]), float(self.lat_deg[-1])],
                     "dlon_deg": float(np.median(np.diff(self.lon_deg))) if len(self.lon_deg) > 1 else None,
                     "dlat_deg": float(np.median(np.diff(self.lat_deg))) if len(self.lat_deg) > 1 else None},
            "depth_levels_m": [float(z) for z in self.z_m],
            "times": {"n": len(self.t_s), "first": str(self.datetime(self.t_s[0])) + "Z",
                      "last": str(self.datetime(self.t_s[-1])) + "Z", "epoch": str(self.epoch) + "Z",
                      "steady": self.steady},
            "frame": {"lat0_deg": self.frame.lat0_deg, "lon0_deg": self.frame.lon0_deg},
            "land_fraction": float(1.0 - self.water.mean()),
            "water_depth_m": None if self.bottom_m is None else {
                "min": float(np.nanmin(self.bottom_m)) if self.water.any() else None,
                "max": float(np.nanmax(self.bottom_m)) if self.water.any() else None},
            "max_speed_mps": self._max_speed,
            "speed_at_depth": self.speed_stats(),
        })
        return d

    def speed_stats(self, depths_m: Iterable[float] | None = None) -> list[dict]:
        """Speed statistics over water nodes and times at a few levels (m/s)."""
        if depths_m is None:
            want = [0.0, 50.0, 100.0, 200.0, 500.0, 1000.0]
            ks = sorted({int(np.argmin(np.abs(self.z_m - d))) for d in want if d <= self.z_m[-1] + 1e-9})
        else:
            ks = sorted({int(np.argmin(np.abs(self.z_m - d))) for d in depths_m})
        out = []
        for k in ks:
            s = np.hypot(self.u[:, k], self.v[:, k])[:, self.water]
            if self.bottom_m is not None:
                s = s[:, self.bottom_m[self.water] >= self.z_m[k] - 1e-9]
            if s.size == 0:
                continue
            out.append({"depth_m": float(self.z_m[k]), "mean": float(s.mean()), "p95": float(np.percentile(s, 95)),
                        "max": float(s.max()), "nodes": int(s.shape[1])})
        return out

    def __repr__(self) -> str:
        src = Path(self.sources[0]).name if self.sources else "?"
        more = f"+{len(self.sources) - 1}" if len(self.sources) > 1 else ""
        return (f"GriddedCurrent({src}{more}: {len(self.lon_deg)}x{len(self.lat_deg)} nodes, "
                f"{len(self.z_m)} levels, {len(self.t_s)} times)")


# ---------------------------------------------------------------------------- assembling

def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.allclose(a, b, rtol=0, atol=1e-6)


def _stack(parts: list[Part], kind: str) -> tuple[np.ndarray, np.ndarray, list[Part]]:
    ps = [p for p in parts if p.kind == kind]
    times = np.concatenate([p.times for p in ps])
    data = np.concatenate([p.data for p in ps], axis=0)
    order = np.argsort(times, kind="stable")
    times, data = times[order], data[order]
    dup = np.flatnonzero(np.diff(times.astype(np.int64)) == 0)
    if len(dup):
        raise CurrentsError(f"{ps[0].path}: time {times[dup[0]]} appears in more than one file ({kind})")
    return times, data, ps


def _grid_barycentric(points: np.ndarray, simplices: np.ndarray, lon1: np.ndarray, lat1: np.ndarray):
    """(flat node index, (n, 3) triangle corners, (n, 3) weights) of every node of the grid lon1 x lat1
    (ascending axes) inside a triangle -- each triangle's bounding box of nodes tested, all at once.

    Why not scipy's ``find_simplex``: its barycentric transforms took 7 s for the 6 000 triangles of a
    51 x 64 HYCOM grid (float32 axes make slivers), on every read of a curvilinear file."""
    P = points[simplices]  # (m, 3, 2)
    dx, dy = float(np.min(np.diff(lon1))), float(np.min(np.diff(lat1)))
    ex, ey = 1e-9 * dx, 1e-9 * dy
    i0 = np.searchsorted(lon1, P[..., 0].min(axis=1) - ex, "left")
    i1 = np.searchsorted(lon1, P[..., 0].max(axis=1) + ex, "right") - 1
    j0 = np.searchsorted(lat1, P[..., 1].min(axis=1) - ey, "left")
    j1 = np.searchsorted(lat1, P[..., 1].max(axis=1) + ey, "right") - 1
    ni, nj = np.maximum(i1 - i0 + 1, 0), np.maximum(j1 - j0 + 1, 0)
    cnt = ni * nj
    t = np.repeat(np.arange(len(P)), cnt)
    k = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    ii, jj = i0[t] + k % ni[t], j0[t] + k // ni[t]
    px, py = lon1[ii], lat1[jj]
    (ax, ay), (bx, by), (cx, cy) = (P[t, q].T for q in range(3))
    det = (by - cy) * (ax - cx) + (cx - bx) * (ay - cy)
    ok = np.abs(det) > 1e-12 * abs(dx * dy)  # slivers of no area hold no node of their own
    d = np.where(ok, det, 1.0)
    w0 = ((by - cy) * (px - cx) + (cx - bx) * (py - cy)) / d
    w1 = ((cy - ay) * (px - cx) + (ax - cx) * (py - cy)) / d
    w = np.stack([w0, w1, 1.0 - w0 - w1], axis=1)
    ok &= (w >= -1e-9).all(axis=1)
    flat = jj * len(lon1) + ii
    nodes, first = np.unique(flat[ok], return_index=True)  # a node on a shared side: one triangle's
    sel = np.flatnonzero(ok)[first]
    return nodes, simplices[t[sel]], np.clip(w[sel], 0.0, 1.0)


def _weighted(vals: np.ndarray, nodes, corners, w, n: int) -> np.ndarray:
    """(rows, n): each row of ``vals`` (rows, source nodes) at the target nodes, NaN where none."""
    out = np.full((len(vals), n), np.nan)
    for c in range(0, len(vals), 64):  # 64 rows at a time: bounded memory on long time series
        vc = vals[c:c + 64]
        out[c:c + 64, nodes] = sum(vc[:, corners[:, q]] * w[:, q] for q in range(3))
    return out


def _resample_curvilinear(lon2, lat2, u, v, valid, extra=()):
    """A 2-D lon/lat grid onto a regular lat/lon grid at its median spacing (linear on a triangulation).

    ``valid`` (nz, ny, nx): where each level has data; a regular node is valid at a level only if all
    three nodes around it are (NaN below the seabed stays NaN: the bottom is kept). ``extra``: more
    (ny, nx) fields (a bathymetry) resampled alike, NaN where a node around is NaN. Returns
    (lon1, lat1, u, v, valid, extras); outside the grid's hull is NaN."""
    from scipy.spatial import Delaunay

    dlon = float(np.median(np.abs(np.diff(lon2, axis=1))))
    dlat = float(np.median(np.abs(np.diff(lat2, axis=0))))
    lon1 = np.arange(lon2.min(), lon2.max() + 1e-9, dlon)
    lat1 = np.arange(lat2.min(), lat2.max() + 1e-9, dlat)
    pts = np.column_stack([lon2.ravel(), lat2.ravel()])
    nodes, corners, w = _grid_barycentric(pts, Delaunay(pts).simplices, lon1, lat1)
    nt, nz = u.shape[:2]
    vals = np.concatenate([np.nan_to_num(u).reshape(nt * nz, -1), np.nan_to_num(v).reshape(nt * nz, -1),
                           valid.reshape(nz, -1).astype(float)] + [np.reshape(e, (1, -1)) for e in extra], axis=0)
    out = _weighted(vals, nodes, corners, w, len(lat1) * len(lon1)).reshape(len(vals), len(lat1), len(lon1))
    shape = (nt, nz, len(lat1), len(lon1))
    uu, vv = out[:nt * nz].reshape(shape), out[nt * nz:2 * nt * nz].reshape(shape)
    k = 2 * nt * nz
    valid1 = np.nan_to_num(out[k:k + nz], nan=0.0) > 1.0 - 1e-9  # (nz, ny1, nx1)
    extras = [out[k + nz + i] for i in range(len(extra))]
    return lon1, lat1, np.where(valid1[None], uu, np.nan), np.where(valid1[None], vv, np.nan), valid1, extras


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
    tu, U, V, pu, pv = _paired(parts, files, window)
    ref = pu[0]  # V is on its grid (staggered files: interpolated onto it)
    report = _report(parts, ref, pv[0], len(tu))
    U, V = _rotated(ref, pv[0], U, V, report)
    finite = _land(ref, U, V, land, report)
    lon, lat, U, V, finite, bathy = _regular(ref, U, V, finite, report)
    lon, lat, depth, U, V, finite, bathy = _ascending(lon, lat, ref.depth, U, V, finite, bathy, ref.path)
    water, bottom, U, V = _water_and_bottom(depth, U, V, finite, bathy, ref, report)
    ep = (cf.parse_iso_time(epoch, "epoch") if isinstance(epoch, str) else np.datetime64(epoch, "ms")) \
        if epoch is not None else tu[0]
    t_s = (tu - ep).astype("timedelta64[ms]").astype(np.int64) / 1000.0
    return GriddedCurrent(lon, lat, depth, t_s, U, V, water, frame=frame, epoch=ep, bottom_m=bottom,
                          sources=[str(f) for f in files], report=report)


def _paired(parts: list[Part], files: list[Path], window):
    """(times, U, V, U parts, V parts): U and V stacked in time, on one grid, cut to ``window``."""
    kinds = {p.kind for p in parts}
    if kinds != {"u", "v"}:
        missing = "northward (v)" if "v" not in kinds else "eastward (u)"
        raise CurrentsError(f"{files[0]}: no {missing} velocity in {len(files)} file(s) (give the U and V files)")
    tu, U, pu = _stack(parts, "u")
    tv, V, pv = _stack(parts, "v")
    ref = pu[0]
    if not np.array_equal(tu, tv):
        raise CurrentsError(f"{ref.path}: U and V have different times ({len(tu)} vs {len(tv)})")
    for p in pu[1:] + pv:
        if not _same(p.depth, ref.depth):
            raise CurrentsError(f"{p.path}: its depth levels differ from {ref.path}'s (files from different "
                                "products?)")
        if not (_same(p.lon, ref.lon) and _same(p.lat, ref.lat)) and (p.kind == "u" or not _same(p.lon, pv[0].lon)
                                                                      or not _same(p.lat, pv[0].lat)):
            raise CurrentsError(f"{p.path}: its grid differs from {(ref if p.kind == 'u' else pv[0]).path}'s "
                                "(files of one component from different grids or products)")
    if not (_same(pv[0].lon, ref.lon) and _same(pv[0].lat, ref.lat)):  # staggered (C-grid): V onto U's nodes
        V = _onto(pv[0].lon, pv[0].lat, V, ref.lon, ref.lat, ref.path, pv[0].path)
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


def _onto(lon_a, lat_a, data, lon_b, lat_b, path_b, path_a) -> np.ndarray:
    """``data`` (nt, nz, ny_a, nx_a) on grid a, linear on its triangulated nodes, at grid b's nodes; NaN
    where a node around is NaN (land stays land) or outside grid a."""
    from scipy.interpolate import LinearNDInterpolator

    def nodes(lon, lat):
        lon2, lat2 = (lon, lat) if lon.ndim == 2 else np.meshgrid(lon, lat)
        return np.column_stack([lon2.ravel(), lat2.ravel()]), lon2.shape

    pa, _ = nodes(lon_a, lat_a)
    pb, shape_b = nodes(lon_b, lat_b)
    span = [max(pa[:, k].min(), pb[:, k].min()) - min(pa[:, k].max(), pb[:, k].max()) for k in (0, 1)]
    if max(span) >= 0.0:
        raise CurrentsError(f"{path_a}: its grid does not overlap {path_b}'s (U and V of different areas?)")
    nt, nz = data.shape[:2]
    flat = data.reshape(nt * nz, -1)  # NaN propagates from any corner
    lon_b1, lat_b1 = (lon_b, lat_b) if lon_b.ndim == 1 else (lon_b[0], lat_b[:, 0])
    if lon_b.ndim == 1 or validate.separable(lon_b, lat_b):  # U's nodes on axes: each triangle's nodes at once
        from scipy.spatial import Delaunay

        order_x, order_y = np.argsort(lon_b1), np.argsort(lat_b1)
        nodes, corners, w = _grid_barycentric(pa, Delaunay(pa).simplices, lon_b1[order_x], lat_b1[order_y])
        out = _weighted(flat, nodes, corners, w, len(lat_b1) * len(lon_b1)).reshape(nt * nz, len(lat_b1), -1)
        back = np.empty_like(out)
        back[:, order_y[:, None], order_x[None, :]] = out
        return back.reshape(nt, nz, *shape_b)
    out = LinearNDInterpolator(pa, flat.T)(pb)
    return np.moveaxis(out, -1, 0).reshape(nt, nz, *shape_b)


def _report(parts: list[Part], ref: Part, vref: Part, nt: int) -> dict:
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


def _rotated(ref: Part, vref: Part, U, V, report: dict):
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


def _land(ref: Part, U, V, land: str, report: dict) -> np.ndarray:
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


def _regular(ref: Part, U, V, finite, report: dict):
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
        lon, lat, U, V, _valid1, ex = _resample_curvilinear(lon, lat, np.where(finite, U, np.nan),
                                                            np.where(finite, V, np.nan), valid,
                                                            () if bathy is None else (bathy,))
        bathy = ex[0] if ex else None
        finite = np.isfinite(U) & np.isfinite(V)
        report["grid_kind"] = "curvilinear 2-D lon/lat, resampled once onto a regular lat/lon grid (linear)"
    return lon, lat, U, V, finite, bathy


def _ascending(lon, lat, depth, U, V, finite, bathy, path):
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


def _water_and_bottom(depth, U, V, finite, bathy, ref: Part, report: dict):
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
