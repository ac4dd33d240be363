"""The Simple Simulator over many members at once: numpy across members, one step per loop turn.

For Monte Carlo on the paper's DR lists with thousands of members, the
scalar :func:`simstack.guidance.simple_sim.fly_dr_list` costs a Python loop
turn per Heun step per member. :func:`fly_dr_lists` runs the same algorithm
(Table III with the corrections of ``simple_sim``: Heun steps, eq 5 step-size
control per member, 10 dive intervals per leg, the last step of an interval
shortened) for M members side by side: every member keeps its own step
size, interval and leg, and each loop turn evaluates the current once for
all members -- at the start of an interval for members that begin one, at
the end of the trial step for the others. The arithmetic per member is the
scalar code's, in the same order, so the end points agree with it (see
``tests/test_ensemble.py``, member by member).

The field must evaluate points of shape (M,) for M members at once
(:func:`simstack.ensemble.perturb.perturbed_current_batch`); member m's
truth is the field's m-th component.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from simstack.guidance.common import GuidanceError, check_depth_band, check_speed
from simstack.guidance.simple_sim import DEFAULT_STEP_CONTROL, StepControl, dr_list_legs


@dataclass
class BatchResult:
    """End points (M, 2), arrival times since each member's start (M,), and the work done."""

    end_xy: np.ndarray
    duration_s: np.ndarray
    nsteps: np.ndarray
    nrejected: np.ndarray
    loop_turns: int


def fly_dr_lists(field, xy_dr: Sequence[np.ndarray] | np.ndarray, start_time_s, v_dr_mps: float, v_sim_mps: float,
                 climb_to_m: float, dive_to_m: float, control: StepControl = DEFAULT_STEP_CONTROL) -> BatchResult:
    """Fly M DR lists of the same number of legs (``xy_dr`` (M, N, 2)), member m in field component m.

    ``start_time_s``: field time of each member's departure (scalar or (M,)).
    Depth band and speeds are shared (the Simple Simulator has no vehicle).
    """
    xy = np.asarray(xy_dr, dtype=float)
    if xy.ndim != 3 or xy.shape[2] != 2:
        raise GuidanceError(f"expected M DR lists as an (M, N, 2) array, got shape {xy.shape}")
    M = len(xy)
    zc, zd = check_depth_band(climb_to_m, dive_to_m)
    dur, cvx_all, cvy_all = _leg_table(xy, v_dr_mps, check_speed(v_sim_mps, "simulation speed"))
    n_int = control.n_intervals
    h0, h_min, h_max, eps, tau = control.h0, control.h_min, control.h_max, control.eps, control.tau
    dz = zd - zc
    t_start = np.broadcast_to(np.asarray(start_time_s, dtype=float), (M,)).copy()

    x, y = xy[:, 0, 0].copy(), xy[:, 0, 1].copy()
    leg = np.zeros(M, dtype=int)
    k = np.zeros(M, dtype=int)
    t_leg = t_start.copy()                       # field time at the start of the current leg
    T = dur[:, 0] / n_int                        # interval length of the current leg
    cvx, cvy = cvx_all[:, 0].copy(), cvy_all[:, 0].copy()
    t_loc = np.zeros(M)
    h = np.full(M, h0)
    uc, vc = np.zeros(M), np.zeros(M)
    need_start = np.ones(M, dtype=bool)          # the interval's first current is still to be read
    active = np.ones(M, dtype=bool)
    nsteps = np.zeros(M, dtype=int)
    nrej = np.zeros(M, dtype=int)
    turns = 0
    with np.errstate(divide="ignore", invalid="ignore"):
        while active.any():
            turns += 1
            t0 = t_leg + k * T
            dt = h * T
            last = t_loc + dt >= T
            dt = np.where(last, T - t_loc, dt)
            rx, ry = uc + cvx, vc + cvy
            xe, ye = x + dt * rx, y + dt * ry
            ze = zc + dz * (t_loc + dt) / T
            px = np.where(need_start, x, xe)
            py = np.where(need_start, y, ye)
            pz = np.where(need_start, zc, ze)
            pt = np.where(need_start, t0, t0 + t_loc + dt)
            u, w = field.velocity(px, py, pz, pt)
            _check_finite(active, u, w, px, py, pz, pt)
            starting = active & need_start
            uc = np.where(starting, u, uc)
            vc = np.where(starting, w, vc)
            stepping = active & ~need_start
            ix = 0.5 * (uc + u) + cvx
            iy = 0.5 * (vc + w) + cvy
            err = np.hypot(rx - ix, ry - iy)
            h_new = np.where(err == 0.0, h_max, np.maximum(h_min, np.minimum(h_max, tau * (dt / T) * np.sqrt(eps / err))))
            acc = stepping & ((err < eps) | (h_new == h_min))
            rej = stepping & ~acc
            h = np.where(stepping, h_new, h)
            uc = np.where(acc, u, uc)
            vc = np.where(acc, w, vc)
            x = np.where(acc, x + dt * ix, x)
            y = np.where(acc, y + dt * iy, y)
            t_loc = np.where(acc, np.where(last, T, t_loc + dt), t_loc)
            nsteps += acc
            nrej += rej
            need_start = need_start & ~starting
            # an interval ends when its last step is accepted; a leg after its n-th interval
            ended = acc & last
            k = k + ended
            leg_done = ended & (k == n_int)
            if leg_done.any():
                k, leg, t_leg, T, cvx, cvy = _next_legs(leg_done, k, leg, t_leg, T, cvx, cvy, active,
                                                        (dur, cvx_all, cvy_all, n_int))
            restart = ended & active
            t_loc = np.where(restart, 0.0, t_loc)
            h = np.where(restart, h0, h)
            need_start = need_start | restart
    return BatchResult(end_xy=np.column_stack([x, y]), duration_s=t_leg - t_start, nsteps=nsteps, nrejected=nrej,
                       loop_turns=turns)


def _leg_table(xy: np.ndarray, v_dr_mps: float, v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each member's leg durations (s) and through-water velocity (m/s) per leg: eqs 1-3 per member with
    the scalar code's own function, so the headings and times are the scalar ones bit for bit."""
    legs = [dr_list_legs(xy[m], v_dr_mps) for m in range(len(xy))]
    phi = np.array([p for p, _ in legs])
    dur = np.array([d for _, d in legs])
    cvx_all = np.array([[v * math.cos(p) for p in row] for row in phi])
    cvy_all = np.array([[v * math.sin(p) for p in row] for row in phi])
    return dur, cvx_all, cvy_all


def _check_finite(active, u, w, px, py, pz, pt) -> None:
    """A non-finite current (outside a file, a broken field) names the member and the point."""
    bad = active & ~(np.isfinite(u) & np.isfinite(w))
    if bad.any():
        m = int(np.flatnonzero(bad)[0])
        raise GuidanceError(f"member {m}: current field returned a non-finite current at "
                            f"x={px[m]}, y={py[m]}, z={pz[m]}, t={pt[m]}")


def _next_legs(leg_done, k, leg, t_leg, T, cvx, cvy, active, table):
    """Members whose leg just ended start the next one (its interval length and velocity) or, after the
    last, go inactive (``active`` is updated in place). Returns the new k, leg, t_leg, T, cvx, cvy."""
    dur, cvx_all, cvy_all, n_int = table
    rows, N = np.arange(len(leg)), dur.shape[1] + 1
    t_leg = np.where(leg_done, t_leg + dur[rows, np.minimum(leg, N - 2)], t_leg)
    leg = leg + leg_done
    finished = leg_done & (leg == N - 1)
    active &= ~finished
    nxt = leg_done & ~finished
    li = np.minimum(leg, N - 2)
    k = np.where(leg_done, 0, k)
    T = np.where(nxt, dur[rows, li] / n_int, T)
    cvx = np.where(nxt, cvx_all[rows, li], cvx)
    cvy = np.where(nxt, cvy_all[rows, li], cvy)
    return k, leg, t_leg, T, cvx, cvy
