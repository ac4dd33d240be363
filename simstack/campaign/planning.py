"""A*TVE on the forecast from the glider's last fix: the pilot's re-plan.

``plan_scenario`` plans the scenario's own current; a campaign plans the
*forecast* the pilot has now, from wherever the GPS put the glider. The
scenario object is the same one (area, grid, tactics, planner accuracy), with
its field swapped for the forecast and its start/time for the fix, so a
campaign with forecast = truth plans exactly what ``simstack plan`` /
``simstack paper`` plan.

The planner starts and ends at grid vertices; the glider is rarely on one.
The path's first point is therefore moved to the fix itself (the first element
runs fix -> the plan's first waypoint) and its last to the goal. Closer to the
goal than one grid cell the planner has nothing to plan: the leg is then the
direct element fix -> goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from simstack.ocean.base import CurrentField
from simstack.path import PlannedPath
from simstack.planner.plan import ScenarioPlan, plan_scenario
from simstack.planner.scenario import Scenario


@dataclass(frozen=True)
class _ForecastScenario(Scenario):
    """The scenario with the forecast in place of its own current (planner API unchanged)."""

    forecast_field: CurrentField | None = None

    def make_field(self) -> CurrentField:
        return self.forecast_field if self.forecast_field is not None else super().make_field()


@dataclass
class LegPlan:
    """The path a leg flies (fix -> goal, field times) and the A*TVE plan it came from (None: direct)."""

    path: PlannedPath
    plan: ScenarioPlan | None
    planning_s: float


def plan_from_fix(scenario: Scenario, forecast: CurrentField, fix_xy: tuple[float, float], now_s: float,
                  which: str = "unsmoothed") -> LegPlan:
    """Plan from ``fix_xy`` (LMC m) leaving at field time ``now_s`` to the scenario's goal, on ``forecast``.

    Raises ``simstack.planner.NoPathError`` if the goal cannot be reached.
    """
    import time

    t0 = time.perf_counter()
    fix = np.asarray(fix_xy, dtype=float)
    goal = np.asarray(scenario.goal_m, dtype=float)
    tac = scenario.tactics
    if float(np.hypot(*(goal - fix))) < scenario.grid_m:
        est = float(np.hypot(*(goal - fix))) / tac.v_sim_mps
        path = PlannedPath(np.array([fix, goal]), np.array([now_s, now_s + max(est, 1.0)]),
                           np.full(2, tac.climb_to_m), np.full(2, tac.dive_to_m),
                           meta={"scenario": scenario.name, "path": "direct"})
        return LegPlan(path, None, time.perf_counter() - t0)
    sc = _ForecastScenario(**{f: getattr(scenario, f) for f in scenario.__dataclass_fields__},
                           forecast_field=forecast)
    sc = replace(sc, start_m=(float(fix[0]), float(fix[1])), start_time_s=float(now_s))
    plan = plan_scenario(sc)
    p = plan.to_planned_path(which if plan.smoothed is not None else "unsmoothed")
    xy = p.xy_m.copy()
    xy[0], xy[-1] = fix, goal
    keep = np.ones(len(xy), dtype=bool)
    # a snapped end may leave a zero (or backwards-tiny) first/last element: drop that waypoint
    if len(xy) > 2 and math.hypot(*(xy[1] - xy[0])) < 1.0:
        keep[1] = False
    if len(xy) > 2 and math.hypot(*(xy[-1] - xy[-2])) < 1.0:
        keep[-2] = False
    path = PlannedPath(xy[keep], p.t_s[keep], p.climb_to_m[keep], p.dive_to_m[keep], meta=p.meta)
    return LegPlan(path, plan, time.perf_counter() - t0)
