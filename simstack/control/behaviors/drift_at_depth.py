"""drift_at_depth: hold a depth with the buoyancy pump alone (a virtual mooring, a drift).

The glider dives at full pump to ``target_depth``, then holds it: the pump
command is an estimate of the neutral volume plus corrections for the depth
error and the depth rate (a PID on the pump, the only actuator that moves the
glider vertically when it is not gliding). The pitch is held at
``pitch_value`` (``use_pitch`` 3: servo, rad; 0 -- level -- by default), so
there is no glide and no way on. Done after ``stop_when_hover_for`` s within
``target_deadband`` of the target (< 0: never); ``end_action`` 2 waits for
the start condition again. ``bpump_*`` and ``depth_*`` gains of the firmware
are accepted: simstack's controller is its own, tuned to hold +-2 m.
"""

from __future__ import annotations

from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind

__all__ = ["DriftAtDepth"]

_KP = 40.0    # cc per m of depth error
_KD = 1500.0  # cc per m/s of depth rate
_KI = 0.2     # cc per m s (the neutral volume is learnt)


class DriftAtDepth(Behavior):
    name = "drift_at_depth"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        g = self.args.get
        self.target = float(g("target_depth", 10.0))
        self.band = max(float(g("target_deadband", 5.0)), 0.1)
        self.hover_for = float(g("stop_when_hover_for", 600.0))
        self.end_action = int(g("end_action", 0))
        self.use_pitch = int(g("use_pitch", 3))
        self.pitch = float(g("pitch_value", 0.0))
        self.neutral = 0.0
        self.z_prev = 0.0
        self.t_in = -1.0

    def on_activate(self, fs) -> None:
        self.neutral = 0.0
        self.z_prev = fs.m_depth
        self.t_in = -1.0

    def step(self, fs) -> None:
        z = fs.m_depth
        dt = fs.dt
        w = (z - self.z_prev) / dt if dt > 0.0 else 0.0
        self.z_prev = z
        err = z - self.target
        if abs(err) <= self.band:
            if self.t_in < 0.0:
                self.t_in = fs.t
                fs.event("behavior", {"name": self.name, "index": self.index, "state": "at_depth", "m_depth": z})
            self.neutral += _KI * err * dt
            if 0.0 <= self.hover_for <= fs.t - self.t_in:
                self.complete(fs, cycle=self.end_action == 2)
                return
        fs.want_bpump(self, self.neutral + _KP * err + _KD * w)
        fs.want_pitch(self, self.use_pitch if self.use_pitch in (1, 2, 3) else 3, self.pitch)
        fs.want_fin(self, 0.0)


bind(DriftAtDepth, B.DD_T, "drift_at_depth")
