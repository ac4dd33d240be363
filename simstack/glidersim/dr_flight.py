"""Fly a dead-reckoning waypoint list in the Glider Simulator and measure it as the paper does.

Why one function: ``simstack paper`` and the Table XII experiment both wrap a
DR list into a Slocum mission (``goto_list``), fly it with the paper glider
through the scenario's current, and measure where the glider truly was when
it reached the *last DR waypoint* (the paper's position error) and how late
against the planned travel time (its time delay). Written once here, both
report the same numbers for the same list.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np


@dataclass
class DRListFlight:
    """A flown DR list: the run, its mission file, and the measurement at the last DR waypoint.

    ``t_last_s`` (None: never reached), ``k_last`` (record row of that instant), ``end_xy_m``
    (true position there, m in the scenario frame), ``position_error_m`` (to the path's goal),
    ``time_delay_min`` (against the planned travel time).
    """

    result: Any
    mission_path: Path
    t_last_s: float | None
    k_last: int | None
    end_xy_m: np.ndarray | None
    position_error_m: float | None
    time_delay_min: float | None


def write_dr_list_mission(scn: Any, xy_dr: np.ndarray, mission_dir: Path, name: str, *, header: str,
                          climb_to_m: float | None = None, dive_to_m: float | None = None) -> Path:
    """``xy_dr`` (DR waypoints, m, the start row first) as Slocum mission ``name`` in ``mission_dir``."""
    from simstack.control.mission_writer import dr_list_mission, write_mission

    band = {} if climb_to_m is None else {"climb_to_m": climb_to_m, "dive_to_m": dive_to_m}
    mi, ma = dr_list_mission(np.asarray(xy_dr, float)[1:], scn.origin, name=name, header=header, **band)
    return write_mission(mission_dir, name, mi, ma, overwrite=True)


def fly_dr_mission(scn: Any, mission_path: Path, n_list_rows: int, goal_xy_m: Sequence[float], planned_s: float,
                   *, water_depth_m: float, record: bool | int = 10, observers: Sequence[Any] = (),
                   speed: float | None = None) -> DRListFlight:
    """Fly a DR-list mission (``n_list_rows`` rows in its list, the start row first) with the paper glider
    in ``scn``'s field (``water_depth_m`` deep), for at most twice the ``planned_s`` travel time plus 6 h,
    and measure at the last DR waypoint."""
    from drivers.environment import Environment
    from drivers.vehicle import paper_glider
    from simstack.control.mission_file import load_mission
    from simstack.glidersim.runner import fly

    env = Environment(scn.make_field(), scn.origin, field_t0_s=scn.start_time_s, water_depth_m=water_depth_m)
    res = fly(load_mission(mission_path), vehicle=paper_glider(), environment=env, observers=observers,
              speed=speed, record=record, max_mission_s=2.0 * planned_s + 6 * 3600.0)
    last = n_list_rows - 2  # index of the last waypoint in the goto_list (the start row is not in it)
    t_last = next((float(t) for t, kind, d in reversed(res.events)
                   if kind == "waypoint" and int(d.get("index", -1)) == last), None)
    if t_last is None:
        return DRListFlight(res, mission_path, None, None, None, None, None)
    a = res.arrays
    k = min(max(int(np.searchsorted(a["t_s"], t_last)), 0), len(a["t_s"]) - 1)
    end = np.array([a["xs_x_lmc"][k], a["xs_y_lmc"][k]])
    err = float(np.hypot(*(end - np.asarray(goal_xy_m, float))))
    return DRListFlight(res, mission_path, t_last, k, end, err, (t_last - planned_s) / 60.0)


def fly_dr_list(scn: Any, xy_dr: np.ndarray, goal_xy_m: Sequence[float], planned_s: float, mission_dir: Path,
                name: str, *, header: str, water_depth_m: float, record: bool | int = 10,
                observers: Sequence[Any] = (), speed: float | None = None,
                climb_to_m: float | None = None, dive_to_m: float | None = None) -> DRListFlight:
    """:func:`write_dr_list_mission` then :func:`fly_dr_mission`."""
    mpath = write_dr_list_mission(scn, xy_dr, mission_dir, name, header=header, climb_to_m=climb_to_m,
                                  dive_to_m=dive_to_m)
    return fly_dr_mission(scn, mpath, len(xy_dr), goal_xy_m, planned_s, water_depth_m=water_depth_m,
                          record=record, observers=observers, speed=speed)
