"""A planned path: waypoints with times, and its small CSV file format.

The planner writes it, the guidance (``simstack dr-list``) reads it. File
format (UTF-8 CSV, ``#`` comment lines allowed anywhere before the header)::

    # simstack path v1
    x_m,y_m,t_s[,climb_to_m,dive_to_m]
    0.0,0.0,205459.2
    5000.0,-5000.0,221873.1,2.52,102.48
    ...

``t_s`` is the planned arrival time at each waypoint (the first row is the
start time). The optional depth columns hold the dive band of the element that
*ends* at the row (ignored on the first row).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path as FsPath

import numpy as np

from simstack.textio import read_commented_csv

HEADER_MIN = ["x_m", "y_m", "t_s"]
HEADER_DEPTH = HEADER_MIN + ["climb_to_m", "dive_to_m"]


class PathFileError(ValueError):
    """A path file that cannot be read: names the file and line."""


@dataclass
class PlannedPath:
    """Waypoints ``xy_m`` (N, 2) in metres and arrival times ``t_s`` (N,) in s."""

    xy_m: np.ndarray
    t_s: np.ndarray
    climb_to_m: np.ndarray | None = None
    dive_to_m: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.xy_m = np.asarray(self.xy_m, dtype=float).reshape(-1, 2)
        self.t_s = np.asarray(self.t_s, dtype=float).reshape(-1)
        if len(self.xy_m) != len(self.t_s):
            raise ValueError(f"{len(self.xy_m)} waypoints but {len(self.t_s)} times")
        if len(self.xy_m) < 2:
            raise ValueError(f"a path needs at least 2 waypoints, got {len(self.xy_m)}")
        if not (np.all(np.isfinite(self.xy_m)) and np.all(np.isfinite(self.t_s))):
            raise ValueError("path contains NaN or infinite coordinates or times")
        legs = np.hypot(*np.diff(self.xy_m, axis=0).T)
        if np.any(legs == 0):
            i = int(np.argmax(legs == 0))
            raise ValueError(f"waypoints {i} and {i + 1} are the same point: a leg of zero length")
        if np.any(np.diff(self.t_s) <= 0):
            raise ValueError("waypoint times must increase strictly")
        for name in ("climb_to_m", "dive_to_m"):
            a = getattr(self, name)
            if a is not None:
                setattr(self, name, np.asarray(a, dtype=float).reshape(-1))

    @property
    def n_legs(self) -> int:
        return len(self.xy_m) - 1

    @property
    def length_m(self) -> float:
        return float(np.sum(np.hypot(*np.diff(self.xy_m, axis=0).T)))

    @property
    def travel_time_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    def to_csv(self) -> str:
        out = io.StringIO()
        out.write("# simstack path v1\n")
        for k, v in self.meta.items():
            out.write(f"# {k}: {v}\n")
        has_depth = self.climb_to_m is not None and self.dive_to_m is not None
        w = csv.writer(out, lineterminator="\n")
        w.writerow(HEADER_DEPTH if has_depth else HEADER_MIN)
        for i, ((x, y), t) in enumerate(zip(self.xy_m, self.t_s)):
            row = [repr(float(x)), repr(float(y)), repr(float(t))]
            if has_depth:
                row += ["", ""] if i == 0 else [repr(float(self.climb_to_m[i])), repr(float(self.dive_to_m[i]))]
            w.writerow(row)
        return out.getvalue()

    def write(self, path: str | FsPath) -> None:
        FsPath(path).write_text(self.to_csv(), encoding="utf-8")

    @classmethod
    def read(cls, path: str | FsPath) -> "PlannedPath":
        """Read a path file; errors name the file, the line and what was expected."""
        path = FsPath(path)
        table = read_commented_csv(path, "path file", [HEADER_MIN, HEADER_DEPTH], {"climb_to_m", "dive_to_m"},
                                   PathFileError)
        header, rows = table.header, [r for _, r in table.rows]
        meta = {k: v for k, (v, _) in table.meta.items()}
        if len(rows) < 2:
            raise PathFileError(f"{path}: a path needs at least 2 waypoints, found {len(rows)}")
        a = np.array(rows)
        try:
            if header == HEADER_DEPTH:
                return cls(a[:, :2], a[:, 2], a[:, 3], a[:, 4], meta=meta)
            return cls(a[:, :2], a[:, 2], meta=meta)
        except ValueError as e:
            raise PathFileError(f"{path}: {e}") from None
