"""The Teledyne shoebox simulator's own settings (``s_`` sensors) a mission may carry.

Missions written for Teledyne's bench simulator set where the simulated
glider starts and what water it flies in; the Glider Simulator honours them
so such a mission flies where its pilot meant it to:

* ``s_ini_lat`` / ``s_ini_lon``: the start position (and LMC origin); the sensor
  lists give the unit ``deg``, yet pilots write DDMM.mmm as for every glider
  position: a value beyond +-90 (+-180) is read as DDMM.mmm, else as degrees,
* ``s_water_depth_avg`` (m): the water depth; ``s_water_depth_delta`` (m): the
  bathymetry varies by +- that much about the average, a sinusoid of
  ``s_water_depth_wavelength`` (m; default :data:`DEPTH_WAVELENGTH_M`) along x
  and y (simstack's choice of shape),
* ``s_water_speed`` (m/s) / ``s_water_direction`` (rad, compass, the direction
  the water flows toward): a uniform current.

The command line's ``--origin``, ``--water-depth`` and ``--field`` override them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

from simstack.geo import ddmm_to_deg
from simstack.limits import WATER_DEPTH_M

__all__ = ["SimulatorSettings", "simulator_settings", "DEPTH_WAVELENGTH_M"]

#: Wavelength of the s_water_depth_delta bathymetry (m).
DEPTH_WAVELENGTH_M = 2000.0


@dataclass(frozen=True)
class SimulatorSettings:
    """What the mission's s_ sensors ask of the simulated world (None: not set)."""

    start_lat_deg: float | None = None
    start_lon_deg: float | None = None
    water_depth_avg_m: float | None = None
    water_depth_delta_m: float = 0.0
    water_speed_mps: float | None = None
    water_direction_rad: float = 0.0
    depth_wavelength_m: float = DEPTH_WAVELENGTH_M
    #: where s_ini_lat and s_ini_lon are set ('FILE:LINE: sensor s_ini_lat', ...): an error names the line
    start_where: tuple[str, str] | None = None

    @property
    def start(self) -> tuple[float, float] | None:
        if self.start_lat_deg is None or self.start_lon_deg is None:
            return None
        return self.start_lat_deg, self.start_lon_deg

    def water_depth(self) -> float | Callable[[float, float], float] | None:
        """A constant depth, or depth(x_m, y_m) when s_water_depth_delta varies it; None if unset."""
        avg, delta = self.water_depth_avg_m, abs(self.water_depth_delta_m)
        if avg is None or avg <= 0:
            return None
        if delta == 0.0:
            return avg
        k = 2.0 * math.pi / (self.depth_wavelength_m if self.depth_wavelength_m > 0 else DEPTH_WAVELENGTH_M)
        lo = max(avg - delta, WATER_DEPTH_M.lo)  # the least water --water-depth accepts

        def depth(x_m: float, y_m: float) -> float:
            return max(avg + delta * math.sin(k * x_m) * math.cos(k * y_m), lo)
        return depth

    def current_east_north(self) -> tuple[float, float] | None:
        """(u, v) m/s east and north, or None when no current is set."""
        if self.water_speed_mps is None:
            return None
        th = self.water_direction_rad
        return self.water_speed_mps * math.sin(th), self.water_speed_mps * math.cos(th)


def simulator_settings(mission: Any) -> SimulatorSettings:
    """The s_ settings of a parsed mission (``mission.sensors``: name -> setting with ``.value``)."""
    sensors = {k.lower(): v for k, v in getattr(mission, "sensors", {}).items()}
    s = {k: float(v.value) for k, v in sensors.items()}
    where = tuple(f"{sensors[k].file}:{sensors[k].line}: sensor {k}" if k in sensors else k
                  for k in ("s_ini_lat", "s_ini_lon"))
    return SimulatorSettings(
        start_lat_deg=_deg(s.get("s_ini_lat"), 90.0),
        start_lon_deg=_deg(s.get("s_ini_lon"), 180.0),
        water_depth_avg_m=s.get("s_water_depth_avg"),
        water_depth_delta_m=s.get("s_water_depth_delta", 0.0),
        water_speed_mps=s.get("s_water_speed"),
        water_direction_rad=s.get("s_water_direction", 0.0),
        depth_wavelength_m=s.get("s_water_depth_wavelength", DEPTH_WAVELENGTH_M),
        start_where=where,
    )


def _deg(v: float | None, limit: float) -> float | None:
    """Decimal degrees from a value in degrees or, beyond +-limit, DDMM.mmm; None if unset.

    A value beyond the globe even as DDMM.mmm is returned as read: the start's check
    (:func:`simstack.limits.check_origin`) refuses it at its line, rather than the run silently
    starting somewhere else."""
    if v is None:
        return None
    return float(ddmm_to_deg(v)) if abs(v) > limit else v
