"""The Simple Simulator (paper section IV, Table III): CALC-DESTINATION and list flying.

CALC-DESTINATION flies one constant heading ``phi`` for ``t_travel`` seconds
through a time-varying current with Heun's method (explicit trapezoid: a
rough Euler step with the current at the start, then the mean of the
currents at the start and at the rough end point) and the step-size control
of eq 5::

    h = max(h_min, min(h_max, tau * h * sqrt(eps / error_local)))

``h`` is a *fraction of the interval's travel time* (``dt = h * t_travel``),
``eps`` a tolerance on the local velocity error ``|v_rough - v_improved|`` in
the field's velocity unit (m/s for dimensional fields). A step is accepted if
``error_local < eps`` or the step is already at ``h_min``.

The travel time is split into ``n_intervals`` (10, as in the paper) equal
intervals; in each the glider dives from the climb-to to the dive-to depth,
so the depth is a saw-tooth ``z(t) = z_climb + dz * (t - t_interval_start) /
t_interval``. Two slips of Table III as printed are corrected (DESIGN.md):

* the last step of an interval is shortened so the interval ends exactly at
  its travel time (as printed every interval overshoots by up to
  ``h_max * t_travel``);
* the depth is ``z_climb + dz * (t_local + dt) / t_interval`` (as printed it
  is accumulated on the previous depth and runs away).

A step that has to be shortened feeds its *effective* ``h = dt / t_interval``
to eq 5, otherwise a rejected shortened last step would be retried with the
same length forever.

Default parameters (``DEFAULT_STEP_CONTROL``): h0 = 0.05, h_min = 1e-4,
h_max = 0.1, eps = 5e-3 (m/s, or the dimensionless velocity unit), tau = 0.9,
10 intervals. On the paper's 3-D dimensional jet (``paper_3d_jet``, v = 0.382
m/s, dive band 2.52-102.48 m) they keep the end point within 0.4 m of
``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-11) over 12-hour legs and
within 0.012 % of the leg length (< 8 m) over 2-day legs, at 300-800 current
calls per leg. The error estimate |v_rough - v_improved| is a first-order
quantity while Heun's method is second order, so eps is far larger than the
position accuracy suggests; most steps are spent in the top 15 m, where the
wind layer of eq 16 changes fast with depth (see ``tests/test_simple_sim.py``
and ``benchmarks/guidance_accuracy.py``).

Flying lists:

* a DR waypoint list (Table I output): eqs 1-3 turn each pair of DR
  waypoints into a heading ``phi = atan2(dy, dx)`` and a time
  ``t_travel = |dxy| / v_dr`` (the *DR* speed: the glider switches legs when
  its dead reckoning -- which believes it makes ``v_dr`` through still
  water -- reaches the DR waypoint); the leg is flown at the real speed
  ``v_sim``;
* a timed heading list: hold ``phi_i`` from ``t_i`` to ``t_{i+1}``.

Both return the whole track (t, x, y, z), not only the end point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field as dc_field

import numpy as np

from simstack.guidance.common import (
    GuidanceError,
    check_depth_band,
    check_finite,
    check_speed,
    scalar_current,
)
from simstack.limits import check_step_control


@dataclass(frozen=True)
class StepControl:
    """Parameters of Table III / eq 5.

    h0, h_min, h_max: step sizes as fractions of one interval's travel time.
    eps: tolerance on the local velocity error (field velocity unit, m/s).
    tau: safety factor in (0, 1]. n_intervals: dive intervals per call (paper: 10).
    """

    h0: float = 0.05
    h_min: float = 1e-4
    h_max: float = 0.1
    eps: float = 5e-3
    tau: float = 0.9
    n_intervals: int = 10

    def __post_init__(self) -> None:
        check_step_control("step control", "dive interval", GuidanceError, self.h0, self.h_min, self.h_max,
                           self.eps, self.tau)
        if not (isinstance(self.n_intervals, int) and self.n_intervals >= 1):
            raise GuidanceError(f"n_intervals must be an integer >= 1, got {self.n_intervals!r}")


DEFAULT_STEP_CONTROL = StepControl()


@dataclass
class DestinationResult:
    """End point of one CALC-DESTINATION call, with its counts.

    ``track_*`` hold every accepted step (absolute field time ``track_t``)
    when asked for; at an interval boundary the track has two samples at the
    same time: the end of the dive (z = dive-to) and the restart at climb-to.
    """

    x: float
    y: float
    t_end: float
    nsteps: int
    nrejected: int
    current_calls: int
    track_t: np.ndarray | None = None
    track_x: np.ndarray | None = None
    track_y: np.ndarray | None = None
    track_z: np.ndarray | None = None

    @property
    def end_xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


def calc_destination(
    field,
    x_start: float,
    y_start: float,
    t_start: float,
    heading_rad: float,
    t_travel: float,
    climb_to_m: float,
    dive_to_m: float,
    v_mps: float,
    control: StepControl = DEFAULT_STEP_CONTROL,
    record_track: bool = False,
) -> DestinationResult:
    """CALC-DESTINATION (Table III, corrected): fly ``heading_rad`` (math angle) for ``t_travel`` s.

    ``field`` is a ``simstack.ocean.CurrentField``; ``v_mps`` the speed
    through water (the simulation speed). Returns the end point and counts.
    """
    check_finite("start position and time", x_start, y_start, t_start)
    check_finite("heading", heading_rad)
    check_finite("travel time", t_travel)
    if t_travel < 0:
        raise GuidanceError(f"travel time must be >= 0 s, got {t_travel}")
    v_mps = check_speed(v_mps, "simulation speed")
    zc, zd = check_depth_band(climb_to_m, dive_to_m)
    calls0 = field.calls
    current_at = scalar_current(field)
    x, y = float(x_start), float(y_start)
    cvx = v_mps * math.cos(heading_rad)
    cvy = v_mps * math.sin(heading_rad)
    dz = zd - zc
    n = control.n_intervals
    T = float(t_travel) / n
    nsteps = nrejected = 0
    track: list[tuple[float, float, float, float]] | None = [] if record_track else None
    if track is not None:
        track.append((float(t_start), x, y, zc))
    if T == 0.0:
        n = 0
    for k in range(n):
        t0 = t_start + k * T
        if track is not None and k > 0:
            track.append((t0, x, y, zc))
        x, y, acc, rej = _fly_interval(current_at, x, y, t0, T, (cvx, cvy), zc, dz, control, track)
        nsteps += acc
        nrejected += rej
    res = DestinationResult(
        x=x, y=y, t_end=float(t_start) + float(t_travel), nsteps=nsteps, nrejected=nrejected,
        current_calls=field.calls - calls0,
    )
    if track is not None:
        res.track_t, res.track_x, res.track_y, res.track_z = (np.array(c, dtype=float) for c in zip(*track))
    return res


def _fly_interval(current_at, x: float, y: float, t0: float, T: float, cv: tuple[float, float], zc: float,
                  dz: float, control: StepControl, track: list | None) -> tuple[float, float, int, int]:
    """One of the ``n_intervals`` intervals of CALC-DESTINATION (Table III): the glider dives
    ``zc`` -> ``zc + dz`` over ``T`` s with the adaptive step of eq 5. Returns the end (m) and the steps
    accepted and rejected; each accepted step's (t, x, y, z) goes to ``track`` if given."""
    cvx, cvy = cv
    h_min, h_max, eps, tau = control.h_min, control.h_max, control.eps, control.tau
    nsteps = nrejected = 0
    uc, vc = current_at(x, y, zc, t0)
    t_loc = 0.0
    h = control.h0
    while t_loc < T:
        dt = h * T
        last = t_loc + dt >= T
        if last:
            dt = T - t_loc
        rx, ry = uc + cvx, vc + cvy
        xe, ye = x + dt * rx, y + dt * ry
        ze = zc + dz * (t_loc + dt) / T
        ue, ve = current_at(xe, ye, ze, t0 + t_loc + dt)
        ix = 0.5 * (uc + ue) + cvx
        iy = 0.5 * (vc + ve) + cvy
        err = math.hypot(rx - ix, ry - iy)
        h_eff = dt / T
        if err == 0.0:
            h = h_max
        else:
            h = max(h_min, min(h_max, tau * h_eff * math.sqrt(eps / err)))
        if err < eps or h == h_min:
            uc, vc = ue, ve
            x, y = x + dt * ix, y + dt * iy
            t_loc = T if last else t_loc + dt
            nsteps += 1
            if track is not None:
                track.append((t0 + t_loc, x, y, ze))
        else:
            nrejected += 1
    return x, y, nsteps, nrejected


@dataclass
class SimpleSimResult:
    """The Simple Simulator's answer for a whole list.

    ``t_s`` is time since mission start (s); absolute field time is
    ``start_time_s + t_s``. ``leg_end_xy`` (n_legs, 2) are the true positions
    at each leg switch, ``leg_end_t_s`` the switch times since start.
    """

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    end_xy: np.ndarray
    leg_end_xy: np.ndarray
    leg_end_t_s: np.ndarray
    headings_rad: np.ndarray
    start_time_s: float
    nsteps: int
    nrejected: int
    current_calls: int
    meta: dict = dc_field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        return float(self.leg_end_t_s[-1]) if len(self.leg_end_t_s) else 0.0

    def track_csv(self) -> str:
        """Track as CSV ``t_s,x_m,y_m,z_m`` with a ``# start_time_s`` header."""
        lines = ["# simstack simple-sim track v1", f"# start_time_s: {float(self.start_time_s)!r}"]
        for k, v in self.meta.items():
            lines.append(f"# {k}: {v}")
        lines.append("t_s,x_m,y_m,z_m")
        for t, x, y, z in zip(self.t_s, self.x_m, self.y_m, self.z_m):
            lines.append(f"{float(t)!r},{float(x)!r},{float(y)!r},{float(z)!r}")
        return "\n".join(lines) + "\n"


def fly_legs(
    field,
    start_xy,
    start_time_s: float,
    headings_rad,
    durations_s,
    climb_to_m,
    dive_to_m,
    v_sim_mps: float,
    control: StepControl = DEFAULT_STEP_CONTROL,
) -> SimpleSimResult:
    """Fly consecutive (heading, duration) legs with CALC-DESTINATION, keeping the whole track.

    ``climb_to_m`` / ``dive_to_m`` are scalars or one value per leg.
    """
    headings = np.asarray(headings_rad, dtype=float).reshape(-1)
    durations = np.asarray(durations_s, dtype=float).reshape(-1)
    if len(headings) != len(durations):
        raise GuidanceError(f"{len(headings)} headings but {len(durations)} leg durations")
    if len(headings) == 0:
        raise GuidanceError("nothing to fly: the list has no legs")
    zc = np.broadcast_to(np.asarray(climb_to_m, dtype=float), headings.shape)
    zd = np.broadcast_to(np.asarray(dive_to_m, dtype=float), headings.shape)
    sx, sy = (float(a) for a in np.asarray(start_xy, dtype=float).reshape(2))
    check_finite("start position", sx, sy)
    check_finite("start time", start_time_s)
    calls0 = field.calls
    t_parts, x_parts, y_parts, z_parts = [], [], [], []
    leg_end = np.empty((len(headings), 2))
    leg_t = np.empty(len(headings))
    t = float(start_time_s)
    nsteps = nrej = 0
    for i, (phi, dur) in enumerate(zip(headings, durations)):
        if not math.isfinite(dur) or dur <= 0:
            raise GuidanceError(f"leg {i + 1}: duration must be a positive finite time, got {dur} s")
        try:
            r = calc_destination(field, sx, sy, t, phi, dur, zc[i], zd[i], v_sim_mps, control, record_track=True)
        except GuidanceError as e:
            raise GuidanceError(f"leg {i + 1}: {e}") from None
        sl = slice(0 if i == 0 else 1, None)  # drop the duplicated leg-start sample
        t_parts.append(r.track_t[sl]); x_parts.append(r.track_x[sl])
        y_parts.append(r.track_y[sl]); z_parts.append(r.track_z[sl])
        sx, sy, t = r.x, r.y, r.t_end
        leg_end[i] = (sx, sy)
        leg_t[i] = t - start_time_s
        nsteps += r.nsteps
        nrej += r.nrejected
    return SimpleSimResult(
        t_s=np.concatenate(t_parts) - start_time_s,
        x_m=np.concatenate(x_parts),
        y_m=np.concatenate(y_parts),
        z_m=np.concatenate(z_parts),
        end_xy=leg_end[-1].copy(),
        leg_end_xy=leg_end,
        leg_end_t_s=leg_t,
        headings_rad=headings,
        start_time_s=float(start_time_s),
        nsteps=nsteps,
        nrejected=nrej,
        current_calls=field.calls - calls0,
    )


def dr_list_legs(xy_dr, v_dr_mps: float) -> tuple[np.ndarray, np.ndarray]:
    """Eqs 1-3: headings (math rad) and DR travel times (s) of a DR waypoint list."""
    xy = np.asarray(xy_dr, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise GuidanceError(f"a DR waypoint list is an (N, 2) array of x, y; got shape {xy.shape}")
    if len(xy) < 2:
        raise GuidanceError(f"a DR waypoint list needs at least 2 waypoints (start and one goal), got {len(xy)}")
    if not np.all(np.isfinite(xy)):
        i = int(np.argmax(~np.all(np.isfinite(xy), axis=1)))
        raise GuidanceError(f"DR waypoint {i} is not finite: {xy[i].tolist()}")
    v_dr = check_speed(v_dr_mps, "DR speed")
    d = np.diff(xy, axis=0)                      # eq 1
    phi = np.arctan2(d[:, 1], d[:, 0])           # eq 2
    dist = np.hypot(d[:, 0], d[:, 1])
    if np.any(dist == 0):
        i = int(np.argmax(dist == 0))
        raise GuidanceError(f"DR waypoints {i} and {i + 1} are the same point: a leg of zero length")
    return phi, dist / v_dr                      # eq 3


def fly_dr_list(
    field,
    xy_dr,
    start_time_s: float,
    v_dr_mps: float,
    v_sim_mps: float,
    climb_to_m,
    dive_to_m,
    control: StepControl = DEFAULT_STEP_CONTROL,
) -> SimpleSimResult:
    """Simple Simulator on a DR waypoint list: eqs 1-3 with the DR speed, flown at the simulation speed.

    The glider starts at the first DR waypoint (it dives where its DR list begins).
    """
    phi, t_travel = dr_list_legs(xy_dr, v_dr_mps)
    return fly_legs(field, np.asarray(xy_dr, dtype=float)[0], start_time_s, phi, t_travel,
                    climb_to_m, dive_to_m, v_sim_mps, control)


def fly_heading_list(
    field,
    start_xy,
    start_time_s: float,
    t_s,
    headings_rad,
    end_t_s: float,
    v_sim_mps: float,
    climb_to_m,
    dive_to_m,
    control: StepControl = DEFAULT_STEP_CONTROL,
) -> SimpleSimResult:
    """Simple Simulator on a timed heading list: hold ``headings_rad[i]`` from ``t_s[i]`` (s since start).

    ``t_s[0]`` must be 0 (the list starts with the mission); the last heading
    is held until ``end_t_s``.
    """
    t = np.asarray(t_s, dtype=float).reshape(-1)
    if len(t) == 0:
        raise GuidanceError("the heading list is empty")
    if not np.all(np.isfinite(t)) or not math.isfinite(end_t_s):
        raise GuidanceError("heading list times must be finite")
    if t[0] != 0.0:
        raise GuidanceError(f"the heading list must start at t_s = 0 (mission start), starts at {t[0]}")
    edges = np.append(t, float(end_t_s))
    dur = np.diff(edges)
    if np.any(dur <= 0):
        i = int(np.argmax(dur <= 0))
        raise GuidanceError(f"heading list times must increase strictly (row {i + 1} at {edges[i]} s, next {edges[i + 1]} s)")
    return fly_legs(field, start_xy, start_time_s, headings_rad, dur, climb_to_m, dive_to_m, v_sim_mps, control)
