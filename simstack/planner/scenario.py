"""Scenario files: one small TOML file says everything a plan (and a later
simulation of it) needs -- area, grid, current field, tactics, start, goal.

The format is documented in ``missions/README.md``; ``missions/table11.toml``
is the paper's Table XI. ``load_scenario(path)`` validates the whole file and
reports the first problem as ``file:line: [table] key: what is wrong``.

Two unit systems:

- ``units = "m"`` (SI): every length key carries its unit, ``_m`` or ``_km``
  (``grid_km = 5.0`` or ``grid_m = 5000.0``), every time ``_s`` or ``_d``,
  every speed ``_mps``; the loader converts to m, s, m/s.
- ``units = "dimensionless"`` (the paper's Tables IX/X, eqs 13-15): bare key
  names (``grid = 0.4``, ``start_time = 0.0``, ``v_sim = 0.5``) in the jet's
  dimensionless units; depths are optional and default to 0.

The values in a ``Scenario`` are then in m / s / m/s (or dimensionless) with
the ``_m`` / ``_s`` / ``_mps`` attribute names used either way.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from simstack.geo import LocalFrame
from simstack.ocean.base import CurrentField, SumField, UniformCurrent
from simstack.ocean.jet import PAPER_JET, DimensionalJet, MeanderingJet, WindSurfaceLayer
from simstack.planner.graph import GridGraph, Obstacles, grid_shape, vertex_count_text, vertices_within_cap
from simstack.planner.traveltime import (
    DEFAULT_ACCURACY,
    DEFAULT_DEPTH_PROFILE,
    DEPTH_PROFILES,
    N_SEGMENTS_EDGE,
    _check_accuracy,
)
from simstack.limits import CURRENT_MPS, GRID_VERTICES, SECTORS
from simstack.tactics import Tactics
from simstack.textio import TextFileError, read_text, split_lines, toml_line

FORMAT = "simstack-scenario-1"
CURRENT_MODELS = ("paper_3d_jet", "meandering_jet", "uniform", "file")
JET_KEYS = tuple(PAPER_JET)  # B0, eps, omega, theta, k, c

LENGTH_UNITS = {"_m": 1.0, "_km": 1000.0}
TIME_UNITS = {"_s": 1.0, "_d": 86_400.0}


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names file, line and key."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (SI units, or dimensionless numbers if ``dimensionless``)."""

    name: str
    description: str
    units: str
    x_range_m: tuple[float, float]
    y_range_m: tuple[float, float]
    grid_m: float
    sectors: int
    current: dict
    tactics: Tactics
    start_time_s: float
    start_m: tuple[float, float]
    goal_m: tuple[float, float]
    origin: LocalFrame | None = None
    obstacles: tuple[np.ndarray, ...] = ()
    n_segments: int = N_SEGMENTS_EDGE
    accuracy: dict = field(default_factory=lambda: dict(DEFAULT_ACCURACY))
    depth_profile: str = DEFAULT_DEPTH_PROFILE  # "time" or "distance": see simstack.planner.traveltime
    smooth: bool = True
    paper: dict = field(default_factory=dict)
    path: Path | None = None

    @property
    def dimensionless(self) -> bool:
        return self.units == "dimensionless"

    def make_field(self) -> CurrentField:
        """A fresh current field (its own ``calls`` counter) as the file describes."""
        return make_current(self.current, self.origin)

    def make_graph(self, sectors: int | None = None) -> GridGraph:
        obstacles = Obstacles(polygons=list(self.obstacles))
        if self.current.get("model") == "file":
            obstacles = land_obstacles(self.make_field(), self.current.get("min_water_depth_m", 0.0),
                                       polygons=list(self.obstacles))
        return GridGraph(self.x_range_m, self.y_range_m, self.grid_m,
                         self.sectors if sectors is None else sectors, obstacles)


def land_obstacles(field, min_water_depth_m: float = 0.0, polygons=()) -> Obstacles:
    """Obstacles of a gridded field: land / no data (and water shallower than ``min_water_depth_m``),
    tested inside every one of the field's cells an edge crosses (``cell_lines_m``), else sampled at an
    eighth of the field's node spacing along every edge."""
    lines = getattr(field, "cell_lines_m", None)
    return Obstacles(polygons=list(polygons),
                     blocked_at=lambda x, y: field.not_navigable(x, y, min_water_depth_m),
                     blocked_step=field.node_spacing_m / 8.0, cell_lines=lines() if callable(lines) else None)


def make_current(spec: dict, frame: LocalFrame | None = None) -> CurrentField:
    """Build a field from a validated ``[current]`` table (model name + parameters)."""
    model = spec["model"]
    if model == "file":
        from simstack.ocean.factory import open_field_files

        return open_field_files(spec["file"], frame)
    jet_params = {k: spec[k] for k in JET_KEYS if k in spec}
    if model == "uniform":
        return UniformCurrent(spec["u"], spec["v"])
    if model == "meandering_jet":
        return MeanderingJet(**jet_params)
    if model == "paper_3d_jet":
        jet = DimensionalJet(MeanderingJet(**jet_params),
                             length_scale_m=spec.get("length_scale_m", 40_000.0),
                             time_scale_s=spec.get("time_scale_s", 3 * 86_400.0))
        wind = WindSurfaceLayer(W0_mps=spec.get("W0_mps", 0.5), d=spec.get("d", 2.0),
                                omega=jet.jet.omega, z_max_m=spec.get("z_max_m", 15.0),
                                time_scale_s=jet.time_scale_s)
        return SumField(jet, wind)
    raise AssertionError(model)  # validated before


class _Reader:
    """Typed, located access to one TOML file's tables; errors name file:line [table] key."""

    def __init__(self, path: Path, text: str, data: dict, units: str) -> None:
        self.path, self.text, self.data, self.units = path, text, data, units
        self.lines = split_lines(text)
        self.used: dict[str, set[str]] = {}

    # -- locating -----------------------------------------------------------
    def line_of(self, table: str | None, key: str | None) -> int | None:
        return toml_line(self.lines, table, key)

    def error(self, table: str | None, key: str | None, msg: str) -> ScenarioError:
        line = self.line_of(table, key)
        where = f"{self.path}:{line}" if line else f"{self.path}"
        what = f"[{table}] " if table else ""
        what += f"{key}: " if key else ""
        return ScenarioError(f"{where}: {what}{msg}")

    # -- tables -------------------------------------------------------------
    def table(self, name: str, required: bool = True) -> dict:
        t = self.data.get(name)
        if t is None:
            if required:
                raise self.error(None, None, f"missing table [{name}]")
            return {}
        if not isinstance(t, dict):
            raise self.error(None, name, f"must be a table [{name}], got {type(t).__name__}")
        self.used.setdefault(name, set())
        return t

    def _mark(self, table: str, key: str) -> None:
        self.used.setdefault(table, set()).add(key)

    def check_unknown(self, table: str, t: dict, where: str | None = None) -> None:
        used = self.used.get(table, set())
        for k in t:
            if k not in used:
                raise self.error(where or table, k, "unknown key (misspelt, or a unit suffix that does not fit "
                                 f"units = \"{self.units}\")")

    # -- values -------------------------------------------------------------
    def number(self, table: str, t: dict, key: str, *, default=None, positive=False, nonneg=False,
               integer=False) -> float | int | None:
        if key not in t:
            if default is None:
                raise self.error(table, key, "missing")
            return default
        self._mark(table, key)
        v = t[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(table, key, f"must be a number, got {v!r}")
        if integer and not isinstance(v, int):
            raise self.error(table, key, f"must be an integer, got {v!r}")
        if not math.isfinite(v):
            raise self.error(table, key, f"must be finite, got {v!r}")
        if positive and v <= 0:
            raise self.error(table, key, f"must be positive, got {v!r}")
        if nonneg and v < 0:
            raise self.error(table, key, f"must be >= 0, got {v!r}")
        return v

    def text_value(self, table: str | None, t: dict, key: str, default: str | None = None) -> str:
        if key not in t:
            if default is None:
                raise self.error(table, key, "missing")
            return default
        if table is not None:
            self._mark(table, key)
        v = t[key]
        if not isinstance(v, str):
            raise self.error(table, key, f"must be a string, got {v!r}")
        return v

    def boolean(self, table: str, t: dict, key: str, default: bool) -> bool:
        if key not in t:
            return default
        self._mark(table, key)
        v = t[key]
        if not isinstance(v, bool):
            raise self.error(table, key, f"must be true or false, got {v!r}")
        return v

    def _unit_key(self, table: str, t: dict, base: str, units: dict[str, float], required: bool
                  ) -> tuple[str | None, float]:
        if self.units == "dimensionless":
            return (base, 1.0) if base in t else (None, 1.0)
        found = [(base + suf, f) for suf, f in units.items() if base + suf in t]
        if len(found) > 1:
            raise self.error(table, found[1][0], f"give {base} once, not as both {found[0][0]} and {found[1][0]}")
        if found:
            return found[0]
        if required:
            names = " or ".join(base + s for s in units)
            raise self.error(table, None, f"missing {names}")
        return None, 1.0

    def scaled(self, table: str, t: dict, base: str, units: dict[str, float], *, required=True, default=None,
               positive=False, nonneg=False) -> float | None:
        key, f = self._unit_key(table, t, base, units, required and default is None)
        if key is None:
            return default
        return self.number(table, t, key, positive=positive, nonneg=nonneg) * f

    def scaled_pair(self, table: str, t: dict, base: str, units: dict[str, float]) -> tuple[float, float]:
        key, f = self._unit_key(table, t, base, units, True)
        self._mark(table, key)
        v = t[key]
        if not (isinstance(v, list) and len(v) == 2 and all(
                isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in v)):
            raise self.error(table, key, f"must be a pair of finite numbers [a, b], got {v!r}")
        return float(v[0]) * f, float(v[1]) * f

    def length(self, table, t, base, **kw):
        return self.scaled(table, t, base, LENGTH_UNITS, **kw)

    def speed(self, table, t, base, **kw):
        return self.scaled(table, t, base, {"_mps": 1.0}, **kw)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; raises ``ScenarioError`` naming file, line and key."""
    path = Path(path)
    try:
        text = read_text(path)
    except TextFileError as e:
        raise ScenarioError(f"cannot read scenario file: {e}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        line = m.group(1) if m else None
        if line is None and "end of document" in str(e):  # (fuzz) tomllib names no line there: the last one
            line = max(1, len(split_lines(text)))
        where = f"{path}:{line}" if line else str(path)
        raise ScenarioError(f"{where}: not valid TOML: {e}") from None
    return parse_scenario(data, path=path, text=text)


def parse_scenario(data: dict, path: Path | str = "<scenario>", text: str = "") -> Scenario:
    """Validate an already parsed TOML document (``load_scenario`` reads the file)."""
    path = Path(path)
    top_known = {"format", "name", "description", "units", "area", "current", "tactics", "mission",
                 "origin", "planner", "obstacles", "paper"}
    units = data.get("units", "m")
    r = _Reader(path, text, data, units if isinstance(units, str) else "m")
    for k in data:
        if k not in top_known:
            raise r.error(None, k, f"unknown key or table (known: {', '.join(sorted(top_known))})")
    fmt = r.text_value(None, data, "format", default=FORMAT)
    if fmt != FORMAT:
        raise r.error(None, "format", f"unsupported format {fmt!r}, expected {FORMAT!r}")
    units = r.text_value(None, data, "units", default="m")
    if units not in ("m", "dimensionless"):
        raise r.error(None, "units", f"must be \"m\" or \"dimensionless\", got {units!r}")
    name = r.text_value(None, data, "name", default=path.stem)
    description = r.text_value(None, data, "description", default="")
    dimless = units == "dimensionless"

    # [area]
    area = r.table("area")
    x_range = r.scaled_pair("area", area, "x", LENGTH_UNITS)
    y_range = r.scaled_pair("area", area, "y", LENGTH_UNITS)
    for key, (a, b) in (("x", x_range), ("y", y_range)):
        if not b > a:
            raise r.error("area", key + ("" if dimless else "_km" if key + "_km" in area else "_m"),
                          f"needs min < max, got [{a}, {b}]")
    grid = r.length("area", area, "grid", positive=True)
    sectors = r.number("area", area, "sectors", integer=True, positive=True)
    if (x_range[1] - x_range[0]) < grid or (y_range[1] - y_range[0]) < grid:
        raise r.error("area", None, f"grid {grid} is coarser than the area")
    # vertices as GridGraph counts them, refused before anything is allocated (50 m: 82 M, 4.8 GB)
    nx, ny = grid_shape(x_range, y_range, grid)
    if not vertices_within_cap(nx, ny):
        raise r.error("area", _key_present(area, "grid"), f"expected {GRID_VERTICES.describe()} "
                      f"({GRID_VERTICES.why}), got {vertex_count_text(nx, ny)}")
    if not SECTORS.ok(sectors):
        raise r.error("area", "sectors", f"expected {SECTORS.describe()}, got {sectors!r}")
    r.check_unknown("area", area)

    # [current]
    cur = r.table("current")
    model = r.text_value("current", cur, "model", default="file" if "file" in cur else None)
    if model not in CURRENT_MODELS:
        raise r.error("current", "model", f"unknown current model {model!r} (known: {', '.join(CURRENT_MODELS)})")
    spec: dict = {"model": model}
    if model == "paper_3d_jet" and dimless:
        raise r.error("current", "model", "paper_3d_jet is dimensional: needs units = \"m\" "
                      "(use meandering_jet for the dimensionless jet)")
    if model == "meandering_jet" and not dimless:
        raise r.error("current", "model", "meandering_jet is dimensionless: needs units = \"dimensionless\" "
                      "(use paper_3d_jet for the dimensional 3-D jet)")
    if model in ("paper_3d_jet", "meandering_jet"):
        for k in JET_KEYS:
            if k in cur:
                spec[k] = float(r.number("current", cur, k))
    if model == "paper_3d_jet":
        for base, units_, out in (("length_scale", LENGTH_UNITS, "length_scale_m"),
                                  ("time_scale", TIME_UNITS, "time_scale_s"),
                                  ("z_max", LENGTH_UNITS, "z_max_m")):
            v = r.scaled("current", cur, base, units_, required=False, positive=True)
            if v is not None:
                spec[out] = v
        v = r.speed("current", cur, "W0", required=False)
        if v is not None:
            spec["W0_mps"] = v
        if "d" in cur:
            spec["d"] = float(r.number("current", cur, "d"))
    if model == "uniform":
        spec["u"] = float(r.speed("current", cur, "u"))
        spec["v"] = float(r.speed("current", cur, "v"))
        for k in ("u", "v"):
            if not CURRENT_MPS.ok(spec[k]):
                raise r.error("current", _key_present(cur, k), f"expected {CURRENT_MPS.describe()}, got {spec[k]!r}")
    if model == "file":
        if dimless:
            raise r.error("current", "file", "a current file is in m and m/s: needs units = \"m\"")
        f = cur.get("file")
        r._mark("current", "file")
        names = [f] if isinstance(f, str) else f
        if not (isinstance(names, list) and names and all(isinstance(n, str) and n.strip() for n in names)):
            raise r.error("current", "file", f"must be a file name, glob or list of them, got {f!r}")
        spec["file"] = [n if Path(n).is_absolute() else str(path.parent / n) for n in names]
        v = r.length("current", cur, "min_water_depth", required=False, nonneg=True)
        if v is not None:
            spec["min_water_depth_m"] = float(v)
    r.check_unknown("current", cur)
    if model != "file":
        try:
            make_current(spec)
        except (ValueError, TypeError) as e:
            raise r.error("current", None, str(e)) from None

    # [tactics]
    tac = r.table("tactics")
    if dimless:
        v_sim = r.number("tactics", tac, "v_sim", positive=True)
        v_dr = r.number("tactics", tac, "v_dr", default=v_sim, positive=True)
        zc = r.number("tactics", tac, "climb_to", default=0.0, nonneg=True)
        zd = r.number("tactics", tac, "dive_to", default=zc, nonneg=True)
    else:
        v_sim = r.speed("tactics", tac, "v_sim", positive=True)
        v_dr = r.speed("tactics", tac, "v_dr", positive=True)
        zc = r.length("tactics", tac, "climb_to", nonneg=True)
        zd = r.length("tactics", tac, "dive_to", nonneg=True)
    r.check_unknown("tactics", tac)
    try:
        tactics = Tactics(v_sim_mps=float(v_sim), v_dr_mps=float(v_dr), climb_to_m=float(zc), dive_to_m=float(zd))
    except ValueError as e:
        raise r.error("tactics", None, str(e)) from None

    # [mission]
    mis = r.table("mission")
    t0 = r.scaled("mission", mis, "start_time", TIME_UNITS)
    start = r.scaled_pair("mission", mis, "start", LENGTH_UNITS)
    goal = r.scaled_pair("mission", mis, "goal", LENGTH_UNITS)
    for key, p in (("start", start), ("goal", goal)):
        if not (x_range[0] <= p[0] <= x_range[1] and y_range[0] <= p[1] <= y_range[1]):
            raise r.error("mission", _key_present(mis, key), f"{p} lies outside the area x {x_range}, y {y_range}")
    if start == goal:
        raise r.error("mission", _key_present(mis, "goal"), "goal equals start")
    r.check_unknown("mission", mis)

    # [origin]
    origin = None
    org = r.table("origin", required=False)
    if org:
        lat = r.number("origin", org, "lat_deg")
        lon = r.number("origin", org, "lon_deg")
        r.check_unknown("origin", org)
        try:
            origin = LocalFrame(float(lat), float(lon))
        except ValueError as e:
            raise r.error("origin", None, str(e)) from None

    if model == "file":
        if origin is None:
            raise r.error(None, "current", "a current file needs [origin] lat_deg / lon_deg: the scenario's x/y "
                          "are metres from it")
        from simstack.ocean.cf import CurrentsError

        try:
            make_current(spec, origin)
        except CurrentsError as e:
            raise r.error("current", "file", str(e)) from None

    # [planner]
    pl = r.table("planner", required=False)
    n_segments = r.number("planner", pl, "n_segments", default=N_SEGMENTS_EDGE, integer=True, positive=True)
    acc = {k: float(r.number("planner", pl, k, default=v, positive=True)) for k, v in DEFAULT_ACCURACY.items()}
    smooth = r.boolean("planner", pl, "smooth", True)
    depth_profile = r.text_value("planner", pl, "depth_profile", default=DEFAULT_DEPTH_PROFILE)
    if depth_profile not in DEPTH_PROFILES:
        raise r.error("planner", "depth_profile",
                      f"must be one of {', '.join(map(repr, DEPTH_PROFILES))} (how the depth runs within "
                      f"a dive), got {depth_profile!r}")
    r.check_unknown("planner", pl)
    try:
        _check_accuracy(**acc)
    except ValueError as e:
        raise r.error("planner", None, str(e)) from None

    # [[obstacles]]
    obstacles = []
    obs = data.get("obstacles", [])
    if not isinstance(obs, list):
        raise r.error(None, "obstacles", "must be an array of tables [[obstacles]]")
    for i, ob in enumerate(obs):
        if not isinstance(ob, dict):
            raise r.error(None, "obstacles", f"entry {i + 1} must be a table")
        tname = "obstacles"
        key, f = r._unit_key(tname, ob, "polygon", LENGTH_UNITS, True)
        v = ob[key]
        ok = isinstance(v, list) and len(v) >= 3 and all(
            isinstance(p, list) and len(p) == 2 and all(
                isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in p) for p in v)
        if not ok:
            raise r.error(tname, key, f"obstacle {i + 1}: must be a list of >= 3 [x, y] corners")
        extra = [k for k in ob if k not in (key, "name")]
        if extra:
            raise r.error(tname, extra[0], f"obstacle {i + 1}: unknown key")
        obstacles.append(np.array(v, dtype=float) * f)

    # [paper] reference figures: numbers only, printed beside ours
    paper = r.table("paper", required=False)
    for k, v in paper.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise r.error("paper", k, f"reference figures must be numbers, got {v!r}")

    return Scenario(
        name=name, description=description, units=units,
        x_range_m=x_range, y_range_m=y_range, grid_m=float(grid), sectors=int(sectors),
        current=spec, tactics=tactics, start_time_s=float(t0), start_m=start, goal_m=goal,
        origin=origin, obstacles=tuple(obstacles), n_segments=int(n_segments), accuracy=acc,
        depth_profile=depth_profile, smooth=smooth, paper=dict(paper), path=path,
    )


def _key_present(t: dict, base: str) -> str:
    for k in t:
        if k == base or k.startswith(base + "_"):
            return k
    return base
