"""The sub-step integrator: one ``advance`` of the truth as sub-steps that end at every kink.

Each sub-step (:func:`drivers.kernel.substeps_k.substep`): motors to the midpoint and the end, pitch
there (the exact oscillator, :mod:`drivers.kernel.pitch_k`), glide at the midpoint
(:mod:`drivers.kernel.glide_k`); in steady flight heading and position with the midpoint velocity
(the chord of a steady turn exact), in the steady glide's transients Simpson's rule on the start,
middle and end, with the dynamic model RK4 (:mod:`drivers.kernel.dynamic_k`). Sub-steps end at the
surface or the seafloor, where a motor stops, where B crosses zero, where the pitch crosses a stall
kink and where the pitch swing may be snapped: so the truth converges with the sub-step
(``tests/test_drivers_convergence.py``).

Sub-step lengths: while a motor moves at most ``max_substep_s`` (the buoyancy and pitch change);
while the pitch swings out and the dynamic glide relaxes, at most ``max_dynamic_step_s``; in steady
flight at most ``max_steady_step_s``.

:class:`SubStepIntegrator` is a mixin of :class:`drivers.simdrvr.SimDriver`.
"""

from __future__ import annotations

import math

from drivers.current_sampling import answer_plan
from drivers.kernel import layout as L
from drivers.kernel import substeps_k

TWO_PI = 2.0 * math.pi


class SubStepIntegrator:
    """``_integrate(h)``: the sub-step loop over the driver's state arrays."""

    def _integrate(self, h_total: float) -> None:
        """Sub-steps over ``h_total`` s (current from the plan at each sub-step's midpoint); a re-plan
        that needs the field's own call is answered and its sub-step flown again from its start."""
        D, P, TA, TF, PLAN = self.D, self.P, self.TA, self.TF, self.PLAN
        points0 = self.current_points
        if P[L.FIELD_KIND] == 0.0:  # a UniformCurrent: every re-plan is the kernel's own
            substeps_k.integrate(D, P, TA, TF, PLAN, h_total)
            self._count_uniform(points0)
            return
        rem = h_total
        while rem > 1e-9:
            d0, p0 = D.copy(), PLAN[:L.PLAN_ROWS].copy()
            h = substeps_k.substep(D, P, TA, TF, PLAN, rem)
            if h < 0.0:
                answer_plan(self._field, PLAN)
                D[:] = d0
                PLAN[:L.PLAN_ROWS] = p0
                continue
            rem -= h
        D[L.PITCH] = D[L.PITCH_END]
        self._count_uniform(points0)
