"""Finding the velocity, its axes, units and times in a CF-style dataset.

Why a module of its own: every forecast product spells the same things
differently (HYCOM ``water_u`` in packed int16 with a ``tau`` that CF
decoding rejects, CMEMS ``uo`` with ``standard_name``, HF radar ``u`` in cm/s
with ``surface_eastward_sea_water_velocity``, NEMO ``nav_lon``/``nav_lat``).
The rules, in the order they are tried, are written once here, and every
choice is returned with *how* it was made so ``simstack currents`` can tell a
pilot what was read.

Variables are found by CF ``standard_name`` first, then by the usual names.
Nothing here guesses silently: an unknown unit, a calendar we cannot do, or a
ROMS s-coordinate file is a :class:`CurrentsError` naming the file.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from simstack.errors import UserError

#: standard_names of the eastward / northward component, best first.
U_STANDARD_NAMES = ("eastward_sea_water_velocity", "surface_eastward_sea_water_velocity",
                    "eastward_sea_water_velocity_assuming_no_tide", "sea_water_x_velocity", "x_sea_water_velocity",
                    "surface_sea_water_x_velocity", "grid_eastward_sea_water_velocity",
                    "surface_geostrophic_eastward_sea_water_velocity", "eastward_eulerian_current_velocity")
V_STANDARD_NAMES = ("northward_sea_water_velocity", "surface_northward_sea_water_velocity",
                    "northward_sea_water_velocity_assuming_no_tide", "sea_water_y_velocity", "y_sea_water_velocity",
                    "surface_sea_water_y_velocity", "grid_northward_sea_water_velocity",
                    "surface_geostrophic_northward_sea_water_velocity", "northward_eulerian_current_velocity")
#: Usual variable names, in order (CMEMS, HYCOM, HF radar / OSCAR / generic, NEMO, and the rest).
UV_NAMES = (("uo", "vo"), ("water_u", "water_v"), ("u", "v"), ("U", "V"), ("vozocrtx", "vomecrty"),
            # GlobCurrent, RTOFS, NEMO surface, CMEMS altimetry (geostrophic)
            ("eastward_eulerian_current_velocity", "northward_eulerian_current_velocity"),
            ("u_velocity", "v_velocity"), ("uos", "vos"), ("ugos", "vgos"))
#: standard_names that mean "relative to the grid's axes", turned by the grid angle.
GRID_RELATIVE = ("sea_water_x_velocity", "sea_water_y_velocity", "x_sea_water_velocity", "y_sea_water_velocity",
                 "surface_sea_water_x_velocity", "surface_sea_water_y_velocity", "grid_eastward_sea_water_velocity",
                 "grid_northward_sea_water_velocity")

#: Units of speed we convert, to m/s.
SPEED_UNITS = {
    "m/s": 1.0, "m s-1": 1.0, "m.s-1": 1.0, "m s**-1": 1.0, "m s^-1": 1.0, "ms-1": 1.0, "meter second-1": 1.0,
    "meters/second": 1.0, "meter/second": 1.0, "metres/second": 1.0, "m/sec": 1.0, "meters second-1": 1.0,
    "cm/s": 0.01, "cm s-1": 0.01, "cm.s-1": 0.01, "cm s^-1": 0.01, "cm s**-1": 0.01, "centimeter/second": 0.01,
    "centimeters/second": 0.01, "centimeter second-1": 0.01, "cm/sec": 0.01,
}

TIME_UNITS_S = {"second": 1.0, "seconds": 1.0, "sec": 1.0, "secs": 1.0, "s": 1.0,
                "minute": 60.0, "minutes": 60.0, "min": 60.0, "mins": 60.0,
                "hour": 3600.0, "hours": 3600.0, "hr": 3600.0, "hrs": 3600.0, "h": 3600.0,
                "day": 86400.0, "days": 86400.0, "d": 86400.0}
CALENDARS = ("", "standard", "gregorian", "proleptic_gregorian")
#: The other CF calendars: a model's time axis in one of them is read as the elapsed time from its
#: reference date (what "<unit> since <date>" counts in every calendar); the dates it labels may
#: differ from the real ones by the leap days one calendar has and the other does not.
MODEL_CALENDARS = ("noleap", "365_day", "all_leap", "366_day", "360_day", "julian")
#: Farthest a time may lie from its units' reference date (10,000 years in s): no forecast or
#: observation does; a fill value (9.97e36) or garbled units does, and overflows the int64 milliseconds.
MAX_TIME_OFFSET_S = 10_000 * 365.25 * 86400.0

LON_NAMES = ("lon", "longitude", "nav_lon", "glamt", "glamu", "glamv", "nav_lon_u", "nav_lon_v", "lon_rho", "x")
LAT_NAMES = ("lat", "latitude", "nav_lat", "gphit", "gphiu", "gphiv", "nav_lat_u", "nav_lat_v", "lat_rho", "y")
DEPTH_NAMES = ("depth", "deptht", "depthu", "depthv", "z", "lev", "level")
TIME_NAMES = ("time", "time_counter", "ocean_time", "t")
MASK_NAMES = ("mask", "tmask", "umask", "land_mask", "mask_rho")
MASK_STANDARD_NAMES = {"sea_binary_mask": True, "land_binary_mask": False}  # value True where 1 means water?
ANGLE_NAMES = ("angle", "grid_angle", "rotation")
BATHYMETRY_STANDARD_NAMES = ("sea_floor_depth_below_geoid", "sea_floor_depth_below_sea_surface",
                             "sea_floor_depth_below_mean_sea_level", "sea_floor_depth")
BATHYMETRY_NAMES = ("h", "deptho", "bathymetry", "bathy", "depth_bottom", "model_depth")

ROMS_MARKERS = ("s_rho", "s_w", "xi_u", "eta_u", "xi_rho", "eta_rho")


class CurrentsError(UserError):
    """A current file that cannot be read as asked; the message names the file and what was expected."""


def attr(var, name: str, default: str = "") -> str:
    v = var.attrs.get(name, default)
    return str(v).strip() if v is not None else default


@dataclass(frozen=True)
class Choice:
    """One found variable and the rule that found it (for ``describe()``)."""

    name: str
    how: str


def velocity_units(var) -> str:
    """A velocity's units: CF ``units``, else the ``Unit`` / ``unit`` some products (GlobCurrent) write."""
    for key in ("units", "Unit", "unit", "UNITS"):
        u = attr(var, key)
        if u:
            return u
    return ""


def find_bathymetry(ds, ydim: str, xdim: str) -> str | None:
    """A water-depth variable on the (y, x) grid: by standard_name, then the usual names."""
    for n, var in ds.variables.items():
        if attr(var, "standard_name") in BATHYMETRY_STANDARD_NAMES and set(var.dims) >= {ydim, xdim}:
            return n
    for n in BATHYMETRY_NAMES:
        if n in ds.variables and set(ds[n].dims) >= {ydim, xdim} and ds[n].ndim <= 3:
            return n
    return None


def speed_factor(units: str, where: str) -> float:
    """m/s per unit of ``units``; CurrentsError for a unit that is not a speed we know."""
    key = re.sub(r"\s+", " ", units.strip().lower())
    if key in SPEED_UNITS:
        return SPEED_UNITS[key]
    raise CurrentsError(f"{where}: velocity units {units!r} are not a speed simstack knows "
                        "(expected m/s, m s-1, cm/s, cm s-1, ...)")


def refuse_roms(ds, where: str) -> None:
    """ROMS native output (s-coordinates, C-grid) is not read: say so instead of reading it wrong."""
    dims = set(ds.dims)
    hit = [d for d in ROMS_MARKERS if d in dims]
    s_coord = [n for n, v in ds.variables.items() if attr(v, "standard_name").startswith("ocean_s_coordinate")]
    if hit or s_coord:
        what = ", ".join(hit + s_coord)
        raise CurrentsError(f"{where}: ROMS native output ({what}: terrain-following s-coordinates on a C-grid) "
                            "is not supported; interpolate it to z-levels on the rho points first "
                            "(e.g. with xroms or ROMS' own z-level output)")


def find_velocity(ds, where: str) -> tuple[Choice | None, Choice | None]:
    """(u, v) variables of one dataset; either may be None (a file holding only U or only V)."""

    def by_standard(names) -> Choice | None:
        for sn in names:
            for n, var in ds.data_vars.items():
                if attr(var, "standard_name") == sn and var.ndim >= 2:
                    return Choice(n, f"standard_name {sn}")
        return None

    u, v = by_standard(U_STANDARD_NAMES), by_standard(V_STANDARD_NAMES)
    if u is not None or v is not None:
        return u, v
    for un, vn in UV_NAMES:
        cu = Choice(un, f"variable name {un}") if un in ds.data_vars and ds[un].ndim >= 2 else None
        cv = Choice(vn, f"variable name {vn}") if vn in ds.data_vars and ds[vn].ndim >= 2 else None
        if cu is not None or cv is not None:
            return cu, cv
    return None, None


def _pick(ds, names, standard: str, units_ok) -> str | None:
    for n, var in ds.variables.items():
        if attr(var, "standard_name") == standard:
            return n
    for n, var in ds.variables.items():
        if units_ok(attr(var, "units").lower()):
            return n
    for n in names:
        if n in ds.variables:
            return n
    return None


def _named_coordinates(ds, velocity: str | None) -> tuple[str | None, str | None]:
    """(lon, lat) named in the velocity's CF ``coordinates`` attribute (a NEMO U file names its U points)."""
    if velocity is None or velocity not in ds.variables:
        return None, None
    names = [n for n in attr(ds[velocity], "coordinates").split() if n in ds.variables]
    lon = next((n for n in names if attr(ds[n], "standard_name") == "longitude" or n in LON_NAMES
                or attr(ds[n], "units").lower() in ("degrees_east", "degree_east")), None)
    lat = next((n for n in names if attr(ds[n], "standard_name") == "latitude" or n in LAT_NAMES
                or attr(ds[n], "units").lower() in ("degrees_north", "degree_north")), None)
    return lon, lat


def find_lon_lat(ds, where: str, velocity: str | None = None) -> tuple[str, str]:
    """(lon, lat) names: those the velocity's ``coordinates`` attribute names, else by standard_name,
    units, then the usual names."""
    named = _named_coordinates(ds, velocity)
    if named[0] is not None and named[1] is not None:
        return named[0], named[1]
    lon = _pick(ds, LON_NAMES, "longitude", lambda u: u in ("degrees_east", "degree_east", "degrees_e"))
    lat = _pick(ds, LAT_NAMES, "latitude", lambda u: u in ("degrees_north", "degree_north", "degrees_n"))
    if lon is None or lat is None:
        raise CurrentsError(f"{where}: no longitude/latitude coordinates (expected standard_name longitude/"
                            "latitude, units degrees_east/north, or variables lon/lat, nav_lon/nav_lat)")
    return lon, lat


def find_depth(ds, dims: tuple[str, ...], where: str) -> str | None:
    """The depth coordinate along one of ``dims``, or None (a surface field)."""
    for n, var in ds.variables.items():
        if var.ndim != 1 or var.dims[0] not in dims:
            continue
        if (attr(var, "standard_name") in ("depth", "height_below_sea_surface") or attr(var, "axis") == "Z"
                or attr(var, "positive").lower() in ("up", "down")):
            return n
    for n in DEPTH_NAMES:
        if n in ds.variables and ds[n].ndim == 1 and ds[n].dims[0] in dims:
            return n
    return None


def depth_values(var, where: str) -> np.ndarray:
    """Depth levels in m, positive down (``positive = "up"`` heights are negated)."""
    z = np.asarray(var.values, dtype=float)
    units = attr(var, "units").lower()
    if units in ("km", "kilometers"):
        z = z * 1000.0
    elif units not in ("", "m", "meter", "meters", "metre", "metres"):
        raise CurrentsError(f"{where}: depth units {attr(var, 'units')!r} (expected m)")
    if attr(var, "positive").lower() == "up":
        z = -z
    if not np.all(np.isfinite(z)):
        raise CurrentsError(f"{where}: depth coordinate {var.name!r} has missing values")
    return z


def find_time(ds, dims: tuple[str, ...], where: str) -> str | None:
    """The time coordinate along one of ``dims`` (the dimension coordinate first, e.g. not HYCOM's tau)."""
    for d in dims:
        if d in ds.variables and ds[d].ndim == 1 and (attr(ds[d], "standard_name") == "time"
                                                      or attr(ds[d], "axis") == "T" or d in TIME_NAMES
                                                      or " since " in attr(ds[d], "units")):
            return d
    for n, var in ds.variables.items():
        if var.ndim <= 1 and (attr(var, "standard_name") == "time" or attr(var, "axis") == "T"):
            if var.ndim == 0 or var.dims[0] in dims:
                return n
    for n in TIME_NAMES:
        if n in ds.variables and ds[n].ndim <= 1:
            return n
    return None


_SINCE = re.compile(r"^\s*([A-Za-z]+)\s+since\s+(.+?)\s*$")


def _parse_date(text: str) -> np.datetime64 | None:
    s = text.strip().replace("UTC", "").replace("Z", "").strip()
    s = re.sub(r"\s*[+-]00:?00$", "", s)
    s = s.replace(" ", "T", 1) if re.match(r"^\d{1,4}-\d{1,2}-\d{1,2} \d", s) else s
    m = re.match(r"^(\d{1,4})-(\d{1,2})-(\d{1,2})(?:T(\d{1,2})(?::(\d{1,2})(?::(\d{1,2}(?:\.\d*)?))?)?)?$", s)
    if not m:
        return None
    y, mo, d, hh, mm, ss = m.groups()
    sec = float(ss or 0)
    iso = f"{int(y):04d}-{int(mo):02d}-{int(d):02d}T{int(hh or 0):02d}:{int(mm or 0):02d}:{int(sec):02d}"
    try:
        return np.datetime64(iso, "ms") + np.timedelta64(int(round((sec - int(sec)) * 1000)), "ms")
    except ValueError:
        return None


def decode_time(var, where: str) -> tuple[np.ndarray, str]:
    """(times as datetime64[ms], how) of a numeric CF time variable.

    Our own decoding, not xarray's: a file where one time-like variable has
    units CF rejects (HYCOM's ``tau`` in "hours since analysis") must still
    give its valid times. The fallback for "UNIT since <not a date>" is the
    variable's ``time_origin`` attribute (HYCOM writes one)."""
    units = attr(var, "units")
    cal = attr(var, "calendar").lower()
    if cal not in CALENDARS + MODEL_CALENDARS:
        raise CurrentsError(f"{where}: time {var.name!r} has calendar {cal!r}; expected one of the CF calendars "
                            f"({', '.join(c for c in CALENDARS + MODEL_CALENDARS if c)})")
    m = _SINCE.match(units)
    if not m or m.group(1).lower() not in TIME_UNITS_S:
        raise CurrentsError(f"{where}: time {var.name!r} has units {units!r} (expected '<seconds|hours|days> "
                            "since <date>')")
    scale = TIME_UNITS_S[m.group(1).lower()]
    ref = _parse_date(m.group(2))
    how = f"{var.name!r} in {units!r}"
    if ref is None:
        origin = _parse_date(attr(var, "time_origin"))
        if origin is None:
            raise CurrentsError(f"{where}: time {var.name!r} has units {units!r} whose reference is not a date, "
                                "and no time_origin attribute")
        ref = origin
        how += f" from time_origin {attr(var, 'time_origin')!r} (CF decoding rejects these units)"
    vals = np.atleast_1d(np.asarray(var.values, dtype=float))
    if not np.all(np.isfinite(vals)):
        raise CurrentsError(f"{where}: time {var.name!r} has missing values")
    far = np.flatnonzero(np.abs(vals) * scale > MAX_TIME_OFFSET_S)
    if len(far):  # beyond it the milliseconds overflow int64 silently, or it is a fill value read as a time
        raise CurrentsError(f"{where}: time {var.name!r} has {len(far)} value(s) more than 10,000 years from its "
                            f"reference date (first {vals[far[0]]:.6g} {m.group(1)} at index {far[0]}; "
                            f"units {units!r})")
    ms = np.rint(vals * scale * 1000.0).astype(np.int64)
    if cal in MODEL_CALENDARS:
        how += (f"; calendar {cal!r}: the elapsed time from {m.group(2).strip()} (its dates may differ from the "
                "file's own by its leap days)")
    return ref + ms.astype("timedelta64[ms]"), how


def parse_iso_time(text: str, what: str = "time") -> np.datetime64:
    """ISO 8601 (``2019-03-07T15:00:00Z``, ``2019-03-07 15:00``, ``2019-03-07``) as datetime64[ms], UTC."""
    t = _parse_date(text)
    if t is None:
        raise UserError(f"{what} {text!r} is not an ISO 8601 UTC time (e.g. 2019-03-07T15:00:00Z)")
    return t
