"""simstack.planner: n-sector grid graph, time-variant travel-time cost, A*TVE, smoothing.

- ``traveltime``: TRAVELTIME (the edge cost and the SIM heading sequence);
  the guidance imports it from there. Dives run their depth linearly in time
  (``depth_profile="time"``, as flown) or in distance (``"distance"``).
- ``graph``: the rectangular n-sector grid with obstacles.
- ``astar``: A*TVE (``astar_tve``, ``NoPathError``), ``bounds`` its heuristic,
  ``fastcost`` the inline (numba-compiled if available) edge-cost kernel.
- ``smoothing``: fewer waypoints, no longer travel time.
- ``scenario``: scenario TOML files (``load_scenario``); ``plan``: ``plan_scenario``.

The heavier names are imported on first use, so importing the travel time
alone does not load numba.
"""

from __future__ import annotations

import importlib

from simstack.planner.traveltime import (
    DEFAULT_ACCURACY,
    DEFAULT_DEPTH_PROFILE,
    DEPTH_PROFILES,
    N_SEGMENTS_EDGE,
    Accuracy,
    ElementTravelTimeResult,
    TravelTimeResult,
    element_travel_time,
    segment_travel_time,
)
from simstack.planner.traveltime_batch import BatchTravelTimeResult, batch_element_travel_times

_LAZY = {
    "GridGraph": "simstack.planner.graph",
    "Obstacles": "simstack.planner.graph",
    "astar_tve": "simstack.planner.astar",
    "NoPathError": "simstack.planner.astar",
    "PlanResult": "simstack.planner.astar",
    "smooth_path": "simstack.planner.smoothing",
    "load_scenario": "simstack.planner.scenario",
    "Scenario": "simstack.planner.scenario",
    "ScenarioError": "simstack.planner.scenario",
    "plan_scenario": "simstack.planner.plan",
    "ScenarioPlan": "simstack.planner.plan",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'simstack.planner' has no attribute {name!r}")


__all__ = [
    "DEFAULT_ACCURACY",
    "DEFAULT_DEPTH_PROFILE",
    "DEPTH_PROFILES",
    "N_SEGMENTS_EDGE",
    "Accuracy",
    "BatchTravelTimeResult",
    "ElementTravelTimeResult",
    "TravelTimeResult",
    "batch_element_travel_times",
    "element_travel_time",
    "segment_travel_time",
    *_LAZY,
]
