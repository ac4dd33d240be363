"""Dead reckoning compiled: :meth:`simstack.control.dead_reckoning.DeadReckoning.step` over ``F``.

Why: the per-cycle position estimate runs in every cycle the compiled loop flies; the state
changes (dive, surfacing, fix) are events the Python flight software makes (the cycle kernel
wakes it), so only the integration step lives here. Same floating-point operations, same order,
on the ``DR_*`` fields of :mod:`simstack.control.kernel.fs_layout` (LMC metres, m/s, rad).
"""

from __future__ import annotations

import math

import numpy as np

from simstack.control.dead_reckoning import AWAITING_DIVE, UNDERWATER
from simstack.control.kernel.fs_layout import (DR_AOA, DR_AVG_ALPHA, DR_AVG_SPEED, DR_MAX_SPEED, DR_MIN_PITCH,
                                               DR_SPEED, DR_STATE, DR_WATER_VX, DR_WATER_VY, DR_X, DR_Y)
from simstack.jit import njit

__all__ = ["dr_step"]

TWO_PI = 2.0 * math.pi


@njit
def dr_step(F: np.ndarray, dt: float, depth_prev: float, depth: float, pitch_prev: float, pitch: float,
            heading_prev: float, heading: float, use_cc: bool) -> None:
    """DeadReckoning.step over the last cycle (``dt`` s) from its two ends' depth (m), pitch and
    heading (rad): the speed from the depth rate and pitch, the position from the mean heading
    (plus the water velocity estimate with current correction). Only under water or awaiting_dive.
    (``at_surface`` of the Python method is not used there, so it is not passed.)"""
    st = F[DR_STATE]
    if (st != UNDERWATER and st != AWAITING_DIVE) or dt <= 0.0:
        return
    w = (depth - depth_prev) / dt
    p = 0.5 * (pitch + pitch_prev)
    ap = -p if p < 0.0 else p
    if ap >= F[DR_MIN_PITCH] and w * p < 0.0:  # nose down and sinking, or nose up and rising
        v = (-w if w < 0.0 else w) / math.tan(ap + F[DR_AOA])
        if v > F[DR_MAX_SPEED]:
            v = F[DR_MAX_SPEED]
        avg = F[DR_AVG_SPEED]
        # Python: avg_speed += (alpha * (v - avg_speed) if avg_speed > 0.0 else v)
        F[DR_AVG_SPEED] = avg + (F[DR_AVG_ALPHA] * (v - avg) if avg > 0.0 else v)
    else:
        v = 0.0
    F[DR_SPEED] = v
    d = heading - heading_prev
    if d > math.pi:
        d -= TWO_PI
    elif d < -math.pi:
        d += TWO_PI
    h = heading_prev + 0.5 * d
    vx = v * math.sin(h)
    vy = v * math.cos(h)
    if use_cc:
        vx += F[DR_WATER_VX]
        vy += F[DR_WATER_VY]
    F[DR_X] += vx * dt
    F[DR_Y] += vy * dt
