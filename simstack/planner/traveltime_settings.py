"""The settings of TRAVELTIME: the step-size control (``Accuracy``), dives per planner edge, and
how the depth runs within a dive. Why these defaults: the ``simstack.planner.traveltime`` docstring.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from simstack.limits import check_step_control
from simstack.ocean.base import CurrentField, SumField, UniformCurrent
from simstack.ocean.jet import DimensionalJet, MeanderingJet, WindSurfaceLayer


@dataclass(frozen=True)
class Accuracy:
    """The step-size control of TRAVELTIME (defaults and why: the module docstring).

    ``h0``, ``h_min``, ``h_max``: first, smallest and largest step as fractions of a segment;
    ``eps``: the speed error accepted per step (m/s, dimensionless for dimensionless fields);
    ``tau``: the safety factor of the step update. Checked once, here.
    """

    h0: float = 0.25
    h_min: float = 0.01
    h_max: float = 0.25
    eps: float = 0.01
    tau: float = 0.9

    def __post_init__(self) -> None:
        check_step_control("TRAVELTIME accuracy", "segment", ValueError, self.h0, self.h_min, self.h_max,
                           self.eps, self.tau)


#: The defaults as keywords (scenario files and the planner's edge costs pass them on as a dict).
DEFAULT_ACCURACY: dict[str, float] = dataclasses.asdict(Accuracy())

#: Dives per planner edge (see the module docstring).
N_SEGMENTS_EDGE = 1


#: How the depth runs within one dive: ``"time"`` (default, as the vehicle flies)
#: or ``"distance"`` (the paper's simplified reading of Fig. 3).
DEPTH_PROFILES = ("time", "distance")
DEFAULT_DEPTH_PROFILE = "time"

#: Passes per dive for the time-linear profile (see the module docstring).
TIME_PASSES = 2


def check_depth_profile(depth_profile: str, time_passes: int = TIME_PASSES) -> None:
    """ValueError naming the bad value unless ``depth_profile`` / ``time_passes`` are known."""
    if depth_profile not in DEPTH_PROFILES:
        raise ValueError(f"depth_profile must be one of {', '.join(map(repr, DEPTH_PROFILES))}, "
                         f"got {depth_profile!r}")
    if not (isinstance(time_passes, (int, np.integer)) and not isinstance(time_passes, bool) and time_passes >= 2):
        raise ValueError(f"time_passes must be an integer >= 2 (pass 1 is distance-linear), got {time_passes!r}")


def depth_matters(field: CurrentField, climb_to_m: float, dive_to_m: float) -> bool:
    """False if the current cannot depend on depth within the dive band.

    Then both depth profiles give the same numbers and TRAVELTIME takes the
    one-pass scheme. Known depth-independent parts: uniform currents and the
    meandering jet (any scale); a wind surface layer matters only if the band
    reaches into it. Unknown field types are assumed to depend on depth.
    """
    if climb_to_m == dive_to_m:
        return False
    parts = field.parts if isinstance(field, SumField) else (field,)
    for p in parts:
        if type(p) in (UniformCurrent, MeanderingJet, DimensionalJet):
            continue
        if getattr(p, "depth_dependent", None) is False:  # a gridded field with one level
            continue
        if type(p) is WindSurfaceLayer:
            if p.W0_mps != 0.0 and min(climb_to_m, dive_to_m) < p.z_max_m:
                return True
            continue
        return True
    return False


def n_passes(field: CurrentField, climb_to_m: float, dive_to_m: float, depth_profile: str,
             time_passes: int = TIME_PASSES) -> int:
    """Passes per dive: 1 for ``"distance"`` or where depth cannot matter, else ``time_passes``."""
    check_depth_profile(depth_profile, time_passes)
    if depth_profile == "distance" or not depth_matters(field, climb_to_m, dive_to_m):
        return 1
    return int(time_passes)
