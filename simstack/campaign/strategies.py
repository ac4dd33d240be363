"""What each strategy sends the glider: the leg's list and the mission files a pilot would send.

Three kinds of guidance (``Strategy.guidance``):

* ``straight`` -- a ``goto_list`` with the goal as its one waypoint, as a
  pilot writes it, current correction as the strategy says (a pilot's goto
  normally uses it: ``u_use_current_correction 1``), and a surface
  behaviour every ``surface_every`` (``start_when 9``, BAW_EVERY_SECS) that
  *resumes* (``end_action 2``): the glider gets its fix and a new current
  estimate there and flies on to the goal. Nothing is planned.
* ``dr-list`` -- the paper's dead-reckoning waypoint list (CALC / SIM / OPT)
  built on the forecast with the vehicle's tactical data, ``goto_l10.ma``.
* ``heading-list`` -- the timed heading list of the same run (simstack's
  ``heading_list`` behaviour).

Re-planned strategies add a surface behaviour every ``surface_every`` that
*quits* (``end_action 0``): that is where the pilot sends the new list. The
open-loop strategies (``replan = false``) are the paper's missions unchanged:
no surfacing until the list is done.

The mission text is :mod:`simstack.control.mission_writer`'s, with the
periodic surface block inserted above its end-of-list surface and the
current-correction line set; the files are parsed back by the glider's own
mission parser when flown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from simstack.campaign.config import Strategy
from simstack.control.mission_writer import dr_list_mission, heading_list_mission, write_mission
from simstack.geo import LocalFrame
from simstack.guidance.lists import DRList, create_dr_list
from simstack.path import PlannedPath
from simstack.tactics import Tactics

CC_LINE = "sensor: u_use_current_correction(nodim) 0"


@dataclass
class LegMission:
    """The files of one leg and the list behind them."""

    mission_path: Path
    kind: str                 # "straight" | "dr-list" | "heading-list"
    dr: DRList | None = None
    waypoints_xy: np.ndarray | None = None  # the .ma waypoints in the campaign frame (m)


def periodic_surface_block(every_s: float, end_action: int) -> str:
    """A Teledyne ``surface`` behaviour every ``every_s`` since its last start; quit (0) or resume (2)."""
    what = "0 quit: the pilot sends the next list" if end_action == 0 else "2 resume: fly on"
    return (
        "# surfacing cadence of the campaign: every when_secs a GPS fix and the glider's current estimate\n"
        "behavior: surface\n"
        "    b_arg: start_when(enum) 9                # BAW_EVERY_SECS since the last start (mission start first)\n"
        f"    b_arg: when_secs(s) {every_s:.10g}\n"
        f"    b_arg: end_action(enum) {end_action}                # {what}\n"
        "    b_arg: gps_wait_time(s) 300\n"
        "    b_arg: keystroke_wait_time(sec) 300\n"
        "    b_arg: c_use_bpump(enum) 2\n"
        "    b_arg: c_bpump_value(X) 1000\n"
        "    b_arg: c_use_pitch(enum) 3\n"
        "    b_arg: c_pitch_value(X) 0.4538             # 26 deg\n"
    )


def adapt_mission(mi: str, *, surface_every_s: float | None, end_action: int, current_correction: bool) -> str:
    """The writer's .mi with the campaign's periodic surfacing above its end-of-list surface, and cc set."""
    if CC_LINE not in mi:
        raise RuntimeError("mission writer output changed: no u_use_current_correction line")  # pragma: no cover
    mi = mi.replace(CC_LINE, f"sensor: u_use_current_correction(nodim) {1 if current_correction else 0}", 1)
    if surface_every_s is None:
        return mi
    mi = mi.replace("# no surfacing until the list is done (surface on heading idle, then quit).",
                    f"# campaign: a surfacing every {surface_every_s / 3600:g} h (below), and when the list is done.", 1)
    lines = mi.split("\n")
    at = next(i for i, ln in enumerate(lines) if ln.startswith("behavior: surface"))
    while at > 0 and lines[at - 1].startswith("#"):
        at -= 1
    return "\n".join(lines[:at] + periodic_surface_block(surface_every_s, end_action).split("\n") + lines[at:])


def build_leg(strategy: Strategy, *, leg: int, out: Path, frame: LocalFrame, goal_xy, path: PlannedPath | None,
              field, tactics: Tactics, surface_every_s: float | None, dr: DRList | None = None,
              band_m: tuple[float, float] = (5.0, 100.0)) -> LegMission:
    """Write leg ``leg``'s mission (``out/missions/legNN.mi``, ``out/mafiles/*.ma``); return it.

    ``frame``: the campaign's LMC origin (the .ma holds lat/lon). ``path``:
    the planned path from the fix (not for ``straight``); ``field``: the
    forecast the list is built on; ``tactics``: the vehicle's measured data;
    ``surface_every_s``: None for no periodic surfacing. ``dr``: the list if
    it is already built (the same plan, forecast and tactics give the same list).
    ``band_m``: the commanded (climb-to, dive-to) yo band, m (the paper's [5, 100]).
    """
    zc, zd = band_m
    name = f"leg{leg:02d}"
    header = f"simstack campaign: strategy {strategy.name!r}, leg {leg}"
    if strategy.guidance == "straight":
        wp = np.asarray([goal_xy], dtype=float)
        mi, ma = dr_list_mission(wp, frame, name=name, climb_to_m=zc,
                                 dive_to_m=zd, header=header + ": goto the goal")
        mi = adapt_mission(mi, surface_every_s=surface_every_s, end_action=2,
                           current_correction=strategy.current_correction)
        return LegMission(write_mission(out, name, mi, ma, overwrite=True), "straight", None, wp)
    if dr is None:
        dr = create_dr_list(field, path, tactics, strategy.method, origin=frame)
    end_action = 0
    if strategy.guidance == "dr-list":
        mi, ma = dr_list_mission(dr.xy_dr[1:], frame, name=name, climb_to_m=zc,
                                 dive_to_m=zd, header=header + f": {strategy.method} DR list")
    else:
        hl = dr.heading_list()
        mi, ma = heading_list_mission(hl.t_s, hl.headings_deg, hl.end_t_s, name=name,
                                      climb_to_m=zc, dive_to_m=zd,
                                      header=header + f": {strategy.method} heading list")
    mi = adapt_mission(mi, surface_every_s=surface_every_s, end_action=end_action,
                       current_correction=strategy.current_correction)
    return LegMission(write_mission(out, name, mi, ma, overwrite=True), strategy.guidance, dr, dr.xy_dr[1:].copy())


def leg_needs_plan(strategy: Strategy) -> bool:
    return strategy.guidance != "straight"


def surfacing_for(strategy: Strategy, every_s: float) -> float | None:
    """The leg's periodic surfacing: every ``every_s`` unless the strategy is the paper's open loop."""
    if strategy.guidance != "straight" and not strategy.replan:
        return None
    return float(every_s) if math.isfinite(every_s) else None
