"""Dead reckoning as a Slocum glider does it: depth rate and pitch, compass, GPS fixes.

A glider has no speed sensor. Under water it takes its horizontal speed
through water from the depth rate and the measured pitch,

    m_speed = |dz/dt| / tan(|m_pitch| + u_angle_of_attack),

i.e. it takes the body axis, tilted by an *assumed* angle of attack, for the
flight path. With ``u_angle_of_attack`` 0 (simstack's default) the body axis
is taken for the path; the true path is tilted from the body by the true
angle of attack, so the speed is biased -- the reason the paper's DR speed
(0.342 m/s) differs from the true one (0.382 m/s). The error is not added
here: it arises from the driver's physics. (comet's own logs obey
m_speed = |m_depth_rate| / tan(|m_pitch| + |u_angle_of_attack|) to 1e-7 with
|u_angle_of_attack| 0.042-0.050 rad; a path steeper than the body, as the
Merckelbach flight model has it, makes the zero-AoA estimate too *fast*.)

Position: m_x_lmc += (m_speed sin(heading) + cc * m_water_vx) dt (likewise y
with cos), heading from the compass, cc = ``u_use_current_correction``.

States (``x_dr_state``, as on real gliders)::

    0 mission_start -> (first fix) 3 awaiting_postfix -> 4 awaiting_dive
    4 awaiting_dive -> (deeper than u_dive_depth_underwater) 1 underwater
    1 underwater -> (a surface behaviour reaches the surface) 2 awaiting_fix
    2 awaiting_fix -> (first fix) 3 awaiting_postfix -> ... -> 4

The water velocity is estimated at the first fix after a dive: the fix minus
the dead-reckoned position at that moment, over the time since the last fix
before the dive (the whole interval in which dead reckoning did not see the
current: under water and the surface drift before the fix). With current
correction on, dead reckoning already included the old estimate, so the
difference is added to it (``m_water_delta_vx`` on real gliders).

The state lives in the flight software's array ``F`` (the ``DR_*`` fields of
:mod:`simstack.control.kernel.fs_layout`); :class:`DeadReckoning` is a view of it whose per-cycle
step and fix are the compiled cycle's own functions (:mod:`simstack.control.kernel.dr_k`).
"""

from __future__ import annotations

import numpy as np

from simstack.control.kernel import fs_layout as L
from simstack.control.kernel.dr_k import dr_fix, dr_step
from simstack.control.kernel.fs_layout import AWAITING_DIVE, AWAITING_FIX, AWAITING_POSTFIX, MISSION_START, UNDERWATER
from simstack.control.kernel.state_table import Viewed, attach, bind

__all__ = ["DeadReckoning", "MISSION_START", "UNDERWATER", "AWAITING_FIX", "AWAITING_POSTFIX",
           "AWAITING_DIVE"]


class DeadReckoning(Viewed):
    """The glider's own position estimate (LMC metres) and water-velocity estimate: a view of ``F``.

    ``min_pitch_rad``: below this |pitch| the depth-rate speed would blow up;
    the speed is then 0, as it is when the depth did not change or pitch and
    depth rate disagree (mid-inflection) -- comet's logs show m_speed = 0 in
    those cycles, not a held value.
    ``max_speed_mps`` caps the estimate. ``angle_of_attack_rad``: the angle
    of attack the estimate assumes (``u_angle_of_attack``, its magnitude is
    added to |pitch|). ``avg_alpha`` is the weight of a new
    speed in the running mean ``m_avg_speed`` that steering against the
    current uses. ``F``: the flight software's state array (a new one if None).
    The attributes (``x``, ``y``, ``state``, ``speed`` ...) are the ``DR_*`` fields of ``F``.
    """

    __slots__ = ("F", "_Fitem")

    def __init__(self, min_pitch_rad: float = 0.05, max_speed_mps: float = 1.0,
                 avg_alpha: float = 0.05, angle_of_attack_rad: float = 0.0, F: np.ndarray | None = None) -> None:
        attach(self, np.zeros(L.F_SIZE) if F is None else F)
        self.F[L.DR_X:L.DR_AOA + 1] = 0.0
        self.state = MISSION_START
        self.min_pitch = float(min_pitch_rad)
        self.max_speed = float(max_speed_mps)
        self.avg_alpha = float(avg_alpha)
        self.aoa = abs(float(angle_of_attack_rad))

    # ------------------------------------------------------------------ per cycle
    def step(self, dt: float, depth_prev: float, depth: float, pitch_prev: float, pitch: float,
             heading_prev: float, heading: float, at_surface: bool, use_cc: bool) -> None:
        """Integrate over the last cycle (``dt`` s) from the two ends' sensor readings
        (:func:`simstack.control.kernel.dr_k.dr_step`; ``at_surface`` is not used)."""
        dr_step(self.F, dt, depth_prev, depth, pitch_prev, pitch, heading_prev, heading, use_cc)

    # ------------------------------------------------------------------ events
    def dived(self) -> None:
        """awaiting_dive -> underwater (the glider has left the surface)."""
        if self.state == AWAITING_DIVE:
            self.state = UNDERWATER

    def surfaced(self, t: float) -> None:
        """A surface behaviour reached the surface: remember where DR thinks it is."""
        self.surf_x, self.surf_y, self.t_surf = self.x, self.y, t
        self.state = AWAITING_FIX

    def ready_to_dive(self) -> None:
        """The surface behaviour (or prepare_to_dive) is done: awaiting_dive."""
        if self.state in (MISSION_START, AWAITING_FIX, AWAITING_POSTFIX):
            self.state = AWAITING_DIVE

    def fix(self, t: float, x: float, y: float, use_cc: bool) -> bool:
        """A valid GPS fix at LMC (x, y). Returns True if it was the first after a dive
        (:func:`simstack.control.kernel.dr_k.dr_fix`); under water it is ignored."""
        return dr_fix(self.F, t, x, y, use_cc)


bind(DeadReckoning, L.FS, "dr")
