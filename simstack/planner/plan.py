"""Plan a scenario end to end: graph, A*TVE, smoothing, path files, the Table XI figures."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from simstack.path import PlannedPath
from simstack.planner.astar import PlanResult, astar_tve, make_edge_cost
from simstack.planner.scenario import Scenario
from simstack.planner.smoothing import smooth_path

DAY_S = 86_400.0


@dataclass
class ScenarioPlan:
    """What ``simstack plan`` reports: graph size, counts, times, both paths."""

    scenario: Scenario
    sectors: int
    vertices: int
    edges: int
    graph_time_s: float
    unsmoothed: PlanResult
    smoothed: PlanResult | None

    @property
    def cost_function_calls(self) -> int:
        return self.unsmoothed.cost_function_calls

    @property
    def current_model_calls(self) -> int:
        return self.unsmoothed.current_model_calls

    @property
    def computing_time_s(self) -> float:
        return self.unsmoothed.computing_time_s

    def to_planned_path(self, which: str = "unsmoothed") -> PlannedPath:
        p = self.unsmoothed if which == "unsmoothed" else self.smoothed
        if p is None:
            raise ValueError("no smoothed path (smoothing is off)")
        n = len(p.xy_m)
        sc = self.scenario
        meta = {
            "scenario": sc.name,
            "path": which,
            "units": "dimensionless" if sc.dimensionless else "m, s",
            "sectors": self.sectors,
            "v_sim_mps": sc.tactics.v_sim_mps,
            "v_dr_mps": sc.tactics.v_dr_mps,
            "travel_time_s": repr(p.travel_time_s),
            "depth_profile": sc.depth_profile,
        }
        return PlannedPath(p.xy_m, p.t_s, np.full(n, p.climb_to_m), np.full(n, p.dive_to_m), meta=meta)

    def write(self, out_dir: str | Path) -> list[Path]:
        """Write ``<name>_unsmoothed.csv`` (and ``_smoothed.csv``) into out_dir; return the paths."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        files = []
        for which in ("unsmoothed", "smoothed"):
            if which == "smoothed" and self.smoothed is None:
                continue
            f = out / f"{self.scenario.name}_{which}.csv"
            self.to_planned_path(which).write(f)
            files.append(f)
        return files

    def to_dict(self) -> dict:
        """The JSON object of ``simstack plan --json``."""
        sc = self.scenario
        tscale = 1.0 if sc.dimensionless else DAY_S
        lscale = 1.0 if sc.dimensionless else 1000.0

        def one(p: PlanResult) -> dict:
            return {
                "length_km": p.length_m / lscale,
                "waypoints": p.n_legs,
                "travel_time_d": p.travel_time_s / tscale,
                "travel_time_s": p.travel_time_s,
                "leg_times_s": p.leg_times_s.tolist(),
                "cost_function_calls": p.cost_function_calls,
                "current_model_calls": p.current_model_calls,
                "path": [[float(x), float(y), float(t)] for (x, y), t in zip(p.xy_m, p.t_s)],
            }

        d = {
            "scenario": sc.name,
            "units": sc.units,
            "sectors": self.sectors,
            "vertices": self.vertices,
            "edges": self.edges,
            "cost_function_calls": self.cost_function_calls,
            "current_model_calls": self.current_model_calls,
            "computing_time_s": self.computing_time_s,
            "graph_time_s": self.graph_time_s,
            "depth_profile": sc.depth_profile,
            "expanded_vertices": self.unsmoothed.n_expanded,
            "start_snap": self.unsmoothed.extra.get("start_snap", 0.0),
            "goal_snap": self.unsmoothed.extra.get("goal_snap", 0.0),
            # the path ends at the goal itself unless its last leg is not flyable (then how far short)
            "goal_reached": self.unsmoothed.extra.get("goal_reached", True),
            "goal_miss_m": self.unsmoothed.extra.get("goal_miss_m", 0.0),
            "unsmoothed": one(self.unsmoothed),
            "smoothed": one(self.smoothed) if self.smoothed is not None else None,
            "paper": dict(sc.paper),
        }
        if sc.dimensionless:
            d["note"] = "dimensionless scenario: length_km and travel_time_d hold dimensionless units"
        return d


def plan_scenario(scenario: Scenario, *, sectors: int | None = None, smooth: bool | None = None,
                  lazy: bool = True) -> ScenarioPlan:
    """Build the graph, run A*TVE and (optionally) smoothing for a scenario.

    Raises ``simstack.planner.astar.NoPathError`` if the goal cannot be reached.
    """
    t = time.perf_counter()
    graph = scenario.make_graph(sectors)
    graph_time = time.perf_counter() - t
    field = scenario.make_field()
    tac = scenario.tactics
    cost = make_edge_cost(field, tac.v_sim_mps, tac.climb_to_m, tac.dive_to_m, scenario.n_segments,
                          scenario.accuracy, depth_profile=scenario.depth_profile)
    plan = astar_tve(graph, field, scenario.start_m, scenario.goal_m, scenario.start_time_s,
                     tac.v_sim_mps, tac.climb_to_m, tac.dive_to_m, n_segments=scenario.n_segments,
                     accuracy=scenario.accuracy, lazy=lazy, edge_cost=cost)
    smoothed = None
    if scenario.smooth if smooth is None else smooth:
        smoothed = smooth_path(plan, graph, cost, scenario.n_segments)
    return ScenarioPlan(scenario, graph.sectors, graph.n_vertices, graph.n_edges, graph_time, plan, smoothed)
