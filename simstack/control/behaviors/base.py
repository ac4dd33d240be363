"""The behaviour base class: a small state machine with a start condition.

Layered control as on a Slocum glider: behaviours are evaluated every cycle in
the mission's order (the first one has the highest priority); each active
behaviour *asks* for heading, pitch and buoyancy through the flight software's
``want_*`` methods, and the first (highest-priority) request for a control
wins that control for the cycle. Lower behaviours keep running (they still
track their own state) but are overridden, exactly why a pilot puts
``abend`` and the surfacing behaviours first.

Start conditions follow Teledyne's ``start_when`` (``BAW_*``; see
:data:`simstack.control.behavior_args.START_WHEN`). "Idle" conditions (stack,
pitch, heading, up/down idle) look at which behaviour owned each control in
the *previous* cycle, as the glider's layered control does; they are never
true in the first cycle, when no behaviour has had a chance to ask yet.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar, Mapping

import numpy as np

from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel import behavior_start_k as S
from simstack.control.kernel.state_table import attach, bind

if TYPE_CHECKING:  # pragma: no cover
    from simstack.control.behaviors.interface import FlightInterface as FlightSoftware

__all__ = ["Behavior", "BehaviorConfigError", "WAITING", "ACTIVE", "DONE"]

WAITING = 1
ACTIVE = 2
DONE = 3

_INF = float("inf")


class BehaviorConfigError(ValueError):
    """A behaviour argument simstack cannot fly (message names file:line)."""


class Behavior:
    """One behaviour of a mission, named as in the mission file.

    ``args`` maps every b_arg of the schema (defaults filled in) to its value;
    ``blocks`` the data blocks (``waypoints``, ``headings``); ``where`` is
    ``file:line`` of its ``behavior:`` line, for messages.

    Its numbers are views of its row of the behaviour state (``F``: a row of ``BS``, the columns of
    :mod:`simstack.control.kernel.behaviors_layout`): a row of its own until the flight software
    gives it one of its ``BS`` (:meth:`own_row`), which the compiled cycle then flies as it is.
    """

    name: ClassVar[str] = ""
    #: True for behaviours that never command anything per cycle (sample, sensors_in):
    #: the flight software leaves them out of the cycle loop.
    passive: ClassVar[bool] = False
    #: The start condition argument (``start_when``); None: starts at once.
    start_arg: ClassVar[str | None] = "start_when"
    #: start_when codes this behaviour cannot meet in simstack (error at load).
    unsupported_start: ClassVar[frozenset[int]] = frozenset({16})

    def __init__(self, args: Mapping[str, float], blocks: Mapping[str, list[tuple[float, ...]]] | None = None,
                 *, index: int = 0, where: str = "", arg_where: Mapping[str, str] | None = None) -> None:
        attach(self, np.zeros(B.NB))  # its own row until own_row (the subclass's lists are not made yet)
        self.args = dict(args)
        self.blocks = dict(blocks or {})
        self.index = index
        self.where = where
        self.arg_where = dict(arg_where or {})
        self.state = WAITING
        self.t_started = -_INF   # secs into mission of the last activation
        self.t_ended = 0.0       # of the last completion (mission start before the first)
        self.t_prior_start = 0.0  # for "every when_secs": the prior START (mission start at first)
        self.activations = 0
        self.start_when = int(self.args.get(self.start_arg, 0)) if self.start_arg else 0
        if self.start_when in self.unsupported_start:
            self.config_error(self.start_arg or "start_when",
                              f"start_when {self.start_when} is not supported by simstack")
        self.when_secs = float(self.args.get("when_secs", 0.0))
        self.when_wpt_dist = float(self.args.get("when_wpt_dist", 0.0))
        self._utc_matched = False
        for col, arg in ((B.UTC_MIN, "when_utc_min"), (B.UTC_HOUR, "when_utc_hour"), (B.UTC_DAY, "when_utc_day"),
                         (B.UTC_MONTH, "when_utc_month")):  # start_when 13's fields (-1 any), as ints
            self.F[col] = float(int(self.args.get(arg, -1)))
        self.own_row(np.zeros((1, B.NB)), 0)

    def own_row(self, BS: np.ndarray, j: int, BD: np.ndarray | None = None) -> None:
        """Make row ``j`` of ``BS`` this behaviour's state (the numbers it has so far copied in) and
        ``BD[j]`` its list (:meth:`data_rows`; ``BD`` None: an array of its own)."""
        if "F" in self.__dict__:
            BS[j] = self.F
        rows = self.data_rows()
        if BD is None:
            BD = np.zeros((BS.shape[0], max(1, len(rows)), B.BD_COLS))
        BD[j] = 0.0
        for i, r in enumerate(rows):
            BD[j, i, :len(r)] = r
        self._BS, self._j, self._BD = BS, j, BD
        attach(self, BS[j])

    def data_rows(self) -> list[tuple[float, ...]]:
        """The list the kernel reads from ``BD`` (rows of up to BD_COLS numbers): none but goto_list's
        waypoints and heading_list's rows."""
        return []

    def __setstate__(self, state: dict[str, Any]) -> None:
        """A copy (deepcopy, pickle) views its own copy of ``BS`` (a copied row would stand alone)."""
        self.__dict__.update(state)
        attach(self, self._BS[self._j])

    # ------------------------------------------------------------ helpers
    def arg(self, name: str) -> float:
        return self.args[name]

    def config_error(self, arg: str, msg: str) -> None:
        where = self.arg_where.get(arg) or self.where or self.name
        raise BehaviorConfigError(f"{where}: behavior {self.name}: {msg}")

    def label(self) -> str:
        return f"{self.name}#{self.index}"

    # ------------------------------------------------------------ life cycle
    def ready(self, fs: "FlightSoftware") -> bool:
        """Is the start condition met this cycle? (:func:`~simstack.control.kernel.behavior_start_k.ready`
        over its row: asked once a cycle of a waiting behaviour; start_when 13 remembers its match.)"""
        return S.ready(fs.F, self._BS, self._BS.shape[0], self._j) == 1

    def stop_condition(self, fs: "FlightSoftware", code: int) -> bool:
        """A ``stop_when`` code met this cycle (same codes as start_when, timed from this activation:
        :func:`~simstack.control.kernel.behavior_start_k.stop_condition`).

        0 (complete), 5 (never) and 15 (external control) never stop a hold; 6 and 9 stop
        ``when_secs`` after the start; 7 within ``when_wpt_dist`` of the waypoint; 8 when a
        waypoint was hit; 1-4 when the named control was idle in the last cycle.
        """
        return S.stop_condition(fs.F, self._BS, self._BS.shape[0], self._j, code)

    def activate(self, fs: "FlightSoftware") -> None:
        self.state = ACTIVE
        self.t_prior_start = fs.t
        self.t_started = fs.t
        self.activations += 1
        fs.event("behavior", {"name": self.name, "index": self.index, "state": "active"})
        self.on_activate(fs)

    def complete(self, fs: "FlightSoftware", *, cycle: bool = False) -> None:
        """Done: back to waiting if ``cycle`` (behaviours that run again), else done for good."""
        self.state = WAITING if cycle else DONE
        self.t_ended = fs.t
        fs.event("behavior", {"name": self.name, "index": self.index,
                              "state": "waiting" if cycle else "complete"})

    # ------------------------------------------------------------ to override
    def on_activate(self, fs: "FlightSoftware") -> None:
        """Called once per activation."""

    def step(self, fs: "FlightSoftware") -> None:
        """Called every cycle while active: track state, make requests."""

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "index": self.index, "where": self.where}


bind(Behavior, B.COMMON, "behavior")

