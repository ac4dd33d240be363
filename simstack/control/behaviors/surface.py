"""surface: climb to the surface, get a GPS fix, then quit, wait or resume.

Phases: *climb* (pump ``c_bpump_value``, pitch ``c_use_pitch`` /
``c_pitch_value``) until shallower than ``u_reqd_depth_at_surface``; then
*at surface*: pump full up, battery forward (``u_pitch_surface_battpos``:
nose down lifts the antenna), fin centred, GPS and air pump on. Dead
reckoning goes awaiting_fix; the first fix estimates the current
(awaiting_postfix). An Iridium session of ``u_iridium_call_secs`` follows
the fix (0 by default: none). Then by ``end_action``:

* 0 quit the mission (after the fix, or after ``gps_wait_time`` without one),
* 1 / 4 wait ``keystroke_wait_time`` for a ^C that never comes, then resume,
* 5 wait ``keystroke_wait_time``, then quit,
* 2 resume at once,
* 3 drift until ``m_dist_to_wpt`` < ``end_wpt_dist``, then resume.

On resume the behaviour goes back to waiting (surface behaviours cycle), dead
reckoning goes awaiting_dive, and the time of this "comms" is kept for
start_when 12.
"""

from __future__ import annotations

from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind
from simstack.control.kernel import behavior_kinds_k as K

__all__ = ["Surface"]

CLIMB = 0
AT_SURFACE = 1


class Surface(Behavior):
    name = "surface"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        a = self.args
        self.end_action = int(a.get("end_action", 1))
        self.gps_wait = float(a.get("gps_wait_time", 120.0))
        self.key_wait = float(a.get("keystroke_wait_time", 300.0))
        self.use_bpump = int(a.get("c_use_bpump", 2))
        self.bpump = float(a.get("c_bpump_value", 1000.0))
        self.use_pitch = int(a.get("c_use_pitch", 1))
        self.pitch = float(a.get("c_pitch_value", 0.4538))
        self.end_wpt_dist = float(a.get("end_wpt_dist", 0.0))
        self.phase = CLIMB
        self.t_surface = 0.0
        self.t_fix = -1.0

    def on_activate(self, fs) -> None:
        self.phase = CLIMB
        self.t_fix = -1.0

    def step(self, fs) -> None:
        """Climb, hold and wait (:func:`~simstack.control.kernel.behavior_kinds_k.surface_step`); what
        happened reported: the surface reached, no fix, the end by end_action."""
        r = K.surface_step(fs.F, self._BS, self._j)
        if r & K.SU_SURFACED:
            fs.surface_reached(self)
        if r & K.SU_NO_FIX:
            fs.event("gps_fix", {"valid": False, "waited_s": self.gps_wait})
        if r & K.SU_QUIT:
            fs.end_mission(self, "surface end_action 0: quit at the surface" if self.end_action == 0
                           else "surface end_action 5: no ^C within keystroke_wait_time, quit")
        elif r & K.SU_RESUME:
            self._resume(fs)
    def _resume(self, fs) -> None:
        fs.surface_done(self)
        self.complete(fs, cycle=True)


bind(Surface, B.SU_T, "surface")
