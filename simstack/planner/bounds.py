"""Lower bounds on travel time per metre: the A*TVE heuristic.

Holding any track, the speed along it is v_path_ef = ê·c + sqrt(V^2 - |c×ê|^2)
<= V + |c|. So a segment takes at least ∫ ds / (V + b(z(s))), where b(z) is an
upper bound of the current speed at depth z over the whole area and time.
Every planner edge is flown as whole dives climb_to -> dive_to. With the
depth linear in distance (``depth_profile="distance"``) this lower bound is
the same per metre on every edge:

    kappa = (1 / (zd - zc)) ∫_zc^zd dz / (V + b(z))     (s/m)

With the depth linear in time (``"time"``, the default) a dive of duration T
covers L = ∫_0^T v dt <= ∫_0^T (V + b(z(t))) dt = T (V + mean b), the mean
over the band (z is uniform in time), so

    kappa = 1 / (V + (1 / (zd - zc)) ∫_zc^zd b(z) dz)     (s/m)

-- smaller than the distance one (Jensen: mean of 1/(V+b) >= 1/(V + mean b)):
the vehicle may cover more of a dive's distance in the fast layer.
Either way any path to the goal takes at least kappa × (straight-line distance).
The depth dependence pays in the 3-D jet: the 0.5 m/s wind layer reaches
only 15 m of the 2.52-102.48 m dive band, so kappa is about a third larger
than 1 / (V + max|c|) and A* expands fewer vertices.

The integral is taken with the midpoint rule, which never overestimates the
integral of a convex function (1 / (V + b) with b piecewise linear in z is
convex on each linear piece; the pieces are split at the kinks), so kappa
stays a lower bound and the heuristic stays admissible. For the time profile
the midpoint rule integrates b (linear on each piece) exactly.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.ocean.base import CurrentField, SumField
from simstack.ocean.jet import DimensionalJet, MeanderingJet, WindSurfaceLayer

#: MeanderingJet.max_speed() runs a small optimisation (~50 ms) per new
#: instance; the bound depends only on the jet's parameters, so keep it.
_JET_BOUND_CACHE: dict[tuple, float] = {}


def _part_bound(p: CurrentField) -> float:
    jet = p.jet if type(p) is DimensionalJet else p if type(p) is MeanderingJet else None
    if jet is None or type(jet) is not MeanderingJet:
        return p.max_speed()
    key = (jet.B0, jet.eps, jet.omega, jet.theta, jet.k, jet.c)
    if key not in _JET_BOUND_CACHE:
        _JET_BOUND_CACHE[key] = jet.max_speed()
    return _JET_BOUND_CACHE[key]


def speed_bound_parts(field: CurrentField) -> tuple[float, list[tuple[float, float]]]:
    """(depth-independent bound, [(W0, z_max) wind layers]) for known field types.

    Unknown fields contribute their ``max_speed()`` as a depth-independent bound.
    """
    parts = field.parts if isinstance(field, SumField) else (field,)
    const = 0.0
    layers: list[tuple[float, float]] = []
    for p in parts:
        if isinstance(p, WindSurfaceLayer):
            layers.append((abs(p.W0_mps), p.z_max_m))
        else:
            const += _part_bound(p)
    return const, layers


def speed_bound(field: CurrentField, z_m: np.ndarray) -> np.ndarray:
    """Upper bound of |current| at depth z (m) over all positions and times."""
    const, layers = speed_bound_parts(field)
    z = np.asarray(z_m, dtype=float)
    b = np.full(z.shape, const)
    for W0, zmax in layers:
        b = b + W0 * np.maximum(1.0 - z / zmax, 0.0)
    return b


def min_time_per_metre(field: CurrentField, v_mps: float, climb_to_m: float, dive_to_m: float,
                       n_points: int = 2000, depth_profile: str = "time") -> float:
    """kappa (s/m): a lower bound of travel time per metre along any planner edge.

    ``depth_profile``: ``"time"`` or ``"distance"`` (how the edge cost runs the
    depth within a dive; see the module docstring)."""
    if depth_profile not in ("time", "distance"):
        raise ValueError(f"depth_profile must be 'time' or 'distance', got {depth_profile!r}")
    const, layers = speed_bound_parts(field)
    if not math.isfinite(const):
        raise ValueError(f"the current field {field!r} gives no finite speed bound")
    V = float(v_mps)
    zc, zd = float(climb_to_m), float(dive_to_m)
    if zd <= zc or not layers:
        return 1.0 / (V + float(speed_bound(field, np.array(zc))))
    kinks = sorted({zc, zd, *(zm for _, zm in layers if zc < zm < zd)})
    total = 0.0
    for a, b in zip(kinks[:-1], kinks[1:]):
        m = max(2, int(n_points * (b - a) / (zd - zc)))
        zm = a + (np.arange(m) + 0.5) * (b - a) / m
        if depth_profile == "time":
            total += float(np.sum(speed_bound(field, zm))) * (b - a) / m
        else:
            total += float(np.sum(1.0 / (V + speed_bound(field, zm)))) * (b - a) / m
    if depth_profile == "time":
        return 1.0 / (V + total / (zd - zc))
    return total / (zd - zc)

