"""The heading autopilot and the pitch servo against their closed forms.

Why: both engines call the one definition (:mod:`simstack.control.kernel.autopilot_k`) through the
views of :mod:`simstack.control.autopilot`; these check that definition against the control laws
the module documents: c_fin = Kp e + Ki int(e) dt - Kd r clipped to +-fin_max, the integral held
while frozen or saturated, one integral per direction; the servo's step gain x error clipped to
the step and the battery limits, only with the motors at rest, held after settling in mode 2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from simstack.control.autopilot import HeadingAutopilot, PitchServo, wrap_pi
from simstack.control.kernel import fs_layout as L


def test_wrap_pi_is_the_half_open_interval():
    for a in (0.0, 1.0, -1.0, 3.0 * math.pi, -3.0 * math.pi, 7.5, -7.5, math.pi, -math.pi):
        w = wrap_pi(a)
        assert -math.pi < w <= math.pi
        assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12) and \
            math.isclose(math.sin(w), math.sin(a), abs_tol=1e-12)


def test_the_fin_is_the_pid_with_one_integral_per_direction():
    kp, ki, kd, fmax = 0.8, 0.01, 1.5, 0.47
    ap = HeadingAutopilot(kp, ki, kd, fmax, deadband=0.02)
    dive = climb = 0.0
    rng = np.random.default_rng(3)
    for _ in range(200):
        e = float(rng.uniform(-0.3, 0.3))
        r = float(rng.normal(0.0, 0.01))
        climbing = bool(rng.random() < 0.5)
        mh = float(rng.uniform(0.0, 2.0 * math.pi))
        u = ap.fin(mh + e, mh, r, 4.0, False, climbing)
        ee = 0.0 if abs(e) < 0.02 else e
        integral = climb if climbing else dive
        want = kp * ee + ki * integral - kd * r
        assert u == pytest.approx(max(-fmax, min(fmax, want)), abs=1e-12)
        if abs(want) < fmax:  # no wind-up while saturated
            if climbing:
                climb += ee * 4.0
            else:
                dive += ee * 4.0
        assert (ap.ints[0], ap.ints[1]) == pytest.approx((dive, climb), abs=1e-12)
    ap.fin(1.0, 0.9, 0.0, 4.0, True, False)  # frozen (inflection holdoff): the integral holds
    assert ap.ints[0] == pytest.approx(dive, abs=1e-12)
    assert ap.fin(0.1, 2.0 * math.pi, 0.0, 0.0, True) == pytest.approx(kp * 0.1 + ki * dive, abs=1e-9)  # across north
    ap.reset()
    assert list(ap.ints) == [0.0, 0.0] and ap.F[L.AP_INT_DIVE] == 0.0


def test_the_servo_steps_toward_the_pitch_within_its_limits():
    sv = PitchServo(0.6, 0.05, 0.2, -0.6, 0.9)
    assert sv.battpos(0.3, 0.1, 0.0, 0.5, True, False) == pytest.approx(0.6 * 0.2)  # gain x error
    assert sv.battpos(0.9, 0.0, 0.0, 0.5, True, False) == pytest.approx(0.2)  # the step clipped
    assert sv.battpos(0.9, 0.0, 0.85, 0.5, True, False) == pytest.approx(0.9)  # the battery limit
    assert sv.battpos(-0.9, 0.0, -0.55, 0.5, True, False) == pytest.approx(-0.6)
    assert sv.battpos(0.3, 0.1, 0.0, 0.5, False, False) == 0.5  # motors moving: held
    assert not sv.settled
    assert sv.battpos(0.3, 0.28, 0.0, 0.5, True, True) == 0.5 and sv.settled  # inside the deadband
    assert sv.battpos(0.3, -0.3, 0.0, 0.5, True, True) == 0.5  # mode 2: held once settled
    assert sv.battpos(0.3, -0.3, 0.0, 0.5, True, False) == pytest.approx(0.2)  # mode 3 servos on
