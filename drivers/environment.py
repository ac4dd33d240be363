"""The world the glider flies in: currents, seafloor, water density, GPS.

Only the driver layer sees this. The current comes from a
``simstack.ocean.CurrentField`` evaluated at the TRUE position (x east, y
north in the frame's LMC metres), depth (m, + down) and field time
``field_t0_s + (t - t_start)`` (s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Union

from simstack.geo import LocalFrame
from simstack.ocean import CurrentField
from simstack.errors import UserError
from simstack.ocean.base import EnvironmentLimit

WaterDepth = Union[float, Callable[[float, float], float]]


class Beached(EnvironmentLimit, UserError):
    """The true position is on land or off the field's grid (its water depth there is 0).

    A ``UserError`` too: at the start of a run (a start on land) it is bad input, one line."""


@dataclass(frozen=True)
class Environment:
    """Currents, seafloor and GPS conditions.

    ``field``: the current (m/s). ``frame``: the LMC origin (the mission's
    first position; the same origin the flight software uses for m_x_lmc).
    ``field_t0_s``: field time at mission start (e.g. 2.378 days for the
    paper's Table XI). ``water_depth_m``: a constant (m) or callable(x_m, y_m)
    -> m; a field that knows its bottom (``field.water_depth_m`` with
    ``field.bottom_m``) replaces a constant (the constant is for fields
    without bathymetry). ``gps_acquire_s``: seconds at the surface with the GPS on before
    the first valid fix. ``density_kg_m3``: sea water density (constant).
    ``temperature_c``: water temperature (constant; with the vehicle's
    thermal expansion it changes the hull volume).
    """

    field: CurrentField
    frame: LocalFrame
    field_t0_s: float = 0.0
    water_depth_m: WaterDepth = 1.0e4
    gps_acquire_s: float = 30.0
    density_kg_m3: float = 1025.0
    temperature_c: float = 10.0

    def __post_init__(self) -> None:
        if not isinstance(self.field, CurrentField):
            raise TypeError(f"Environment.field must be a simstack.ocean.CurrentField, got {type(self.field).__name__}")
        if not isinstance(self.frame, LocalFrame):
            raise TypeError(f"Environment.frame must be a simstack.geo.LocalFrame, got {type(self.frame).__name__}")
        with_frame = getattr(self.field, "with_frame", None)
        if callable(with_frame):  # a gridded field: x/y in this environment's frame
            object.__setattr__(self, "field", with_frame(self.frame))
            if getattr(self.field, "bottom_m", None) is not None and not callable(self.water_depth_m):
                object.__setattr__(self, "water_depth_m", self.field.water_depth_m)
        if not math.isfinite(self.field_t0_s):
            raise ValueError(f"Environment.field_t0_s must be finite, got {self.field_t0_s}")
        if not callable(self.water_depth_m):
            wd = self.water_depth_m
            if not (isinstance(wd, (int, float)) and math.isfinite(wd) and wd > 0):
                raise ValueError(f"Environment.water_depth_m must be a positive number or callable(x_m, y_m), got {wd!r}")
        if not (math.isfinite(self.gps_acquire_s) and self.gps_acquire_s >= 0):
            raise ValueError(f"Environment.gps_acquire_s must be >= 0, got {self.gps_acquire_s}")
        if not (900.0 < self.density_kg_m3 < 1100.0):
            raise ValueError(f"Environment.density_kg_m3 must be a sea water density (900..1100), got {self.density_kg_m3}")

    def water_depth_at(self, x_m: float, y_m: float) -> float:
        """Water depth (m) at LMC (x, y); a callable's bad answer is reported, not used."""
        wd = self.water_depth_m
        if not callable(wd):
            return float(wd)
        v = float(wd(x_m, y_m))
        if v == 0.0 and getattr(wd, "__self__", None) is self.field:
            lat, lon = self.frame.to_latlon(x_m, y_m)
            x0, x1, y0, y1 = self.field.bounds_xy_m
            where = "left the grid" if not (x0 <= x_m <= x1 and y0 <= y_m <= y1) else "reached land"
            raise Beached(f"beached: the glider {where} at lat {float(lat):.5f}, lon {float(lon):.5f} "
                          f"(LMC x {x_m:.0f} m, y {y_m:.0f} m) in {self.field!r}")
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"water_depth_m({x_m:.1f}, {y_m:.1f}) returned {v!r}: must be a positive depth in m")
        return v
