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
from simstack.control.kernel.behavior_kinds_k import END, EVENT, drift_step

__all__ = ["DriftAtDepth"]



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
        """The pump PID (:func:`~simstack.control.kernel.behavior_kinds_k.drift_step`); arrival and end reported."""
        r = drift_step(fs.F, self._BS, self._j)
        if r & EVENT:
            fs.event("behavior", {"name": self.name, "index": self.index, "state": "at_depth", "m_depth": fs.m_depth})
        if r & END:
            self.complete(fs, cycle=self.end_action == 2)


bind(DriftAtDepth, B.DD_T, "drift_at_depth")
