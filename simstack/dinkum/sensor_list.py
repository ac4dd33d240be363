"""The sensor list of a Dinkum binary file, its ``.cac`` cache text and its CRC.

Every Dinkum binary file (``.dbd``, ``.sbd`` ...) describes the *full* list
of the glider's sensors, each flagged ``T`` (written in this file, with its
index among the written ones) or ``F`` (not written, index -1), one line each::

    s: T    0    0 8 m_present_time timestamp
    s: F    1   -1 4 m_speed m/s

The list either follows the ASCII header or is *factored out* into a cache
file ``<crc>.cac`` that readers (``dbdreader``, Teledyne's ``dbd2asc``) look up
by the header's ``sensor_list_crc``. That CRC is a CRC-32 (the zlib/IEEE
polynomial, reflected, initial value 0xFFFFFFFF) of the cache text *without*
the final inversion, i.e. ``zlib.crc32(text) ^ 0xFFFFFFFF``: checked against
the four cache files comet wrote (``data/comet/cac``), whose names it reproduces.
"""

from __future__ import annotations

import re
import zlib
from dataclasses import dataclass
from typing import Iterable, Sequence

from simstack.textio import split_lines

__all__ = ["DinkumSensor", "SensorList", "sensor_list_crc", "parse_cac", "VALID_NBYTES"]

#: byte sizes a Dinkum binary file can hold: int8, int16, float32, float64
VALID_NBYTES = (1, 2, 4, 8)
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_UNIT_RE = re.compile(r"^\S+$")


@dataclass(frozen=True)
class DinkumSensor:
    """One sensor as a Dinkum file describes it: name, unit (one word) and byte size."""

    name: str
    unit: str
    nbytes: int

    def __post_init__(self) -> None:
        if not _NAME_RE.match(self.name):
            raise ValueError(f"sensor name {self.name!r} is not a glider sensor name (letters, digits, _)")
        if not _UNIT_RE.match(self.unit):
            raise ValueError(f"sensor {self.name}: unit {self.unit!r} must be one word without spaces")
        if self.nbytes not in VALID_NBYTES:
            raise ValueError(f"sensor {self.name}: nbytes {self.nbytes} not one of {VALID_NBYTES}")


def sensor_list_crc(cac_text: str | bytes) -> str:
    """The header's ``sensor_list_crc`` (8 lower-case hex digits) of a sensor-list text."""
    data = cac_text.encode("ascii") if isinstance(cac_text, str) else cac_text
    return f"{zlib.crc32(data) ^ 0xFFFFFFFF:08x}"


class SensorList:
    """The full sensor list and the subset written in one file (in full-list order).

    ``in_file=None`` means every sensor (a ``.dbd``); otherwise the names of
    the sensors this file carries (an ``.sbd``-style subset). Unknown names
    in ``in_file`` are an error, not skipped.
    """

    def __init__(self, sensors: Sequence[DinkumSensor], in_file: Iterable[str] | None = None) -> None:
        self.sensors: tuple[DinkumSensor, ...] = tuple(sensors)
        names = [s.name for s in self.sensors]
        seen: set[str] = set()
        dups = [n for n in names if n in seen or seen.add(n)]
        if dups:
            raise ValueError(f"duplicate sensor names in the sensor list: {', '.join(sorted(set(dups)))}")
        if not self.sensors:
            raise ValueError("the sensor list is empty")
        if in_file is None:
            chosen = set(names)
        else:
            chosen = set(in_file)
            unknown = sorted(chosen - set(names))
            if unknown:
                raise ValueError(f"unknown sensor(s) asked for the file: {', '.join(unknown)}")
        self.in_file: tuple[DinkumSensor, ...] = tuple(s for s in self.sensors if s.name in chosen)
        if "m_present_time" not in chosen and "sci_m_present_time" not in chosen:
            raise ValueError("a Dinkum file needs m_present_time (its time base) among its sensors")
        self.all_sensors = len(self.in_file) == len(self.sensors)

    @property
    def total_num_sensors(self) -> int:
        return len(self.sensors)

    @property
    def sensors_per_cycle(self) -> int:
        return len(self.in_file)

    @property
    def state_bytes_per_cycle(self) -> int:
        return (len(self.in_file) + 3) // 4

    def cac_text(self) -> str:
        """The sensor lines, as in the file header and in the ``.cac`` cache file."""
        lines = []
        j = 0
        chosen = {s.name for s in self.in_file}
        for i, s in enumerate(self.sensors):
            if s.name in chosen:
                flag, idx = "T", j
                j += 1
            else:
                flag, idx = "F", -1
            lines.append(f"s: {flag}{i:5d}{idx:5d}{s.nbytes:2d} {s.name} {s.unit}\n")
        return "".join(lines)

    @property
    def crc(self) -> str:
        return sensor_list_crc(self.cac_text())


def parse_cac(text: str, *, source: str = "<cac>") -> SensorList:
    """A sensor list back from ``.cac`` text (the lines a Dinkum header carries).

    Errors name ``source:line``.
    """
    sensors = []
    in_file = []
    for lineno, line in enumerate(split_lines(text), 1):
        if not line.strip():
            continue
        w = line.split()
        if len(w) != 7 or w[0] != "s:" or w[1] not in ("T", "F"):
            raise ValueError(f"{source}:{lineno}: not a sensor line 's: T|F index used_index nbytes name unit'")
        try:
            nbytes = int(w[4])
        except ValueError:
            raise ValueError(f"{source}:{lineno}: byte size {w[4]!r} is not a number") from None
        sensors.append(DinkumSensor(w[5], w[6], nbytes))
        if w[1] == "T":
            in_file.append(w[5])
    return SensorList(sensors, in_file)
