"""TRAVELTIME for many elements at once: the planner's edge costs, vectorised over elements.

The scheme, the evaluation points and the counts are those of ``traveltime.element_travel_time``
(tests check equality); see ``simstack.planner.traveltime`` for the scheme.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from simstack.ocean.base import CurrentField
from simstack.planner.traveltime import (
    DEFAULT_DEPTH_PROFILE,
    N_SEGMENTS_EDGE,
    SPEED_TOL,
    TIME_PASSES,
    Accuracy,
    n_passes,
)


@dataclass
class BatchTravelTimeResult:
    """Travel times of many elements at once (the planner's edge costs).

    ``t_travel_s`` (m,) with ``inf`` where impassable, ``passable`` (m,),
    ``current_calls`` the total current-model points evaluated, ``n_iterations``
    the vectorised steps taken (the Python-level loop count).
    """

    t_travel_s: np.ndarray
    passable: np.ndarray
    current_calls: int
    n_iterations: int = 0


def batch_element_travel_times(
    field: CurrentField,
    x0_m: ArrayLike,
    x1_m: ArrayLike,
    t0_s: ArrayLike,
    v_mps: float,
    climb_to_m: float,
    dive_to_m: float,
    n_segments: int = N_SEGMENTS_EDGE,
    *,
    depth_profile: str = DEFAULT_DEPTH_PROFILE,
    time_passes: int = TIME_PASSES,
    **accuracy: float,
) -> BatchTravelTimeResult:
    """``element_travel_time`` for m elements at once, vectorised over elements.

    Same scheme, same evaluation points, same counts as the scalar function
    (tests check equality); every element runs its own step-size control, so
    the loop runs until the slowest element is done. ``x0_m``, ``x1_m``: (m, 2);
    ``t0_s``: (m,) or scalar. Headings are not recorded (the planner needs times).
    ``accuracy``: the keywords of :class:`Accuracy`.
    """
    x0 = np.asarray(x0_m, dtype=float).reshape(-1, 2)
    x1 = np.asarray(x1_m, dtype=float).reshape(-1, 2)
    m = len(x0)
    if x1.shape != x0.shape:
        raise ValueError(f"x0_m and x1_m must have the same shape (m, 2), got {x0.shape} and {x1.shape}")
    t0 = np.broadcast_to(np.asarray(t0_s, dtype=float), (m,)).copy()
    acc = Accuracy(**accuracy)
    if not (isinstance(n_segments, (int, np.integer)) and n_segments >= 1):
        raise ValueError(f"n_segments must be an integer >= 1, got {n_segments!r}")
    V = float(v_mps)
    if not (math.isfinite(V) and V > 0):
        raise ValueError(f"vehicle speed v_mps must be positive and finite, got {v_mps!r}")
    zc, zd = float(climb_to_m), float(dive_to_m)
    if not (math.isfinite(zc) and math.isfinite(zd)):
        raise ValueError(f"depths must be finite, got climb_to {climb_to_m!r}, dive_to {dive_to_m!r}")
    npass = n_passes(field, zc, zd, depth_profile, time_passes)
    calls0 = field.calls
    b = _Batch(field, x0, x1, t0, V, zc, zd, int(n_segments), acc, npass)
    while True:
        b.start_segments()
        a = np.flatnonzero(b.active)
        if a.size == 0:
            break
        b.iters += 1
        b.step(a)
    tt = np.where(b.passable, b.t, math.inf)
    return BatchTravelTimeResult(tt, b.passable, field.calls - calls0, b.iters)


class _Batch:
    """The state of m elements stepped together (arrays of m), one attribute per quantity of the
    scalar ``_segment``/``_segment_pass``, so each vectorised line reads as its scalar twin."""

    def __init__(self, field, x0, x1, t0, V, zc, zd, n, acc: Accuracy, npass) -> None:
        m = len(x0)
        self.field, self.t0, self.V, self.zc, self.n, self.acc, self.npass = field, t0, V, zc, n, acc, npass
        D = x1 - x0
        self.dx, self.dy = D[:, 0].copy(), D[:, 1].copy()
        elen = np.sqrt(self.dx * self.dx + self.dy * self.dy)
        if np.any(elen == 0.0):
            raise ValueError(f"element of zero length at index {int(np.argmax(elen == 0.0))}")
        self.ex, self.ey = self.dx / elen, self.dy / elen
        self.seg_len = elen / n
        self.dz = zd - zc
        self.V2 = V * V
        self.px, self.py = x0[:, 0].copy(), x0[:, 1].copy()
        self.k = np.zeros(m)  # segment index (float for the fraction arithmetic)
        self.s = np.zeros(m)
        self.t = np.zeros(m)  # element-local time (s)
        self.h = np.full(m, float(acc.h0))
        self.cu, self.cv, self.vs = np.zeros(m), np.zeros(m), np.zeros(m)
        self.active = np.ones(m, dtype=bool)
        self.passable = np.ones(m, dtype=bool)
        self.need_start = np.ones(m, dtype=bool)
        self.pas = np.zeros(m, dtype=np.int64)  # pass of the current segment (0: depth linear in distance)
        self.tau0 = np.zeros(m)  # local time at the segment start (s)
        self.t_dive = np.ones(m)  # dive duration the time-linear pass runs the depth over (s)
        self.cu0, self.cv0, self.vs0 = np.zeros(m), np.zeros(m), np.zeros(m)  # current at the segment start
        self.iters = 0

    def speed(self, u, v, exa, eya):
        """``path_speed`` over arrays."""
        cp = exa * u + eya * v
        disc = cp * cp + self.V2 - (u * u + v * v)
        with np.errstate(invalid="ignore"):
            out = cp + np.sqrt(disc)
        out[disc < 0.0] = -math.inf
        out[(out >= 0.0) & (out <= SPEED_TOL * self.V)] = 0.0  # rounding residue: see SPEED_TOL
        return out

    def next_pass(self, i) -> None:
        """Restart the segments of elements i at their start for the next pass."""
        self.pas[i] += 1
        self.t[i] = self.tau0[i]
        self.s[i] = 0.0
        self.h[i] = self.acc.h0
        self.cu[i], self.cv[i], self.vs[i] = self.cu0[i], self.cv0[i], self.vs0[i]

    def start_segments(self) -> None:
        """The current at the start of every segment just begun; a track not held there is impassable."""
        idx = np.flatnonzero(self.need_start)
        if not idx.size:
            return
        f0 = self.k[idx] / self.n
        u, v = self.field.velocity(self.px[idx] + f0 * self.dx[idx], self.py[idx] + f0 * self.dy[idx], self.zc,
                                   self.t0[idx] + self.t[idx])
        self.cu[idx], self.cv[idx] = u, v
        vs_i = self.speed(u, v, self.ex[idx], self.ey[idx])
        self.vs[idx] = vs_i
        self.cu0[idx], self.cv0[idx], self.vs0[idx] = u, v, vs_i
        self.tau0[idx] = self.t[idx]
        self.need_start[idx] = False
        bad = idx[~(vs_i > 0.0)]
        self.passable[bad] = False
        self.active[bad] = False

    def step(self, a) -> None:
        """One sub-segment step of the active elements ``a`` (``_segment_pass``'s loop body)."""
        acc, npass, pas, tau0, t_dive = self.acc, self.npass, self.pas, self.tau0, self.t_dive
        sa, ha, ka = self.s[a], self.h[a], self.k[a]
        last = ha >= 1.0 - sa
        hs = np.where(last, 1.0 - sa, ha)
        s_end = np.where(last, 1.0, sa + hs)
        ds = hs * self.seg_len[a]
        vsa = self.vs[a]
        ta = self.t[a]
        f = (ka + s_end) / self.n
        tr = ta + ds / vsa
        z = self.zc + self.dz * s_end
        if npass > 1:
            tp = pas[a] > 0
            z[tp] = self.zc + self.dz * np.minimum(1.0, (tr[tp] - tau0[a][tp]) / t_dive[a][tp])
        eu, ev = self.field.velocity(self.px[a] + f * self.dx[a], self.py[a] + f * self.dy[a], z, self.t0[a] + tr)
        exa, eya = self.ex[a], self.ey[a]
        v_end = self.speed(eu, ev, exa, eya)
        cua, cva = self.cu[a], self.cv[a]
        mu, mv = 0.5 * (cua + eu), 0.5 * (cva + ev)
        v_impr = self.speed(mu, mv, exa, eya)
        ok = (v_end > 0.0) & (v_impr > 0.0)
        bad = a[~ok]
        retry = bad[:0]
        if npass > 1:  # a pass that cannot hold the track hands on the still-water duration
            retry = bad[pas[bad] < npass - 1]
            bad = bad[pas[bad] >= npass - 1]
        self.passable[bad] = False
        self.active[bad] = False
        du, dv = eu - cua, ev - cva
        with np.errstate(invalid="ignore"):
            err = np.maximum(np.abs(vsa - v_impr), 0.5 * np.sqrt(du * du + dv * dv))
            with np.errstate(divide="ignore"):
                hn = np.maximum(acc.h_min, np.minimum(acc.h_max, acc.tau * hs * np.sqrt(acc.eps / err)))
        hn[err == 0.0] = acc.h_max
        self.h[a] = hn
        if retry.size:
            t_dive[retry] = self.seg_len[retry] / self.V
            self.next_pass(retry)
        accept = ok & ((err < acc.eps) | (hn == acc.h_min))
        aa = a[accept]
        self.t[aa] = ta[accept] + ds[accept] / v_impr[accept]
        self.cu[aa], self.cv[aa], self.vs[aa] = eu[accept], ev[accept], v_end[accept]
        self.s[aa] = s_end[accept]
        self.end_segments(aa[last[accept]])

    def end_segments(self, done_seg) -> None:
        """Segments just flown to their end: the next pass, the next segment, or the element is done."""
        if self.npass > 1 and done_seg.size:
            more = self.pas[done_seg] < self.npass - 1
            again = done_seg[more]
            self.t_dive[again] = self.t[again] - self.tau0[again]
            self.next_pass(again)
            done_seg = done_seg[~more]
            self.pas[done_seg] = 0
        if done_seg.size:
            self.k[done_seg] += 1.0
            self.s[done_seg] = 0.0
            self.h[done_seg] = self.acc.h0
            fin = done_seg[self.k[done_seg] >= self.n]
            self.active[fin] = False
            self.need_start[done_seg[self.k[done_seg] < self.n]] = True
