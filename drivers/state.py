"""Where the glider starts, and the true state the driver integrates.

``xs_`` names are simulation-only truth: the flight software never sees
them. Units: m, s, rad, m/s; depth + down; headings compass (0 north,
clockwise, [0, 2 pi)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class StartState:
    """Initial truth.

    ``time_s``: m_present_time at start (s since 1970). ``x_m`` / ``y_m``:
    true LMC position (m east / north of the environment frame's origin).
    ``depth_m``, ``heading_rad`` (compass). ``pumped_cc`` (None: the pump's
    maximum less its stop distance, i.e. floating buoyant at the surface), ``battpos_in`` (None:
    midway between the limits), ``fin_rad``.
    """

    time_s: float = 1.5652224e9  # 2019-08-08 00:00 UTC: a plausible epoch, comet's year
    x_m: float = 0.0
    y_m: float = 0.0
    depth_m: float = 0.0
    heading_rad: float = 0.0
    pumped_cc: float | None = None
    battpos_in: float | None = None
    fin_rad: float = 0.0
    amphr_total0: float = 0.0

    def __post_init__(self) -> None:
        for k in ("time_s", "x_m", "y_m", "depth_m", "heading_rad", "fin_rad", "amphr_total0"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"StartState.{k} must be a finite number, got {v!r}")
        if self.depth_m < 0:
            raise ValueError(f"StartState.depth_m must be >= 0 (m, + down), got {self.depth_m}")
