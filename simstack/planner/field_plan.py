"""The scenario of a plan on a current file: ``simstack plan --field FILE --start LAT,LON --goal LAT,LON``.

Why its own module: a pilot with a fresh forecast has no scenario file --
only the file, where the glider is, where it must go and when it leaves. This
builds the scenario from those (the local frame at the start, the area the
grid covers, land and too-shallow water as obstacles) under the scenarios'
vertex cap; :mod:`simstack.guidance.field_mission` plans it and writes what
the glider needs.
"""

from __future__ import annotations

import math
from pathlib import Path

from simstack.errors import UserError
from simstack.geo import LocalFrame
from simstack.limits import GRID_VERTICES
from simstack.planner.graph import grid_shape, vertex_count_text, vertices_within_cap
from simstack.planner.scenario import Scenario
from simstack.tactics import PAPER_TABLE11, Tactics

#: The corridor's first margin on every side of the start-goal box, as a fraction of their distance:
#: wide enough for the detours a current forces on most routes, grown when the path runs along a side.
CORRIDOR_MARGIN = 0.5
#: ... and at least this many grid steps (a short route still gets room to go around an island).
CORRIDOR_MIN_STEPS = 10


def _aligned(lo: float, hi: float, grid: float) -> tuple[float, float]:
    """The grid's range inside [lo, hi] on multiples of ``grid`` (vertices aligned on the start, x = 0);
    for a spacing so fine that lo / grid overflows, [lo, hi] itself (its count is refused all the same)."""
    a, b = lo / grid, hi / grid
    if not (math.isfinite(a) and math.isfinite(b)):
        return lo, hi
    return math.ceil(a) * grid, math.floor(b) * grid


def _grid_km_for(width_m: float, height_m: float, vertices: float) -> float:
    """The finest grid spacing (km) at which an area of width x height m has at most ``vertices`` vertices."""
    w, h = max(width_m, 0.0), max(height_m, 0.0)
    if w * h == 0.0:
        return max(w, h) / max(vertices - 1.0, 1.0) / 1000.0
    u = (-(w + h) + math.sqrt((w + h) ** 2 + 4.0 * w * h * (vertices - 1.0))) / (2.0 * w * h)  # 1 / spacing
    return 1.0 / u / 1000.0


def check_grid_size(x_range: tuple[float, float], y_range: tuple[float, float], grid_km: float,
                    area_m: tuple[float, float], source: str) -> None:
    """``--grid-km`` over the file's area under the scenarios' vertex cap (``limits.GRID_VERTICES``),
    refused before the graph allocates it (0.01 km over the HYCOM Cape Hatteras file wanted 4.3 GiB)."""
    nx, ny = grid_shape(x_range, y_range, grid_km * 1000.0)
    if nx >= 2 and ny >= 2 and vertices_within_cap(nx, ny):
        return
    w_km, h_km = area_m[0] / 1000.0, area_m[1] / 1000.0
    where = f"--grid-km {grid_km:g} over {source} ({w_km:.4g} x {h_km:.4g} km)"
    if nx < 2 or ny < 2:
        raise UserError(f"{where} makes {max(nx, 0)} x {max(ny, 0)} vertices: expected at least 2 x 2; "
                        f"use a --grid-km of {min(w_km, h_km) / 2:.3g} or finer")
    fine = _grid_km_for(area_m[0], area_m[1], GRID_VERTICES.hi)
    step = 10.0 ** (math.floor(math.log10(fine)) - 1)  # two significant digits, rounded up
    coarser = float(f"{math.ceil(fine * 1.0001 / step) * step:.2g}")
    raise UserError(f"{where} makes {vertex_count_text(nx, ny)} vertices: expected {GRID_VERTICES.describe()} "
                    f"({GRID_VERTICES.why.split(';')[0]}, as for a scenario); use --grid-km {coarser:g} or coarser")


def corridor(bounds: tuple[float, float, float, float], goal_xy: tuple[float, float],
             margin_m: float | None) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the box around start (0, 0) and goal grown by ``margin_m`` on every side, inside
    the file's ``bounds``; the file's bounds themselves for ``margin_m`` None."""
    if margin_m is None:
        return bounds
    x0, x1, y0, y1 = bounds
    gx, gy = goal_xy
    return (max(x0, min(0.0, gx) - margin_m), min(x1, max(0.0, gx) + margin_m),
            max(y0, min(0.0, gy) - margin_m), min(y1, max(0.0, gy) + margin_m))


def field_scenario(field_spec, start: tuple[float, float], goal: tuple[float, float], start_time: str, *,
                   grid_km: float = 2.0, sectors: int = 3, tactics: Tactics | None = None,
                   min_water_depth_m: float | None = None, smooth: bool = True,
                   margin_m: float | None = None) -> tuple[Scenario, object]:
    """(Scenario, field): the frame at the start, the grid aligned on the start over the file's area --
    or, with ``margin_m``, over the :func:`corridor` around start and goal only (the graph's size then
    follows the route, not the file)."""
    from simstack.ocean.factory import open_field_files

    tac = tactics or PAPER_TABLE11
    if not (math.isfinite(grid_km * 1000.0) and grid_km > 0):
        raise UserError(f"--grid-km: expected a positive, finite spacing in km, got {grid_km:g}")
    if sectors < 1:
        raise UserError(f"--sectors must be >= 1, got {sectors}")
    frame = LocalFrame(*start)
    field = open_field_files(field_spec, frame)
    t0 = field.time_s(start_time)
    lo, hi = field.time_span_s
    if not lo <= t0 < hi or (t0 == hi and not field.steady):
        raise UserError(f"--start-time {start_time}: outside the field's time span "
                        f"{field.datetime(lo)}..{field.datetime(hi)} UTC ({field.sources[0]})")
    g = grid_km * 1000.0
    gx, gy = (float(v) for v in frame.to_xy(*goal))
    x0, x1, y0, y1 = corridor(field.bounds_xy_m, (gx, gy), margin_m)
    xr, yr = _aligned(x0, x1, g), _aligned(y0, y1, g)
    area = field.sources[0] if margin_m is None else f"the corridor around start and goal in {field.sources[0]}"
    check_grid_size(xr, yr, grid_km, (x1 - x0, y1 - y0), area)
    for what, (lat, lon), (px, py) in (("--start", start, (0.0, 0.0)), ("--goal", goal, (gx, gy))):
        if not (xr[0] <= px <= xr[1] and yr[0] <= py <= yr[1]):
            raise UserError(f"{what} {lat},{lon} lies outside the grid of {field.sources[0]} "
                            f"(lat {field.lat_deg[0]:.3f}..{field.lat_deg[-1]:.3f}, "
                            f"lon {field.lon_deg[0]:.3f}..{field.lon_deg[-1]:.3f})")
    mwd = tac.dive_to_m if min_water_depth_m is None else float(min_water_depth_m)
    for what, (lat, lon), (px, py) in (("--start", start, (0.0, 0.0)), ("--goal", goal, (gx, gy))):
        if bool(field.not_navigable(px, py, mwd)):
            deep = "" if field.bottom_m is None else f" or shallower than {mwd:g} m (--min-water-depth)"
            raise UserError(f"{what} {lat},{lon} is on land / outside the data's coverage{deep} in {field.sources[0]}")
    sc = Scenario(name="path", description=f"planned on {', '.join(Path(s).name for s in field.sources[:3])}",
                  units="m", x_range_m=xr, y_range_m=yr, grid_m=g, sectors=int(sectors),
                  current={"model": "file", "file": list(field.sources), "min_water_depth_m": mwd},
                  tactics=tac, start_time_s=t0, start_m=(0.0, 0.0), goal_m=(gx, gy), origin=frame, smooth=smooth)
    return sc, field


def covers(ranges: tuple[tuple[float, float], tuple[float, float]], field, grid_m: float) -> bool:
    """True if the grid's ranges reach the file's bounds on every side (to within one step)."""
    x0, x1, y0, y1 = field.bounds_xy_m
    (a, b), (c, d) = ranges
    return a - x0 < grid_m and x1 - b < grid_m and c - y0 < grid_m and y1 - d < grid_m


def _near_edge(xy, ranges, field, grid_m: float) -> bool:
    """True if a path comes within two grid steps of a corridor side that is not the file's own edge:
    the best route may lie beyond it."""
    x0, x1, y0, y1 = field.bounds_xy_m
    (a, b), (c, d) = ranges
    x, y = xy[:, 0], xy[:, 1]
    near = 2.0 * grid_m
    return bool(((a - x0 >= grid_m) & (x.min() - a < near)) or ((x1 - b >= grid_m) & (b - x.max() < near))
                or ((c - y0 >= grid_m) & (y.min() - c < near)) or ((y1 - d >= grid_m) & (d - y.max() < near)))


def plan_in_corridor(field_spec, start: tuple[float, float], goal: tuple[float, float], start_time: str,
                     **kw) -> tuple[object, Scenario, object, dict]:
    """(ScenarioPlan, Scenario, field, corridor report): A*TVE on a corridor around start and goal, not
    the file: first ``CORRIDOR_MARGIN`` x the straight-line distance on every side (at least
    ``CORRIDOR_MIN_STEPS`` grid steps), doubled while no path is found or the path runs along a side
    of the corridor, until it covers the file or would pass the vertex cap.

    Raises ``NoPathError`` as :func:`simstack.planner.plan.plan_scenario` does, on the largest corridor."""
    from simstack.planner.astar import NoPathError
    from simstack.planner.plan import plan_scenario

    d = math.hypot(*(float(v) for v in LocalFrame(*start).to_xy(*goal)))
    margin = max(CORRIDOR_MARGIN * d, CORRIDOR_MIN_STEPS * kw.get("grid_km", 2.0) * 1000.0)
    tries = 0
    while True:
        sc, field = field_scenario(field_spec, start, goal, start_time, margin_m=margin, **kw)
        ranges = (sc.x_range_m, sc.y_range_m)
        last = covers(ranges, field, sc.grid_m) or not _within_cap(field, sc, 2.0 * margin)
        tries += 1
        try:
            res = plan_scenario(sc)
        except NoPathError:
            if last:
                raise
            margin *= 2.0
            continue
        path = (res.smoothed or res.unsmoothed).xy_m
        if last or not (_near_edge(res.unsmoothed.xy_m, ranges, field, sc.grid_m)
                        or _near_edge(path, ranges, field, sc.grid_m)):
            nx, ny = grid_shape(sc.x_range_m, sc.y_range_m, sc.grid_m)
            return res, sc, field, {"margin_m": margin, "tries": tries, "grid_nodes": [nx, ny],
                                    "x_range_m": list(sc.x_range_m), "y_range_m": list(sc.y_range_m),
                                    "whole_file": covers(ranges, field, sc.grid_m)}
        margin *= 2.0


def _within_cap(field, sc: Scenario, margin_m: float) -> bool:
    """True if the corridor grown to ``margin_m`` stays under the vertex cap."""
    x0, x1, y0, y1 = corridor(field.bounds_xy_m, sc.goal_m, margin_m)
    nx, ny = grid_shape(_aligned(x0, x1, sc.grid_m), _aligned(y0, y1, sc.grid_m), sc.grid_m)
    return vertices_within_cap(nx, ny)
