"""The gridded current itself: a lat/lon(/depth/time) grid answering the ``CurrentField`` questions.

:func:`simstack.ocean.gridded.open_currents` builds one from files; this module holds what it is
once read -- velocity through the compiled kernel (:mod:`simstack.ocean.grid_kernel`), land and
water depth for the planner and the driver, and ``describe()``. Outside its data ``velocity``
raises :class:`OutsideField`, never a silent extrapolation.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from simstack.geo import LocalFrame, metres_per_degree
from simstack.ocean import cf
from simstack.ocean.base import CurrentField, EnvironmentLimit
from simstack.ocean.cf import CurrentsError
from simstack.ocean.grid_kernel import STATUS_TEXT, grid_bottom, grid_uv_many, pack

__all__ = ["GriddedCurrent", "OutsideField"]


class OutsideField(CurrentsError, EnvironmentLimit):
    """A point the field has no data for (outside the grid or time span, too deep, on land)."""

    def __init__(self, message: str, status: int = 0) -> None:
        super().__init__(message)
        self.status = status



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

