"""Environment sampling: the true current along the glider's track, from a plan of one field call.

Why: a scalar ``CurrentField.velocity`` call costs tens of µs (the paper's jet
is ~30 numpy operations), as much as a vectorised call on 16 points. So the
driver plans: it predicts its own track ``current_plan_s`` ahead (present
glide, heading and turn rate, depth clamped to the surface and seafloor) at
``current_plan_points`` times, evaluates the field there in ONE vectorised
call, and takes the current at each sub-step's midpoint time by linear
interpolation along that plan; the same call evaluates every point
``PLAN_DZ_M`` deeper too, so the plan carries the current's depth gradient and
corrects for the glider being off the planned depth (first order: exact for
the paper's wind layer, which varies 0.5 m/s over 15 m). The plan is redone
when it runs out or when the true state leaves it by more than
``current_tol_z_m`` in depth or ``current_tol_xy_m`` horizontally: in steady
flight one field call per minute, around inflections a few. A uniform current
is exact whatever the plan.

:class:`CurrentSampling` is a mixin of :class:`drivers.simdrvr.SimDriver`
(it reads the true state and sets ``uc`` / ``vc``, the true current, m/s east /
north). The seafloor (``water_depth_m``) and the GPS are sampled in
:mod:`drivers.simdrvr` and :mod:`drivers.sensing`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from drivers.kernel import layout as L

from drivers.kernel import current_k
from drivers.kernel.layout import PLAN_DZ_M

__all__ = ["PLAN_DZ_M", "CurrentSampling", "answer_plan"]


def answer_plan(field: Any, PLAN: np.ndarray) -> None:
    """Answer the re-plan request in ``PLAN`` (its rows PLAN_RX .. PLAN_RT, written by
    :func:`drivers.kernel.current_k.plan_current`) with the field's own vectorised call: the track, then
    the same points ``PLAN_DZ_M`` deeper. The field's EnvironmentLimit (points out of its grid or time
    span) propagates."""
    xs, ys, zs, ts = PLAN[L.PLAN_RX], PLAN[L.PLAN_RY], PLAN[L.PLAN_RZ], PLAN[L.PLAN_RT]
    u, v = field.velocity(np.concatenate((xs, xs)), np.concatenate((ys, ys)),
                          np.concatenate((zs, zs + PLAN_DZ_M)), np.concatenate((ts, ts)))
    n = len(xs)
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    PLAN[L.PLAN_AU0], PLAN[L.PLAN_AU1] = u[:n], u[n:]
    PLAN[L.PLAN_AV0], PLAN[L.PLAN_AV1] = v[:n], v[n:]
    PLAN[L.PLAN_REQ, 0] = L.REQ_ANSWERED


class CurrentSampling:
    """The current plan (``PLAN``) and the current at a sub-step's midpoint from it
    (:mod:`drivers.kernel.current_k`); the field's own call made here when a re-plan asks for it."""

    def _count_uniform(self, points0: int) -> None:
        """A UniformCurrent counts the points of the plans made without its call (``velocity`` would)."""
        if self.P[L.FIELD_KIND] == 0.0:
            self._field.calls += self.current_points - points0

    def _plan_current(self) -> None:
        """Predict the track ``current_plan_s`` ahead and take the current along it (one field call,
        which also takes every point ``PLAN_DZ_M`` m deeper: the depth gradient along the track)."""
        D, P, PLAN = self.D, self.P, self.PLAN
        points0 = self.current_points
        if current_k.plan_current(D, P, PLAN) == L.NEED_PLAN:
            answer_plan(self._field, PLAN)
            current_k.plan_current(D, P, PLAN)
        self._count_uniform(points0)

    def _current_at(self, t_mid: float, t_now: float, z_mid: float) -> None:
        """(uc, vc) at ``t_mid`` and true depth ``z_mid`` from the plan; re-plan if it ran out
        or the truth left it by more than the tolerances."""
        if current_k.needs_plan(self.D, self.P, self.PLAN, t_mid, t_now):
            self._plan_current()
        current_k.interpolate(self.D, self.P, self.PLAN, t_mid, z_mid)
