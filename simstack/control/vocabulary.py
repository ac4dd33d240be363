"""The glider's whole sensor and behaviour-argument vocabulary, as real files show it.

Why: a pilot's mission sets whatever its glider knows -- ``c_science_on``,
``f_max_working_depth``, ``u_use_ctd_depth_for_flying`` -- and the simulator
models only a few dozen of those. A name a real glider knows must be accepted
(kept, logged, reported as not modelled), a name no glider knows must still
be an error with "did you mean". The tables come from public files
(``data/sensors_seen.csv``: 3615 sensors of 2651 real sensor lists;
``data/behavior_args_seen.csv``: every b_arg public missions give; see
``data/README.md``), merged with simstack's own table
(:data:`simstack.control.sensors.SENSORS`), which wins for the names it has.

Real firmware matches sensor names case-insensitively, so every look-up here
is by the lower-case name; the canonical spelling is the lower-case one.
"""

from __future__ import annotations

import csv
import difflib
import functools
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Iterator, Mapping

from simstack.control.sensors import SENSORS

__all__ = ["KnownSensor", "SensorVocabulary", "sensor_vocabulary", "behavior_args_seen",
           "SETTABLE_PREFIXES", "SIMULATOR_SETTINGS", "INERT_SETTINGS"]

_DATA = Path(__file__).resolve().parent / "data"

#: Prefixes a mission's ``sensor:`` line may set: user, commanded, factory, shoebox-simulator and computed.
SETTABLE_PREFIXES = ("u_", "c_", "f_", "s_", "x_")

#: The Teledyne shoebox simulator's own settings that the Glider Simulator honours (start position,
#: bathymetry, current); read by :func:`simstack.control.sim_settings.simulator_settings`.
SIMULATOR_SETTINGS = frozenset({"s_ini_lat", "s_ini_lon", "s_water_depth_avg", "s_water_depth_delta",
                                "s_water_depth_wavelength", "s_water_speed", "s_water_direction"})

#: Names simstack's own table lists so that missions may set them, but which change nothing in the
#: simulation (telemetry and science switches): reported as not modelled like any unknown-to-us sensor.
INERT_SETTINGS = frozenset({"u_dbd_sensor_list_xmit_control", "u_sci_dbd_sensor_list_xmit_control",
                            "c_ctd41cp_num_fields_to_send", "c_science_all_on_enabled", "c_science_all_on",
                            "c_profile_on", "c_att_time", "c_pressure_time", "c_alt_time", "u_battery_time",
                            "u_vacuum_time"})


@dataclass(frozen=True)
class KnownSensor:
    """A sensor some real glider knows: lower-case name, the units seen (``a|b``), dbd byte width."""

    name: str
    unit: str
    nbytes: int
    modelled: bool

    @property
    def units(self) -> tuple[str, ...]:
        return tuple(u for u in self.unit.split("|") if u)


class SensorVocabulary(Mapping[str, KnownSensor]):
    """Lower-case sensor name -> :class:`KnownSensor`; ``in`` and ``[]`` ignore case."""

    def __init__(self, table: Mapping[str, KnownSensor]) -> None:
        self._t = dict(table)

    def __getitem__(self, name: str) -> KnownSensor:
        return self._t[name.lower()]

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name.lower() in self._t

    def __iter__(self) -> Iterator[str]:
        return iter(self._t)

    def __len__(self) -> int:
        return len(self._t)

    def suggest(self, name: str) -> str | None:
        """The closest known name with the same prefix (for "did you mean"), or None."""
        low = name.lower()
        pool = [n for n in self._t if n[:2] == low[:2]] or list(self._t)
        close = difflib.get_close_matches(low, pool, n=1, cutoff=0.7)
        return close[0] if close else None


@functools.lru_cache(maxsize=1)
def sensor_vocabulary() -> SensorVocabulary:
    """simstack's sensor table merged with every sensor of ``data/sensors_seen.csv`` (read once)."""
    seen: dict[str, tuple[list[str], int]] = {}
    with open(_DATA / "sensors_seen.csv", newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            n = r["sensor"].strip().lower()
            widths = [int(b) for b in (r["bytes"] or "8").split("|") if b.strip().isdigit()]
            units, nb = seen.setdefault(n, ([], max(widths or [8])))
            for u in r["units"].split("|"):
                if u and u not in units:
                    units.append(u)
    out: dict[str, KnownSensor] = {}
    for n, (units, nb) in seen.items():
        out[n] = KnownSensor(n, "|".join(units), nb, False)
    for n, s in SENSORS.items():
        extra = [u for u in (out[n].units if n in out else ()) if u.lower() != s.unit.lower()]
        out[n] = KnownSensor(n, "|".join([s.unit, *extra]), s.nbytes or 8, n not in INERT_SETTINGS)
    for n in SIMULATOR_SETTINGS:
        if n in out:
            out[n] = KnownSensor(n, out[n].unit, out[n].nbytes, True)
    return SensorVocabulary(out)


@functools.lru_cache(maxsize=1)
def behavior_args_seen() -> Mapping[str, Mapping[str, str]]:
    """behaviour -> {b_arg -> unit as public files write it}, from ``data/behavior_args_seen.csv``."""
    out: dict[str, dict[str, str]] = {}
    with open(_DATA / "behavior_args_seen.csv", newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            out.setdefault(r["behavior"].strip().lower(), {})[r["b_arg"].strip().lower()] = r["units"].strip()
    return MappingProxyType({k: MappingProxyType(v) for k, v in out.items()})
