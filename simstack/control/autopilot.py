"""Dynamic control: heading on the fin, pitch on the battery, buoyancy on the pump.

What the behaviours ask for (a heading, a pitch mode and value, a pump volume)
becomes motor commands here, as in the glider's ``control`` layer:

* heading: a PID on the compass error, c_fin = Kp e + Ki int(e) dt - Kd r
  (``u_hd_fin_ap_gain`` / ``_igain`` / ``_dgain``, r the heading rate), clipped
  to +-``f_fin_safety_max``; the integrator stops while the fin is saturated
  (no wind-up) and is cleared when the heading owner changes. It keeps one
  integral for dives and one for climbs: a glider that flies heeled (comet
  hangs ~10 deg to port) turns one way diving and the other way climbing, so
  the fin trim flips at every inflection; one shared integral would have to
  unwind and wind up again on every leg.
* pitch: ``use_pitch`` 1 puts the battery where the value says (in);
  3 servos on the pitch (rad): whenever the battery and the pump are at rest,
  the pitch is steady (changed less than ``u_pitch_ap_steady`` over the last
  cycle) and |c_pitch - m_pitch| exceeds ``u_pitch_ap_deadband``, the battery moves by
  ``u_pitch_ap_gain`` x error (at most ``u_pitch_max_delta_battpos``); 2 does
  the same until the pitch is first within the deadband, then holds (the
  glider's "set once from the curve").
* buoyancy: ``use_bpump`` 2 commands the pump volume (cc), clipped to
  +-``f_ballast_pumped_safety_max`` (so -1000 / 1000 mean "full").

Overshoot at an inflection is not modelled here: it arises from the pump's
travel time in the driver.

The state lives in the flight software's array ``F`` (the ``AP_*`` / ``SV_*`` fields of
:mod:`simstack.control.kernel.fs_layout`); the classes here are views of it whose per-cycle
steps are the compiled cycle's own functions (:mod:`simstack.control.kernel.autopilot_k`).
"""

from __future__ import annotations

import numpy as np

from simstack.control.kernel import fs_layout as L
from simstack.control.kernel.autopilot_k import ap_fin, ap_reset, servo_battpos, wrap_pi
from simstack.control.kernel.state_table import Viewed, attach, bind

__all__ = ["HeadingAutopilot", "PitchServo", "wrap_pi"]


class HeadingAutopilot(Viewed):
    """PID from heading error to fin angle (rad), with one integral for dives and one for climbs:
    a view of ``F`` (a new one if None; ``F[AP_OWNER]``: the heading owner the integrals belong to)."""

    __slots__ = ("F", "_Fitem")

    def __init__(self, kp: float, ki: float, kd: float, fin_max: float, deadband: float = 0.0,
                 F: np.ndarray | None = None) -> None:
        attach(self, np.zeros(L.F_SIZE) if F is None else F)
        self.kp, self.ki, self.kd = float(kp), float(ki), float(kd)
        self.fin_max = float(fin_max)
        self.deadband = float(deadband)
        self.reset()
        self.F[L.AP_OWNER] = L.NO_OWNER

    @property
    def ints(self) -> np.ndarray:
        """[dive, climb] integrals of the heading error (rad s): a view of ``F``."""
        return self.F[L.AP_INT_DIVE:L.AP_INT_CLIMB + 1]

    def reset(self) -> None:
        ap_reset(self.F)

    def fin(self, c_heading: float, m_heading: float, hdg_rate: float, dt: float, freeze: bool,
            climbing: bool = False) -> float:
        """The fin command for this cycle; ``freeze`` holds the integrator (inflection holdoff);
        ``climbing`` selects the climb integral (else the dive one)."""
        return ap_fin(self.F, c_heading, m_heading, hdg_rate, dt, freeze, climbing)


class PitchServo(Viewed):
    """The battery position that gives a commanded pitch (use_pitch 2 and 3): a view of ``F``."""

    __slots__ = ("F", "_Fitem")

    def __init__(self, gain_in_per_rad: float, deadband_rad: float, max_step_in: float,
                 lo_in: float, hi_in: float, F: np.ndarray | None = None) -> None:
        attach(self, np.zeros(L.F_SIZE) if F is None else F)
        self.gain = float(gain_in_per_rad)
        self.deadband = float(deadband_rad)
        self.max_step = float(max_step_in)
        self.lo, self.hi = float(lo_in), float(hi_in)
        self.settled = False

    def battpos(self, c_pitch: float, m_pitch: float, m_battpos: float, c_battpos: float,
                motors_idle: bool, once: bool) -> float:
        """The new c_battpos (in): move only when the motors rest and the error is outside the deadband."""
        return servo_battpos(self.F, c_pitch, m_pitch, m_battpos, c_battpos, motors_idle, once)


bind(HeadingAutopilot, L.FS, "ap")
bind(PitchServo, L.FS, "servo")
