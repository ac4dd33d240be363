"""set_heading and heading_list: steer without waypoints.

``set_heading`` holds ``heading_value`` by the firmware's ``use_heading`` modes
(the masterdata's numbering, as comet's spiral.mi and MIT-LL's backse01.mi
write it): 1 C_HEADING (rad, compass), 2 C_ROLL (rad, flown as the fin that
rolls the glider), 3 C_BATTROLL (rad; the vehicle model has no roll battery:
flown as that fin angle), 4 C_FIN (rad, > 0 turns to starboard) -- until its ``stop_when`` (see :meth:`Behavior.stop_condition`: 5 and 15
never, 6/9 ``when_secs`` after it started, 0 when complete = never for a
hold); ``end_action`` 2 waits for the start condition again.

``heading_list`` (a simstack extension for the paper's sequential-control
mode, section II) works off a ``headings`` block of (t_s, heading_deg) rows:
from the first cycle at or after t_s it asks for that heading (before the
first row's time, for the first one: an active list never leaves the heading
idle, which would start a ``start_when`` 3 surfacing). ``time_base``
0 counts t_s from the mission start, 1 from the behaviour's activation. It
completes (heading idle) at ``end_secs`` (same base) if >= 0, else holds the
last heading. No dead reckoning is used: the list is open-loop by design.
"""

from __future__ import annotations

import math

from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind
from simstack.control.kernel.behavior_kinds_k import END, EVENT, heading_list_step, set_heading_step

__all__ = ["SetHeading", "HeadingList"]


class SetHeading(Behavior):
    name = "set_heading"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        self.use = int(self.args.get("use_heading", 1))
        self.value = float(self.args.get("heading_value", 0.0))
        if self.use == 1:
            self.value %= 2.0 * math.pi
        self.stop_when = int(self.args.get("stop_when", 5))
        self.end_action = int(self.args.get("end_action", 0))

    def step(self, fs) -> None:
        """The heading or fin (:func:`~simstack.control.kernel.behavior_kinds_k.set_heading_step`) until its stop_when."""
        if set_heading_step(fs.F, self._BS, self._BS.shape[0], self._j):
            self.complete(fs, cycle=self.end_action == 2)


class HeadingList(Behavior):
    name = "heading_list"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        rows = self.blocks.get("headings") or []
        if not rows:
            self.config_error("num_headings", "needs a <start:headings> block with at least one row")
        self.times = [float(r[0]) for r in rows]
        self.headings = [math.radians(float(r[1])) % (2.0 * math.pi) for r in rows]
        self.time_base = int(self.args.get("time_base", 0))
        self.end_secs = float(self.args.get("end_secs", -1.0))
        self.k = -1
        self.F[B.N_ROWS] = float(len(self.times))
        self.own_row(self._BS, 0)  # its rows (t_s, heading_rad) into a BD of its own

    def data_rows(self) -> list[tuple[float, ...]]:
        return list(zip(self.__dict__.get("times", []), self.__dict__.get("headings", [])))

    def on_activate(self, fs) -> None:
        self.k = -1

    def step(self, fs) -> None:
        """The row in force (:func:`~simstack.control.kernel.behavior_kinds_k.heading_list_step`); a new row reported."""
        r = heading_list_step(fs.F, self._BS, self._BD, self._j)
        if r & END:
            self.complete(fs)
        elif r & EVENT:
            k = self.k
            fs.event("behavior", {"name": self.name, "index": self.index, "state": "heading",
                                  "row": k, "t_s": self.times[k], "heading_deg": math.degrees(self.headings[k])})


bind(SetHeading, B.SH_T, "set_heading")
bind(HeadingList, B.HL_T, "heading_list")
