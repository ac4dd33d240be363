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
    Accuracy,
)
from simstack.limits import CURRENT_MPS, GRID_VERTICES, SECTORS
from simstack.tactics import Tactics
from simstack.planner.scenario_reader import LENGTH_UNITS, TIME_UNITS, ScenarioError, _Reader
from simstack.textio import load_toml

FORMAT = "simstack-scenario-1"
CURRENT_MODELS = ("paper_3d_jet", "meandering_jet", "uniform", "file")
JET_KEYS = tuple(PAPER_JET)  # B0, eps, omega, theta, k, c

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


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; raises ``ScenarioError`` naming file, line and key."""
    path = Path(path)
    data, text = load_toml(path, ScenarioError, unreadable="cannot read scenario file: ")
    return parse_scenario(data, path=path, text=text)


def parse_scenario(data: dict, path: Path | str = "<scenario>", text: str = "") -> Scenario:
    """Validate an already parsed TOML document (``load_scenario`` reads the file).

    One step per table, in file order, so each error names the first problem a reader meets.
    """
    path = Path(path)
    r, units, name, description = _header(data, path, text)
    x_range, y_range, grid, sectors = _area(r, units == "dimensionless")
    spec = _current(r, path, units == "dimensionless")
    tactics = _tactics(r, units == "dimensionless")
    t0, start, goal = _mission(r, x_range, y_range)
    origin = _origin(r)
    if spec["model"] == "file":
        _check_current_file(r, spec, origin)
    n_segments, acc, smooth, depth_profile = _planner(r)
    obstacles = _obstacles(r, data)
    paper = _paper(r)
    return Scenario(
        name=name, description=description, units=units,
        x_range_m=x_range, y_range_m=y_range, grid_m=float(grid), sectors=int(sectors),
        current=spec, tactics=tactics, start_time_s=float(t0), start_m=start, goal_m=goal,
        origin=origin, obstacles=tuple(obstacles), n_segments=int(n_segments), accuracy=acc,
        depth_profile=depth_profile, smooth=smooth, paper=dict(paper), path=path,
    )


def _header(data: dict, path: Path, text: str) -> tuple[_Reader, str, str, str]:
    """The top-level keys: the format and the unit system decide how every table below is read."""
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
    return r, units, name, description


def _area(r: _Reader, dimless: bool) -> tuple[tuple[float, float], tuple[float, float], float, int]:
    """[area]: the ranges, grid and sectors; the vertex count is refused before anything is allocated."""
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
    # vertices as GridGraph counts them (50 m: 82 M, 4.8 GB)
    nx, ny = grid_shape(x_range, y_range, grid)
    if not vertices_within_cap(nx, ny):
        raise r.error("area", _key_present(area, "grid"), f"expected {GRID_VERTICES.describe()} "
                      f"({GRID_VERTICES.why}), got {vertex_count_text(nx, ny)}")
    if not SECTORS.ok(sectors):
        raise r.error("area", "sectors", f"expected {SECTORS.describe()}, got {sectors!r}")
    r.check_unknown("area", area)
    return x_range, y_range, grid, sectors


def _current(r: _Reader, path: Path, dimless: bool) -> dict:
    """[current]: the model and its parameters; an analytic field is built once here to check them
    (a file field waits for [origin], see ``_check_current_file``)."""
    cur = r.table("current")
    model = r.text_value("current", cur, "model", default="file" if "file" in cur else None)
    if model not in CURRENT_MODELS:
        raise r.error("current", "model", f"unknown current model {model!r} (known: {', '.join(CURRENT_MODELS)})")
    if model == "paper_3d_jet" and dimless:
        raise r.error("current", "model", "paper_3d_jet is dimensional: needs units = \"m\" "
                      "(use meandering_jet for the dimensionless jet)")
    if model == "meandering_jet" and not dimless:
        raise r.error("current", "model", "meandering_jet is dimensionless: needs units = \"dimensionless\" "
                      "(use paper_3d_jet for the dimensional 3-D jet)")
    spec: dict = {"model": model}
    if model in ("paper_3d_jet", "meandering_jet"):
        for k in JET_KEYS:
            if k in cur:
                spec[k] = float(r.number("current", cur, k))
    if model == "paper_3d_jet":
        _paper_jet_scales(r, cur, spec)
    if model == "uniform":
        _uniform_current(r, cur, spec)
    if model == "file":
        _current_files(r, cur, spec, path, dimless)
    r.check_unknown("current", cur)
    if model != "file":
        try:
            make_current(spec)
        except (ValueError, TypeError) as e:
            raise r.error("current", None, str(e)) from None
    return spec


def _paper_jet_scales(r: _Reader, cur: dict, spec: dict) -> None:
    """The dimensional jet's scales and wind layer, each optional (``make_current`` has the defaults)."""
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


def _uniform_current(r: _Reader, cur: dict, spec: dict) -> None:
    """A uniform current's u and v (m/s), within the plausible current range."""
    spec["u"] = float(r.speed("current", cur, "u"))
    spec["v"] = float(r.speed("current", cur, "v"))
    for k in ("u", "v"):
        if not CURRENT_MPS.ok(spec[k]):
            raise r.error("current", _key_present(cur, k), f"expected {CURRENT_MPS.describe()}, got {spec[k]!r}")


def _current_files(r: _Reader, cur: dict, spec: dict, path: Path, dimless: bool) -> None:
    """A current file (name, glob or list), relative to the scenario file's folder."""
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


def _tactics(r: _Reader, dimless: bool) -> Tactics:
    """[tactics]: the speeds and depths; dimensionless files may leave the depths out (0)."""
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
        return Tactics(v_sim_mps=float(v_sim), v_dr_mps=float(v_dr), climb_to_m=float(zc), dive_to_m=float(zd))
    except ValueError as e:
        raise r.error("tactics", None, str(e)) from None


def _mission(r: _Reader, x_range, y_range) -> tuple[float, tuple[float, float], tuple[float, float]]:
    """[mission]: start time, start and goal, both inside the area and apart."""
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
    return t0, start, goal


def _origin(r: _Reader) -> LocalFrame | None:
    """[origin] (optional): the lat/lon the scenario's x/y metres count from."""
    org = r.table("origin", required=False)
    if not org:
        return None
    lat = r.number("origin", org, "lat_deg")
    lon = r.number("origin", org, "lon_deg")
    r.check_unknown("origin", org)
    try:
        return LocalFrame(float(lat), float(lon))
    except ValueError as e:
        raise r.error("origin", None, str(e)) from None


def _check_current_file(r: _Reader, spec: dict, origin: LocalFrame | None) -> None:
    """Open the current file once now, in the scenario's frame, so a bad file fails at load."""
    if origin is None:
        raise r.error(None, "current", "a current file needs [origin] lat_deg / lon_deg: the scenario's x/y "
                      "are metres from it")
    from simstack.ocean.cf import CurrentsError

    try:
        make_current(spec, origin)
    except CurrentsError as e:
        raise r.error("current", "file", str(e)) from None


def _planner(r: _Reader) -> tuple[int, dict, bool, str]:
    """[planner] (optional): segments per edge, the travel-time accuracy, smoothing, the depth profile."""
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
        Accuracy(**acc)
    except ValueError as e:
        raise r.error("planner", None, str(e)) from None
    return n_segments, acc, smooth, depth_profile


def _obstacles(r: _Reader, data: dict) -> list[np.ndarray]:
    """[[obstacles]]: polygons of >= 3 finite corners, scaled to metres."""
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
    return obstacles


def _paper(r: _Reader) -> dict:
    """[paper] reference figures: numbers only, printed beside ours."""
    paper = r.table("paper", required=False)
    for k, v in paper.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise r.error("paper", k, f"reference figures must be numbers, got {v!r}")
    return paper


def _key_present(t: dict, base: str) -> str:
    for k in t:
        if k == base or k.startswith(base + "_"):
            return k
    return base
