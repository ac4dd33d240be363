"""What a simulation run tells the outside world, cycle by cycle.

The Glider Simulator's runner calls a list of observers; telemetry (Zenoh),
logging (MCAP, Dinkum dbd/dba) and progress bars are observers. Keeping this
a tiny protocol is what lets the flight code stay ignorant of who watches.

``state`` maps the glider's own sensor names (``m_depth``, ``c_heading``,
``x_dr_state``, ``m_x_lmc`` ...) plus the simulation-only truth (``xs_...``)
to values in the glider's units; see ``simstack.cycle_schema`` for the
per-cycle fields (names, units, who may see them). Observers must not mutate it and must not block:
a slow consumer drops data rather than stall the flight.
"""

from __future__ import annotations

from typing import Any, Mapping, Protocol, runtime_checkable


@runtime_checkable
class RunObserver(Protocol):
    def on_start(self, meta: Mapping[str, Any]) -> None:
        """Once before the first cycle: mission name, files, configuration, start time."""

    def on_cycle(self, t_s: float, state: Mapping[str, Any]) -> None:
        """After every flight-software cycle, ``t_s`` seconds since mission start."""

    def on_event(self, t_s: float, kind: str, detail: Mapping[str, Any]) -> None:
        """Behaviour change, waypoint reached, surfacing, GPS fix, abort, ..."""

    def on_end(self, summary: Mapping[str, Any]) -> None:
        """Once after the last cycle, also after an abort or cancel."""


class NullObserver:
    """An observer that ignores everything (base class for partial observers)."""

    def on_start(self, meta: Mapping[str, Any]) -> None:
        pass

    def on_cycle(self, t_s: float, state: Mapping[str, Any]) -> None:
        pass

    def on_event(self, t_s: float, kind: str, detail: Mapping[str, Any]) -> None:
        pass

    def on_end(self, summary: Mapping[str, Any]) -> None:
        pass
