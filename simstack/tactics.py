"""Tactical data: the few vehicle numbers that planning and guidance rely on.

The paper (section VI.C) uses *two* speeds through water: the speed that the
glider's dead reckoning believes (``v_dr_mps``, 0.342 m/s) builds the DR
waypoint list, so the glider switches legs when the plan expects it to; the
speed the vehicle really makes (``v_sim_mps``, 0.382 m/s) is used for travel
times and heading detection. ``climb_to_m`` / ``dive_to_m`` are the depths the
glider really turns at (commanded [5, 100] m overshoot to [2.52, 102.48] m).
"""

from __future__ import annotations

import math

from simstack.limits import VEHICLE_SPEED_MPS
from dataclasses import dataclass


@dataclass(frozen=True)
class Tactics:
    """Vehicle speeds (m/s) and the saw-tooth depth band (m, positive down)."""

    v_sim_mps: float
    v_dr_mps: float
    climb_to_m: float = 0.0
    dive_to_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("v_sim_mps", "v_dr_mps"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive finite speed, got {v!r}")
            if not VEHICLE_SPEED_MPS.ok(v):
                raise ValueError(f"{name}: expected {VEHICLE_SPEED_MPS.describe()} ({VEHICLE_SPEED_MPS.why}), got {v!r}")
        for name in ("climb_to_m", "dive_to_m"):
            z = getattr(self, name)
            if not (isinstance(z, (int, float)) and math.isfinite(z) and z >= 0):
                raise ValueError(f"{name} must be a finite depth >= 0 m, got {z!r}")
        if self.climb_to_m > self.dive_to_m:
            raise ValueError(
                f"climb_to_m ({self.climb_to_m}) is deeper than dive_to_m ({self.dive_to_m})"
            )


#: Table XI of the paper (dimensional 3-D jet, Glider Simulator tactical data).
PAPER_TABLE11 = Tactics(v_sim_mps=0.382, v_dr_mps=0.342, climb_to_m=2.52, dive_to_m=102.48)

#: Section VI.A: the dimensionless jet, vehicle speed 0.5, no depth dependence.
PAPER_DIMENSIONLESS = Tactics(v_sim_mps=0.5, v_dr_mps=0.5, climb_to_m=0.0, dive_to_m=0.0)
