"""One place that turns a ``--field`` text into a current field.

Every command that takes a field (``plan``, ``dr-list``, ``simple-sim``,
``run``) and the service worker call :func:`make_field`: the paper's analytic
fields by name, ``uniform:U,V``, or current files -- ``FILE.nc``,
``FILE.nc,FILE2.nc``, a glob (``'hourly/*.nc'``), a folder of ``.nc`` files or
a ``.zarr`` store, read with :func:`simstack.ocean.open_currents`.

Why a cache: a pilot's workflow reads the same forecast in several steps of
one process (plan, then the DR list, then the simulators); a file is read
once per process and re-projected into each caller's frame (cheap).
The service worker passes ``allow_files=False``: a field named over the
network must never open a path.
"""

from __future__ import annotations

import math
from pathlib import Path

from simstack.errors import UserError
from simstack.geo import LocalFrame
from simstack.ocean.base import CurrentField

FIELD_HELP = (
    "current field: paper_3d_jet (the paper's section VI.C jet with the wind layer, m and s), "
    "dimensional_jet (the same without wind), meandering_jet (dimensionless, section VI.A), "
    "uniform:U,V (east, north m/s), or current file(s): FILE.nc[,FILE...], a glob 'DIR/*.nc', "
    "a folder of .nc files or a .zarr store (HYCOM, CMEMS, HF radar, NEMO z-levels)"
)

NAMES = ("paper_3d_jet", "dimensional_jet", "meandering_jet")

_CACHE: dict[tuple, CurrentField] = {}


FILE_SUFFIXES = (".nc", ".nc4", ".cdf", ".netcdf", ".zarr", ".h5")


def is_file_spec(spec: str) -> bool:
    """True if ``spec`` names current files (a path, list or glob) rather than an analytic field."""
    s = spec.strip()
    if not s or s in NAMES or s.startswith("uniform:") or s == "none":
        return False
    return (any(c in s for c in "*?[,/\\") or Path(s).suffix.lower() in FILE_SUFFIXES or Path(s).exists())


def open_field_files(spec, frame: LocalFrame | None = None, base: Path | None = None):
    """A ``GriddedCurrent`` for file names/globs (relative to ``base`` if given), read once per process."""
    from simstack.ocean.gridded import expand_paths, open_currents

    items = spec if isinstance(spec, (list, tuple)) else [p for p in str(spec).split(",") if p.strip()]
    if base is not None:
        items = [str(Path(base) / p) if not Path(p).is_absolute() else str(p) for p in items]
    files = expand_paths(items)
    key = tuple((str(f.resolve()), f.stat().st_mtime_ns if f.exists() else 0) for f in files)
    g = _CACHE.get(key)
    if g is None:
        g = _CACHE[key] = open_currents(files)
    return g.with_frame(frame if frame is not None else g.frame)


def make_field(spec: str, *, frame: LocalFrame | None = None, allow_files: bool = True) -> CurrentField:
    """A current field from its command-line text (see the module docstring); ``UserError`` if unknown."""
    from simstack.ocean import DimensionalJet, MeanderingJet, UniformCurrent, paper_3d_jet

    s = spec.strip()
    if s == "paper_3d_jet":
        return paper_3d_jet()
    if s == "dimensional_jet":
        return DimensionalJet()
    if s == "meandering_jet":
        return MeanderingJet()
    if s.startswith("uniform:"):
        from simstack.limits import check_uniform_spec
        check_uniform_spec(s)  # |U|, |V| <= 10 m/s: 1e308 overflowed the glider's position
        try:
            u, v = (float(p) for p in s[len("uniform:"):].split(","))
        except ValueError:
            raise UserError(f"--field uniform:U,V needs two numbers (m/s east, north), got {spec!r}") from None
        if not (math.isfinite(u) and math.isfinite(v)):
            raise UserError(f"--field uniform:U,V must be finite, got {spec!r}")
        return UniformCurrent(u, v)
    if allow_files and is_file_spec(s):
        return open_field_files(s, frame)
    raise UserError(f"unknown --field {spec!r}; {FIELD_HELP}")
