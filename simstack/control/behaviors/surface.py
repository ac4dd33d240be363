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
        if self.phase == CLIMB:
            if fs.m_depth > fs.u_reqd_depth_at_surface:
                if self.use_bpump != 0:  # 1, 3 flown as 2 (absolute cc); a thruster is not modelled
                    fs.want_bpump(self, self.bpump)
                fs.want_pitch(self, self.use_pitch, self.pitch)
                return
            self.phase = AT_SURFACE
            self.t_surface = fs.t
            fs.surface_reached(self)
        fs.hold_at_surface(self)
        if self.t_fix < 0.0:
            if fs.gps_fix:
                self.t_fix = fs.t
            elif fs.t - self.t_surface < self.gps_wait:
                return
            else:
                self.t_fix = fs.t  # gave up waiting: carry on without a fix
                fs.event("gps_fix", {"valid": False, "waited_s": self.gps_wait})
        ea = self.end_action
        waited = fs.t - self.t_fix - fs.u_iridium_call_secs  # the Iridium session comes first
        if waited < 0.0:
            return
        if ea == 0:
            fs.end_mission(self, "surface end_action 0: quit at the surface")
        elif ea == 2:
            self._resume(fs)
        elif ea in (1, 4):
            if waited >= self.key_wait:
                self._resume(fs)
        elif ea == 5:
            if waited >= self.key_wait:
                fs.end_mission(self, "surface end_action 5: no ^C within keystroke_wait_time, quit")
        elif ea == 3:
            if 0.0 <= fs.m_dist_to_wpt < self.end_wpt_dist or fs.m_dist_to_wpt < 0.0:
                self._resume(fs)

    def _resume(self, fs) -> None:
        fs.surface_done(self)
        self.complete(fs, cycle=True)


bind(Surface, B.SU_T, "surface")
