"""Local mission coordinates (LMC) and the glider's DDMM.mmm lat/lon convention.

A Slocum glider logs ``m_lat`` / ``m_lon`` as signed DDMM.mmm (degrees times
100 plus decimal minutes) and navigates in local mission coordinates
``m_x_lmc`` (east, m) / ``m_y_lmc`` (north, m) about an origin. Over the
hundreds of kilometres of a glider mission a local tangent plane with the
standard metres-per-degree series at the origin's latitude is what glider
tools use; it is exact at the origin and drifts by well under 0.1 % over
±300 km in longitude at mid latitudes.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


#: One definition, compiled for the kernels (:mod:`simstack.ddmm_k`), imported on first use so that
#: importing geo does not load numba (``simstack --help``, the telemetry tools).
_LAZY = {"deg_to_ddmm_scalar": "simstack.ddmm_k", "ddmm_to_deg_scalar": "simstack.ddmm_k"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def deg_to_ddmm(deg: ArrayLike) -> np.ndarray | float:
    """Decimal degrees -> signed DDMM.mmm (e.g. 54.5 -> 5430.0)."""
    d = np.asarray(deg, dtype=float)
    sign = np.sign(d)
    a = np.abs(d)
    whole = np.floor(a)
    out = sign * (whole * 100.0 + (a - whole) * 60.0)
    return float(out) if out.ndim == 0 else out


def ddmm_to_deg(ddmm: ArrayLike) -> np.ndarray | float:
    """Signed DDMM.mmm -> decimal degrees (e.g. -7012.3 -> -70.205)."""
    v = np.asarray(ddmm, dtype=float)
    sign = np.sign(v)
    a = np.abs(v)
    whole = np.floor(a / 100.0)
    minutes = a - whole * 100.0
    if np.any(minutes >= 60.0 + 1e-9):
        raise ValueError(f"DDMM.mmm value has minutes >= 60: {ddmm!r}")
    out = sign * (whole + minutes / 60.0)
    return float(out) if out.ndim == 0 else out


#: decimals of minutes written for a waypoint: 1e-4 min = 0.19 m of latitude.
DDMM_DECIMALS = 4


def format_ddmm(deg: float, decimals: int = DDMM_DECIMALS) -> str:
    """Decimal degrees -> signed DDMM.mmmm text, rounded in minutes (59.99999' carries to the next degree).

    ``deg_to_ddmm`` followed by a plain ``%.4f`` could print 35 deg 59.99999' as ``3560.0000``, a
    minute value of 60 a glider rejects. Raises ValueError for a non-finite ``deg``.
    """
    if not math.isfinite(deg):
        raise ValueError(f"coordinate must be finite, got {deg!r}")
    sign = "-" if deg < 0 else ""
    a = abs(float(deg))
    whole = math.floor(a)
    minutes = round((a - whole) * 60.0, decimals)
    if minutes >= 60.0:
        whole += 1
        minutes -= 60.0
    minutes = abs(minutes)
    if whole == 0 and minutes == 0.0:
        sign = ""
    return f"{sign}{whole * 100 + minutes:.{decimals}f}"


def metres_per_degree(lat_deg: float) -> tuple[float, float]:
    """(metres per degree latitude, metres per degree longitude) at ``lat_deg``."""
    p = math.radians(lat_deg)
    m_lat = 111132.92 - 559.82 * math.cos(2 * p) + 1.175 * math.cos(4 * p) - 0.0023 * math.cos(6 * p)
    m_lon = 111412.84 * math.cos(p) - 93.5 * math.cos(3 * p) + 0.118 * math.cos(5 * p)
    return m_lat, m_lon


@dataclass(frozen=True)
class LocalFrame:
    """A local tangent plane about (lat0_deg, lon0_deg) in decimal degrees."""

    lat0_deg: float
    lon0_deg: float

    def __post_init__(self) -> None:
        if not (-90 < self.lat0_deg < 90 and -180 <= self.lon0_deg <= 180):
            raise ValueError(f"origin out of range: lat {self.lat0_deg}, lon {self.lon0_deg}")

    def to_xy(self, lat_deg: ArrayLike, lon_deg: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Decimal degrees -> (x east m, y north m)."""
        m_lat, m_lon = metres_per_degree(self.lat0_deg)
        x = (np.asarray(lon_deg, dtype=float) - self.lon0_deg) * m_lon
        y = (np.asarray(lat_deg, dtype=float) - self.lat0_deg) * m_lat
        return x, y

    def to_latlon(self, x_m: ArrayLike, y_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(x east m, y north m) -> (lat, lon) in decimal degrees."""
        m_lat, m_lon = metres_per_degree(self.lat0_deg)
        lat = self.lat0_deg + np.asarray(y_m, dtype=float) / m_lat
        lon = self.lon0_deg + np.asarray(x_m, dtype=float) / m_lon
        return lat, lon


#: The origin we place the paper's (otherwise abstract) scenario at: open
#: water south of the Gulf Stream's separation point, deep enough for 100 m dives.
PAPER_ORIGIN = LocalFrame(lat0_deg=36.0, lon0_deg=-70.0)


_COORD = re.compile(r"^([NSEW])?\s*([+-])?\s*(\d+(?:\.\d*)?|\.\d+)(?:[\s°:]+(\d+(?:\.\d*)?)['′]?"
                    r"(?:[\s:]+(\d+(?:\.\d*)?)[\"″]?)?)?\s*°?\s*([NSEW])?$", re.IGNORECASE)
LATLON_FORMS = "decimal degrees (-38.5), DD MM.mmm (-38 30.0) or with a hemisphere (38 30.0S, W74 12.3)"


def parse_coordinate(text: str, axis: str) -> float:
    """One latitude (``axis="lat"``) or longitude (``"lon"``) as pilots write it, in decimal degrees:
    ``-38.5``, ``-38 30.0`` (DD MM.mmm), ``38 30 15`` (DD MM SS), ``38°30.0'S``, ``S38 30.0``, ``74.2W``.

    ValueError (a one-line reason) for anything else: minutes or seconds of 60 or more, a fraction of
    degrees with minutes, a hemisphere of the other axis or given twice, a sign with a hemisphere."""
    m = _COORD.match(text.strip())
    if not m:
        raise ValueError(f"{text.strip()!r} is not a {'latitude' if axis == 'lat' else 'longitude'}")
    h1, sign, deg, minutes, seconds, h2 = m.groups()
    if h1 and h2:
        raise ValueError(f"{text.strip()!r} gives its hemisphere twice")
    hemi = (h1 or h2 or "").upper()
    if hemi and hemi not in ("NS" if axis == "lat" else "EW"):
        raise ValueError(f"{text.strip()!r}: hemisphere {hemi} is not one of a {'latitude' if axis == 'lat' else 'longitude'}")
    if hemi and sign:
        raise ValueError(f"{text.strip()!r} gives both a sign and a hemisphere")
    value = float(deg)
    if minutes is not None:
        if "." in deg:
            raise ValueError(f"{text.strip()!r}: degrees with a fraction and minutes too")
        if float(minutes) >= 60.0 or (seconds is not None and float(seconds) >= 60.0):
            raise ValueError(f"{text.strip()!r}: minutes and seconds must be below 60")
        if seconds is not None and "." in minutes:
            raise ValueError(f"{text.strip()!r}: minutes with a fraction and seconds too")
        value += float(minutes) / 60.0 + (float(seconds) / 3600.0 if seconds is not None else 0.0)
    return -value if sign == "-" or hemi in ("S", "W") else value


def parse_latlon(text: str, what: str, example: str = "35.0,-74.9") -> tuple[float, float]:
    """``LAT,LON`` from a command-line option ``what`` in any :func:`parse_coordinate` form
    (``-38.5,30.0``, ``-38 30.0,30 00.0``, ``38 30.0S,74 12.3W``); a one-line UserError otherwise."""
    from simstack.errors import UserError

    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError(f"{len(parts)} part(s) separated by ','")
        lat, lon = parse_coordinate(parts[0], "lat"), parse_coordinate(parts[1], "lon")
    except ValueError as e:
        raise UserError(f"{what} must be LAT,LON in {LATLON_FORMS} (e.g. {example}), got {text!r}: {e}") from None
    if not (-90 < lat < 90 and -180 <= lon <= 180):
        raise UserError(f"{what} {text}: latitude must be in (-90, 90), longitude in [-180, 180]")
    return lat, lon
