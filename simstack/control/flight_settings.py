"""The flight software's settings: a mission's ``sensor:`` lines and its behaviours, checked.

Why a module of its own: :class:`simstack.control.flight.FlightSoftware` flies; turning
a parsed mission and the caller's (name, value, where) overrides into the numbers and
behaviour instances it flies with -- and refusing, with file and line, what no glider
would accept -- is a separate job done once before the first cycle.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

from simstack.control.behaviors import BEHAVIOR_CLASSES, Behavior, BehaviorConfigError
from simstack.control.sensor_ranges import setting_refusal
from simstack.control.sensors import SENSORS
from simstack.control.vocabulary import INERT_SETTINGS, SETTABLE_PREFIXES, sensor_vocabulary

__all__ = ["MissionConfigError", "settings_from_overrides", "behaviors_from_mission", "mission_settings"]


class MissionConfigError(ValueError):
    """A mission the flight software cannot fly (message names file:line where known)."""


def settings_from_overrides(overrides: Iterable[tuple[str, float, str]]
                            ) -> tuple[dict[str, float], dict[str, float], dict[str, float]]:
    """(modelled, kept, given): u_/f_/c_ defaults from the sensor table with the overrides (name, value,
    where) applied; the settings of sensors a real glider knows but simstack does not model (kept as
    set); and every setting given, last one winning (for the logs).

    Names match case-insensitively, as on the glider. A name no glider knows, or one the glider measures
    itself (``m_``, ``sci_``), is an error naming where it was set.
    """
    out = {n: float(s.default) for n, s in SENSORS.items()
           if n[:2] in ("u_", "f_", "c_") and isinstance(s.default, float)}
    kept: dict[str, float] = {}
    given: dict[str, float] = {}
    for name, value, where in overrides:
        low = name.lower()
        s = SENSORS.get(low)
        if s is None:
            voc = sensor_vocabulary()
            if low not in voc:
                close = voc.suggest(low)
                hint = f" (did you mean {close!r}?)" if close else ""
                raise MissionConfigError(f"{where}: sensor {name!r} is not a sensor any glider knows{hint}")
        if low[:2] not in SETTABLE_PREFIXES:
            raise MissionConfigError(f"{where}: sensor {name} is measured or computed by the glider; "
                                     f"a mission may set {', '.join(SETTABLE_PREFIXES)} sensors only")
        v = float(value)
        if not math.isfinite(v):
            raise MissionConfigError(f"{where}: sensor {name} must be a finite number, got {value!r}")
        refused = setting_refusal(low, v, where)  # its physical range, or its unit's plausibility bound
        if refused:
            raise MissionConfigError(refused)
        given[low] = v
        if low in out:
            out[low] = v
            if low in INERT_SETTINGS:
                kept[low] = v
        else:
            kept[low] = v
    if not out["u_cycle_time"] > 0:
        raise MissionConfigError(f"u_cycle_time must be > 0 s, got {out['u_cycle_time']}")
    return out, kept, given


def behaviors_from_mission(mission: Any) -> list[Behavior]:
    """The behaviour instances of a parsed mission, in priority order.

    A behaviour simstack has no class for, or an argument it cannot fly, raises
    :class:`MissionConfigError` naming file and line.
    """
    behs: list[Behavior] = []
    for spec in mission.behaviors:
        klass = BEHAVIOR_CLASSES.get(spec.name)
        where = f"{spec.file}:{spec.line}"
        if klass is None:
            raise MissionConfigError(f"{where}: behavior {spec.name!r} is known to the mission parser but "
                                     f"not flown by simstack (flown: {', '.join(BEHAVIOR_CLASSES)})")
        args = {k: float(v.value) for k, v in spec.args.items()}
        arg_where = {k: v.where for k, v in spec.args.items() if getattr(v, "given", False)}
        try:
            behs.append(klass(args, spec.blocks, index=spec.index, where=where, arg_where=arg_where))
        except BehaviorConfigError as e:
            raise MissionConfigError(str(e)) from None
    return behs


def mission_settings(mission: Any) -> list[tuple[str, float, str]]:
    """The mission's ``sensor:`` lines as (name, value, "file:line") overrides."""
    return [(s.name, s.value, f"{s.file}:{s.line}") for s in mission.sensors.values()]
