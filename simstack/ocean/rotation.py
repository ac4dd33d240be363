"""The angle of a grid's x axis from east, to turn grid-relative velocity into east/north.

Why a module of its own: a polar-stereographic or rotated-pole product stores
the velocity along its grid's axes (CF ``sea_water_x_velocity``, or the
``x_sea_water_velocity`` some products write), 40-70 degrees off east/north at
high latitudes; read as east/north it sends a plan tens of km off. The angle is
found, in this order, from:

1. an ``angle`` variable on the grid (ROMS/NEMO style; radians or degrees);
2. the velocity's ``grid_mapping`` (a CF projection, through pyproj): the
   direction of the projection's +x at each node;
3. the grid's own 2-D lon/lat: the direction from each node to its neighbours
   along x (central differences).

Angles are radians, counter-clockwise from east, shape (ny, nx):
``east = u_x cos a - u_y sin a``, ``north = u_x sin a + u_y cos a``.
"""

from __future__ import annotations

import numpy as np

from simstack.ocean import cf
from simstack.ocean.cf import CurrentsError

__all__ = ["grid_angle", "to_east_north", "has_angle_variable", "GRID_RELATIVE_NAMES"]

#: Variable names that are grid-relative by definition (NEMO's x/y components), with no standard_name.
GRID_RELATIVE_NAMES = ("vozocrtx", "vomecrty")

#: Step (m, in the projection's units) along +x to find its direction: far above rounding, far below a cell.
_STEP = 10.0


def to_east_north(ux: np.ndarray, uy: np.ndarray, angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Grid-relative (x, y) components, angle (ny, nx) radians from east -> (east, north)."""
    ca, sa = np.cos(angle), np.sin(angle)
    return ux * ca - uy * sa, ux * sa + uy * ca


def has_angle_variable(ds, ydim: str, xdim: str) -> bool:
    """True if the file has an angle variable on the grid (see :data:`cf.ANGLE_NAMES`)."""
    return any(an in ds.variables and set(ds[an].dims) == {ydim, xdim} for an in cf.ANGLE_NAMES)


def _from_variable(ds, ydim: str, xdim: str) -> tuple[np.ndarray, str] | None:
    for an in cf.ANGLE_NAMES:
        if an in ds.variables and set(ds[an].dims) == {ydim, xdim}:
            a = np.asarray(ds[an].transpose(ydim, xdim).values, dtype=float)
            if cf.attr(ds[an], "units").lower().startswith("deg"):
                a = np.radians(a)
            return a, f"the grid's {an!r} variable"
    return None


def _from_grid_mapping(ds, var, lon2: np.ndarray, lat2: np.ndarray, where: str) -> tuple[np.ndarray, str] | None:
    gm = cf.attr(var, "grid_mapping").split(":")[0].strip()
    if not gm or gm not in ds.variables:
        return None
    try:
        from pyproj import CRS, Transformer
        crs = CRS.from_cf(dict(ds[gm].attrs))
    except Exception as e:  # pyproj's reasons vary by version: one line naming the file and variable
        raise CurrentsError(f"{where}: grid_mapping {gm!r} is not a projection pyproj can read "
                            f"({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    if crs.is_geographic:
        return np.zeros(lon2.shape), f"grid_mapping {gm!r} (geographic: the axes are east/north)"
    fwd = Transformer.from_crs(crs.geodetic_crs, crs, always_xy=True)
    inv = Transformer.from_crs(crs, crs.geodetic_crs, always_xy=True)
    x, y = fwd.transform(lon2, lat2)
    lon_b, lat_b = inv.transform(np.asarray(x) + _STEP, np.asarray(y))
    return _direction(lon2, lat2, np.asarray(lon_b), np.asarray(lat_b)), \
        f"grid_mapping {gm!r} ({crs.to_dict().get('proj', crs.name)}, through pyproj)"


def _direction(lon_a, lat_a, lon_b, lat_b) -> np.ndarray:
    """Angle from east of the short step a -> b (degrees in, radians out; locally flat)."""
    dlon = (np.asarray(lon_b) - lon_a + 180.0) % 360.0 - 180.0
    return np.arctan2(np.asarray(lat_b) - lat_a, dlon * np.cos(np.radians(lat_a)))


def _from_lon_lat(lon2: np.ndarray, lat2: np.ndarray) -> tuple[np.ndarray, str]:
    lon_u = np.degrees(np.unwrap(np.radians(lon2), axis=1))
    dlon = np.gradient(lon_u, axis=1)
    dlat = np.gradient(lat2, axis=1)
    return np.arctan2(dlat, dlon * np.cos(np.radians(lat2))), "the grid's 2-D lon/lat (along its x dimension)"


def grid_angle(ds, var, lon: np.ndarray, lat: np.ndarray, ydim: str, xdim: str,
               where: str) -> tuple[np.ndarray | None, str]:
    """(angle (ny, nx) radians from east, how it was found) for the grid of ``var``; (None, "") on a 1-D
    lat/lon grid with no angle variable (its axes are east and north, whatever its grid_mapping)."""
    found = _from_variable(ds, ydim, xdim)
    if found is not None:
        return found
    if lon.ndim == 1:
        return None, ""
    found = _from_grid_mapping(ds, var, lon, lat, where)
    return found if found is not None else _from_lon_lat(lon, lat)
