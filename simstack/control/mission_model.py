"""The data model of a parsed Slocum mission: what :mod:`simstack.control.mission_file` returns.

Why a module of its own: the .mi parser, the .ma parser (:mod:`simstack.control.mission_ma`)
and the autoexec reader all build these; keeping them apart from the parsers lets each
parser import them without importing the others. All are re-exported by
:mod:`simstack.control.mission_file`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from simstack.geo import ddmm_to_deg

__all__ = ["ArgValue", "BehaviorSpec", "Mission", "MissionFileError", "SensorSetting"]


class MissionFileError(ValueError):
    """A mission that cannot be used. The message is ``FILE:LINE: expected ..., found ...``."""


@dataclass(frozen=True)
class SensorSetting:
    """``sensor: name(unit) value`` -- a sensor the mission sets at its start."""

    name: str
    unit: str
    value: float
    file: str
    line: int


@dataclass(frozen=True)
class ArgValue:
    """One behaviour argument: its value and where it came from.

    ``given`` is False for a schema default (then ``file`` is None, ``line`` 0).
    ``unit`` is the unit as written (or the schema's for a default).
    """

    value: float
    unit: str
    file: str | None
    line: int
    given: bool = True

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}" if self.given else "default"


@dataclass(frozen=True)
class BehaviorSpec:
    """One ``behavior:`` section, with every schema argument filled in.

    ``index`` is its position in the mission (0 = first = highest priority).
    ``blocks`` maps a block name (``waypoints``, ``headings``) to its rows.
    ``source_files`` are the files it was read from (.mi, then its .ma);
    ``first_row_lines`` maps a block to the line of its first row (in the last source file).
    """

    name: str
    index: int
    args: dict[str, ArgValue]
    blocks: dict[str, list[tuple[float, ...]]]
    file: str
    line: int
    source_files: tuple[str, ...]
    first_row_lines: dict[str, int] = field(default_factory=dict)

    def __getitem__(self, arg: str) -> float:
        """The argument's value: ``beh["d_target_depth"]``."""
        return self.args[arg].value

    def waypoints_lonlat_deg(self) -> np.ndarray:
        """The ``waypoints`` block as (N, 2) decimal degrees (lon, lat)."""
        rows = self.blocks.get("waypoints", [])
        if not rows:
            return np.zeros((0, 2))
        return np.asarray(ddmm_to_deg(np.asarray(rows, dtype=float)), dtype=float).reshape(-1, 2)


@dataclass(frozen=True)
class Mission:
    """A parsed mission: sensor settings and behaviours in priority order.

    ``notes`` lists what a pilot may want to know but is not an error
    (an .mi argument overridden by the .ma, a sensor set twice).
    """

    path: str
    name: str
    sensors: dict[str, SensorSetting]
    behaviors: list[BehaviorSpec]
    source_files: tuple[str, ...]
    notes: tuple[str, ...] = field(default=())

    def find(self, name: str) -> list[BehaviorSpec]:
        """All behaviours called ``name``, in priority order."""
        return [b for b in self.behaviors if b.name == name]
