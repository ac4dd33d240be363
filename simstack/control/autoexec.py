"""autoexec.mi: the glider's own configuration, read before any mission.

A glider's ``config/autoexec.mi`` names it (``name calanus``), lists its
installed devices (``installed gps``) and sets its ``u_`` / ``f_`` sensors
(``sensor: f_max_working_depth(m) 1000``). GliderDOS applies it at boot, so
a mission's own ``sensor:`` lines come after it and win. Sensor names and
units are checked against the glider's vocabulary, as in a mission.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from simstack.control.mission_file import MissionFileError, SensorSetting, _assignment, _err, _resolve_sensor, _strip
from simstack.control.vocabulary import sensor_vocabulary
from simstack.control.behavior_args import units_compatible
from simstack.textio import TextFileError, read_text, split_lines

__all__ = ["Autoexec", "read_autoexec", "apply_autoexec", "looks_like_autoexec", "autoexec_as_mission"]


@dataclass(frozen=True)
class Autoexec:
    """A parsed autoexec.mi: the glider's name, installed devices, sensor settings."""

    path: str
    name: str | None
    installed: tuple[str, ...]
    sensors: dict[str, SensorSetting] = field(default_factory=dict)


def read_autoexec(path: str | Path) -> Autoexec:
    """Parse ``path``; a line that is not ``name``, ``installed`` or ``sensor:`` is an error at FILE:LINE."""
    label = str(path)
    try:
        text = read_text(path)
    except TextFileError:
        try:
            text = Path(path).read_bytes().decode("latin-1")
        except OSError as e:
            raise MissionFileError(f"{label}: cannot read the autoexec file: {e.strerror or e}") from None
    voc = sensor_vocabulary()
    name: str | None = None
    installed: list[str] = []
    sensors: dict[str, SensorSetting] = {}
    for lineno, raw in enumerate(split_lines(text), start=1):
        s = _strip(raw)
        if not s:
            continue
        head, _, rest = s.partition(":") if s.lower().startswith("sensor:") else (s.split(None, 1) + [""])[:2] + [""]
        if s.lower().startswith("sensor:"):
            sname, unit, value = _assignment(label, lineno, rest.strip(), "sensor")
            sname = _resolve_sensor(voc, sname, label, lineno)
            want = voc[sname].unit
            if not units_compatible(unit, want):
                raise _err(label, lineno, f"sensor {sname}: expected unit ({want}), found ({unit})")
            sensors[sname] = SensorSetting(sname, unit, value, label, lineno)
        elif head.lower() == "name":
            name = s.split(None, 1)[1].strip() if len(s.split(None, 1)) > 1 else None
        elif head.lower() == "installed":
            installed.append(s.split(None, 1)[1].strip() if len(s.split(None, 1)) > 1 else "")
        else:
            raise _err(label, lineno, f"expected 'name NAME', 'installed DEVICE' or 'sensor: name(unit) value' "
                                      f"in an autoexec.mi, found {s!r}")
    return Autoexec(label, name, tuple(installed), sensors)


def apply_autoexec(mission: Any, auto: Autoexec) -> Any:
    """The mission with the autoexec's sensor settings first (the mission's own lines win)."""
    return dataclasses.replace(mission, sensors={**auto.sensors, **mission.sensors},
                               source_files=(*mission.source_files, auto.path))


def looks_like_autoexec(text: str) -> bool:
    """True if ``text`` is a glider's autoexec.mi (its first line that says something is ``name`` or
    ``installed``), whatever the file is called (``ORIGNIAL_autoexec.mi`` in a deployment folder)."""
    for raw in split_lines(text):
        s = _strip(raw)
        if s:
            return s.split(None, 1)[0].lower() in ("name", "installed")
    return False


def autoexec_as_mission(auto: Autoexec) -> Any:
    """The autoexec flown as the glider runs it at boot: its settings applied, no behaviour -- a mission
    of sensor settings only, which completes at once (as ctdon.mi does)."""
    from simstack.control.mission_model import Mission

    return Mission(path=auto.path, name=Path(auto.path).stem, sensors=dict(auto.sensors), behaviors=[],
                   source_files=(auto.path,),
                   notes=(f"{auto.path}: an autoexec.mi (glider {auto.name or 'unnamed'}, {len(auto.sensors)} "
                          "settings): applied, no mission in it; give it to a mission with --autoexec FILE",))
