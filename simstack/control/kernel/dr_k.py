"""Dead reckoning's per-cycle step and its GPS fix over ``F``: one definition for both engines.

Why: :class:`simstack.control.dead_reckoning.DeadReckoning` is a view of the ``DR_*`` fields of
:mod:`simstack.control.kernel.fs_layout` (LMC metres, m/s, rad) and calls these; the compiled cycle
calls them too. The other state changes (dive, surfacing) are events only the Python flight
software makes, on the view.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.control.kernel.fs_layout import (AWAITING_DIVE, AWAITING_FIX, AWAITING_POSTFIX, DR_AOA, DR_AVG_ALPHA,
                                               DR_AVG_SPEED, DR_FIX_X, DR_FIX_Y, DR_FIXES, DR_LAST_DR_TIME,
                                               DR_MAX_SPEED, DR_MIN_PITCH, DR_SPEED, DR_STATE, DR_T_LAST_FIX,
                                               DR_WATER_ESTIMATES, DR_WATER_VX, DR_WATER_VY, DR_X, DR_Y,
                                               MISSION_START, UNDERWATER)
from simstack.jit import njit

__all__ = ["dr_step", "dr_fix"]

TWO_PI = 2.0 * math.pi


@njit
def dr_step(F: np.ndarray, dt: float, depth_prev: float, depth: float, pitch_prev: float, pitch: float,
            heading_prev: float, heading: float, use_cc: bool) -> None:
    """Integrate over the last cycle (``dt`` s) from its two ends' depth (m), pitch and heading (rad):
    the speed from the depth rate and pitch, the position from the mean heading (plus the water
    velocity estimate with current correction). Only under water or awaiting_dive: in the other
    states the glider is at the surface and takes its position from GPS."""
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
        F[DR_AVG_SPEED] = avg + (F[DR_AVG_ALPHA] * (v - avg) if avg > 0.0 else v)
    else:  # no depth change, pitch and depth rate disagree (an inflection), or too flat to trust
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


@njit
def dr_fix(F: np.ndarray, t: float, x: float, y: float, use_cc: bool) -> bool:
    """A valid GPS fix at LMC (``x``, ``y``) m at ``t`` s: the position goes on the fix. True if it
    was the first after a dive: then the water velocity is estimated from the fix minus the dead
    reckoned position over the time since the last fix before the dive (added to the old estimate
    with current correction on, which dead reckoning already included). Under water (a real glider
    cannot have a fix there) it is ignored."""
    st = F[DR_STATE]
    if st == UNDERWATER:
        return False
    first_after_dive = st == AWAITING_FIX
    if first_after_dive:
        dt = t - F[DR_T_LAST_FIX]
        F[DR_LAST_DR_TIME] = dt
        if dt > 0.0:
            dvx = (x - F[DR_X]) / dt
            dvy = (y - F[DR_Y]) / dt
            if use_cc:
                F[DR_WATER_VX] += dvx
                F[DR_WATER_VY] += dvy
            else:
                F[DR_WATER_VX] = dvx
                F[DR_WATER_VY] = dvy
            F[DR_WATER_ESTIMATES] += 1.0
        F[DR_FIX_X] = x
        F[DR_FIX_Y] = y
        F[DR_STATE] = AWAITING_POSTFIX
    elif st == MISSION_START:
        F[DR_STATE] = AWAITING_POSTFIX
    F[DR_X] = x
    F[DR_Y] = y
    F[DR_T_LAST_FIX] = t
    F[DR_FIXES] += 1.0
    return True if first_after_dive else False
