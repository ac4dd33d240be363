"""What a behaviour may ask of the flight software: the controls it wants, the events it reports.

Why a module of its own: this is the interface every behaviour in
:mod:`simstack.control.behaviors` calls (``fs.want_heading(self, ...)``,
``fs.surface_reached(self)``, ...); :class:`simstack.control.flight.FlightSoftware`
inherits it, so the cycle and this contract can be read apart. The mission status
constants live here because ending and aborting set them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from simstack.control.kernel.state_table import Viewed
from simstack.control.kernel.behavior_api_k import (count_inflection, hold_at_surface, set_waypoint, want_bpump,
                                                    want_fin, want_heading, want_pitch)

if TYPE_CHECKING:
    from simstack.control.behaviors import Behavior
    from simstack.control.dead_reckoning import DeadReckoning

__all__ = ["BehaviorInterface", "RUNNING", "COMPLETED", "ABORTED"]

RUNNING = 0
COMPLETED = 1
ABORTED = 2


class BehaviorInterface(Viewed):
    """The calls behaviours make on the flight software; the state they touch is set up by
    :class:`simstack.control.flight.FlightSoftware`. First request for a control wins it."""

    F: np.ndarray
    cycle_list: list[Behavior]
    hdg_owner: Behavior | None
    pitch_owner: Behavior | None
    bpump_owner: Behavior | None
    dr: DeadReckoning
    events: list[tuple[float, str, dict[str, Any]]]
    t: float
    status: int

    # the requests: the compiled behaviours' own functions (behavior_api_k) over F, with the behaviour's
    # owner code (its position in the cycle list)
    def want_heading(self, b: Behavior, heading_rad: float) -> None:
        want_heading(self.F, b.owner_code, heading_rad)

    def want_fin(self, b: Behavior, fin_rad: float) -> None:
        want_fin(self.F, b.owner_code, fin_rad)

    def want_pitch(self, b: Behavior, mode: int, value: float) -> None:
        want_pitch(self.F, b.owner_code, mode, value)

    def want_bpump(self, b: Behavior, cc: float) -> None:
        want_bpump(self.F, b.owner_code, cc)

    def hold_at_surface(self, b: Behavior) -> None:
        """Buoyant, battery forward, fin centred, GPS and air pump on."""
        hold_at_surface(self.F, b.owner_code)

    def event(self, kind: str, detail: dict[str, Any]) -> None:
        self.events.append((self.t, kind, detail))

    def inflection(self, b: Behavior, depth: float, to: str) -> None:
        count_inflection(self.F)
        self.event("inflection", {"behavior": b.name, "depth_m": depth, "to": to})

    def set_waypoint(self, i: int, x: float, y: float, lat_ddmm: float, lon_ddmm: float) -> None:
        set_waypoint(self.F, float(i), x, y, lat_ddmm, lon_ddmm)

    def clear_waypoint(self) -> None:
        self.x_wpt_index = -1
        self.c_wpt_x = self.c_wpt_y = self.c_wpt_lat = self.c_wpt_lon = float("nan")
        self.m_dist_to_wpt = -1.0

    def surface_reached(self, b: Behavior) -> None:
        self.surfacings += 1
        dr = self.dr
        dr.surfaced(self.t)
        self.event("surfacing", {"behavior": b.name, "index": b.index, "m_depth": self.m_depth,
                                 "dr_x_lmc": dr.x, "dr_y_lmc": dr.y, "number": self.surfacings})

    def surface_done(self, b: Behavior) -> None:
        self.t_last_comms = self.t
        self.dr.ready_to_dive()

    def end_mission(self, b: Behavior | None, reason: str) -> None:
        if self.status == RUNNING:
            self.status = COMPLETED
            self.end_reason = reason

    def abort(self, b: Behavior | None, reason: str, detail: Mapping[str, Any] | None = None) -> None:
        """Abort: drop the behaviours, climb to the surface, end after a fix."""
        if self.abort_reason is None and self.status == RUNNING:
            self.abort_reason = reason
            self._abort_phase = 1
            self.event("abort", {"reason": reason, **(detail or {})})
