"""The glider's pitch as a damped oscillator about its static (trim) pitch: exact solutions.

Why a module of its own: the pitch is the one state of the driver with a
closed-form solution (a linear second-order system), which the sub-step
integrator (:mod:`drivers.integrator`) evaluates at each sub-step's middle and
end and which the stall-kink search evaluates between them. Keeping the
formulas here, over the oscillator's constants only, makes them testable
against the closed form on their own.

The static pitch is tan(pitch_s) = T1 V_bp + T2 battpos + T3
(:meth:`drivers.simdrvr.SimDriver` computes it from the motors); the pitch
follows it as pitch'' + 2 zeta wn pitch' + wn^2 (pitch - pitch_s) = 0.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.kernel import layout as L
from drivers.kernel import pitch_k

#: rad and rad/s: a free swing whose envelope is within these is snapped to the static pitch
#: (below a Slocum pitch sensor's resolution: comet logs 0.1 deg)
SNAP_PITCH_RAD = 5e-4
SNAP_RATE_RAD_S = 5e-5


class PitchOscillator:
    """pitch'' + 2 zeta wn pitch' + wn^2 (pitch - T(t)) = 0, solved exactly for a ramp or parabola T.

    ``wn_rad_s`` (natural frequency, rad/s; 0: the pitch jumps to the static
    pitch) and ``zeta`` (damping ratio < 1).
    """

    def __init__(self, wn_rad_s: float, zeta: float, P: np.ndarray | None = None) -> None:
        self.wn = wn_rad_s
        self.sigma = zeta * wn_rad_s  #: 1/s: the decay rate zeta wn
        #: rad/s: the damped frequency wn sqrt(1 - zeta^2)
        self.omega_d = wn_rad_s * math.sqrt(1.0 - zeta**2) if wn_rad_s > 0 else 0.0
        self.inv_omega_d = 1.0 / self.omega_d if self.omega_d > 0 else 0.0
        self.wn2 = wn_rad_s**2
        self.ramp_k = 2.0 * zeta / wn_rad_s if wn_rad_s > 0 else 0.0  #: s: a ramp's lag 2 zeta / wn
        self.snap_pitch_rad = SNAP_PITCH_RAD
        self.snap_rate_rad_s = SNAP_RATE_RAD_S
        #: the constants as :mod:`drivers.kernel.pitch_k` reads them (the driver's P, or its own)
        self.P = np.zeros(L.P_SIZE) if P is None else P
        self.P[L.OSC_SIGMA:L.SNAP_RATE + 1] = (self.sigma, self.omega_d, self.inv_omega_d, self.wn2, self.ramp_k,
                                                self.snap_pitch_rad, self.snap_rate_rad_s)

    def after_ramp(self, pitch: float, rate: float, t0: float, t1: float, h: float) -> tuple[float, float]:
        """(pitch, rate) after ``h`` s, the static pitch ramping t0 -> t1 (rad).

        With the ramp T(t) = t0 + c t (c = (t1 - t0) / h) the particular solution is
        T(t) - 2 zeta c / wn; the rest e obeys the free oscillator:
        e(h) = exp(-s h) (e0 cos(wd h) + (q0 + s e0) / wd sin(wd h)),
        q(h) = exp(-s h) (q0 cos(wd h) - (wn^2 e0 + s q0) / wd sin(wd h)), s = zeta wn,
        wd = wn sqrt(1 - zeta^2). Exact for any h (stable at any sub-step), and
        for the piecewise-linear static pitch of motors moving at constant speed.
        """
        return pitch_k.after_ramp(self.P, pitch, rate, t0, t1, h)

    def _particular(self, t0: float, tm: float, t1: float, h: float) -> tuple[float, float, float]:
        """(A, B, c2) of the particular solution P = A + B t + c2 t^2 for the static pitch T(t) =
        t0 + c1 t + c2 t^2 through t0, tm, t1 at 0, h/2, h (rad): B = c1 - 4 s c2 / wn^2,
        A = t0 - 2 (c2 + s B) / wn^2 (s = zeta wn). One definition for :meth:`after_parabola` and
        :meth:`parabola_nodes`."""
        return pitch_k.particular(self.P, t0, tm, t1, h)

    def after_parabola(self, pitch: float, rate: float, t0: float, tm: float, t1: float, h: float,
                       tau: float) -> tuple[float, float]:
        """(pitch, rate) after ``tau`` s, the static pitch a parabola through t0, tm, t1 at 0, h/2, h
        (rad; the trim pitch atan(linear) of motors at constant speed is not a ramp: a parabola
        makes the pitch third order in the sub-step).

        T(t) = t0 + c1 t + c2 t^2 has the particular solution P = A + B t + c2 t^2 with
        B = c1 - 4 s c2 / wn^2, A = t0 - 2 (c2 + s B) / wn^2 (s = zeta wn); the rest
        obeys the free oscillator (see :meth:`after_ramp`).
        """
        return pitch_k.after_parabola(self.P, pitch, rate, t0, tm, t1, h, tau)

    def free_swing(self, pitch: float, rate: float, t: float, h: float) -> tuple[float, float, float, float]:
        """(pitch, rate) after ``h`` and after ``2 h`` s about a constant static pitch ``t`` (rad):
        ``after_ramp(pitch, rate, t, t, h)`` and then ``after_ramp`` on from there, bit for bit.

        Why: the integrator takes a settling swing's middle and end node this way; both halves have
        the same length, so exp, cos and sin are taken once. The arithmetic is after_ramp's with
        its ramp c = (t - t) / h = 0.0 and lag ramp_k c = 0.0, term for term (subtracting 0.0
        included: it keeps the signs of zeros as after_ramp does).
        """
        return pitch_k.free_swing(self.P, pitch, rate, t, h)

    def parabola_nodes(self, pitch: float, rate: float, t0: float, tm: float, t1: float,
                       h: float) -> tuple[float, float, float, float]:
        """(pitch, rate) at ``h / 2`` and at ``h``: ``after_parabola(..., h, 0.5 * h)`` and
        ``after_parabola(..., h, h)`` bit for bit, the parabola's coefficients computed once."""
        return pitch_k.parabola_nodes(self.P, pitch, rate, t0, tm, t1, h)

    def snap_envelope(self, e: float, q: float) -> float:
        """The free swing's envelope over the snap tolerances (> 1: keep integrating it), for the
        rest ``e`` = pitch - static pitch (rad) and its rate ``q`` (rad/s).

        With the static pitch constant, e and q swing as exp(-s t) (C cos(wd t) + D sin(wd t));
        e^2 + ((q + s e) / wd)^2 and q^2 + ((wn^2 e + s q) / wd)^2 are then exactly
        exp(-2 s t) times constants: the envelope decays smoothly, so the instant it crosses
        the tolerances can be found (:meth:`time_to_snap`) and does not depend on where
        sub-steps end.
        """
        return pitch_k.snap_envelope(self.P, e, q)

    def time_to_snap(self, e: float, q: float) -> float:
        """Seconds until the free swing's envelope is within the snap tolerances (0: now)."""
        return pitch_k.time_to_snap(self.P, e, q)
