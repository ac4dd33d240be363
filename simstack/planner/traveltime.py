"""TRAVELTIME: the time to traverse a straight path element while holding its track.

This is the planner's edge cost and the core of the SIM heading method
(paper section V.B, Tables V-VI). The vehicle holds the track from ``x0`` to
``x1``: at every moment it steers so that its earth-fixed velocity points
along the unit track vector ê. With the current c and the speed through
water V that gives the speed along the track (eqs 8-9)::

    disc       = (ê·c)^2 + V^2 - c·c          (= V^2 - (c×ê)^2)
    v_path_ef  = ê·c + sqrt(disc)

and the heading that achieves it (eqs 10-11)::

    v_veh_bf = v_path_ef ê - c,   phi = atan2(v_veh_bf_y, v_veh_bf_x)

(radians, math convention: 0 = east, counter-clockwise positive).

Integration along the segment
-----------------------------
The segment is cut into sub-segments whose length is a fraction ``h`` of the
segment (the "step" is distance, not time -- so every evaluation point lies on
the track and the last step ends exactly at ``x1``). For one sub-segment from
fraction s to s + h (length ds = h |x1 - x0|):

1. rough speed   v_rough = v_path_ef(c_start)         (c at the sub-segment start)
2. rough arrival t_end   = t + ds / v_rough
3. c_end         = current at the sub-segment end, at depth z(s + h), time t_end
4. c_mean        = (c_start + c_end) / 2               (arithmetic mean)
5. improved speed v_impr = v_path_ef(c_mean)
6. local error   err = max(|v_rough - v_impr|, |c_mean - c_start|)   (m/s)
7. step size     h <- max(h_min, min(h_max, tau h sqrt(eps / err)))   (eq 5)
8. accept if err < eps or h == h_min: t += ds / v_impr, record phi(c_mean, v_impr)

The error is the larger of the change of the speed along the track and the
change of the current the estimate is based on: the speed difference alone
can vanish by accident (along- and cross-track parts of a current change
cancel in v_path_ef) while the heading still changes, and then one step
would jump the sharp wind layer unnoticed.

This is a Heun-type (second-order) scheme in the along-track distance with the
paper's step-size control. Each segment is one dive from ``climb_to`` (start)
to ``dive_to`` (end); the depth matters because the 3-D jet's wind layer
(15 m deep, up to 0.5 m/s) depends on it.

Depth profile within a dive (``depth_profile``)
------------------------------------------------
``"time"`` (default): the depth runs linearly in *time* over the dive, as the
vehicle flies it -- the Simple Simulator's CALC-DESTINATION (Table III:
z = zc + Δz (t_local + Δt) / t_travel in each interval) and the Glider
Simulator's glider, which dives at a nearly constant vertical speed.
``"distance"``: linearly along the track, the paper's simplified saw-tooth of
Fig. 3 -- kept to reproduce that reading. The two differ where the vehicle's
speed changes with depth: in a tail-wind layer it covers more distance per
second near the surface, so a time-linear dive spends a larger share of its
distance there. On Table XI the distance profile made the plan about 6 min
slower than both simulators fly it; the time profile removes that bias.

The time profile needs the dive's duration T before the dive is flown. It is
found by a fixed point, ``time_passes`` passes (default 2, ``TIME_PASSES``):
pass 1 is the distance-linear scheme, giving T_1; pass p runs the depth
z = zc + Δz min(1, (t - t_dive_start) / T_{p-1}) at each sub-segment end
(t its rough arrival time, step 2 above) and gives T_p. The map T -> T_p
contracts strongly (factor about 0.015-0.035 on Table XI edges: the duration
barely depends on how the depth is spread over it), so pass 2 is within
about 3e-4 (typically 5e-5) of the exact time-linear dive -- the size of the
scheme's own step error at the default accuracy -- and more passes only pay with tighter
``eps`` (4 passes reach 1e-7). Cost: twice the current-model calls of the
distance profile. The alternative considered, a one-pass predictor
T ≈ elapsed + remaining distance / current path speed, costs nothing extra
but is biased exactly where it matters: at the dive start the vehicle is in
the tail wind, the predictor takes that speed for the whole rest of the
dive, underestimates T and leaves the layer too early (measured on 12 Table XI
edges: max error 1.2e-2 against 7.6e-4 for the two passes). Measured against
the exact time-linear dive (``solve_ivp`` with T from root finding, see
tests/test_traveltime.py) the default is within 1e-3 on every test edge.
A pass that cannot hold the track hands the still-water duration L / V on to
the next pass; only the last pass decides passability. Where the current
cannot depend on depth (``depth_matters``: no dive, uniform or jet parts
only, or a band below the wind layer) both profiles are the one-pass scheme
with identical numbers and counts.

A path element is cut into ``n_segments`` equal segments, each one dive from
climb_to to dive_to, chained in time (HEADING-SEQUENCE, Table V). Each segment
starts afresh with step ``h0`` and one current evaluation at its start point.

Impassable
----------
If ``disc < 0`` (a cross-current stronger than the vehicle) or ``v_path_ef <= 0``
(a head current the vehicle cannot beat) at any evaluated point, the vehicle
cannot hold the track: the travel time is ``inf`` and ``passable`` is False --
never NaN. Checking the evaluated point currents is enough: the set of passable
currents {|c×ê| <= V, ê·c + sqrt(V^2 - (c×ê)^2) > 0} is convex, so the mean of
two passable currents is passable too.

Units: positions m, times s, speeds m/s, depths m positive down, headings rad.
Dimensionless fields (the paper's eqs 13-15) work with dimensionless numbers
throughout (then ``eps`` is dimensionless too).

Accuracy parameters (defaults, ``DEFAULT_ACCURACY``)
----------------------------------------------------
``eps`` = 0.01 m/s, ``tau`` = 0.9, ``h0`` = ``h_max`` = 0.25, ``h_min`` = 0.01.
A segment thus takes at least 4 sub-segments; the step shrinks where the
current changes fast along the track (the wind layer above 15 m in the 3-D
jet). Measured against ``scipy.integrate.solve_ivp`` (rtol 1e-10) of
ds/dt = v_path_ef along Table XI planner edges in the 3-D jet the relative
travel-time error is about 1e-4, below 1e-3 for the distance profile; for the
time profile below 1e-3 (max about 8e-4) against the exact time-linear dive
(see tests/test_traveltime.py). Tighter ``eps`` converges to the exact value
(second order; for the time profile with ``time_passes`` >= 3).

``N_SEGMENTS_EDGE`` = 1: a planner edge (5 to 18 km on the Table XI grid) is
one dive. (The figures in this paragraph were measured with the distance profile.) The jet varies over 40 km and days, so one adaptive segment per
edge resolves it; more segments mostly redistribute where the shallow wind
band is sampled, and each extra segment costs a current evaluation at its
start. Measured on Table XI: 10 dives per edge give the same path and a
travel time 0.02 % shorter (2.4730 d against 2.4735 d) for 9 times the
current-model calls; eps = 0.001 changes it by 0.005 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field as dc_field

import numpy as np
from numpy.typing import ArrayLike

from simstack.ocean.base import CurrentField
from simstack.planner.traveltime_settings import (  # noqa: F401  (the settings are part of this module's face)
    DEFAULT_ACCURACY,
    DEFAULT_DEPTH_PROFILE,
    DEPTH_PROFILES,
    N_SEGMENTS_EDGE,
    TIME_PASSES,
    Accuracy,
    check_depth_profile,
    depth_matters,
    n_passes,
)
from simstack.tactics import Tactics


@dataclass
class TravelTimeResult:
    """One segment's travel time, scipy.optimize style.

    ``t_travel_s``: time to traverse (s), ``inf`` if impassable.
    ``headings_rad``: heading of eqs 10-11 for every accepted sub-segment, in order.
    ``passable``: False if the vehicle cannot hold the track somewhere.
    ``current_calls``: current-model points evaluated (the field's ``calls`` increase).
    ``n_accepted`` / ``n_rejected``: sub-segment steps accepted / rejected.
    ``step_fractions``: the accepted sub-segment lengths as fractions of the segment.
    """

    t_travel_s: float
    headings_rad: np.ndarray
    passable: bool
    current_calls: int
    n_accepted: int = 0
    n_rejected: int = 0
    step_fractions: np.ndarray = dc_field(default_factory=lambda: np.empty(0))
    message: str = ""

    @property
    def success(self) -> bool:
        return self.passable


@dataclass
class ElementTravelTimeResult:
    """A path element cut into ``n_segments`` dives (HEADING-SEQUENCE, Table V).

    ``t_travel_s`` total (``inf`` if any segment is impassable), ``segment_times_s``
    per segment (only the segments simulated; an impassable segment ends the list
    with ``inf``), ``headings_rad`` the concatenated heading sequence,
    ``segment_headings_rad`` the per-segment sequences.
    """

    t_travel_s: float
    headings_rad: np.ndarray
    segment_times_s: np.ndarray
    segment_headings_rad: list[np.ndarray]
    passable: bool
    current_calls: int
    n_segments: int
    message: str = ""

    @property
    def success(self) -> bool:
        return self.passable


#: v_path_ef at or below this fraction of the vehicle speed is a rounding residue, not progress: a current
#: exactly as strong as the vehicle leaves ~1e-17 m/s on some tracks (a 9.3e16-day "path"); impassable
SPEED_TOL = 1e-9


def path_speed(cu: float, cv: float, ex: float, ey: float, v_mps: float) -> float:
    """v_path_ef of eqs 8-9 for current (cu, cv), unit track (ex, ey); -inf if disc < 0."""
    cp = ex * cu + ey * cv
    disc = cp * cp + v_mps * v_mps - (cu * cu + cv * cv)
    if disc < 0.0:
        return -math.inf
    v = cp + math.sqrt(disc)
    return 0.0 if v <= SPEED_TOL * v_mps else v  # a NaN (outside a current file) stays NaN


def _check_common(x0: np.ndarray, x1: np.ndarray, v_mps: float, climb_to_m: float, dive_to_m: float) -> float:
    if x0.shape != (2,) or x1.shape != (2,):
        raise ValueError(f"x0_m and x1_m must be 2-D points, got shapes {x0.shape} and {x1.shape}")
    if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(x1))):
        raise ValueError(f"segment end points must be finite, got {x0} -> {x1}")
    if not (math.isfinite(v_mps) and v_mps > 0):
        raise ValueError(f"vehicle speed v_mps must be positive and finite, got {v_mps!r}")
    if not (math.isfinite(climb_to_m) and math.isfinite(dive_to_m)):
        raise ValueError(f"depths must be finite, got climb_to {climb_to_m!r}, dive_to {dive_to_m!r}")
    dx, dy = x1[0] - x0[0], x1[1] - x0[1]
    length = math.sqrt(dx * dx + dy * dy)
    if length == 0.0:
        raise ValueError(f"segment of zero length at {x0}")
    return length


def segment_travel_time(
    field: CurrentField,
    x0_m: ArrayLike,
    x1_m: ArrayLike,
    t0_s: float,
    v_mps: float,
    climb_to_m: float,
    dive_to_m: float,
    *,
    depth_profile: str = DEFAULT_DEPTH_PROFILE,
    time_passes: int = TIME_PASSES,
    **accuracy: float,
) -> TravelTimeResult:
    """TRAVELTIME of one segment (one dive climb_to -> dive_to) from ``x0_m`` to ``x1_m``.

    ``t0_s`` is the start time (s, field epoch), ``v_mps`` the speed through water.
    ``depth_profile`` ``"time"`` (depth linear in time, as flown) or
    ``"distance"`` (linear along the track). See the module docstring for the
    scheme; ``accuracy``: the keywords of :class:`Accuracy`.
    """
    x0 = np.asarray(x0_m, dtype=float).reshape(-1)
    x1 = np.asarray(x1_m, dtype=float).reshape(-1)
    acc = Accuracy(**accuracy)
    length = _check_common(x0, x1, float(v_mps), float(climb_to_m), float(dive_to_m))
    npass = n_passes(field, float(climb_to_m), float(dive_to_m), depth_profile, time_passes)
    return _segment(field, x0, x1, float(t0_s), 0.0, float(v_mps), float(climb_to_m), float(dive_to_m),
                    length, 0, 1, acc, npass)[0]


def _segment(field, x0, x1, t0, tau0, V, zc, zd, seg_len, k, n, acc: Accuracy, npass=1
             ) -> tuple[TravelTimeResult, float]:
    """Segment k of n of the element x0 -> x1 (element start time t0, s), in ``npass`` passes.

    The segment starts at element-local time ``tau0`` (s); returns the result
    and the local end time. Local time is accumulated from 0 and the field is
    evaluated at t0 + local time (the paper's t_start_local), so in a steady
    current the travel time does not depend on t0 even in its last bit.
    Points are computed from the element's geometry exactly as the batch
    kernel does, so both give the same results (to the last bit, but for
    numpy evaluating the field's sin/cosh on arrays and on 0-d values).

    Pass 1 runs the depth linearly in distance; pass p > 1 linearly in time
    over the dive duration of pass p - 1 (a pass that could not hold the
    track hands on the still-water duration ``seg_len / V`` instead). The
    current at the segment start is evaluated once for all passes. The
    result's headings, steps and step counts are the last pass's; its
    ``current_calls`` count all passes.
    """
    calls0 = field.calls
    dx, dy = x1[0] - x0[0], x1[1] - x0[1]
    elen = math.sqrt(dx * dx + dy * dy)
    ex, ey = dx / elen, dy / elen
    # current at the segment start (climb_to depth)
    f0 = k / n
    cu0, cv0 = field.velocity(x0[0] + f0 * dx, x0[1] + f0 * dy, zc, t0 + tau0)
    cu0, cv0 = float(cu0), float(cv0)
    v_start0 = path_speed(cu0, cv0, ex, ey, V)
    if not v_start0 > 0.0:
        return _impassable([], [], field.calls - calls0, 0,
                           f"cannot hold the track at the start of segment {k + 1}/{n}"), math.inf
    geometry = _SegmentGeometry(x0[0], x0[1], dx, dy, ex, ey, zc, zd - zc, seg_len, k, n, V)
    t_dive = 0.0  # duration of the dive (s) the time-linear passes run the depth over
    for p in range(npass):
        headings, steps, tl, n_rej, failed = _segment_pass(field, geometry, t0, tau0, (cu0, cv0, v_start0),
                                                           acc, p, t_dive)
        if failed:
            if p == npass - 1:
                return _impassable(headings, steps, field.calls - calls0, n_rej, failed), math.inf
            t_dive = seg_len / V
        else:
            t_dive = tl - tau0
    return TravelTimeResult(
        t_travel_s=tl - tau0,
        headings_rad=np.array(headings),
        passable=True,
        current_calls=field.calls - calls0,
        n_accepted=len(headings),
        n_rejected=n_rej,
        step_fractions=np.array(steps),
        message="ok",
    ), tl


@dataclass(frozen=True)
class _SegmentGeometry:
    """Where segment k of n of an element lies: the element's start, vector and unit track (m),
    the dive band (climb_to, dive_to - climb_to; m), the segment length (m), and the speed (m/s)."""

    px: float
    py: float
    dx: float
    dy: float
    ex: float
    ey: float
    zc: float
    dz: float
    seg_len: float
    k: int
    n: int
    V: float


def _segment_pass(field, g: _SegmentGeometry, t0: float, tau0: float, start: tuple[float, float, float],
                  acc: Accuracy, p: int, t_dive: float) -> tuple[list[float], list[float], float, int, str]:
    """One pass over a segment with the adaptive step control of the module docstring.

    Pass 0 runs the depth linearly in distance, pass p > 0 linearly in time over ``t_dive`` (s).
    ``start``: the current (m/s) and path speed at the segment start. Returns the headings and step
    fractions accepted, the local end time (s), the rejected steps, and why the track could not be held
    ("" if it could).
    """
    headings: list[float] = []
    steps: list[float] = []
    s = 0.0
    tl = tau0
    h = acc.h0
    n_rej = 0
    cu, cv, v_start = start
    k, n, ex, ey = g.k, g.n, g.ex, g.ey
    while True:
        last = h >= 1.0 - s
        hs = 1.0 - s if last else h
        s_end = 1.0 if last else s + hs
        ds = hs * g.seg_len
        f = (k + s_end) / n
        tr = tl + ds / v_start  # rough arrival at the sub-segment end (local s)
        z = g.zc + g.dz * s_end if p == 0 else g.zc + g.dz * min(1.0, (tr - tau0) / t_dive)
        eu, ev = field.velocity(g.px + f * g.dx, g.py + f * g.dy, z, t0 + tr)
        eu, ev = float(eu), float(ev)
        v_end = path_speed(eu, ev, ex, ey, g.V)
        mu, mv = 0.5 * (cu + eu), 0.5 * (cv + ev)
        v_impr = path_speed(mu, mv, ex, ey, g.V)
        if not (v_end > 0.0 and v_impr > 0.0):
            return headings, steps, tl, n_rej, f"cannot hold the track near fraction {s_end:.4g} of segment {k + 1}/{n}"
        du, dv = eu - cu, ev - cv
        err = max(abs(v_start - v_impr), 0.5 * math.sqrt(du * du + dv * dv))
        h = acc.h_max if err == 0.0 else max(acc.h_min, min(acc.h_max, acc.tau * hs * math.sqrt(acc.eps / err)))
        if err < acc.eps or h == acc.h_min:
            tl = tl + ds / v_impr
            headings.append(math.atan2(v_impr * ey - mv, v_impr * ex - mu))
            steps.append(hs)
            if last:
                return headings, steps, tl, n_rej, ""
            s = s_end
            cu, cv, v_start = eu, ev, v_end
        else:
            n_rej += 1


def _impassable(headings, steps, calls, n_rej, msg) -> TravelTimeResult:
    return TravelTimeResult(
        t_travel_s=math.inf,
        headings_rad=np.array(headings),
        passable=False,
        current_calls=calls,
        n_accepted=len(headings),
        n_rejected=n_rej,
        step_fractions=np.array(steps),
        message=msg,
    )


def element_travel_time(
    field: CurrentField,
    x0_m: ArrayLike,
    x1_m: ArrayLike,
    t0_s: float,
    tactics: Tactics,
    n_segments: int = N_SEGMENTS_EDGE,
    *,
    v_mps: float | None = None,
    depth_profile: str = DEFAULT_DEPTH_PROFILE,
    time_passes: int = TIME_PASSES,
    **accuracy: float,
) -> ElementTravelTimeResult:
    """TRAVELTIME of a path element cut into ``n_segments`` dives, chained in time.

    Uses ``tactics.v_sim_mps`` (the speed the vehicle really makes; override with
    ``v_mps``) and the dive band ``tactics.climb_to_m`` -> ``tactics.dive_to_m``.
    Each segment starts at climb_to at the time the previous one ended.
    ``depth_profile``: ``"time"`` or ``"distance"`` (module docstring); ``accuracy``: the keywords of
    :class:`Accuracy`.
    """
    if not (isinstance(n_segments, (int, np.integer)) and n_segments >= 1):
        raise ValueError(f"n_segments must be an integer >= 1, got {n_segments!r}")
    n = int(n_segments)
    V = float(tactics.v_sim_mps if v_mps is None else v_mps)
    x0 = np.asarray(x0_m, dtype=float).reshape(-1)
    x1 = np.asarray(x1_m, dtype=float).reshape(-1)
    acc = Accuracy(**accuracy)
    elen = _check_common(x0, x1, V, tactics.climb_to_m, tactics.dive_to_m)
    npass = n_passes(field, float(tactics.climb_to_m), float(tactics.dive_to_m), depth_profile, time_passes)
    seg_len = elen / n
    t0 = float(t0_s)
    tl = 0.0
    calls = 0
    seg_times: list[float] = []
    seg_heads: list[np.ndarray] = []
    for k in range(n):
        r, tl_end = _segment(field, x0, x1, t0, tl, V, float(tactics.climb_to_m), float(tactics.dive_to_m),
                             seg_len, k, n, acc, npass)
        calls += r.current_calls
        seg_times.append(r.t_travel_s)
        seg_heads.append(r.headings_rad)
        if not r.passable:
            return ElementTravelTimeResult(
                math.inf, np.concatenate(seg_heads), np.array(seg_times), seg_heads, False, calls, n, r.message
            )
        tl = tl_end
    return ElementTravelTimeResult(
        t_travel_s=tl,
        headings_rad=np.concatenate(seg_heads),
        segment_times_s=np.array(seg_times),
        segment_headings_rad=seg_heads,
        passable=True,
        current_calls=calls,
        n_segments=n,
        message="ok",
    )
